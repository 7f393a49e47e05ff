"""Gait analysis of a mocap walk: foot contacts, steps, key poses, the cycle.

A foot is in contact while its ankle or toe is near its lowest height and
nearly still. A *step* runs from one foot's heel strike to the other's. Each
step has the four key poses of Williams' walk (as used by Angare & De
Martino): **contact** (the front foot's heel strikes: the first frame it is
down and slowing, a few frames before it is flat and still), **down** (pelvis
lowest after contact, before passing), **passing** (the swing foot passes the
planted one), **up** (pelvis highest, between passing and the next contact).
The walk's cycle (one stride, two steps) is chosen by the same selection as
for video, :func:`videoloop.loop.best_loop_from_features`, on
:func:`~videoloop.mocap.pose.pose_features`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_closing, binary_opening, gaussian_filter1d, percentile_filter

from ..loop import LoopConfig, best_loop_from_features
from .body import BodyMap, find_body, measure
from .conventions import UP_AXIS
from .motion import Motion, forward_kinematics
from .pose import facing, pose_features, travel_direction
from .walking import WalkConfig, analysis_step, refine_at_full_rate, selection_at_full_rate, steady_walk

__all__ = [
    "GaitConfig",
    "FootContacts",
    "Step",
    "Gait",
    "KEY_POSES",
    "foot_contacts",
    "swing_contacts",
    "find_steps",
    "analyse_gait",
    "walk_cycle",
]

#: The key poses of a step, in order.
KEY_POSES: tuple[str, ...] = ("contact", "down", "passing", "up")


@dataclass(frozen=True)
class GaitConfig:
    """Thresholds of the contact detector.

    Parameters
    ----------
    height_tol : float
        A foot point is down while within this fraction of the leg length of
        its own lowest height (its 5th percentile over the clip).
    speed_tol : float
        ... and moving slower than this many leg lengths per second
        (horizontally).
    min_run_s : float
        Contacts and gaps shorter than this (seconds) are removed.
    strike_speed_tol : float
        The heel strike (the key pose *contact*) is the first frame before a
        foot is planted from which its ankle stays within ``height_tol`` of
        its lowest height and slower than this many leg lengths per second:
        the heel is down and the foot slowing, before it is flat and still.
    swing_fraction : float
        :func:`swing_contacts`: a foot swings while its ankle moves faster
        (horizontally) than this fraction of its own fast speed (the 90th
        percentile over the clip) and than the other foot...
    swing_peak : float
        ... and reaches this fraction of that fast speed within the run ...
    min_swing_s : float
        ... for at least this long (seconds).
    swing_height_tol : float
        :func:`swing_contacts`: a foot not swinging is down while its lowest
        point (ankle or toe) is within this fraction of the leg length of its
        running floor (the 5th percentile over :attr:`floor_window_s`): a
        tiptoe stance lifts the heel, a sliding one moves the foot slowly.
    floor_window_s : float
        Seconds.
    detector : str
        ``'still'`` (:func:`foot_contacts`), ``'swing'``
        (:func:`swing_contacts`), or ``'auto'``: still, unless it finds no
        steady walk and the swing detector does (a sliding, tiptoe walk such
        as CMU 131_02).
    """

    height_tol: float = 0.04
    speed_tol: float = 0.35
    min_run_s: float = 0.07
    strike_speed_tol: float = 1.5
    swing_fraction: float = 0.3
    swing_peak: float = 0.6
    min_swing_s: float = 0.1
    swing_height_tol: float = 0.1
    floor_window_s: float = 2.0
    detector: str = "auto"

    def __post_init__(self):
        if self.detector not in ("auto", "still", "swing"):
            raise ValueError(f"detector must be 'auto', 'still' or 'swing', got {self.detector!r}")


@dataclass(frozen=True, eq=False)
class FootContacts:
    """Per-frame foot contacts.

    Parameters
    ----------
    left, right : (T,) ndarray of bool
        True where the foot is planted.
    """

    left: np.ndarray
    right: np.ndarray

    def strikes(self, foot: str) -> np.ndarray:
        """Frames where ``foot`` ('left' or 'right') touches down (a contact starts after a gap)."""
        c = {"left": self.left, "right": self.right}[foot]
        return np.flatnonzero(c[1:] & ~c[:-1]) + 1


@dataclass(frozen=True)
class Step:
    """One step: ``foot`` strikes at ``contact``; key poses follow; the other foot strikes at ``end``."""

    foot: str
    contact: int
    down: int
    passing: int
    up: int
    end: int

    @property
    def frames(self) -> int:
        """Duration in frames (``end - contact``)."""
        return self.end - self.contact

    def key_frames(self) -> tuple[int, int, int, int]:
        """``(contact, down, passing, up)``."""
        return (self.contact, self.down, self.passing, self.up)


@dataclass(frozen=True, eq=False)
class Gait:
    """The gait of a walk.

    Parameters
    ----------
    contacts : FootContacts
    steps : tuple of Step
    step_frames : float
        Median step duration, frames (nan when no step).
    stride_frames : float
        The expected cycle length: the median time from one foot's strike to
        its next over two steps in a row (twice ``step_frames`` when no two
        steps follow each other).
    detector : str
        Which contact detector made ``contacts``: ``'still'`` or ``'swing'``.
    """

    contacts: FootContacts
    steps: tuple
    step_frames: float
    stride_frames: float
    detector: str = "still"


def _clean(mask: np.ndarray, n: int) -> np.ndarray:
    if n < 1 or mask.size == 0:
        return mask
    s = np.ones(2 * n + 1, dtype=bool)
    pad = 2 * n + 1
    m = np.pad(mask, pad, mode="edge")
    m = binary_closing(binary_opening(m, structure=s), structure=s)
    return m[pad:-pad]


def _foot_points(body: BodyMap, side: str):
    leg = body.left_leg if side == "left" else body.right_leg
    return [leg.foot] + ([leg.toe] if leg.toe is not None else [])


def foot_contacts(
    motion: Motion,
    *,
    config: GaitConfig = GaitConfig(),
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
) -> FootContacts:
    """Detect foot contacts from the height and horizontal speed of ankles and toes.

    Parameters
    ----------
    motion : Motion
    config : GaitConfig
    body : BodyMap, optional
    positions : (T, J, 3) ndarray, optional
        Precomputed world positions.

    Returns
    -------
    FootContacts

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=2)
    >>> c = foot_contacts(w.motion)
    >>> c.strikes("left").tolist(), c.strikes("right").tolist()
    ([36], [18, 54])
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    leg = measure(motion, body=body, positions=P).leg_length
    fps = motion.fps
    n = max(0, int(round(config.min_run_s * fps / 2)))
    out = {}
    for side in ("left", "right"):
        down = np.zeros(len(P), dtype=bool)
        for j in _foot_points(body, side):
            h = P[:, j, UP_AXIS]
            low = np.percentile(h, 5)
            horiz = np.delete(P[:, j], UP_AXIS, axis=1)
            speed = (
                np.linalg.norm(np.gradient(horiz, axis=0), axis=1) * fps if len(P) > 1 else np.zeros(len(P))
            )
            down |= (h - low < config.height_tol * leg) & (speed < config.speed_tol * leg)
        out[side] = _clean(down, n)
    return FootContacts(left=out["left"], right=out["right"])


