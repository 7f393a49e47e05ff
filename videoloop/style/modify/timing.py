"""Constant speed or added acceleration by time-warping each limb (Lehtonen & Takala 3.4).

Two heuristics retime a motion from its own velocity, with no reference
motion, keeping the total duration:

- **constant speed**: each frame-to-frame interval lasts as long as the
  limb's displacement over it (fast parts spread out, slow parts
  compressed), but never less than a minimum (:attr:`TimingConfig.min_speed`)
  so that pauses survive;
- **added acceleration**: intervals keep their duration, except that those
  next to local minima of the limb's velocity last longer (pauses longer,
  the rest faster).

The durations are scaled to sum to the original length, the original frames
are placed at the new times, and the limb is resampled at the frame times
between them (slerp for rotations, linear for the travel). Each limb is
warped on its own (:func:`limb_groups`): each arm, the head and neck, the
spine, and the lower body (hips, travel and both legs together, so a planted
foot stays planted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from ...mocap.body import BodyMap, find_body
from ...mocap.motion import (
    Motion,
    Skeleton,
    local_rotations,
    local_translations,
    quat_slerp,
    translation_joint,
    with_local_rotations,
    with_root_positions,
)
from ...mocap.pose import body_positions

__all__ = [
    "TIMING_MODES",
    "TimingConfig",
    "LimbGroup",
    "limb_groups",
    "frame_durations",
    "warp_positions",
    "limb_warps",
    "retime",
]

#: The timing modes: no change, constant speed, added acceleration.
TIMING_MODES: tuple[str, ...] = ("none", "constant", "accel")


@dataclass(frozen=True)
class TimingConfig:
    """How a motion is retimed.

    Parameters
    ----------
    mode : {'none', 'constant', 'accel'}
    amount : float
        ``constant``: how far toward constant speed (0 none, 1 the heuristic's
        durations, between: a blend of durations). ``accel``: how much longer
        the intervals next to a velocity minimum last (1: twice as long).
    min_speed : float
        ``constant``: the shortest interval, as a fraction of the median
        displacement per frame.
    spread_s : float
        ``accel``: Gaussian sigma (seconds) of the lengthening around each
        minimum.
    prominence : float
        ``accel``: a velocity minimum counts when at least this fraction of
        the limb's speed range deep.
    """

    mode: str = "none"
    amount: float = 1.0
    min_speed: float = 0.2
    spread_s: float = 0.05
    prominence: float = 0.1

    def __post_init__(self):
        if self.mode not in TIMING_MODES:
            raise ValueError(f"mode must be one of {', '.join(TIMING_MODES)}, got {self.mode!r}")
        if not (np.isfinite(self.amount) and self.amount >= 0):
            raise ValueError(f"amount must be finite and >= 0, got {self.amount!r}")
        if self.mode == "constant" and self.amount > 1:
            raise ValueError(f"amount must be in 0..1 for constant speed, got {self.amount!r}")
        if not 0 < self.min_speed <= 1:
            raise ValueError(f"min_speed must be in (0, 1], got {self.min_speed!r}")
        if not self.spread_s > 0:
            raise ValueError(f"spread_s must be positive, got {self.spread_s!r}")
        if not 0 <= self.prominence < 1:
            raise ValueError(f"prominence must be in [0, 1), got {self.prominence!r}")


@dataclass(frozen=True)
class LimbGroup:
    """Joints retimed together and the end points whose speed sets their timing.

    ``joints``: indices whose rotations are warped; ``ends``: joints whose
    positions relative to the hips (body frame) give the speed; ``travel``:
    whether the travel joint's position channels are warped with them.
    """

    name: str
    joints: tuple
    ends: tuple
    travel: bool = False


def limb_groups(body: BodyMap, skeleton: Skeleton) -> tuple[LimbGroup, ...]:
    """The limbs of a body: left_arm, right_arm, head, spine, lower (hips, travel, legs, the rest)."""
    taken: set[int] = set()
    groups = []
    for side, arm in (("left", body.left_arm), ("right", body.right_arm)):
        first = arm.clavicle if arm.clavicle is not None else arm.upper
        joints = tuple(skeleton.descendants(first))
        groups.append(LimbGroup(f"{side}_arm", joints, (arm.hand,)))
        taken |= set(joints)
    head = tuple(j for j in body.parts["head_neck"] if j not in taken)
    groups.append(LimbGroup("head", head, (body.head,)))
    spine = tuple(j for j in body.spine if j not in taken)
    top = body.neck[0] if body.neck else body.head
    groups.append(LimbGroup("spine", spine, (top,)))
    taken |= set(head) | set(spine)
    rest = tuple(j for j in range(skeleton.n_joints) if j not in taken)
    groups.append(LimbGroup("lower", rest, (body.left_leg.foot, body.right_leg.foot), travel=True))
    return tuple(groups)


def frame_durations(displacement: np.ndarray, *, fps: float, config: TimingConfig) -> np.ndarray:
    """New durations of the ``T - 1`` frame intervals, summing to ``T - 1`` (frames).

    Parameters
    ----------
    displacement : (T - 1,) ndarray of float64
        How far the limb moves over each interval.
    fps : float
    config : TimingConfig

    Returns
    -------
    (T - 1,) ndarray of float64

    Examples
    --------
    >>> d = frame_durations(np.array([1.0, 3.0, 0.0, 4.0]), fps=30, config=TimingConfig(mode="constant"))
    >>> np.round(d, 3).tolist()  # proportional to the displacement; the pause kept at 0.2 x the median
    [0.476, 1.429, 0.19, 1.905]
    """
    s = np.asarray(displacement, dtype=np.float64)
    n = len(s)
    if n == 0 or config.mode == "none":
        return np.ones(n)
    if config.mode == "constant":
        floor = config.min_speed * float(np.median(s))
        d = np.maximum(s, floor if floor > 0 else 1e-12)
        d = d * n / d.sum()
        d = (1.0 - config.amount) + config.amount * d
    else:
        v = np.concatenate([s[:1], 0.5 * (s[1:] + s[:-1]), s[-1:]])  # per frame
        v = gaussian_filter1d(v, sigma=1.0, mode="nearest") if n > 2 else v
        rng = float(np.ptp(v))
        from scipy.signal import find_peaks  # here: scipy.signal takes ~1 s to import, for this call only

        minima, _ = find_peaks(-v, prominence=config.prominence * rng if rng > 0 else None)
        centres = np.arange(n) + 0.5
        sigma = config.spread_s * fps
        bump = np.zeros(n)
        for m in minima:
            bump += np.exp(-0.5 * ((centres - m) / sigma) ** 2)
        d = 1.0 + config.amount * bump
    return d * n / d.sum()


def warp_positions(durations: np.ndarray) -> np.ndarray:
    """Source frame positions shown at each output frame, ``(T,)``, from interval durations.

    Frame ``i`` of the source is placed at time ``sum(durations[:i])``; the
    output samples times ``0, 1, ..., T - 1``.

    Examples
    --------
    >>> warp_positions(np.array([0.5, 1.5, 1.0])).tolist()
    [0.0, 1.3333333333333333, 2.0, 3.0]
    """
    d = np.asarray(durations, dtype=np.float64)
    T = len(d) + 1
    tau = np.concatenate([[0.0], np.cumsum(d)])
    tau[-1] = T - 1  # total duration exactly kept
    return np.interp(np.arange(T, dtype=np.float64), tau, np.arange(T, dtype=np.float64))


def limb_warps(motion: Motion, *, config: TimingConfig, body: BodyMap | None = None) -> dict[str, np.ndarray]:
    """Per limb, the ``(T,)`` source frame positions of its retimed frames."""
    body = body or find_body(motion.skeleton)
    rel = body_positions(motion, body=body)
    out = {}
    for g in limb_groups(body, motion.skeleton):
        p = rel[:, list(g.ends)].reshape(motion.n_frames, -1)
        disp = np.linalg.norm(np.diff(p, axis=0), axis=-1)
        out[g.name] = warp_positions(frame_durations(disp, fps=motion.fps, config=config))
    return out


def retime(motion: Motion, *, config: TimingConfig, body: BodyMap | None = None) -> Motion:
    """A new motion with each limb retimed; same frames, frame time and first and last poses.

    Parameters
    ----------
    motion : Motion
    config : TimingConfig
    body : BodyMap, optional

    Returns
    -------
    Motion

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=2).motion
    >>> r = retime(w, config=TimingConfig(mode="accel"))
    >>> r.n_frames == w.n_frames and r.frame_time_s == w.frame_time_s
    True
    """
    if config.mode == "none" or motion.n_frames < 3:
        return motion.replace()
    body = body or find_body(motion.skeleton)
    sk = motion.skeleton
    T = motion.n_frames
    q = local_rotations(motion)
    q_new = np.array(q, copy=True)
    warps = limb_warps(motion, config=config, body=body)
    out = motion
    for g in limb_groups(body, sk):
        u = warps[g.name]
        i0 = np.clip(np.floor(u).astype(int), 0, T - 1)
        i1 = np.minimum(i0 + 1, T - 1)
        f = u - i0
        js = list(g.joints)
        if js:
            q_new[:, js] = quat_slerp(q[i0][:, js], q[i1][:, js], np.broadcast_to(f[:, None], (T, len(js))))
        if g.travel:
            j = translation_joint(motion)
            t = local_translations(motion)[:, j]
            out = with_root_positions(out, t[i0] * (1 - f)[:, None] + t[i1] * f[:, None], joint=j)
    rot = [j for j in range(sk.n_joints) if sk.rotation_order(j)]
    return with_local_rotations(out, q_new, joints=rot)
