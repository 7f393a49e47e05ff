"""The steady part of a walk, and the analysis rate of a high-frame-rate capture.

A capture such as CMU's 131_01 starts standing, walks a few strides, stops
and strikes poses. The cycle of the walk is only in the walking, so
:func:`steady_walk` finds the longest run of regular, alternating steps
(each a real step: the feet apart at the strike by
:attr:`WalkConfig.min_step_legs` leg lengths, the swinging foot no higher than
:attr:`WalkConfig.max_lift_legs`, each step lasting about as long as the
run's median), and the cycle is sought there only.

At 120 fps consecutive poses are four times closer than at 30 fps, so a seam
ratio (the seam's jump over an ordinary frame-to-frame step) would be four
times harsher for the same jump. The cycle is therefore chosen at an
*analysis rate* near :attr:`WalkConfig.analysis_fps` (every k-th frame, k =
round(fps / 30)) and mapped back to the file's frames
(:func:`selection_at_full_rate`): the seam ratio compares the seam with the
motion over one analysis frame (1/30 s). The chosen cycle is then refined
at the file's rate (:func:`refine_at_full_rate`): its start and length move
by up to ``k - 1`` file frames to the best seam there, measured on the same
time scale (the diagonal filter ``k`` times as wide, the ordinary step the
motion over ``k`` file frames), so the ratio stays comparable with a 30 fps
video's while the cycle's length need not be a multiple of ``k``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..similarity import banded_distances, filter_lags
from .body import BodyMap, find_body, measure
from .conventions import UP_AXIS
from .motion import Motion, forward_kinematics

__all__ = [
    "WalkConfig",
    "SteadyWalk",
    "steady_walk",
    "analysis_step",
    "selection_at_full_rate",
    "refine_at_full_rate",
]


@dataclass(frozen=True)
class WalkConfig:
    """What counts as steady walking, and the analysis rate.

    Parameters
    ----------
    min_step_s, max_step_s : float
        A step (strike to the other foot's strike) lasts this long (seconds).
    min_step_legs : float
        At the strike the two ankles are at least this many leg lengths apart
        (horizontally): a step, not a shuffle or a pose.
    min_swing_step_legs : float
        The same for contacts from the swing detector
        (:func:`~videoloop.mocap.gait.swing_contacts`, a sliding walk's
        short steps: CMU 131_02's feet are 0.12-0.31 leg lengths apart).
    max_lift_legs : float
        During a step the swinging ankle rises at most this many leg lengths
        above its lowest height: higher is a kick or a knee raise, not a
        walking step (Bandai's 30 walks lift 0.09-0.24, CMU 131_01's kick
        0.59).
    regularity : float
        In a run of steady steps, every step lasts between ``1 / regularity``
        and ``regularity`` times the run's median step.
    min_steps : int
        A steady walk has at least this many steps.
    analysis_fps : float
        Captures faster than 1.5 times this are analysed at about this rate.
    """

    min_step_s: float = 0.2
    max_step_s: float = 1.5
    min_step_legs: float = 0.3
    min_swing_step_legs: float = 0.1
    max_lift_legs: float = 0.5
    regularity: float = 1.4
    min_steps: int = 3
    analysis_fps: float = 30.0

    def __post_init__(self):
        if not 0 < self.min_step_s < self.max_step_s:
            raise ValueError(
                f"need 0 < min_step_s < max_step_s, got {self.min_step_s!r}, {self.max_step_s!r}"
            )
        if not self.regularity > 1:
            raise ValueError(f"regularity must be > 1, got {self.regularity!r}")
        if self.min_steps < 2:
            raise ValueError(f"min_steps must be >= 2, got {self.min_steps!r}")
        if not self.analysis_fps > 0:
            raise ValueError(f"analysis_fps must be positive, got {self.analysis_fps!r}")


@dataclass(frozen=True)
class SteadyWalk:
    """The steady walking part of a motion.

    Parameters
    ----------
    start, stop : int
        First and last frame (inclusive): the first step's strike and the
        last step's end, or the clip's first (last) frame when that is
        within a step of it (the clip starts or ends mid-walk).
    steps : tuple of Step
    step_frames : float
        Median step duration in the run, frames.
    stride_frames : float
        Median strike-to-strike time of one foot over two steps, frames.
    walk_start, walk_stop : int
        The whole run of real alternating steps around the regular ones
        (first strike, last step's end; widened to the clip's ends like
        ``start`` and ``stop``). A styled walk's rhythm can be irregular step
        by step (CMU 131_02: slow, slow, slow, quick, quick) and still be one
        walk: the cycle is sought over this span (:meth:`search_mask`), its
        length guided by the regular steps' stride. None: ``start``, ``stop``.
    walk_stride_frames : float or None
        Median strike-to-strike time of one foot over two steps in a row
        over that whole run (None: ``stride_frames``): the cycle's length is
        held near it.
    """

    start: int
    stop: int
    steps: tuple
    step_frames: float
    stride_frames: float
    walk_start: int | None = None
    walk_stop: int | None = None
    walk_stride_frames: float | None = None

    def mask(self, n_frames: int) -> np.ndarray:
        """``(n_frames,)`` bool: True from ``start`` to ``stop``."""
        m = np.zeros(n_frames, dtype=bool)
        m[self.start : self.stop + 1] = True
        return m

    def search_mask(self, n_frames: int) -> np.ndarray:
        """``(n_frames,)`` bool: True over the whole walk (``walk_start`` .. ``walk_stop``)."""
        a = self.start if self.walk_start is None else self.walk_start
        b = self.stop if self.walk_stop is None else self.walk_stop
        m = np.zeros(n_frames, dtype=bool)
        m[a : b + 1] = True
        return m


def _is_step(s, P, body, *, leg, fps, config, ground, min_legs) -> bool:
    if not config.min_step_s * fps <= s.frames <= config.max_step_s * fps:
        return False
    gap = P[s.contact, body.left_leg.foot] - P[s.contact, body.right_leg.foot]
    gap[UP_AXIS] = 0.0
    if float(np.linalg.norm(gap)) < min_legs * leg:
        return False
    swing = (body.right_leg if s.foot == "left" else body.left_leg).foot
    lift = float(P[s.contact : s.end + 1, swing, UP_AXIS].max()) - ground[swing]
    return lift <= config.max_lift_legs * leg


def steady_walk(
    motion: Motion,
    gait,
    *,
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
    config: WalkConfig = WalkConfig(),
) -> SteadyWalk | None:
    """The longest run of regular alternating steps (see the module docstring), or None.

    Parameters
    ----------
    motion : Motion
    gait : Gait
        From :func:`~videoloop.mocap.gait.analyse_gait`.
    body : BodyMap, optional
    positions : (T, J, 3) ndarray, optional
    config : WalkConfig

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> from videoloop.mocap.gait import analyse_gait
    >>> m = synthetic_walk(n_strides=4, stride_frames=40).motion
    >>> w = steady_walk(m, analyse_gait(m))
    >>> w.start, w.stop, len(w.steps), w.stride_frames
    (0, 159, 6, 40.0)
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    leg = measure(motion, body=body, positions=P).leg_length
    ground = {j: float(np.percentile(P[:, j, UP_AXIS], 5)) for j in (body.left_leg.foot, body.right_leg.foot)}
    swing = getattr(gait, "detector", "still") == "swing"
    min_legs = config.min_swing_step_legs if swing else config.min_step_legs
    good = [
        _is_step(s, P, body, leg=leg, fps=motion.fps, config=config, ground=ground, min_legs=min_legs)
        for s in gait.steps
    ]
    runs, cur = [], []
    for s, ok in zip(gait.steps, good):
        if ok and cur and cur[-1].end == s.contact and cur[-1].foot != s.foot:
            cur.append(s)
            continue
        if cur:
            runs.append(cur)
        cur = [s] if ok else []
    if cur:
        runs.append(cur)
    best = None
    for run in runs:
        for piece in _regular_pieces(run, config.regularity):
            if len(piece) < config.min_steps:
                continue
            key = (len(piece), piece[-1].end - piece[0].contact)
            if best is None or key > best[0]:
                best = (key, piece, run)
    if best is None:
        return None
    steps, run = tuple(best[1]), best[2]
    step_frames = float(np.median([s.frames for s in steps]))
    strides = [b.end - a.contact for a, b in zip(steps, steps[1:])]
    # a clip that starts (or ends) within a step of the first (last) regular strike starts mid-walk:
    # its first frames are walking too
    start, stop = steps[0].contact, steps[-1].end
    if start <= step_frames:
        start = 0
    if motion.n_frames - 1 - stop <= step_frames:
        stop = motion.n_frames - 1
    walk_strides = [b.end - a.contact for a, b in zip(run, run[1:])]
    walk_start = 0 if start == 0 or run[0].contact <= step_frames else run[0].contact
    walk_stop = motion.n_frames - 1 if stop == motion.n_frames - 1 else run[-1].end
    if motion.n_frames - 1 - walk_stop <= step_frames:
        walk_stop = motion.n_frames - 1
    return SteadyWalk(
        start=start,
        stop=stop,
        steps=steps,
        step_frames=step_frames,
        stride_frames=float(np.median(strides)) if strides else 2 * step_frames,
        walk_start=min(start, walk_start),
        walk_stop=max(stop, walk_stop),
        walk_stride_frames=float(np.median(walk_strides)) if len(walk_strides) else None,
    )


def _regular_pieces(run, regularity: float):
    """Split a run where a step is far from the run's median duration (then recurse on the pieces)."""
    med = float(np.median([s.frames for s in run]))
    bad = [k for k, s in enumerate(run) if not med / regularity <= s.frames <= med * regularity]
    if not bad:
        yield run
        return
    edges = [-1, *bad, len(run)]
    for a, b in zip(edges, edges[1:]):
        piece = run[a + 1 : b]
        if piece and len(piece) < len(run):
            yield from _regular_pieces(piece, regularity)


def analysis_step(fps: float, *, config: WalkConfig = WalkConfig()) -> int:
    """Every how many frames the cycle search looks: ``round(fps / analysis_fps)``, 1 below 1.5x.

    Examples
    --------
    >>> analysis_step(30.0), analysis_step(60.0), analysis_step(120.0), analysis_step(25.0)
    (1, 2, 4, 1)
    """
    if fps < 1.5 * config.analysis_fps:
        return 1
    return max(1, int(round(fps / config.analysis_fps)))


def _candidate(c, k: int):
    return dataclasses.replace(c, start=c.start * k, stop=(c.stop + 1) * k - 1, length=c.length * k)


def selection_at_full_rate(sel, k: int):
    """A :class:`~videoloop.loop.Selection` made at every ``k``-th frame, in the file's frames.

    A loop ``start..stop`` of the analysis frames becomes ``start*k ..
    (stop+1)*k - 1``: it has ``k`` times the frames and the same seam (the
    jump from file frame ``(stop+1)*k`` to ``start*k``). Costs and seam
    ratios are those measured at the analysis rate.
    """
    if k == 1:
        return sel
    period = sel.period
    if period is not None:
        lags = np.arange((len(period.profile) - 1) * k + 1) / k
        profile = np.interp(lags, np.arange(len(period.profile)), period.profile).astype(np.float32)
        period = dataclasses.replace(
            period,
            period_frames=period.period_frames * k,
            step_frames=None if period.step_frames is None else period.step_frames * k,
            minima=tuple(m * k for m in period.minima),
            profile=profile,
            choice=f"at the analysis rate (every {k}th frame): {period.choice}; "
            f"in file frames, a cycle of {period.period_frames * k}",
        )
    lo, hi = sel.length_limits
    return dataclasses.replace(
        sel,
        best=None if sel.best is None else _candidate(sel.best, k),
        alternatives=tuple(_candidate(c, k) for c in sel.alternatives),
        period=period,
        length_limits=(lo * k, hi * k),
    )


def refine_at_full_rate(features, cand, k: int, *, m: int, usable=None, length_limits=None):
    """Move a cycle found at every ``k``-th frame to its best seam at the file's rate.

    Start and length each move by up to ``k - 1`` frames. The seam cost is
    the filtered distance ``D'(start, stop + 1)`` with the diagonal filter's
    half-width ``m * k`` (the same time span as ``m`` analysis frames); the
    ordinary step is the median over the cycle of ``D'(i, i + k)``, the
    motion over one analysis frame. So the seam ratio is on the scale of the
    one measured at the analysis rate.

    Parameters
    ----------
    features : (T, d) ndarray of float32
        Pose features at the file's rate.
    cand : LoopCandidate
        In file frames (from :func:`selection_at_full_rate`).
    k : int
        The analysis step.
    m : int
        Half-width of the diagonal filter in analysis frames.
    usable : (T,) ndarray of bool, optional
    length_limits : (int, int), optional
        Lengths allowed (file frames).

    Returns
    -------
    LoopCandidate
        The nearby cycle (``cand``'s start and length included) with the lowest seam ratio at
        the file's rate, its ``cost`` and ``seam_ratio`` measured there; ``cand`` itself when
        ``k == 1`` or no cycle of the grid can be measured.
    """
    if k <= 1 or cand is None:
        return cand
    T = len(features)
    mk = m * k
    a = max(0, cand.start - (k - 1) - mk)
    b = min(T, cand.stop + 1 + (k - 1) + k + mk + 1)
    f = np.asarray(features[a:b], np.float32)
    valid = None if usable is None else np.asarray(usable[a:b], bool)
    max_lag = cand.length + k
    band = filter_lags(banded_distances(f, max_lag=max_lag, valid=valid), m=mk)
    lo, hi = length_limits if length_limits is not None else (2, T)
    # every cycle of the grid, ``cand`` included, is measured the same way at the file's rate, so
    # the one kept and the ratio reported are on one scale (not the analysis rate's against these)
    best, best_ratio = cand, math.inf
    for start in range(cand.start - (k - 1), cand.start + k):
        for length in range(cand.length - (k - 1), cand.length + k):
            stop = start + length - 1
            if start < 0 or stop + 1 >= T or not lo <= length <= hi or length > max_lag:
                continue
            if usable is not None and not np.all(usable[start : stop + 1]):
                continue
            i = start - a
            cost = float(band[i, length]) if i + length < len(f) else float("nan")
            steps = band[i : i + length - k + 1, k]
            steps = steps[np.isfinite(steps)]
            if not np.isfinite(cost) or steps.size == 0 or not np.median(steps) > 0:
                continue
            ratio = cost / float(np.median(steps))
            if ratio < best_ratio:
                best_ratio = ratio
                best = dataclasses.replace(
                    cand, start=int(start), stop=int(stop), length=int(length), cost=cost, seam_ratio=ratio
                )
    return best