def _runs(mask: np.ndarray):
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1))


def swing_contacts(
    motion: Motion,
    *,
    config: GaitConfig = GaitConfig(),
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
) -> FootContacts:
    """Contacts as the time between swings: for a sliding or tiptoe walk.

    :func:`foot_contacts` wants a planted foot flat and still. In a sliding
    walk (CMU 131_02, "Michael Jackson styled") the planted foot glides at up
    to 0.6 leg lengths a second and the heel is up: it finds no steady walk.
    Here a foot *swings* while its ankle's horizontal speed is over
    :attr:`GaitConfig.swing_fraction` of its own fast speed (the 90th
    percentile over the clip) and over the other foot's, for at least
    :attr:`GaitConfig.min_swing_s`, reaching :attr:`GaitConfig.swing_peak`
    of the fast speed; it is down when not swinging and its lowest point
    (ankle or toe) is within :attr:`GaitConfig.swing_height_tol` leg lengths
    of its running floor (a knee raise or a kick is not down).

    Parameters
    ----------
    motion : Motion
    config : GaitConfig
    body : BodyMap, optional
    positions : (T, J, 3) ndarray, optional

    Returns
    -------
    FootContacts

    Examples
    --------
    >>> from videoloop.mocap.synth import sliding_walk
    >>> w = sliding_walk(n_strides=3)
    >>> c = swing_contacts(w.motion)
    >>> c.strikes("left").tolist()[:2], c.strikes("right").tolist()[:2]
    ([35, 71], [17, 53])
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    T = len(P)
    leg = measure(motion, body=body, positions=P).leg_length
    fps = motion.fps
    speed, low = {}, {}
    for side in ("left", "right"):
        ankle = (body.left_leg if side == "left" else body.right_leg).foot
        horiz = np.delete(P[:, ankle], UP_AXIS, axis=1)
        v = np.linalg.norm(np.gradient(horiz, axis=0), axis=1) * fps / leg if T > 1 else np.zeros(T)
        speed[side] = gaussian_filter1d(v, max(0.5, 0.02 * fps), mode="nearest")
        size = max(3, int(round(config.floor_window_s * fps)) | 1)
        above = [
            P[:, j, UP_AXIS] - percentile_filter(P[:, j, UP_AXIS], 5, size=size, mode="nearest")
            for j in _foot_points(body, side)
        ]
        low[side] = np.min(above, axis=0) / leg
    n = max(0, int(round(config.min_run_s * fps / 2)))
    out = {}
    for side, other in (("left", "right"), ("right", "left")):
        s = speed[side]
        fast = float(np.percentile(s, 90)) if T else 0.0
        raw = (s > max(config.speed_tol, config.swing_fraction * fast)) & (s > speed[other])
        swing = np.zeros(T, dtype=bool)
        for a, b in _runs(_clean(raw, n)):
            if b - a >= config.min_swing_s * fps and s[a:b].max() >= config.swing_peak * fast:
                swing[a:b] = True
        out[side] = _clean(~swing & (low[side] < config.swing_height_tol), n)
    return FootContacts(left=out["left"], right=out["right"])


def _heel_strikes(P, body, contacts, side, *, leg, fps, config) -> np.ndarray:
    """Heel strike of each contact of ``side``: back from the planted frame while the ankle is
    down (within ``height_tol``) and slowing (below ``strike_speed_tol``), not into the swing."""
    c = contacts.left if side == "left" else contacts.right
    ankle = (body.left_leg if side == "left" else body.right_leg).foot
    h = P[:, ankle, UP_AXIS]
    low = np.percentile(h, 5)
    horiz = np.delete(P[:, ankle], UP_AXIS, axis=1)
    speed = np.linalg.norm(np.gradient(horiz, axis=0), axis=1) * fps if len(P) > 1 else np.zeros(len(P))
    near = (h - low < config.height_tol * leg) & (speed < config.strike_speed_tol * leg)
    out = []
    limit = int(round(0.25 * fps))  # a heel is down for a quarter second at most before the foot is flat
    for s in contacts.strikes(side):
        f = int(s)
        while f - 1 >= 0 and s - (f - 1) <= limit and near[f - 1] and not c[f - 1]:
            f -= 1
        out.append(f)
    return np.array(out, dtype=int)


def find_steps(
    motion: Motion,
    contacts: FootContacts,
    *,
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
    config: GaitConfig = GaitConfig(),
) -> tuple[Step, ...]:
    """The steps of a walk and their key poses.

    Steps run from one heel strike to the next strike of the other foot;
    strikes of the same foot in a row (a shuffle) end no step. The key poses
    of a step from ``contact`` (the heel strike, see
    :attr:`GaitConfig.strike_speed_tol`) to ``end``: ``passing``, where the
    swing foot passes the planted one; ``down``, the lowest hips point after
    contact and before passing; ``up``, the highest after passing and before
    the end (so ``contact < down < passing < up < end``). "Passing" is along
    the hips' travel over the step, or along the body's facing when the hips
    travel less than a quarter of the leg (a gliding step, where their sway
    is no direction).

    Returns
    -------
    tuple of Step
        In time order; empty when fewer than two alternating strikes.
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    leg = measure(motion, body=body, positions=P).leg_length
    strikes = sorted(
        [
            (int(f), side)
            for side in ("left", "right")
            for f in _heel_strikes(P, body, contacts, side, leg=leg, fps=motion.fps, config=config)
        ]
    )
    hips_h = P[:, body.hips, UP_AXIS]
    steps = []
    for (c, foot), (e, other) in zip(strikes, strikes[1:]):
        if foot == other or e - c < 4:
            continue
        stance = (body.left_leg if foot == "left" else body.right_leg).foot
        swing = (body.right_leg if foot == "left" else body.left_leg).foot
        fwd = travel_direction(P, body, start=c, stop=e + 1)
        travel = np.delete(P[e, body.hips] - P[c, body.hips], UP_AXIS)
        if np.linalg.norm(travel) < 0.25 * leg:
            # a gliding step barely moves the hips (CMU 131_02: 0.1 leg): their sway is no direction
            f = facing(P[c : e + 1], body, fps=1.0, smooth_s=0).mean(axis=0)
            if np.linalg.norm(f) > 1e-9:
                fwd = f / np.linalg.norm(f)
        ahead = (P[c : e + 1, swing] - P[c : e + 1, stance]) @ fwd  # < 0 behind, > 0 in front
        cross = np.flatnonzero((ahead[:-1] < 0) & (ahead[1:] >= 0))
        if cross.size:
            k = cross[0]
            passing = c + k + (1 if abs(ahead[k + 1]) < abs(ahead[k]) else 0)
        else:
            passing = c + int(np.argmin(np.abs(ahead)))
        passing = int(min(max(passing, c + 2), e - 2))
        down = c + 1 + int(np.argmin(hips_h[c + 1 : passing]))
        up = passing + 1 + int(np.argmax(hips_h[passing + 1 : e]))
        steps.append(Step(foot=foot, contact=c, down=down, passing=passing, up=up, end=e))
    return tuple(steps)


