"""``videoloop find walk.bvh``: the seamless cycle of a mocap walk, reported like a video's.

The same similarity engine runs on pose features (joint positions relative to
the hips in the body's heading frame, and their velocities) instead of pixels;
the loop's frames are drawn by :mod:`videoloop.mocap.render` as a shaded
figure walking in place, so plates, GIFs and movies come from the same export
code as for video.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import InputUnreadable
from ..loop import LoopCandidate, LoopConfig, Selection, thesis_line
from ..report import (
    Candidate,
    MatteFacts,
    PeriodFacts,
    Report,
    SourceFacts,
    Thresholds,
    TrackColumns,
    source_fingerprint,
)
from ..similarity import (
    SimilarityConfig,
    banded_distances,
    distance_matrix,
    filter_diagonals,
    filter_lags,
)
from ..track import CropPlan
from .body import find_body
from .bvh import read_bvh
from .gait import analyse_gait, walk_cycle
from .motion import Motion
from .pose import feature_joints, pose_features
from .render import RenderConfig, render_layout, render_rgba
from .skeletons import JointMap, SkeletonUnrecognised
from .walking import analysis_step, steady_walk

__all__ = [
    "MocapLoopResult",
    "find_mocap_loop",
    "iter_mocap_rgba",
    "mocap_ground_line",
    "seam_shares",
    "MOCAP_RENDER",
]

#: How mocap loops are drawn for previews and exports: walking in place.
MOCAP_RENDER = RenderConfig(width=360, height=480, camera="follow")


@dataclasses.dataclass(frozen=True)
class MocapLoopResult:
    """What ``find`` found in a BVH walk.

    Attributes
    ----------
    path : str
    motion : Motion
    loop : LoopCandidate or None
    good : bool
    selection : Selection
    dp : (T, T) ndarray of float32 or None
        Filtered pose distances (for the heat map); None beyond
        ``SimilarityConfig.dense_limit`` frames (a 100 000-frame capture
        would need 37 GiB), when ``dp_lags`` holds the band.
    stride_frames : float
        The stride measured from foot contacts (NaN when no steps were found).
    config : LoopConfig
    """

    path: str
    motion: Motion
    loop: LoopCandidate | None
    good: bool
    selection: Selection
    dp: np.ndarray
    stride_frames: float
    config: LoopConfig
    joint_map: JointMap | None = None
    #: (T, L + 1) filtered distances in lag form (``[i, l] = D'[i, i + l]``) when ``dp`` is None.
    dp_lags: np.ndarray | None = None

    @property
    def period(self):
        return self.selection.period

    def loop_frames(self) -> list[int]:
        return [] if self.loop is None else list(range(self.loop.start, self.loop.stop + 1))

    def to_report(self, *, files: dict | None = None) -> Report:
        """The typed report, in the same shape as a video's (the figure is drawn, not matted)."""
        motion, sel = self.motion, self.selection
        fps = float(motion.fps)
        n = motion.n_frames
        period = sel.period
        fingerprint = source_fingerprint(self.path)
        stride = (
            ""
            if not math.isfinite(self.stride_frames)
            else f"; the feet measure a stride of {self.stride_frames:.1f} frames"
        )
        return Report(
            tool=f"videoloop {__version__}",
            created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            source=SourceFacts(
                path=self.path,
                name=Path(self.path).name,
                kind="bvh",
                fps=fps,
                fps_assumed=False,
                total_frames=n,
                decoded_frames=n,
                width=MOCAP_RENDER.width,
                height=MOCAP_RENDER.height,
                duration_s=round(n / fps, 4),
                frame_delays_s=None,
                trim_start=0,
                trim_end=n - 1,
                joints=len(motion.skeleton.names),
                size_bytes=fingerprint["size_bytes"],
                sha256_head_tail=fingerprint["sha256_head_tail"],
            ),
            summary=thesis_line(n, self.loop) if self.loop is not None else None,
            loop=Candidate.of(self.loop, fps, good=self.good, cycles=self.config.cycles),
            alternatives=tuple(
                Candidate.of(c, fps, good=bool(c.seam_ratio <= sel.max_seam)) for c in sel.alternatives
            ),
            period=None
            if period is None
            else PeriodFacts.of(period, gait="any (pose features tell the legs apart)", choice_suffix=stride),
            thresholds=Thresholds(sel.max_seam, sel.length_limits[0], sel.length_limits[1]),
            verdict=sel.verdict,
            usable=((0, n - 1),),
            track=TrackColumns(),
            crop=CropPlan(
                width=MOCAP_RENDER.width,
                height=MOCAP_RENDER.height,
                ground_line=mocap_ground_line(motion, joint_map=self.joint_map),
                margin=0,
                align="feet",
                floor_y=None,
            ),
            matte=MatteFacts("none", "mocap: the figure is drawn, not matted"),
            params={
                "loop": dataclasses.asdict(self.config),
                "render": dataclasses.asdict(MOCAP_RENDER),
                # exports draw the figure again and must find its joints again
                **({"joint_map": _jsonable_roles(self.joint_map)} if self.joint_map is not None else {}),
            },
            files=dict(files or {}),
        )


