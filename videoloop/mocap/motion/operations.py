"""Edits of a motion, each returning a new :class:`Motion`: new rotations or root path, turns, resampling, cut and join."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import UP_AXIS
from .conversions import _as_euler, euler_nearest, quat_slerp
from .core import Motion, forward_kinematics, local_rotations, local_translations


def with_local_rotations(motion: Motion, quats: np.ndarray, *, joints=None) -> Motion:
    """A new motion whose rotation channels encode the given local rotations.

    Euler angles are chosen nearest the motion's current channel values
    (:func:`euler_nearest`), so the channels stay continuous and close to
    the original. Joints with fewer than three rotation channels can only
    take rotations about their axes; the rest of the rotation is dropped.

    Parameters
    ----------
    motion : Motion
    quats : (T, J, 4) ndarray of float64
        Local rotations, ``(x, y, z, w)``, for every joint.
    joints : iterable of int, optional
        Only these joints are changed (default: every joint with rotation
        channels).

    Returns
    -------
    Motion
    """
    sk = motion.skeleton
    quats = np.asarray(quats, dtype=np.float64)
    if quats.shape != (motion.n_frames, sk.n_joints, 4):
        raise ValueError(f"quats must be {(motion.n_frames, sk.n_joints, 4)}, got {quats.shape!r}")
    vals = np.array(motion.values, copy=True)
    for j in range(sk.n_joints) if joints is None else joints:
        order = sk.rotation_order(j)
        if not order:
            continue
        cols = [sk.column(j, f"{a}rotation") for a in order]
        e = _as_euler(quats[:, j], order)
        vals[:, cols] = (
            euler_nearest(e, vals[:, cols], order)
            if len(order) == 3
            else (vals[:, cols] + (e - vals[:, cols] + 180.0) % 360.0 - 180.0)
        )
    return motion.replace(values=vals)


def with_root_positions(motion: Motion, positions: np.ndarray, *, joint: int | None = None) -> Motion:
    """A new motion with joint ``joint``'s position channels set to ``positions``.

    Parameters
    ----------
    positions : (T, 3) ndarray of float64
        Local translation (parent frame) of the joint; only the axes the joint
        has position channels for are written.
    joint : int, optional
        Default: the first joint with position channels that moves.
    """
    sk = motion.skeleton
    j = translation_joint(motion) if joint is None else joint
    positions = np.asarray(positions, dtype=np.float64)
    if positions.shape != (motion.n_frames, 3):
        raise ValueError(f"positions must be {(motion.n_frames, 3)}, got {positions.shape!r}")
    vals = np.array(motion.values, copy=True)
    for axis, a in enumerate("XYZ"):
        col = sk.column(j, f"{a}position")
        if col is not None:
            vals[:, col] = positions[:, axis]
    return motion.replace(values=vals)


def shift_world(motion: Motion, delta: np.ndarray, *, joint: int | None = None) -> Motion:
    """A new motion whose body is moved by world offsets ``delta`` (T, 3) in each frame.

    The offset goes into the position channels of ``joint`` (default: the
    nearest joint at or above the hips that has position channels, found as
    :func:`translation_joint`), through its parent's world rotation.
    """
    sk = motion.skeleton
    delta = np.asarray(delta, dtype=np.float64)
    if delta.shape != (motion.n_frames, 3):
        raise ValueError(f"delta must be {(motion.n_frames, 3)}, got {delta.shape!r}")
    j = translation_joint(motion) if joint is None else joint
    p = sk.parents[j]
    if p >= 0:
        R = forward_kinematics(motion).rotations[:, p]
        local = np.einsum("tba,tb->ta", R, delta)
    else:
        local = delta
    return with_root_positions(motion, local_translations(motion)[:, j] + local, joint=j)


def turned(motion: Motion, degrees: float) -> Motion:
    """A new motion turned by ``degrees`` about the up axis through the origin.

    Every root joint's rotation and translation is turned; nothing else
    changes (the walk now heads elsewhere).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=1).motion
    >>> t = turned(w, 90.0)
    >>> np.round(forward_kinematics(t).positions[-1, 0], 3)  # the hips went toward +X instead of +Z
    array([43.333, 89.066,  0.   ])
    """
    axis = "XYZ"[UP_AXIS]
    R = Rotation.from_euler(axis, [degrees], degrees=True)
    q = local_rotations(motion)
    t = local_translations(motion)
    roots = [j for j, p in enumerate(motion.skeleton.parents) if p < 0]
    for j in roots:
        q[:, j] = (R * Rotation.from_quat(q[:, j])).as_quat()
    out = with_local_rotations(motion, q, joints=roots)
    for j in roots:
        if any(c.endswith("position") for c in motion.skeleton.channels[j]):
            out = with_root_positions(out, R.apply(t[:, j]), joint=j)
    return out


def translation_joint(motion: Motion) -> int:
    """The joint whose position channels carry the body's travel.

    The position-channel joint whose local translation varies most over the
    clip (a dummy root that stays put loses to the hips below it).
    """
    sk = motion.skeleton
    t = local_translations(motion)
    best, best_var = None, -1.0
    for j in range(sk.n_joints):
        if not any(c.endswith("position") for c in sk.channels[j]):
            continue
        var = float(np.ptp(t[:, j], axis=0).sum()) if motion.n_frames else 0.0
        if var > best_var + 1e-9:
            best, best_var = j, var
    if best is None:
        raise ValueError("the skeleton has no position channels")
    return best


def resample_at(motion: Motion, times: np.ndarray, *, frame_time_s: float | None = None) -> Motion:
    """A new motion sampled at fractional frame positions ``times``.

    Rotations are interpolated by slerp, positions linearly; the Euler
    channels of the result stay nearest the linearly interpolated originals.

    Parameters
    ----------
    motion : Motion
    times : (N,) ndarray of float64
        Frame positions in ``[0, T - 1]`` (clipped).
    frame_time_s : float, optional
        Frame time of the result (default: the motion's).
    """
    T = motion.n_frames
    if T == 0:
        raise ValueError("cannot resample a motion with no frames")
    t = np.clip(np.asarray(times, dtype=np.float64), 0.0, T - 1)
    i0 = np.floor(t).astype(int)
    i1 = np.minimum(i0 + 1, T - 1)
    u = t - i0
    lin = motion.values[i0] * (1.0 - u)[:, None] + motion.values[i1] * u[:, None]
    q = local_rotations(motion)
    qs = quat_slerp(q[i0], q[i1], np.broadcast_to(u[:, None], q[i0].shape[:-1]))
    out = motion.replace(values=lin, frame_time_s=frame_time_s or motion.frame_time_s)
    return with_local_rotations(out, qs)


def resample(motion: Motion, n_frames: int, *, keep_duration: bool = False) -> Motion:
    """Retime a motion to ``n_frames`` frames spanning the same first..last pose.

    Parameters
    ----------
    motion : Motion
    n_frames : int
        Number of frames of the result (>= 1; a one-frame motion repeats).
    keep_duration : bool
        False (default): the frame time is kept, so the motion plays slower
        or faster (a retime). True: the frame time changes so the duration
        stays (a change of frame rate).

    Examples
    --------
    >>> from videoloop.mocap.synth import turning_joint
    >>> m = resample(turning_joint(n_frames=45), 89)
    >>> m.n_frames, round(float(m.channel("Joint1", "Zrotation")[3]), 9)
    (89, 1.5)
    """
    if int(n_frames) != n_frames or n_frames < 1:
        raise ValueError(f"n_frames must be a positive integer, got {n_frames!r}")
    T = motion.n_frames
    times = np.linspace(0.0, T - 1, int(n_frames)) if n_frames > 1 else np.zeros(1)
    ft = motion.frame_time_s
    if keep_duration and n_frames > 1 and T > 1:
        ft = ft * (T - 1) / (n_frames - 1)
    return resample_at(motion, times, frame_time_s=ft)


def cut(motion: Motion, start: int, stop: int) -> Motion:
    """Frames ``start .. stop - 1`` as a new motion (Python slice semantics, no step)."""
    T = motion.n_frames
    if not (0 <= start < stop <= T):
        raise ValueError(f"need 0 <= start < stop <= {T}, got start={start!r}, stop={stop!r}")
    return motion.replace(values=motion.values[start:stop])


def join(first: Motion, second: Motion, *, blend_frames: int = 0) -> Motion:
    """``second`` appended to ``first``, its travel continuing where ``first`` ends.

    The second clip's root is moved horizontally so that its first frame
    starts where the first clip's last frame is; with ``blend_frames > 0``
    the last ``blend_frames`` of ``first`` cross-fade (slerp) into the first
    ``blend_frames`` of ``second``, shortening the result by that many frames.

    Raises
    ------
    ValueError
        The skeletons differ, or ``blend_frames`` is out of range.
    """
    if not first.skeleton.same_as(second.skeleton):
        raise ValueError("first and second must have the same skeleton (names, channels, offsets)")
    if not 0 <= blend_frames <= min(first.n_frames, second.n_frames):
        raise ValueError(
            f"blend_frames must be in 0..{min(first.n_frames, second.n_frames)}, got {blend_frames!r}"
        )
    j = translation_joint(first)
    horiz = [a for a in range(3) if a != UP_AXIS]
    p1 = local_translations(first)[:, j]
    p2 = local_translations(second)[:, j]
    shift = np.zeros(3)
    k = blend_frames
    anchor = first.n_frames - k if k else first.n_frames - 1
    shift[horiz] = p1[anchor, horiz] - p2[0, horiz]
    if k == 0:
        shift[horiz] += p1[-1, horiz] - p1[-2, horiz] if first.n_frames > 1 else 0.0
    second = with_root_positions(second, p2 + shift, joint=j)
    if k == 0:
        return first.replace(values=np.concatenate([first.values, second.values]))
    a, b = first.values[-k:], second.values[:k]
    w = 0.5 - 0.5 * np.cos(np.pi * (np.arange(k) + 0.5) / k)
    mixed = first.replace(values=a * (1 - w[:, None]) + b * w[:, None])
    qa = local_rotations(first.replace(values=a))
    qb = local_rotations(second.replace(values=b))
    mixed = with_local_rotations(mixed, quat_slerp(qa, qb, np.broadcast_to(w[:, None], qa.shape[:-1])))
    return first.replace(values=np.concatenate([first.values[:-k], mixed.values, second.values[k:]]))