def analyse_gait(motion: Motion, *, config: GaitConfig = GaitConfig(), body: BodyMap | None = None) -> Gait:
    """Contacts, steps with key poses, and step / stride durations of a walk.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> g = analyse_gait(synthetic_walk(n_strides=3, stride_frames=40).motion)
    >>> [s.key_frames() for s in g.steps[:2]], g.stride_frames
    ([(19, 25, 32, 36), (39, 45, 52, 56)], 40.0)
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    if config.detector != "auto":
        return _gait(motion, config.detector, config=config, body=body, positions=P)
    still = _gait(motion, "still", config=config, body=body, positions=P)
    if steady_walk(motion, still, body=body, positions=P) is not None:
        return still
    swing = _gait(motion, "swing", config=config, body=body, positions=P)
    return swing if steady_walk(motion, swing, body=body, positions=P) is not None else still


def _gait(motion, detector, *, config, body, positions) -> Gait:
    detect = foot_contacts if detector == "still" else swing_contacts
    contacts = detect(motion, config=config, body=body, positions=positions)
    steps = find_steps(motion, contacts, body=body, positions=positions, config=config)
    step_frames = float(np.median([s.frames for s in steps])) if steps else float("nan")
    return Gait(
        contacts=contacts,
        steps=steps,
        step_frames=step_frames,
        stride_frames=_stride(steps, step_frames),
        detector=detector,
    )


def _stride(steps, step_frames: float) -> float:
    """Median strike-to-strike time of one foot over two steps in a row (twice the step when none)."""
    strides = [b.end - a.contact for a, b in zip(steps, steps[1:]) if a.end == b.contact]
    return float(np.median(strides)) if strides else 2 * step_frames


def walk_cycle(
    motion: Motion,
    *,
    min_length: int | None = None,
    max_length: int | None = None,
    gait: Gait | None = None,
    config=None,
    m: int = 2,
    body: BodyMap | None = None,
    steady="auto",
    walk_config=None,
):
    """The walk's seamless cycle, chosen by the video-looping selection on pose features.

        The search is limited to the steady walking part
        (:func:`~videoloop.mocap.walking.steady_walk`: no start, stop or poses
        around it) when one is found, and runs at an analysis rate near 30 fps
        (every k-th frame of a 120 fps capture; the loop is mapped back to the
        file's frames, see :func:`~videoloop.mocap.walking.selection_at_full_rate`,
    and refined there, :func:`~videoloop.mocap.walking.refine_at_full_rate`).
        When no limits are given and steps are found, the cycle is held to
        0.8 .. 1.25 times the stride (of the steady part, else of all steps), so
        that a half cycle (one step, legs swapped at the seam) cannot win. The
        selection runs with ``LoopConfig(gait='any')``: unlike silhouettes, pose
        features tell the legs apart, so the first repeat of the features is the
        stride itself.

        Parameters
        ----------
        motion : Motion
        min_length, max_length : int, optional
            Length limits in the file's frames.
        gait : Gait, optional
        config : LoopConfig, optional
            The user's seam threshold, cycles and length limits (file frames);
            its gait is always ``'any'``.
        m : int
            Half-width of the diagonal filter, in analysis frames.
        body : BodyMap, optional
        steady : SteadyWalk or None or 'auto'
            The part to search ('auto': found; None: the whole motion).
        walk_config : WalkConfig, optional

        Returns
        -------
        videoloop.loop.Selection
            ``.best`` is the cycle (a ``LoopCandidate``: start..stop inclusive,
            length, seam ratio), ``.good`` whether its seam is good enough.

        Raises
        ------
        videoloop.errors.NoLoopFound
            From the selection, when no candidate fits.
    """

    config = config or LoopConfig()
    walk_config = walk_config or WalkConfig()
    body = body or find_body(motion.skeleton)
    if min_length is None and max_length is None:
        min_length, max_length = config.min_length, config.max_length
    if steady == "auto" or (min_length is None and max_length is None):
        gait = gait or analyse_gait(motion, body=body)
    if steady == "auto":
        steady = steady_walk(motion, gait, body=body, config=walk_config)
    if min_length is None and max_length is None:
        stride = gait.stride_frames if steady is None else steady.walk_stride_frames or steady.stride_frames
        if np.isfinite(stride):
            min_length = max(2, int(np.floor(0.8 * stride)))
            max_length = int(np.ceil(1.25 * stride))
    k = analysis_step(motion.fps, config=walk_config)
    full = pose_features(motion, body=body)
    full_usable = None if steady is None else steady.search_mask(motion.n_frames)
    features, usable = full, full_usable
    full_limits = (min_length, max_length)
    if k > 1:
        features = features[::k]
        usable = None if usable is None else usable[::k]
        min_length = None if min_length is None else max(2, int(np.floor(min_length / k)))
        max_length = None if max_length is None else max(2, int(np.ceil(max_length / k)))
        config = dataclasses.replace(
            config,
            min_length=None if config.min_length is None else max(2, config.min_length // k),
            max_length=None if config.max_length is None else max(2, -(-config.max_length // k)),
        )
    # pose features tell the left leg from the right, so the first repeat already is the
    # stride: the selection must not double it as it does for silhouettes (gait='biped')
    sel = best_loop_from_features(
        features,
        fps=motion.fps / k,
        min_length=min_length,
        max_length=max_length,
        usable=usable,
        m=m,
        config=dataclasses.replace(config, gait="any"),
    )
    sel = selection_at_full_rate(sel, k)
    if k == 1 or sel.best is None:
        return sel
    lo, hi = sel.length_limits
    if full_limits[0] is not None:
        lo = max(lo, full_limits[0])
    if full_limits[1] is not None:
        hi = min(hi, full_limits[1])
    best = refine_at_full_rate(full, sel.best, k, m=m, usable=full_usable, length_limits=(lo, hi))
    verdict = sel.verdict
    if not verdict or verdict.startswith("best seam ratio"):
        verdict = (
            ""
            if best.seam_ratio <= sel.max_seam
            else f"best seam ratio {best.seam_ratio:.2f} is over the threshold {sel.max_seam:.2f}"
        )
    return dataclasses.replace(sel, best=best, good=not verdict, verdict=verdict)
