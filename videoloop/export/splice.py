"""Splicing two loops of the same motion into one longer loop (thesis fig. 24).

Two takes of a walk each give a loop, A (``La`` frames) and B (``Lb``). The
spliced loop plays a run of A, jumps into B, plays a run of B and jumps back
to A::

    A[s], A[s+1], ..., A[p],  B[q], B[q+1], ..., B[r],  (back to A[s])

with indices cyclic within each loop. Its two seams are ``A[p] -> B[q]``
(good when ``B[q]`` looks like ``A[p+1]``) and ``B[r] -> A[s]`` (good when
``A[s]`` looks like ``B[r+1]``). Frames are compared as ``find`` compares
them: the same per-frame features (:mod:`videoloop.similarity`: matted
crop on neutral grey, downscaled), the same L2 distances, and the same
diagonal filter over ``2m`` neighbouring frames (cyclic here, since both are
loops), so a seam also matches the motion's direction and speed.

B's frames are first brought onto A's crop: scaled so the subject is as
tall, feet on A's ground line, centre line on A's. The two runs' lengths are
bounded by ``min_fraction`` and ``max_fraction`` of each loop; with whole
cycles allowed the best splice is often both loops in full, joined twice at
their single best-matching pair of frames.

The seam ratio of each seam is its filtered distance over the median
filtered distance between consecutive frames within the smoother of the
two loops (1.0 is as smooth as an ordinary step of either take; measured:
two takes of CASIA subject 001, 0.97; CASIA 001 against the izzy90 walker,
1.55, where the median over both takes' steps gave 1.39, hiding the change of
person behind the noisier take's steps). As with ``find``, a splice is
good when both ratios are at most ``max_seam`` (1.5); otherwise its
``verdict`` says which seam failed (two different people, or two different
motions, cannot be joined smoothly).

A spliced folder holds a ``report.json`` (the same version-1 report as
``find`` writes, with ``source.kind = 'splice'``: its frames are the folder's
own ``frames/``, and ``splice`` holds the takes and seams), so ``export``,
``composite`` and ``splice`` read it like any loop folder
(:func:`read_frames_of`).
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import warnings
from pathlib import Path

import cv2
import numpy as np

from .._version import __version__
from ..errors import InputUnreadable
from ..fsutil import atomic_dir
from ..loop import LoopConfig
from ..report import write_report
from ..report.schema import Candidate, GifFacts, MatteFacts, Report, SourceFacts, Thresholds, TrackColumns
from ..similarity import (
    FeatureConfig,
    SimilarityConfig,
    assemble_features,
    binomial_weights,
    distance_matrix,
    feature_scale,
    thumbnail,
)
from ..source import FPS_RANGE, check_image_size
from ..track import Box, CropPlan
from .composite import measured_travel
from .config import ExportConfig
from .frames import write_frames
from .gif import write_gif
from .loop_frames import LoopFrames, read_loop_frames

__all__ = [
    "SpliceConfig",
    "Seam",
    "Splice",
    "subject_height",
    "fit_frames",
    "loop_features",
    "cross_distances",
    "splice_loops",
    "splice_report",
    "write_splice",
    "is_splice",
    "read_spliced",
    "read_frames_of",
]


@dataclasses.dataclass(frozen=True)
class SpliceConfig:
    """How two loops are spliced.

    Attributes
    ----------
    min_fraction, max_fraction : float
        Bounds on each run's length as a fraction of its loop (0 < min <= max <= 1).
    filter_m : int
        Diagonal filter half-width (``find``'s ``--filter-m``).
    feature_size : int
        Longer side of the feature image (``find``'s ``--feature-size``).
    max_seam : float
        Largest seam ratio of a good splice (``find``'s ``--max-seam``).
    """

    min_fraction: float = 0.5
    max_fraction: float = 1.0
    filter_m: int = SimilarityConfig.filter_m
    feature_size: int = FeatureConfig.size
    max_seam: float = LoopConfig.max_seam

    @classmethod
    def for_report(cls, report, *, max_seam: float | None = None, **fields) -> SpliceConfig:
        """The settings take A's ``find`` used (its filter, feature size and threshold), unless given."""
        params = report.params
        features = params.get("features") if isinstance(params.get("features"), dict) else {}
        return cls(
            filter_m=int(params.get("filter_m", cls.filter_m)),
            feature_size=int(features.get("size", cls.feature_size)),
            max_seam=float(
                max_seam
                if max_seam is not None
                else (report.thresholds.max_seam if report.thresholds is not None else cls.max_seam)
            ),
            **fields,
        )

    def __post_init__(self):
        if not 0 < self.min_fraction <= self.max_fraction <= 1:
            raise ValueError(
                f"min_fraction/max_fraction: need 0 < min <= max <= 1, got "
                f"{self.min_fraction!r}, {self.max_fraction!r}"
            )
        lo, hi = SimilarityConfig.FILTER_M_RANGE
        if not lo <= self.filter_m <= hi:
            raise ValueError(f"filter_m: must be in {lo}..{hi}, got {self.filter_m!r}")
        lo, hi = FeatureConfig.SIZE_RANGE
        if not lo <= self.feature_size <= hi:
            raise ValueError(f"feature_size: must be in {lo}..{hi}, got {self.feature_size!r}")
        if not (math.isfinite(self.max_seam) and self.max_seam > 0):
            raise ValueError(f"max_seam: must be a positive number, got {self.max_seam!r}")


@dataclasses.dataclass(frozen=True)
class Seam:
    """One jump of the spliced loop: after ``from_take`` frame ``from_frame`` comes ``to_take`` frame ``to_frame``.

    Frames are source indices of each take; positions are 0-based in each loop.
    """

    from_take: str
    from_frame: int
    from_position: int
    to_take: str
    to_frame: int
    to_position: int
    distance: float
    seam_ratio: float


@dataclasses.dataclass(frozen=True)
class Splice:
    """A spliced loop.

    Attributes
    ----------
    loop : LoopFrames
        The frames in play order (on A's crop), ``source_frames`` from both takes.
    takes : tuple of str
        ``'a'`` or ``'b'`` for each frame.
    a_positions, b_positions : tuple of int
        Loop positions used from A and from B, in play order.
    seams : tuple of Seam
        ``A -> B`` then ``B -> A``.
    b_scale : float
        Scale applied to B's frames.
    max_seam : float
        The threshold the seams were held to.
    """

    loop: LoopFrames
    takes: tuple
    a_positions: tuple
    b_positions: tuple
    seams: tuple
    b_scale: float
    max_seam: float = 1.5

    @property
    def worst_seam_ratio(self) -> float:
        return max(s.seam_ratio for s in self.seams)

    @property
    def good(self) -> bool:
        return self.worst_seam_ratio <= self.max_seam

    @property
    def verdict(self) -> str:
        """Why the splice is not good ("" when it is)."""
        bad = [s for s in self.seams if s.seam_ratio > self.max_seam]
        if not bad:
            return ""
        parts = [
            f"seam {s.from_take.upper()} {s.from_frame} -> {s.to_take.upper()} {s.to_frame} has ratio "
            f"{s.seam_ratio:.2f}"
            for s in bad
        ]
        return (
            "; ".join(parts) + f", over the threshold {self.max_seam:.2f}: the takes do not meet smoothly "
            "(a different subject, motion or viewpoint?)"
        )

    def as_dict(self) -> dict:
        return {
            "good": self.good,
            "verdict": self.verdict,
            "max_seam": self.max_seam,
            "worst_seam_ratio": round(self.worst_seam_ratio, 4),
            "length": len(self.takes),
            "fps": self.loop.fps,
            "a_positions": list(self.a_positions),
            "b_positions": list(self.b_positions),
            "a_frames": [f for f, t in zip(self.loop.source_frames, self.takes) if t == "a"],
            "b_frames": [f for f, t in zip(self.loop.source_frames, self.takes) if t == "b"],
            "b_scale": round(self.b_scale, 4),
            "seams": [dataclasses.asdict(s) for s in self.seams],
        }


def subject_height(frames, *, ground_line: int) -> float:
    """Median height (px) of the silhouette above the ground line over a loop's frames."""
    heights = []
    for f in frames:
        rows = np.flatnonzero((f[..., 3] >= 128).any(axis=1))
        if len(rows):
            heights.append(ground_line - rows[0])
    return float(np.median(heights)) if heights else 0.0


def fit_frames(
    loop: LoopFrames, *, scale: float, height: int, width: int, ground_line: int, pivot_x: int
) -> list[np.ndarray]:
    """A loop's RGBA frames scaled by ``scale`` and moved onto another crop (ground line and centre line kept).

    Returns
    -------
    list of (height, width, 4) ndarray of uint8
    """
    m = np.float32(
        [[scale, 0, pivot_x - scale * loop.pivot_x], [0, scale, ground_line - scale * loop.ground_line]]
    )
    out = []
    for f in loop.frames:
        pre = f.astype(np.float32)
        pre[..., :3] *= pre[..., 3:] / 255.0
        warped = cv2.warpAffine(
            pre,
            m,
            (width, height),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0, 0),
        )
        a = warped[..., 3:]
        warped[..., :3] = np.where(a > 1e-3, warped[..., :3] * 255.0 / np.maximum(a, 1e-3), 0)
        out.append(np.clip(warped + 0.5, 0, 255).astype(np.uint8))
    return out


def loop_features(frames, *, feature_size: int = 80) -> np.ndarray:
    """``find``'s per-frame features for aligned RGBA crops.

    Returns
    -------
    (N, d) ndarray of float32
    """

    h, w = frames[0].shape[:2]
    config = FeatureConfig(size=feature_size)
    scale = feature_scale(w, h, size=feature_size)
    box = Box(0, 0, h, w)
    thumbs = [thumbnail(f[..., :3], f[..., 3].astype(np.float32) / 255.0, box, scale=scale) for f in frames]
    th, tw = thumbs[0].shape[:2]
    return assemble_features(thumbs, [(0, 0)] * len(thumbs), canvas_size=(tw, th), config=config)


def _cyclic_filter(d: np.ndarray, m: int) -> np.ndarray:
    """``D'[i, j] = sum_k w_k D[i+k, j+k]`` with both indices cyclic."""

    if m == 0:
        return d.copy()
    out = np.zeros_like(d)
    for w, k in zip(binomial_weights(m), range(-m, m)):
        out += np.float32(w) * np.roll(np.roll(d, -k, axis=0), -k, axis=1)
    return out


def cross_distances(
    fa: np.ndarray, fb: np.ndarray, *, m: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filtered distances between two loops' features, and within each.

    Returns
    -------
    ab : (La, Lb) ndarray of float32
        ``D'[A_i, B_j]``.
    aa : (La, La) ndarray of float32
    bb : (Lb, Lb) ndarray of float32
    """

    d = distance_matrix(np.concatenate([fa, fb]))
    la = len(fa)
    return (_cyclic_filter(d[:la, la:], m), _cyclic_filter(d[:la, :la], m), _cyclic_filter(d[la:, la:], m))


def _bounds(length: int, config: SpliceConfig) -> range:
    lo = max(1, math.ceil(config.min_fraction * length - 1e-9))
    hi = max(lo, math.floor(config.max_fraction * length + 1e-9))
    return range(lo, hi + 1)


def splice_loops(a: LoopFrames, b: LoopFrames, *, config: SpliceConfig = SpliceConfig()) -> Splice:
    """Splice loop B into loop A at their best-matching frames (two seams).

    Parameters
    ----------
    a, b : LoopFrames
        The two loops (aligned crops, loop order).
    config : SpliceConfig

    Returns
    -------
    Splice

    Warns
    -----
    UserWarning
        When the two loops' frame rates differ by more than 1% (A's is used).
    """
    if len(a.frames) < 2 or len(b.frames) < 2:
        raise ValueError("a/b: each loop needs at least 2 frames")
    if abs(a.fps - b.fps) > 0.01 * a.fps:
        warnings.warn(
            f"the loops' frame rates differ ({a.fps:g} vs {b.fps:g} fps); playing both at {a.fps:g}",
            UserWarning,
            stacklevel=2,
        )
    h, w = a.frames[0].shape[:2]
    ha, hb = (
        subject_height(a.frames, ground_line=a.ground_line),
        subject_height(b.frames, ground_line=b.ground_line),
    )
    scale = ha / hb if ha > 0 and hb > 0 else 1.0
    if abs(scale - 1) < 0.02:
        scale = 1.0
    b_frames = fit_frames(b, scale=scale, height=h, width=w, ground_line=a.ground_line, pivot_x=a.pivot_x)
    fa = loop_features(list(a.frames), feature_size=config.feature_size)
    fb = loop_features(b_frames, feature_size=config.feature_size)
    ab, aa, bb = cross_distances(fa, fb, m=config.filter_m)
    la, lb = len(fa), len(fb)
    # seam 1 after A[p] comes B[q]: cost ab[p+1, q]; seam 2 after B[r] comes A[s]: cost ab[s, r+1]
    seam1 = np.roll(ab, -1, axis=0)  # seam1[p, q] = ab[p+1, q]
    seam2 = np.roll(ab, -1, axis=1)  # seam2[s, r] = ab[s, r+1]
    runs_a, runs_b = np.array(_bounds(la, config)), np.array(_bounds(lb, config))
    # a seam must be as smooth as an ordinary step of either take: of the smoother one
    step_a = float(np.median(np.diagonal(np.roll(aa, -1, axis=1))))
    step_b = float(np.median(np.diagonal(np.roll(bb, -1, axis=1))))
    step = min(step_a, step_b) or 1e-9
    eps = 1e-6 * step  # among equal costs, prefer the longer loop
    lengths = runs_a[:, None] + runs_b[None, :]
    best = (math.inf, None)
    for p in range(la):
        s_idx = (p - runs_a + 1) % la
        for q in range(lb):
            r_idx = (q + runs_b - 1) % lb
            score = seam1[p, q] + seam2[np.ix_(s_idx, r_idx)] - eps * lengths
            k = int(np.argmin(score))
            if score.flat[k] < best[0]:
                best = (float(score.flat[k]), (p, q, int(s_idx[k // len(r_idx)]), int(r_idx[k % len(r_idx)])))
    p, q, s, r = best[1]
    a_pos = [(s + k) % la for k in range((p - s) % la + 1)]
    b_pos = [(q + k) % lb for k in range((r - q) % lb + 1)]
    d1, d2 = float(seam1[p, q]), float(seam2[s, r])
    seams = (
        Seam("a", a.source_frames[p], p, "b", b.source_frames[q], q, d1, d1 / step),
        Seam("b", b.source_frames[r], r, "a", a.source_frames[s], s, d2, d2 / step),
    )
    frames = tuple([a.frames[i] for i in a_pos] + [b_frames[i] for i in b_pos])
    sources = tuple([a.source_frames[i] for i in a_pos] + [b.source_frames[i] for i in b_pos])
    loop = LoopFrames(frames, sources, a.fps, a.ground_line, a.pivot_x)
    return Splice(
        loop,
        tuple(["a"] * len(a_pos) + ["b"] * len(b_pos)),
        tuple(a_pos),
        tuple(b_pos),
        seams,
        scale,
        config.max_seam,
    )


def _clip_facts(report) -> dict:
    if report is None:
        return {}
    loop = report.loop
    return {
        "path": report.source.path,
        "name": report.source.name,
        "loop": None if loop is None else loop.to_json(),
    }


def splice_report(splice: Splice, *, a_report=None, b_report=None, a_name: str, b_name: str):
    """The spliced loop's report (a typed :class:`~videoloop.report.Report`, ``source.kind = 'splice'``).

    Its source is the folder's own ``frames/``; ``params['splice']`` holds
    the takes, their facts and the seams. ``a_report``/``b_report``
    (LoopReports) give the takes' ground speeds (B's scaled like its frames);
    without them the speed is 0.
    """

    loop = splice.loop
    n = len(loop.frames)
    h, w = loop.frames[0].shape[:2]
    travel = 0.0
    if a_report is not None and b_report is not None:
        n_a = len(splice.a_positions)
        travel = (
            measured_travel(a_report) * n_a + measured_travel(b_report) * splice.b_scale * (n - n_a)
        ) / n
    worst = max(splice.seams, key=lambda s: s.seam_ratio)
    ab, ba = splice.seams
    seconds = round(n / loop.fps, 4)
    source = SourceFacts(
        path="frames",
        name=f"splice of {Path(a_name).stem} and {Path(b_name).stem}",
        kind="splice",
        fps=loop.fps,
        fps_assumed=False,
        total_frames=n,
        decoded_frames=n,
        width=w,
        height=h,
        duration_s=seconds,
        frame_delays_s=None,
        trim_start=0,
        trim_end=n - 1,
    )
    candidate = Candidate(
        start=0,
        stop=n - 1,
        length=n,
        seconds=seconds,
        cost=round(worst.distance, 6),
        seam_ratio=round(worst.seam_ratio, 4),
        kind="splice",
        good=splice.good,
        cycles=1,
    )
    track = TrackColumns(
        frames=tuple(range(n)),
        boxes=tuple(Box(0, 0, h, w) for _ in range(n)),
        usable=(True,) * n,
        reasons=("",) * n,
        ground_speed_px=(round(travel, 4),) * n,
    )
    facts = {
        "takes": {
            "a": {"folder": a_name, **_clip_facts(a_report)},
            "b": {"folder": b_name, **_clip_facts(b_report)},
        },
        **splice.as_dict(),
    }
    return Report(
        source=source,
        loop=candidate,
        alternatives=(),
        period=None,
        thresholds=Thresholds(max_seam=splice.max_seam, min_length=n, max_length=n),
        verdict=splice.verdict,
        usable=((0, n - 1),),
        track=track,
        crop=CropPlan(width=w, height=h, ground_line=loop.ground_line, margin=0),
        matte=MatteFacts(method="none", picked="the spliced takes' own mattes (RGBA frames in frames/)"),
        params={"splice": facts},
        summary=(
            f"Spliced: {len(splice.a_positions)} frames of A + {len(splice.b_positions)} of B = {n} frames, "
            f"seam ratios {ab.seam_ratio:.2f} (A->B) and {ba.seam_ratio:.2f} (B->A)"
        ),
        files={"frames": "frames/", "splice": "splice.json", **({"gif": "loop.gif"} if splice.good else {})},
        tool=f"videoloop {__version__}",
        created=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    )


def write_splice(
    splice: Splice,
    dest,
    *,
    a_name: str,
    b_name: str,
    a_report=None,
    b_report=None,
    force: bool = False,
    gif_background: str = "#ffffff",
) -> dict:
    """Write a spliced loop folder: ``report.json``, ``splice.json``, ``frames/`` and, when good, ``loop.gif``.

    A splice that is not good (:attr:`Splice.good`) gets its report, its
    ``splice.json`` and its frames, but no GIF (as ``find`` writes no GIF of
    a loop that is not good).

    Returns
    -------
    dict
        The ``splice.json`` content.
    """
    import json

    dest = Path(dest)
    loop = splice.loop
    report = splice_report(splice, a_report=a_report, b_report=b_report, a_name=a_name, b_name=b_name)
    with atomic_dir(dest, force=force) as tmp:
        write_frames(
            loop.frames,
            tmp / "frames",
            fps=loop.fps,
            ground_line=loop.ground_line,
            pivot_x=loop.pivot_x,
            source_frames=loop.source_frames,
            extra={"takes": list(splice.takes), "clips": {"a": a_name, "b": b_name}},
        )
        doc = {"version": 1, "kind": "splice", "a": a_name, "b": b_name, **splice.as_dict()}
        doc["files"] = {"frames": "frames/", "report": "report.json"}
        if splice.good:
            gif = write_gif(
                loop.frames, tmp / "loop.gif", fps=loop.fps, background=gif_background, max_size=360
            )
            doc["files"]["gif"] = "loop.gif"
            doc["gif_size_bytes"] = gif.size_bytes
            report = report.replace(
                gif=GifFacts(gif.size_bytes, gif.width, gif.height, round(gif.duration_s, 4))
            )
        (tmp / "splice.json").write_text(json.dumps(doc, indent=1) + "\n")
        write_report(report, tmp / "report.json")
    return doc


def is_splice(report) -> bool:
    """Whether a LoopReport is a spliced folder's (its frames are its own ``frames/``)."""
    return report.source.kind == "splice"


def read_spliced(report) -> LoopFrames:
    """A spliced folder's loop, read from its ``frames/`` (RGBA, in play order).

    Raises
    ------
    InputUnreadable
        ``frames/`` or its sidecar is missing or damaged.
    """
    import json

    from PIL import Image, UnidentifiedImageError

    folder = report.folder / "frames"
    try:
        sidecar = folder / "loop.json"
        if sidecar.exists() and not sidecar.is_file():
            raise ValueError("loop.json is not a regular file")
        if sidecar.stat().st_size > 16 << 20:
            raise ValueError("loop.json is over 16 MB")
        meta = json.loads(sidecar.read_text())
        if not isinstance(meta, dict):
            raise TypeError("loop.json is not a JSON object")
        names, fps = meta["files"], float(meta["fps"])
        if not isinstance(names, list) or not 1 <= len(names) <= ExportConfig.MAX_LOOP_FRAMES:
            raise ValueError(f"'files' must list 1..{ExportConfig.MAX_LOOP_FRAMES} frame files")
        if not all(isinstance(n, str) and n and Path(n).name == n and n not in (".", "..") for n in names):
            raise ValueError("'files' must name files inside frames/")
        if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
            raise ValueError(f"'fps' {fps!r} is outside {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g}")
        frames = []
        for name in names:
            check_image_size(folder / name)
            with Image.open(folder / name) as im:
                frames.append(np.asarray(im.convert("RGBA"), dtype=np.uint8).copy())
        return LoopFrames(
            tuple(frames),
            tuple(int(i) for i in meta["source_frames"]),
            fps,
            int(meta["ground_line"]),
            int(meta["pivot_x"]),
        )
    except RecursionError:
        raise InputUnreadable(folder, "loop.json is nested too deeply") from None
    except (OSError, ValueError, KeyError, TypeError, UnidentifiedImageError) as err:
        detail = str(err).splitlines()[0][:160] if str(err).strip() else type(err).__name__
        raise InputUnreadable(folder, f"the spliced loop's frames are missing or damaged ({detail})") from err


def read_frames_of(report, *, source=None, model=None, progress=None) -> LoopFrames:
    """Any loop folder's frames: a splice's from its ``frames/``, others re-read from their clip."""
    if is_splice(report):
        return read_spliced(report)

    return read_loop_frames(report, source=source, model=model, progress=progress)
