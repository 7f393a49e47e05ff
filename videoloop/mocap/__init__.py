"""Motion capture: BVH files, the motion model, gait analysis, rendering.

Conventions (axes, units, quaternion order, Euler order strings) are stated
once, in :mod:`videoloop.mocap.conventions`. Modules: ``bvh`` (read/write),
``motion`` (skeleton, FK, rotations, resampling, cut/join), ``body`` (joint
roles, body parts, measurements), ``pose`` (body-frame poses, pose features
for the similarity engine), ``gait`` (contacts, steps, key poses, cycle),
``feet`` (keeping feet planted after edits), ``render`` (shaded side view;
imports OpenCV, so it is not imported here), ``synth`` (synthetic motions
with known answers).
"""

from .body import BODY_PARTS, BodyMap, Measurements, find_body, measure
from .bvh import format_bvh, parse_bvh, read_bvh, write_bvh
from .gait import Gait, GaitConfig, Step, analyse_gait, foot_contacts, walk_cycle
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
    shift_world,
    turned,
    unwrap_euler,
    with_local_rotations,
    with_root_positions,
)
from .pose import body_positions, mean_posture, pose_features, posture_gap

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
    "shift_world",
    "turned",
    "BODY_PARTS",
    "BodyMap",
    "Measurements",
    "find_body",
    "measure",
    "Gait",
    "GaitConfig",
    "Step",
    "analyse_gait",
    "foot_contacts",
    "walk_cycle",
    "pose_features",
    "body_positions",
    "mean_posture",
    "posture_gap",
]