def find_mocap_loop(
    path, config: LoopConfig | None = None, *, filter_m: int = 2, joint_map=None
) -> MocapLoopResult:
    """Find the walk's cycle in a BVH file.

    Pose features tell the left leg from the right, so the first repeat is the
    stride itself (``gait='any'``); when foot contacts are found the length is
    held to 0.8-1.25 strides unless ``config`` gives limits. The cycle is
    sought in the steady walking part at about 30 fps
    (:func:`~videoloop.mocap.gait.walk_cycle`); ``joint_map`` (a
    :class:`~videoloop.mocap.skeletons.JointMap`) names joints the skeleton
    families do not.

    Raises
    ------
    InputUnreadable
        A malformed BVH file, or a skeleton whose biped joints cannot be found.
    """

    config = LoopConfig() if config is None else config
    motion = read_bvh(path)
    try:
        body = find_body(motion.skeleton, joint_map=joint_map)
    except SkeletonUnrecognised as err:
        raise InputUnreadable(path, str(err)) from err
    gait = analyse_gait(motion, body=body)
    steady = steady_walk(motion, gait, body=body)
    sel = walk_cycle(motion, gait=gait, config=config, m=filter_m, body=body, steady=steady)
    cfg = dataclasses.replace(
        config, gait="any", min_length=sel.length_limits[0], max_length=sel.length_limits[1]
    )
    features = pose_features(motion, body=body)
    if sel.best is not None and not sel.good and sel.verdict.startswith("best seam ratio"):
        shares = seam_shares(features, body, sel.best, step=analysis_step(motion.fps), m=filter_m)
        top = sorted(shares.items(), key=lambda kv: -kv[1])[:2]
        sel = dataclasses.replace(
            sel,
            verdict=sel.verdict
            + "; the jump is in the "
            + " and the ".join(f"{k} ({v:.0%})" for k, v in top),
        )
    dp, dp_lags = None, None
    if motion.n_frames <= SimilarityConfig().dense_limit:
        dp = filter_diagonals(distance_matrix(features), m=filter_m)
    else:  # the band the heat map draws: lags up to the longest length allowed
        hi = cfg.length_limits(motion.fps, motion.n_frames)[1]
        dp_lags = filter_lags(banded_distances(features, max_lag=max(2, hi + 1)), m=filter_m)
    # the stride over the whole walk the cycle is sought in (a styled rhythm's steps are uneven)
    stride = float(
        gait.stride_frames if steady is None else steady.walk_stride_frames or steady.stride_frames
    )
    return MocapLoopResult(
        str(Path(path).resolve()),
        motion,
        sel.best,
        sel.good,
        sel,
        dp,
        stride,
        cfg,
        joint_map=joint_map,
        dp_lags=dp_lags,
    )


def iter_mocap_rgba(path, frames, *, joint_map: JointMap | None = None) -> Iterator[tuple[int, np.ndarray]]:
    """Draw chosen frames of a BVH walk as RGBA (walking in place, ground line fixed)."""
    motion = read_bvh(path)
    body = find_body(motion.skeleton, joint_map=joint_map)
    layout = render_layout(motion, config=MOCAP_RENDER, body=body)
    wanted = list(frames)
    # only the wanted frames are drawn (a loop late in a 100 000-frame capture once drew every frame before it)
    order = sorted(set(wanted))
    images = dict(
        zip(order, render_rgba(motion, config=MOCAP_RENDER, layout=layout, body=body, frames=order))
    )
    for index in wanted:
        yield index, images[index]


def mocap_ground_line(motion: Motion, *, joint_map: JointMap | None = None) -> int:
    """The image row the rendered figure's feet stand on."""
    body = find_body(motion.skeleton, joint_map=joint_map)
    return int(render_layout(motion, config=MOCAP_RENDER, body=body).ground_line)


def _jsonable_roles(joint_map: JointMap) -> dict:
    return {role: list(v) if isinstance(v, tuple) else v for role, v in joint_map.roles.items()}


def seam_shares(features: np.ndarray, body, loop: LoopCandidate, *, step: int = 1, m: int = 2) -> dict:
    """Which body parts the seam's jump is in: each part's share of the squared feature distance.

    The distance from the frames around the loop's last frame + 1 to those around its first
    (offsets ``-m*step .. m*step - 1``, the diagonal filter's span), split by the joints of
    :data:`~videoloop.mocap.body.BODY_PARTS` (positions and velocities) and ``hips`` (the hips'
    height and travel).

    Parameters
    ----------
    features : (T, d) ndarray
        From :func:`~videoloop.mocap.pose.pose_features`.
    body : BodyMap
    loop : LoopCandidate
    step, m : int
        The analysis step and the filter's half-width in analysis frames.

    Returns
    -------
    dict of str to float
        Shares summing to 1 (all 0 when the seam is exact).
    """
    T, d = features.shape
    joints = feature_joints(body)
    half = 3 * len(joints) + 1  # positions and the hips' height; velocities follow, then the travel
    groups: dict[str, list[int]] = {}
    for i, j in enumerate(joints):
        cols = [3 * i + a for a in range(3)]
        groups.setdefault(body.part_of(j) or "torso", []).extend(cols + [half + c for c in cols])
    groups["hips"] = [half - 1, 2 * half - 1, *range(2 * half, d)]
    offs = [o for o in range(-m * step, max(1, m * step)) if 0 <= loop.start + o and loop.stop + 1 + o < T]
    if not offs:
        return {k: 0.0 for k in groups}
    a = features[[loop.start + o for o in offs]].astype(np.float64)
    b = features[[loop.stop + 1 + o for o in offs]].astype(np.float64)
    sq = ((a - b) ** 2).sum(axis=0)
    total = float(sq.sum())
    return {k: (float(sq[c].sum()) / total if total > 0 else 0.0) for k, c in groups.items()}
