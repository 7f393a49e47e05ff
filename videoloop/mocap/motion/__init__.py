"""The motion model: a skeleton, its channels over time, and what follows from them.

A :class:`Motion` is exactly what a BVH file holds: a :class:`Skeleton`
(joint names, parents, offsets, each joint's channel list in file order, end
sites) and a ``(T, C)`` array of channel values in file order (degrees and
file units), plus the exact frame time. Everything else is computed from it:
local rotations as quaternions, forward kinematics to world positions, skeleton
measurements, resampling. Conventions (axes, units, quaternion order, Euler
order strings) are those of :mod:`videoloop.mocap.conventions`.

Edits (:func:`with_local_rotations`, :func:`with_root_positions`,
:func:`resample`, :func:`cut`, :func:`join`, :meth:`Motion.replace`) return
new objects; arrays held by a motion are read-only.
"""

from .conversions import euler_nearest, from_rotvecs, quat_slerp, to_rotvecs, unwrap_euler
from .core import Kinematics, Motion, Skeleton, forward_kinematics, local_rotations, local_translations
from .operations import (
    cut,
    join,
    resample,
    resample_at,
    shift_world,
    translation_joint,
    turned,
    with_local_rotations,
    with_root_positions,
)

__all__ = [
    "Skeleton",
    "Motion",
    "Kinematics",
    "local_rotations",
    "local_translations",
    "forward_kinematics",
    "with_local_rotations",
    "with_root_positions",
    "shift_world",
    "turned",
    "translation_joint",
    "euler_nearest",
    "unwrap_euler",
    "quat_slerp",
    "resample",
    "resample_at",
    "cut",
    "join",
    "to_rotvecs",
    "from_rotvecs",
]
