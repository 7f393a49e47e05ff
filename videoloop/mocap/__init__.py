"""Motion capture: BVH files, the motion model, gait analysis, rendering.

Conventions (axes, units, quaternion order, Euler order strings) are stated
once, in :mod:`videoloop.mocap.conventions`.
"""

from .bvh import format_bvh, parse_bvh, read_bvh, write_bvh
from .motion import (
    Kinematics,
    Motion,
    Skeleton,
    cut,
    forward_kinematics,
    join,
    local_rotations,
    local_translations,
    resample,
    resample_at,
    unwrap_euler,
    with_local_rotations,
    with_root_positions,
)

__all__ = [
    "Motion",
    "Skeleton",
    "Kinematics",
    "read_bvh",
    "parse_bvh",
    "write_bvh",
    "format_bvh",
    "forward_kinematics",
    "local_rotations",
    "local_translations",
    "with_local_rotations",
    "with_root_positions",
    "unwrap_euler",
    "resample",
    "resample_at",
    "cut",
    "join",
]
