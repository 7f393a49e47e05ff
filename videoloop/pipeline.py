"""``find_loop``: source -> matte -> track -> features -> similarity -> loop.

The clip is read twice at most, and never held at full resolution:

1. a few *pilot* frames spread over the clip (keyframes, each decoded once)
   fit the matte (key colour or background) and estimate the subject's size;
   a short clip with too few keyframes for that is decoded once instead and
   kept at the analysis size;
2. one pass at the analysis resolution (``analysis_size``, the longer side),
   streamed with the decoder a few frames ahead in a thread, mattes each
   frame in a window around the subject's last box (the whole frame when
   anything may lie outside it), finds the subject's box and keeps a small
   premultiplied thumbnail of it (a few KB per frame);
3. after the pass, one crop plan aligns every thumbnail (feet on the ground
   line, centre line fixed) into feature vectors; distances, the diagonal
   filter and loop selection run on those.

Memory grows with the clip's length only through the thumbnails, the
features and the banded distance matrix (``N * max_length`` floats).
Exports re-read just the loop's frames at full resolution, one at a time,
matting each in its crop window (:func:`iter_loop_rgba`).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import time
from pathlib import Path
from typing import ClassVar

import cv2
import numpy as np

from ._version import __version__
from .errors import BadOption, InputUnreadable, NoSubjectFound
from .loop import (
    CompoundLoop,
    Drawings,
    LoopCandidate,
    LoopConfig,
    PeriodEstimate,
    Selection,
    compound_loop,
    primitive_loops,
    select_drawn_loop,
    select_loop,
    split_drawings,
    stride_lengths_near,
    thesis_line,
)
from .matte import MatteConfig, fit_matte
from .report import (
    Candidate,
    CompoundFacts,
    MatteFacts,
    PeriodFacts,
    Report,
    SourceFacts,
    Thresholds,
    TrackColumns,
    is_pattern,
    source_fingerprint,
)
from .scan import Progress, ScanConfig, pilot_frames, scan_clip
from .similarity import (
    SimilarityConfig,
    banded_distances,
    default_sigma,
    dense_to_lags,
    distance_matrix,
    features_from_thumbnails,
    filter_diagonals,
    filter_lags,
    transition_probabilities,
)
from .source import VideoInfo, open_source
from .track import (
    Box,
    Cadence,
    CropPlan,
    Track,
    TrackConfig,
    box_from_alpha,
    crop_window,
    drawn_cadence,
    make_track,
    plan_crop,
    usable_runs,
)

__all__ = ["FindConfig", "LoopResult", "find_loop", "Progress"]


@dataclasses.dataclass(frozen=True)
class FindConfig:
    """Everything that shapes a ``find`` run (recorded in the report's ``params``).

    Attributes
    ----------
    matte : MatteConfig
    track : TrackConfig
    similarity : SimilarityConfig
        Features, the diagonal filter, sigma, dense or banded distances.
    loop : LoopConfig
    scan : ScanConfig
        How the analysis pass runs (speed only; not recorded).
    fps : float, optional
        Override the clip's frame rate (image sequences need it).
    start, end : int, optional
        First and last frame (inclusive, 0-based) to analyse.
    analysis_size : int
        Longer side, in pixels, at which frames are matted and tracked.
    pilot_frames : int
        Frames sampled to fit the matte.
    background_path : str, optional
        The clean plate's path, for the report (the plate itself is in
        ``matte.background``).
    compound_length : int, optional
        Also build a compound loop (several primitive loops played as one)
        of this many frames; exports then use its play order.
    deblock : bool, optional
        Whether the analysis pass decodes with the codec's in-loop
        deblocking filter (:attr:`videoloop.source.Source.deblock`). None
        (auto): skipped for a chroma key, whose margins are tens of grey
        levels, when the pilots are keyframes (see :func:`_deblock`); kept
        for every other matte, which compares the frames with a background a
        few levels apart: skipping it there changed the loop on H.264
        footage without a screen (``python -m evaluation.deblock``). The
        pilot frames are always decoded with it (an export refits the matte
        on them), and so is everything an export writes. What was done is
        :attr:`LoopResult.deblocked`.
    """

    matte: MatteConfig = MatteConfig()
    track: TrackConfig = TrackConfig()
    similarity: SimilarityConfig = SimilarityConfig()
    loop: LoopConfig = LoopConfig()
    scan: ScanConfig = ScanConfig()
    fps: float | None = None
    start: int | None = None
    end: int | None = None
    analysis_size: int = 400
    pilot_frames: int = 40
    background_path: str | None = None
    compound_length: int | None = None
    deblock: bool | None = None

    #: Allowed ``analysis_size`` (px, the longer side).
    ANALYSIS_SIZE_RANGE: ClassVar[tuple[int, int]] = (64, 8192)
    #: Allowed ``compound_length`` (frames; the search is a table over every length up to it).
    COMPOUND_RANGE: ClassVar[tuple[int, int]] = (2, 20_000)

    def __post_init__(self):
        lo, hi = self.ANALYSIS_SIZE_RANGE
        if not lo <= self.analysis_size <= hi:
            raise ValueError(f"analysis_size must be in {lo}..{hi}, got {self.analysis_size!r}")
        lo, hi = self.COMPOUND_RANGE
        if self.compound_length is not None and not lo <= self.compound_length <= hi:
            raise BadOption(f"--compound must be in {lo}..{hi} frames, got {self.compound_length!r}")
        if self.pilot_frames < 3:
            raise ValueError(f"pilot_frames must be >= 3, got {self.pilot_frames!r}")

    def params(self) -> dict:
        """JSON-able record of the settings (the plate by path only; the scan's speed settings left out)."""
        matte = {
            f.name: getattr(self.matte, f.name)
            for f in dataclasses.fields(self.matte)
            if f.name != "background"
        }
        sim = self.similarity
        # tuples become lists, as JSON holds them, so a report reads back equal
        return _jsonable(
            {
                "matte": _jsonable(matte),
                "track": {
                    k: v
                    for k, v in dataclasses.asdict(self.track).items()
                    if k not in ("margin_frac", "align")
                },
                "features": dataclasses.asdict(sim.features),
                "loop": dataclasses.asdict(self.loop),
                "fps": self.fps,
                "start": self.start,
                "end": self.end,
                "analysis_size": self.analysis_size,
                # the crop's settings are the track's; recorded here too, where reports always had them
                "margin_frac": self.track.margin_frac,
                "align": self.track.align,
                "filter_m": sim.filter_m,
                "sigma": sim.sigma,
                "dense_limit": sim.dense_limit,
                "pilot_frames": self.pilot_frames,
                "background_path": self.background_path,
                "compound_length": self.compound_length,
                "deblock": self.deblock,
            }
        )


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


@dataclasses.dataclass(frozen=True)
class LoopResult:
    """What ``find_loop`` found.

    Attributes
    ----------
    info : VideoInfo
    decoded_frames : int
        Frames actually decoded in the analysed range.
    loop : LoopCandidate or None
        The best loop (None when no candidate fits the limits).
    good : bool
        Whether its seam ratio is within ``max_seam``.
    selection : Selection
    track : Track
        Full-resolution boxes, usable frames, ground speed.
    crop : CropPlan
        Full-resolution crop.
    matte : MatteModel
    frames : (N,) ndarray of int
        Source index of each analysed frame (row of the distance matrices).
    dp : (N, N) ndarray of float32 or None
        Filtered distances, dense (short clips only).
    dp_lags : (N, L + 1) ndarray of float32
        Filtered distances in lag form.
    sigma : float
    timings_s : dict
        Seconds per stage: ``pilot_and_fit``, ``decode_kept`` (a short clip
        decoded once for its pilots and kept), ``decode_wait`` (the analysis
        waiting on the decoder), ``matte_track_thumbnails``, ``features``,
        ``distances``, ``selection`` and ``total``.
    config : FindConfig
    pilot_frames : tuple of int
        The frames the matte was fitted on (exports refit it from them).
    compound : CompoundLoop or None
        With ``config.compound_length``: the compound loop.
    cadence : Cadence or None
        Held drawings and blends (:func:`videoloop.loop.drawn_cadence`).
    deblocked : bool
        Whether the analysis pass decoded with the deblocking filter
        (``config.deblock``, decided when it is None).
    """

    info: VideoInfo
    decoded_frames: int
    loop: LoopCandidate | None
    good: bool
    selection: Selection
    track: Track
    crop: CropPlan
    matte: object
    frames: np.ndarray
    dp: np.ndarray | None
    dp_lags: np.ndarray
    sigma: float
    timings_s: dict
    config: FindConfig
    pilot_frames: tuple[int, ...] = ()
    compound: CompoundLoop | None = None
    cadence: Cadence | None = None
    deblocked: bool = True

    @property
    def period(self) -> PeriodEstimate | None:
        return self.selection.period

    def loop_frames(self) -> list[int]:
        """Source indices of the loop, in play order (the compound loop's when there is one)."""
        if self.compound is not None:
            return list(self.compound.frames)
        if self.loop is None:
            return []
        return list(range(self.loop.start, self.loop.stop + 1))

    def to_report(self, *, files: dict | None = None) -> Report:
        """The typed report of this result (what ``report.json`` holds)."""
        info, cfg, sel = self.info, self.config, self.selection
        fps = info.fps
        src_path = info.path if is_pattern(info.path) else str(Path(info.path).resolve())
        probe = src_path if Path(src_path).exists() else Path(src_path).parent
        fingerprint = source_fingerprint(probe)
        period = sel.period
        compound = self.compound
        return Report(
            tool=f"videoloop {__version__}",
            created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            source=SourceFacts(
                path=src_path,
                name=Path(info.path).name,
                kind=info.kind,
                fps=fps,
                fps_assumed=info.fps_assumed,
                total_frames=info.n_frames,
                decoded_frames=self.decoded_frames,
                width=info.width,
                height=info.height,
                duration_s=round(info.duration_s, 4),
                frame_delays_s=tuple(info.frame_delays_s) if info.frame_delays_s else None,
                trim_start=int(self.frames[0]),
                trim_end=int(self.frames[-1]),
                size_bytes=fingerprint["size_bytes"],
                sha256_head_tail=fingerprint["sha256_head_tail"],
            ),
            summary=thesis_line(info.n_frames, self.loop) if self.loop is not None else None,
            loop=Candidate.of(self.loop, fps, good=self.good, cycles=cfg.loop.cycles),
            alternatives=tuple(
                Candidate.of(c, fps, good=bool(c.seam_ratio <= sel.max_seam)) for c in sel.alternatives
            ),
            compound=None
            if compound is None
            else CompoundFacts(
                length=compound.length,
                seconds=round(compound.length / fps, 4),
                cost=round(compound.cost, 6),
                worst_seam_ratio=round(compound.worst_seam_ratio, 4),
                good=self.good,
                transitions=tuple(Candidate.of(c, fps) for c in compound.transitions),
                frames=tuple(compound.frames),
            ),
            period=None if period is None else PeriodFacts.of(period, gait=cfg.loop.gait),
            thresholds=Thresholds(sel.max_seam, sel.length_limits[0], sel.length_limits[1]),
            verdict=sel.verdict,
            usable=tuple((int(a), int(b)) for a, b in self.track.runs()),
            track=TrackColumns.of(self.track, loop_frames=self.loop_frames() or None, cadence=self.cadence),
            crop=self.crop,
            matte=MatteFacts.of(self.matte.describe(), pilot_frames=self.pilot_frames),
            sigma=self.sigma,
            params=cfg.params(),
            timings_s=dict(self.timings_s),
            files=dict(files or {}),
        )

    def probabilities(self) -> np.ndarray | None:
        """Transition probabilities P from D' (dense clips only)."""
        if self.dp is None:
            return None
        return transition_probabilities(self.dp, sigma=self.sigma)


def _scale_box(box: Box | None, factor: float, size: tuple[int, int]) -> Box | None:
    if box is None:
        return None
    b = box.scaled(factor)
    w, h = size
    return Box(max(0, b.top), max(0, b.left), min(h, b.bottom), min(w, b.right))


def find_loop(source, config: FindConfig = FindConfig(), *, progress: Progress | None = None) -> LoopResult:
    """Find the best seamless cycle in a clip.

    Parameters
    ----------
    source : str or Path
        A video, GIF, image folder or pattern (see :func:`videoloop.source.open_source`).
    config : FindConfig
    progress : callable(stage, done, total), optional
        Called as frames are analysed.

    Returns
    -------
    LoopResult
        Also when the best loop is not good (``result.good`` is False).

    Raises
    ------
    InputUnreadable
        Not a video, corrupt, no frames.
    NoSubjectFound
        Nothing matted, or the subject never whole and in view.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    with open_source(source, fps=config.fps, start=config.start, end=config.end) as src:
        info = src.info
        a_w, a_h = src.size_for(config.analysis_size)
        model, pilot_idx, scale, buffered = _fit_on_pilot(src, config, timings)
        src.deblock = _deblock(config, model, src, pilot_idx, buffered)
        timings["pilot_and_fit"] = time.perf_counter() - t0 - timings.get("decode_kept", 0.0)
        scan = scan_clip(
            src,
            model,
            scale,
            analysis_size=config.analysis_size,
            alpha_threshold=config.track.alpha_threshold,
            config=config.scan,
            progress=progress,
            timings=timings,
            buffered=buffered,
            torso_band=config.track.torso_band,
        )
    if not scan.frames:
        raise InputUnreadable(info.path, "no frame could be decoded")
    decoded = len(scan.frames)

    t2 = time.perf_counter()
    track_cfg = config.track
    if model.method == "none":  # the whole frame is the subject: it always touches the edge
        track_cfg = dataclasses.replace(track_cfg, require_inside=False)
    torso = None if model.method == "none" else scan.torso
    track_a = make_track(
        scan.frames, scan.boxes, scan.areas, frame_size=(a_w, a_h), config=track_cfg, torso=torso
    )
    _require_subject(track_a, decoded)
    to_full = info.width / a_w
    track = track_a.scaled(to_full, (info.width, info.height))
    crop = plan_crop(track, margin_frac=config.track.margin_frac, align=config.track.align)
    features, legs = _features(scan.thumbs, track_a, scale, config)
    cadence = drawn_cadence(np.stack(scan.glimpses), info.fps) if scan.glimpses else None
    timings["features"] = time.perf_counter() - t2

    t3 = time.perf_counter()
    _, hi = config.loop.length_limits(info.fps, decoded)
    dp, dp_lags = _filtered_distances(features, track.usable, max_lag=max(2, hi + 1), config=config)
    # the legs' silhouettes alone: the step-or-stride decision looks at them
    _, shape_lags = _filtered_distances(legs, track.usable, max_lag=max(2, hi + 1), config=config)
    sigma = (
        config.similarity.sigma
        if config.similarity.sigma is not None
        else (default_sigma(dp) if dp is not None else default_sigma(dp_lags[:, 1:]))
    )
    timings["distances"] = time.perf_counter() - t3

    t4 = time.perf_counter()
    drawn = None
    if cadence is not None and cadence.drawn_on is not None:
        # drawn animation: the cycle is found over the distinct drawings, the seam between two
        drawn = select_drawn_loop(
            dp_lags,
            features,
            split_drawings(np.stack(scan.glimpses)),
            fps=info.fps,
            config=config.loop,
            usable=track.usable,
            legs=legs,
            crossing=_crosses(track_a),
            m=config.similarity.filter_m,
        )
    elif info.kind == "gif" and decoded >= 2 * _GIF_MIN_DRAWINGS:
        # a GIF keeps each held drawing once (the hold is its delay): frames that repeat exactly
        # are an animator's cycle, taken over a near repeat found earlier in the lag profile
        each = Drawings(np.arange(decoded), np.zeros(decoded, bool), np.zeros(decoded, bool))
        drawn = select_drawn_loop(
            dp_lags,
            features,
            each,
            fps=info.fps,
            config=config.loop,
            usable=track.usable,
            legs=legs,
            crossing=_crosses(track_a),
            m=config.similarity.filter_m,
            what="a GIF whose frames repeat exactly, over its",
        )
        if drawn is not None and not (drawn[1].exact and drawn[0].good):
            drawn = None
    # rows are consecutive source frames from the first analysed one
    sel = _offset_selection(
        drawn[0]
        if drawn is not None
        else select_loop(
            dp_lags, fps=info.fps, config=config.loop, shape_lags=shape_lags, crossing=_crosses(track_a)
        ),
        scan.frames[0],
    )
    if info.kind == "gif":
        # a GIF is made to loop: the whole clip wins when no loop inside it is
        # good, or when its own seam is about as smooth as the best one inside
        whole = _whole_gif_loop(features, track.usable, scan.frames, sel, config)
        if whole is not None and (
            not sel.good or sel.best is None or whole.best.seam_ratio <= _GIF_WHOLE_GAIN * sel.best.seam_ratio
        ):
            sel = whole
    if cadence is not None and cadence.label and sel.period is not None:
        sel = dataclasses.replace(
            sel, period=dataclasses.replace(sel.period, choice=f"{sel.period.choice}; {cadence.label}")
        )
    compound = None
    if config.compound_length is not None:
        compound, why = _compound(dp_lags, sel, scan.frames[0], config)
        if compound is None:  # still a report, with the plain loop and the reason (exit 3)
            sel = dataclasses.replace(sel, verdict=why)
    timings["selection"] = time.perf_counter() - t4
    timings["total"] = time.perf_counter() - t0
    return LoopResult(
        info=info,
        decoded_frames=decoded,
        loop=sel.best,
        good=(
            sel.good
            if config.compound_length is None
            else bool(compound is not None and compound.worst_seam_ratio <= config.loop.max_seam)
        ),
        selection=sel,
        compound=compound,
        track=track,
        crop=crop,
        matte=model,
        frames=np.asarray(scan.frames),
        dp=dp,
        dp_lags=dp_lags,
        sigma=float(sigma),
        timings_s={k: round(v, 4) for k, v in timings.items()},
        config=config,
        pilot_frames=tuple(int(i) for i in pilot_idx),
        cadence=cadence,
        deblocked=src.deblock,
    )


def _deblock(config: FindConfig, model, src, pilot_idx, buffered) -> bool:
    """Whether the analysis pass decodes with the deblocking filter (``config.deblock``; None: auto).

    Auto skips it for a chroma key whose pilots were keyframes read alone:
    then the pass streams the clip whatever :class:`~videoloop.scan.ScanConfig`
    says. A clip whose pilots had to be decoded to (too few keyframes) may be
    kept from that decode, made with the filter, or streamed again: with the
    filter both ways, so the result never depends on the scan's speed settings.
    ``deblock=False`` skips it in a streamed pass only: a kept clip was
    decoded with it, as its pilots need.
    """
    if buffered is not None:  # kept from the pilots' decode, which the filter always runs in
        return True
    if config.deblock is not None:
        return config.deblock
    alone = bool(np.isin(pilot_idx, src.keyframe_indices()).all())
    return not (model.method == "chroma" and alone)


def _fit_on_pilot(src, config: FindConfig, timings: dict | None = None):
    """Fit the matte on pilot frames; pick the feature scale from their largest subject.

    Returns the model, the pilot indices, the feature scale, and the whole
    clip at the analysis size when reaching the pilots meant decoding all of
    it anyway (see :func:`videoloop.scan.pilot_frames`), else None.
    """
    a_w, a_h = src.size_for(config.analysis_size)
    got, buffered = pilot_frames(
        src,
        count=config.pilot_frames,
        analysis_size=config.analysis_size,
        config=config.scan,
        timings={} if timings is None else timings,
    )
    if not got:
        raise InputUnreadable(src.info.path, "no frame could be decoded")
    pilot_idx = sorted(got)
    pilot = np.stack([got[i] for i in pilot_idx])
    # the plate stays at its own size: the matte checks its aspect and uses it
    # sharp at export's full resolution
    # the ringing rule decided by the source (the report keeps the setting asked for: exports decide again)
    model = fit_matte(pilot, config.matte.for_source(src.lossless))
    boxes = [box_from_alpha(a, threshold=config.track.alpha_threshold)[0] for a in model.alpha_batch(pilot)]
    sizes = [(b.width, b.height) for b in boxes if b is not None]
    grow = 1 + 2 * config.track.margin_frac
    est = max(max(s[0] for s in sizes), max(s[1] for s in sizes)) * grow if sizes else max(a_w, a_h)
    # never upscale: tiny frames give tiny features
    return model, pilot_idx, min(1.0, config.similarity.features.size / max(est, 1.0)), buffered


def _require_subject(track: Track, decoded: int) -> None:
    if track.usable.any():
        return
    if all(r in ("missing", "small") for r in track.reasons):
        raise NoSubjectFound(decoded, "no subject found")
    raise NoSubjectFound(decoded, "the subject is never whole and in view (it always touches the frame edge)")


def _features(thumbs: list, track_a: Track, scale: float, config: FindConfig):
    """Every thumbnail placed on one aligned canvas (feet on the ground line), flattened.

    Also the legs' silhouettes alone (the alpha of the canvas' lower half,
    halved in size), for the step-or-stride decision. Empties ``thumbs`` as
    it goes.
    """
    plan_a = plan_crop(track_a, margin_frac=config.track.margin_frac, align=config.track.align)
    canvas = (max(1, int(round(plan_a.width * scale))), max(1, int(round(plan_a.height * scale))))
    placements = []
    for k, box in enumerate(track_a.boxes):
        if box is None:
            placements.append((0, 0))
            continue
        win = crop_window(box, plan_a, track_a.pivot_at(k))
        placements.append(
            (int(round((box.top - win.top) * scale)), int(round((box.left - win.left) * scale)))
        )
    legs = _leg_silhouettes(thumbs, placements, canvas)
    feats = features_from_thumbnails(
        thumbs, placements, canvas_size=canvas, config=config.similarity.features
    )
    return feats, legs


def _leg_silhouettes(thumbs: list, placements: list, canvas: tuple[int, int]) -> np.ndarray:
    """``(N, d)`` float32: each thumbnail's alpha on the canvas, lower half, at half size."""
    cw, ch = canvas
    top = ch // 2
    out_w, out_h = max(1, cw // 2), max(1, (ch - top) // 2)
    legs = np.zeros((len(thumbs), out_h * out_w), np.float32)
    for k, (t, (y, x)) in enumerate(zip(thumbs, placements)):
        if t is None:
            continue
        board = np.zeros((ch, cw), np.float32)
        a = t[..., 3].astype(np.float32) / 255.0
        y0, x0 = max(0, y), max(0, x)
        y1, x1 = min(ch, y + a.shape[0]), min(cw, x + a.shape[1])
        if y1 > y0 and x1 > x0:
            board[y0:y1, x0:x1] = a[y0 - y : y1 - y, x0 - x : x1 - x]
        legs[k] = cv2.resize(board[top:], (out_w, out_h), interpolation=cv2.INTER_AREA).reshape(-1)
    return legs


def _crosses(track: Track) -> bool:
    """Whether the subject travels more than its own width within a run of usable frames."""
    widths = [b.width for b, u in zip(track.boxes, track.usable) if u and b is not None]
    if not widths:
        return False
    x = np.array(
        [
            np.nan if b is None else (track.pivot_at(k) if track.pivot_at(k) is not None else b.center_x)
            for k, b in enumerate(track.boxes)
        ]
    )
    travel = [np.nanmax(x[a : b + 1]) - np.nanmin(x[a : b + 1]) for a, b in usable_runs(track.usable)]
    return bool(max(travel) > float(np.median(widths)))


def _filtered_distances(features, usable, *, max_lag: int, config: FindConfig):
    """D' dense (short clips, for the heat map too) or banded, and always in lag form."""
    sim = config.similarity
    if len(features) <= sim.dense_limit:
        dp = filter_diagonals(distance_matrix(features, valid=usable), m=sim.filter_m)
        return dp, dense_to_lags(dp, max_lag=max_lag)
    return None, filter_lags(banded_distances(features, max_lag=max_lag, valid=usable), m=sim.filter_m)


#: A GIF is searched for frames that repeat exactly when it has at least twice this many frames.
_GIF_MIN_DRAWINGS = 8

#: A GIF's whole clip is its loop when its seam ratio is at most this many
#: times the best loop's inside it.
_GIF_WHOLE_GAIN = 1.15


def _whole_gif_loop(features, usable, frames, sel: Selection, config: FindConfig) -> Selection | None:
    """A GIF is made to loop: when no loop inside it is good, try the whole clip as the cycle.

    Its seam is the jump from the last frame back to the first, compared with
    the ordinary steps between consecutive frames: a GIF that already is one
    seamless cycle, such as Muybridge's 11-frame gallop, scores about 1.0.
    """
    n = len(frames)
    if n < 3 or not np.all(usable) or frames[-1] - frames[0] != n - 1 or n > config.similarity.dense_limit:
        return None
    d = distance_matrix(features)
    i = np.arange(n)
    # unfiltered: a filter window across the seam would dilute the jump with
    # the ordinary steps around it
    steps = d[i, (i + 1) % n]
    typical = float(np.median(steps[:-1]))
    if not typical > 0:
        return None
    seam = float(steps[-1])
    ratio = seam / typical
    cand = LoopCandidate(int(frames[0]), int(frames[-1]), n, seam, ratio, "the whole clip (a GIF that loops)")
    if ratio > config.loop.max_seam:
        return None
    period = sel.period
    if period is not None:
        period = dataclasses.replace(
            period,
            choice=period.choice
            + (
                (
                    f"; no loop inside the clip is good ({sel.verdict}), but the GIF loops as a whole: "
                    if not sel.good
                    else f"; the GIF loops as a whole about as smoothly as the best loop inside it "
                    f"({sel.best.seam_ratio:.2f}; a GIF is made to loop): "
                )
                + f"its last-to-first jump is {ratio:.2f} ordinary steps"
            ),
        )
    return dataclasses.replace(
        sel,
        best=cand,
        good=True,
        period=period,
        alternatives=tuple(c for c in (sel.best, *sel.alternatives) if c is not None)[
            : config.loop.alternatives
        ],
        verdict="",
    )


def _compound(dp_lags, sel: Selection, first: int, config: FindConfig) -> tuple[CompoundLoop | None, str]:
    """The compound loop of whole cycles (the stride rule of plain loops), or None and why not."""
    lo, hi = sel.length_limits
    prims = [
        dataclasses.replace(c, start=c.start + first, stop=c.stop + first)
        for c in primitive_loops(dp_lags, min_length=lo, max_length=hi)
    ]
    length = config.compound_length
    period = sel.period.period_frames if sel.period is not None else None
    compound = compound_loop(prims, length=length, period_frames=period)
    if compound is not None:
        return compound, ""
    if period is None:
        return None, f"no compound loop of {length} frames can be built from the cheapest primitive loops"
    near = " or ".join(str(n) for n in stride_lengths_near(length, period))
    return None, (
        f"no compound loop of {length} frames can be built from primitive loops of whole cycles "
        f"({period} frames each; shorter ones would swap the legs): try --compound {near}"
    )


def _offset_selection(sel: Selection, first: int) -> Selection:
    if first == 0:
        return sel

    def move(c: LoopCandidate | None):
        if c is None:
            return None
        return dataclasses.replace(c, start=c.start + first, stop=c.stop + first)

    return dataclasses.replace(
        sel, best=move(sel.best), alternatives=tuple(move(c) for c in sel.alternatives)
    )
