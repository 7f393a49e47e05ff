"""The channels style maps work on, and back.

Per-channel maps on raw BVH Euler angles break where a channel wraps across
+-180 degrees or nears gimbal lock (the Bandai Namco Spine sits at X ~ 87
degrees in ZXY order, where its Z and Y channels swing by hundreds of degrees
for a small bend). So the style tools use, for every joint, the rotation
*relative to a reference* (the neutral walk's mean rotation of that joint) as
a rotation vector in degrees: three small, continuous components
``x, y, z`` with ``q = ref * exp(c)``. The hips' rotation is taken in the
body's heading frame (turning while walking is not a style), and the hips'
travel as frame-to-frame displacements in the heading frame
(``lateral, vertical, forward``, file units per frame), as the paper maps
translations on differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..mocap.body import BodyMap, find_body
from ..mocap.conventions import UP_AXIS
from ..mocap.motion import Motion, forward_kinematics, local_rotations, shift_world, with_local_rotations
from ..mocap.pose import facing

__all__ = ["Decomposition", "decompose", "compose", "relative_channels", "from_relative", "TRANSLATION_AXES"]

#: Components of the hips' per-frame displacement, in the heading frame.
TRANSLATION_AXES: tuple[str, ...] = ("lateral", "vertical", "forward")


def _yaw(fwd: np.ndarray) -> Rotation:
    """Rotations about the up axis taking +Z to ``fwd`` (Y up)."""
    if UP_AXIS != 1:  # pragma: no cover - the conventions fix Y up
        raise NotImplementedError("style tools assume a Y-up skeleton")
    return Rotation.from_euler("Y", np.arctan2(fwd[:, 0], fwd[:, 2])[:, None])


@dataclass(frozen=True, eq=False)
class Decomposition:
    """A motion split into what style maps change and what they keep.

    Parameters
    ----------
    body : BodyMap
    joints : tuple of int
        Joints at or below the hips that have rotation channels.
    rotations : (T, J, 4) ndarray of float64
        Local rotations of every joint, except the hips', which is relative
        to the heading frame.
    heading : (T, 3) ndarray of float64
        Facing direction per frame (smoothed).
    hips_world : (T, 3) ndarray of float64
        The hips' world position.
    displacement : (T, 3) ndarray of float64
        ``hips_world[t] - hips_world[t - 1]`` in the heading frame of ``t``
        (lateral, vertical, forward); row 0 repeats row 1.
    """

    body: BodyMap
    joints: tuple[int, ...]
    rotations: np.ndarray
    heading: np.ndarray
    hips_world: np.ndarray
    displacement: np.ndarray
    parent_rot: np.ndarray
    motion: Motion


def decompose(motion: Motion, *, body: BodyMap | None = None) -> Decomposition:
    """Split a motion into style channels (see the module docstring)."""
    body = body or find_body(motion.skeleton)
    sk = motion.skeleton
    fk = forward_kinematics(motion)
    fwd = facing(fk.positions, body, fps=motion.fps)
    yaw = _yaw(fwd)
    q = local_rotations(motion)
    h = body.hips
    p = sk.parents[h]
    parent_rot = fk.rotations[:, p] if p >= 0 else np.broadcast_to(np.eye(3), (motion.n_frames, 3, 3))
    world_h = Rotation.from_matrix(parent_rot) * Rotation.from_quat(q[:, h])
    q[:, h] = (yaw.inv() * world_h).as_quat()
    hips = fk.positions[:, h]
    d = np.zeros_like(hips)
    if len(hips) > 1:
        d[1:] = yaw[1:].inv().apply(np.diff(hips, axis=0))
        d[0] = d[1]
    joints = tuple(j for j in sk.descendants(h) if sk.rotation_order(j))
    return Decomposition(
        body=body,
        joints=joints,
        rotations=q,
        heading=fwd,
        hips_world=hips,
        displacement=d,
        parent_rot=np.array(parent_rot),
        motion=motion,
    )


def compose(dec: Decomposition, rotations: np.ndarray, displacement: np.ndarray) -> Motion:
    """The motion with the given style-space rotations and hips displacements.

    ``rotations`` and ``displacement`` are laid out as in the
    :class:`Decomposition`; the hips path is integrated from its first
    frame's position. The heading is the original's.
    """

    m = dec.motion
    sk = m.skeleton
    h = dec.body.hips
    yaw = _yaw(dec.heading)
    q = np.array(rotations, dtype=np.float64, copy=True)
    world_h = yaw * Rotation.from_quat(q[:, h])
    q[:, h] = (Rotation.from_matrix(dec.parent_rot).inv() * world_h).as_quat()
    out = with_local_rotations(m, q, joints=dec.joints)
    if len(q) < 2:
        return out
    steps = yaw[1:].apply(np.asarray(displacement, dtype=np.float64)[1:])
    path = dec.hips_world[0] + np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    tj = h
    while tj >= 0 and not any(c.endswith("position") for c in sk.channels[tj]):
        tj = sk.parents[tj]
    if tj < 0:
        return out  # nothing carries the travel: keep it
    return shift_world(out, path - dec.hips_world, joint=tj)


def relative_channels(quats: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Rotation vectors (degrees) of ``reference^-1 * q``: ``(T, 3)`` from ``(T, 4)`` and ``(4,)``."""
    r = Rotation.from_quat(reference).inv() * Rotation.from_quat(quats)
    return np.rad2deg(r.as_rotvec())


def from_relative(channels_deg: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Quaternions ``(T, 4)`` of ``reference * exp(channels)``; inverse of :func:`relative_channels`."""
    return (Rotation.from_quat(reference) * Rotation.from_rotvec(np.deg2rad(channels_deg))).as_quat()
