"""Synthetic motions with known answers, for tests, demos and pipeline checks.

:func:`turning_joint` is a 4-joint chain whose second joint turns a fixed
number of degrees each frame. :func:`synthetic_walk` is a procedural walker
(Y up, centimetres, walking toward +Z) built from designed foot and pelvis
trajectories and analytic leg inverse kinematics, so its foot contacts, its
four key poses per step (contact, down, passing, up) and its stride are known
exactly; it can be rendered to check the video pipeline against a known
cycle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .conventions import UP_AXIS
from .motion import Motion, Skeleton, unwrap_euler
from .motion.core import local_rotations, local_translations
from .motion.operations import shift_world, with_local_rotations, with_root_positions

__all__ = [
    "turning_joint",
    "synthetic_walk",
    "curving",
    "sliding_walk",
    "SyntheticWalk",
    "WalkStepTruth",
    "as_family",
    "FAMILIES",
]

_ZXY = ("Zrotation", "Xrotation", "Yrotation")
_ROOT = ("Xposition", "Yposition", "Zposition") + _ZXY


def turning_joint(*, n_frames: int = 90, degrees_per_frame: float = 1.0, fps: float = 30.0) -> Motion:
    """A chain Root -> Joint1 -> Joint2 -> Joint3 (+ End Site), bones 10 long along +Y.

    ``Joint1``'s ``Zrotation`` is ``degrees_per_frame * t`` in frame ``t``;
    every other channel is zero.

    Examples
    --------
    >>> m = turning_joint(n_frames=5)
    >>> m.channel("Joint1", "Zrotation").tolist()
    [0.0, 1.0, 2.0, 3.0, 4.0]
    """
    sk = Skeleton(
        names=("Root", "Joint1", "Joint2", "Joint3"),
        parents=(-1, 0, 1, 2),
        offsets=np.array([[0, 0, 0], [0, 10, 0], [0, 10, 0], [0, 10, 0]], dtype=float),
        channels=(_ROOT, _ZXY, _ZXY, _ZXY),
        end_sites=(None, None, None, np.array([0.0, 10.0, 0.0])),
    )
    vals = np.zeros((n_frames, sk.n_channels))
    vals[:, sk.column(1, "Zrotation")] = degrees_per_frame * np.arange(n_frames)
    return Motion(sk, vals, 1.0 / fps, name="turning_joint")


@dataclass(frozen=True)
class WalkStepTruth:
    """One step of a synthetic walk: the foot that strikes, and its key-pose frames.

    Frames are fractional (the designed instants); ``contact`` is the heel
    strike, ``down`` the pelvis minimum, ``passing`` the swing foot passing
    the planted one, ``up`` the pelvis maximum, ``end`` the next strike.
    """

    foot: str
    contact: float
    down: float
    passing: float
    up: float
    end: float


@dataclass(frozen=True, eq=False)
class SyntheticWalk:
    """A synthetic walk and its ground truth.

    Parameters
    ----------
    motion : Motion
    left_contact, right_contact : (T,) ndarray of bool
        True where the foot is planted (designed stance phase).
    steps : tuple of WalkStepTruth
    stride_frames : float
        The period of the walk (two steps), in frames.
    """

    motion: Motion
    left_contact: np.ndarray
    right_contact: np.ndarray
    steps: tuple
    stride_frames: float


def _walk_skeleton() -> Skeleton:
    rows = [
        # name, parent, offset, channels, end site
        ("Hips", -1, (0, 0, 0), _ROOT, None),
        ("Spine", 0, (0, 10, 0), _ZXY, None),
        ("Chest", 1, (0, 15, 0), _ZXY, None),
        ("Neck", 2, (0, 20, 0), _ZXY, None),
        ("Head", 3, (0, 8, 0), _ZXY, (0, 15, 0)),
        ("Shoulder_L", 2, (4, 17, 0), _ZXY, None),
        ("UpperArm_L", 5, (13, 0, 0), _ZXY, None),
        ("LowerArm_L", 6, (0, -28, 0), _ZXY, None),
        ("Hand_L", 7, (0, -25, 0), _ZXY, (0, -8, 0)),
        ("Shoulder_R", 2, (-4, 17, 0), _ZXY, None),
        ("UpperArm_R", 9, (-13, 0, 0), _ZXY, None),
        ("LowerArm_R", 10, (0, -28, 0), _ZXY, None),
        ("Hand_R", 11, (0, -25, 0), _ZXY, (0, -8, 0)),
        ("UpperLeg_L", 0, (9, -5, 0), _ZXY, None),
        ("LowerLeg_L", 13, (0, -44, 0), _ZXY, None),
        ("Foot_L", 14, (0, -44, 0), _ZXY, None),
        ("Toes_L", 15, (0, -6, 13), _ZXY, (0, -2, 4)),
        ("UpperLeg_R", 0, (-9, -5, 0), _ZXY, None),
        ("LowerLeg_R", 17, (0, -44, 0), _ZXY, None),
        ("Foot_R", 18, (0, -44, 0), _ZXY, None),
        ("Toes_R", 19, (0, -6, 13), _ZXY, (0, -2, 4)),
    ]
    return Skeleton(
        names=tuple(r[0] for r in rows),
        parents=tuple(r[1] for r in rows),
        offsets=np.array([r[2] for r in rows], dtype=float),
        channels=tuple(r[3] for r in rows),
        end_sites=tuple(None if r[4] is None else np.array(r[4], dtype=float) for r in rows),
    )


_ANKLE_HEIGHT = 8.0  # ankle height with the foot flat (toe end site on the ground)
_STANCE = 0.6  # fraction of the stride a foot is planted
_DOWN, _PASSING, _UP = 0.25, 0.6, 0.8  # key poses as fractions of a step


def _pelvis_bob(sigma: np.ndarray) -> np.ndarray:
    """-1 at the down pose, +1 at the up pose, smooth; ``sigma`` = step phase in [0, 1)."""
    s = np.where(sigma >= _UP, sigma - 1.0, sigma)  # in [UP-1, UP)
    rise = s >= _DOWN
    fall_part = np.cos(np.pi * (s - (_UP - 1.0)) / (_DOWN - (_UP - 1.0)))
    rise_part = -np.cos(np.pi * (s - _DOWN) / (_UP - _DOWN))
    return np.where(rise, rise_part, fall_part)


def _foot_track(t: np.ndarray, period: float, phase0: float, step_length: float, lift: float):
    """Ankle (forward, height) of one foot and its stance mask; the foot plants at phase 0."""
    g = t / period - phase0
    k = np.floor(g)
    phi = g - k
    stance = phi < _STANCE
    s = np.clip((phi - _STANCE) / (1.0 - _STANCE), 0.0, 1.0)
    smooth = s * s * (3.0 - 2.0 * s)
    plant = 2.0 * step_length * k + (2.0 * step_length * phase0)
    z = np.where(stance, plant, plant + 2.0 * step_length * smooth)
    y = _ANKLE_HEIGHT + np.where(stance, 0.0, lift * np.sin(np.pi * s))
    return z, y, stance


def _leg_angles(hip_y, hip_z, ank_y, ank_z, l1=44.0, l2=44.0):
    """Thigh and knee X-rotations (radians) that put the ankle at the target, knee forward."""
    dy, dz = ank_y - hip_y, ank_z - hip_z
    r = np.sqrt(dy * dy + dz * dz)
    if np.any(r > l1 + l2 - 1e-6):
        raise ValueError("leg target out of reach; lower step_length or raise pelvis_height")
    phi = np.arctan2(-dz, -dy)
    alpha = np.arccos(np.clip((l1 * l1 + r * r - l2 * l2) / (2 * l1 * r), -1.0, 1.0))
    thigh = phi - alpha
    ky, kz = hip_y - l1 * np.cos(thigh), hip_z - l1 * np.sin(thigh)
    shin = np.arctan2(-(ank_z - kz), -(ank_y - ky))
    return thigh, shin - thigh


def synthetic_walk(
    *,
    n_strides: float = 4.0,
    stride_frames: float = 36.0,
    fps: float = 30.0,
    step_length: float = 30.0,
    pelvis_height: float = 88.0,
    bob: float = 2.0,
    lift: float = 10.0,
    lean_deg: float = 0.0,
    head_deg: float = 0.0,
    arm_swing_deg: float = 20.0,
    elbow_deg: float = 10.0,
    pelvis_yaw_deg: float = 0.0,
) -> SyntheticWalk:
    """A procedural walker toward +Z with known contacts and key poses.

    The left heel strikes at frame 0, ``stride_frames``, ...; the right heel
    half a stride later. Each foot is planted for 60 % of the stride. In each
    step (strike to next strike) the pelvis is lowest at 25 % (down), the
    swing foot passes the planted one at 60 % (passing), the pelvis is highest
    at 80 % (up).

    Parameters
    ----------
    n_strides : float
        Length of the clip in strides.
    stride_frames : float
        Period of the walk (two steps) in frames; need not be whole.
    fps : float
    step_length : float
        Distance between consecutive footprints, cm.
    pelvis_height, bob, lift : float
        Mean pelvis height, its half range, the swing foot's lift (cm).
    lean_deg, head_deg : float
        Forward bend of the spine and of the neck (degrees), constant.
    arm_swing_deg, elbow_deg : float
        Shoulder swing amplitude and constant elbow bend (degrees).
    pelvis_yaw_deg : float
        Amplitude of the pelvis' turn about the vertical within each stride
        (degrees); the thighs counter-turn, so the feet keep their tracks.

    Returns
    -------
    SyntheticWalk

    Examples
    --------
    >>> w = synthetic_walk(n_strides=2)
    >>> w.motion.n_frames, [s.foot for s in w.steps]
    (72, ['left', 'right', 'left'])
    """
    sk = _walk_skeleton()
    n_frames = int(round(n_strides * stride_frames))
    t = np.arange(n_frames, dtype=np.float64)
    P = float(stride_frames)
    v = 2.0 * step_length / P
    pel_z = v * t - step_length / 2.0
    sigma = (t / (P / 2.0)) % 1.0
    pel_y = pelvis_height + bob * _pelvis_bob(sigma)
    vals = np.zeros((n_frames, sk.n_channels))

    def setx(joint, angle_rad):
        vals[:, sk.column(sk.index(joint), "Xrotation")] = np.rad2deg(angle_rad)

    vals[:, sk.column(0, "Yposition")] = pel_y
    vals[:, sk.column(0, "Zposition")] = pel_z
    yaw = np.deg2rad(pelvis_yaw_deg) * np.sin(2 * np.pi * t / P)
    vals[:, sk.column(0, "Yrotation")] = np.rad2deg(yaw)
    contacts = {}
    for side, phase0 in (("L", 0.0), ("R", 0.5)):
        az, ay, stance = _foot_track(t, P, phase0, step_length, lift)
        hip_z = pel_z - (9.0 if side == "L" else -9.0) * np.sin(yaw)  # the hip joint, turned with the pelvis
        thigh, knee = _leg_angles(pel_y - 5.0, hip_z, ay, az)
        if pelvis_yaw_deg:
            # thigh = Ry(-yaw) Rx(thigh) in the pelvis frame, so it swings in the world's Y-Z plane
            r = Rotation.from_euler("Y", -yaw[:, None]) * Rotation.from_euler("X", thigh[:, None])
            cols = [sk.column(sk.index(f"UpperLeg_{side}"), c) for c in _ZXY]
            vals[:, cols] = unwrap_euler(r.as_euler("ZXY", degrees=True), "ZXY")
            setx(f"LowerLeg_{side}", knee)
            setx(f"Foot_{side}", -(thigh + knee))
            contacts[side] = stance
            swing = np.deg2rad(arm_swing_deg) * np.cos(2 * np.pi * (t / P - phase0))
            setx(f"UpperArm_{side}", swing)
            setx(f"LowerArm_{side}", np.full(n_frames, -np.deg2rad(elbow_deg)))
            continue
        setx(f"UpperLeg_{side}", thigh)
        setx(f"LowerLeg_{side}", knee)
        setx(f"Foot_{side}", -(thigh + knee))
        contacts[side] = stance
        swing = np.deg2rad(arm_swing_deg) * np.cos(2 * np.pi * (t / P - phase0))
        setx(f"UpperArm_{side}", swing)
        setx(f"LowerArm_{side}", np.full(n_frames, -np.deg2rad(elbow_deg)))
    setx("Spine", np.full(n_frames, np.deg2rad(lean_deg) / 2))
    setx("Chest", np.full(n_frames, np.deg2rad(lean_deg) / 2))
    setx("Neck", np.full(n_frames, np.deg2rad(head_deg)))
    half = P / 2.0
    steps = []
    k = 0
    while (k + 1) * half <= n_frames - 1 + 1e-9:
        c = k * half
        steps.append(
            WalkStepTruth(
                foot="left" if k % 2 == 0 else "right",
                contact=c,
                down=c + _DOWN * half,
                passing=c + _PASSING * half,
                up=c + _UP * half,
                end=c + half,
            )
        )
        k += 1
    motion = Motion(sk, vals, 1.0 / fps, name="synthetic_walk")
    return SyntheticWalk(
        motion=motion,
        left_contact=contacts["L"],
        right_contact=contacts["R"],
        steps=tuple(steps),
        stride_frames=P,
    )


#: Joint names of the synthetic walker in other skeleton families (see :func:`as_family`).
_FAMILY_NAMES: dict[str, dict[str, str]] = {
    "bandai": {},
    "cmu": {
        "Spine": "lowerback",
        "Chest": "Chest",
        "Neck": "Neck",
        "Head": "Head",
        "Shoulder_L": "LeftCollar",
        "UpperArm_L": "LeftShoulder",
        "LowerArm_L": "LeftElbow",
        "Hand_L": "LeftWrist",
        "Shoulder_R": "RightCollar",
        "UpperArm_R": "RightShoulder",
        "LowerArm_R": "RightElbow",
        "Hand_R": "RightWrist",
        "UpperLeg_L": "LeftHip",
        "LowerLeg_L": "LeftKnee",
        "Foot_L": "LeftAnkle",
        "Toes_L": "LeftToe",
        "UpperLeg_R": "RightHip",
        "LowerLeg_R": "RightKnee",
        "Foot_R": "RightAnkle",
        "Toes_R": "RightToe",
    },
    "cmu_upleg": {
        "Spine": "LowerBack",
        "Chest": "Spine",
        "Neck": "Neck",
        "Head": "Head",
        "Shoulder_L": "LeftShoulder",
        "UpperArm_L": "LeftArm",
        "LowerArm_L": "LeftForeArm",
        "Hand_L": "LeftHand",
        "Shoulder_R": "RightShoulder",
        "UpperArm_R": "RightArm",
        "LowerArm_R": "RightForeArm",
        "Hand_R": "RightHand",
        "UpperLeg_L": "LeftUpLeg",
        "LowerLeg_L": "LeftLeg",
        "Foot_L": "LeftFoot",
        "Toes_L": "LeftToeBase",
        "UpperLeg_R": "RightUpLeg",
        "LowerLeg_R": "RightLeg",
        "Foot_R": "RightFoot",
        "Toes_R": "RightToeBase",
    },
    "blender": {
        "Hips": "hips",
        "Spine": "spine",
        "Chest": "chest",
        "Neck": "neck",
        "Head": "head",
        "Shoulder_L": "shoulder.L",
        "UpperArm_L": "upper_arm.L",
        "LowerArm_L": "forearm.L",
        "Hand_L": "hand.L",
        "Shoulder_R": "shoulder.R",
        "UpperArm_R": "upper_arm.R",
        "LowerArm_R": "forearm.R",
        "Hand_R": "hand.R",
        "UpperLeg_L": "thigh.L",
        "LowerLeg_L": "shin.L",
        "Foot_L": "foot.L",
        "Toes_L": "toe.L",
        "UpperLeg_R": "thigh.R",
        "LowerLeg_R": "shin.R",
        "Foot_R": "foot.R",
        "Toes_R": "toe.R",
    },
    "rigify": {
        "Hips": "spine",
        "Spine": "spine.001",
        "Chest": "spine.003",
        "Neck": "spine.004",
        "Head": "spine.006",
        "Shoulder_L": "shoulder.L",
        "UpperArm_L": "upper_arm.L",
        "LowerArm_L": "forearm.L",
        "Hand_L": "hand.L",
        "Shoulder_R": "shoulder.R",
        "UpperArm_R": "upper_arm.R",
        "LowerArm_R": "forearm.R",
        "Hand_R": "hand.R",
        "UpperLeg_L": "thigh.L",
        "LowerLeg_L": "shin.L",
        "Foot_L": "foot.L",
        "Toes_L": "toe.L",
        "UpperLeg_R": "thigh.R",
        "LowerLeg_R": "shin.R",
        "Foot_R": "foot.R",
        "Toes_R": "toe.R",
    },
}
_FAMILY_NAMES["unreal"] = {
    "Hips": "pelvis",
    "Spine": "spine_01",
    "Chest": "spine_03",
    "Neck": "neck_01",
    "Head": "head",
    "Shoulder_L": "clavicle_l",
    "UpperArm_L": "upperarm_l",
    "LowerArm_L": "lowerarm_l",
    "Hand_L": "hand_l",
    "Shoulder_R": "clavicle_r",
    "UpperArm_R": "upperarm_r",
    "LowerArm_R": "lowerarm_r",
    "Hand_R": "hand_r",
    "UpperLeg_L": "thigh_l",
    "LowerLeg_L": "calf_l",
    "Foot_L": "foot_l",
    "Toes_L": "ball_l",
    "UpperLeg_R": "thigh_r",
    "LowerLeg_R": "calf_r",
    "Foot_R": "foot_r",
    "Toes_R": "ball_r",
}
_FAMILY_NAMES["mixamo"] = {
    k: "mixamorig:" + v
    for k, v in {**_FAMILY_NAMES["cmu_upleg"], "Hips": "Hips", "Spine": "Spine", "Chest": "Spine2"}.items()
}

#: Zero-offset joints each family puts between a joint and its parent: (new name, above this joint).
_FAMILY_EXTRA: dict[str, tuple[tuple[str, str], ...]] = {
    "bandai": (("joint_Root", "Hips"),),
    "cmu": (("LHipJoint", "UpperLeg_L"), ("RHipJoint", "UpperLeg_R"), ("lowerneck", "Neck")),
    "cmu_upleg": (("LHipJoint", "UpperLeg_L"), ("RHipJoint", "UpperLeg_R"), ("Neck1", "Head")),
    "mixamo": (("mixamorig:Spine1", "Chest"),),
    "blender": (("forearm_twist.L", "Hand_L"), ("forearm_twist.R", "Hand_R")),  # at the elbows
    "rigify": (("spine.002", "Chest"), ("spine.005", "Head")),
    "unreal": (("root", "Hips"), ("spine_02", "Chest")),
}

#: The skeleton families :func:`as_family` can dress the synthetic walker in.
FAMILIES: tuple[str, ...] = tuple(_FAMILY_NAMES)


def as_family(motion: Motion, family: str, *, scale: float = 1.0) -> Motion:
    """The synthetic walker's motion on another family's skeleton (names and zero-length joints).

    Joint names follow ``family`` (:data:`FAMILIES`: ``'bandai'``, ``'cmu'``
    (``LeftHip``/``LeftAnkle``/``LeftWrist``), ``'cmu_upleg'``
    (``LeftUpLeg``/``LeftFoot``/``LeftHand``), ``'mixamo'``
    (``mixamorig:LeftUpLeg``), ``'blender'`` (``thigh.L``), ``'rigify'``
    (``spine.006`` for the head), ``'unreal'`` (``thigh_l``, ``calf_l``,
    ``ball_l`` under a ``root``)); the family's extra joints (CMU's
    ``LHipJoint``, Bandai's dummy ``joint_Root``) are inserted with zero
    offset and zero rotation, so every joint moves exactly as before. Lengths
    are multiplied by ``scale`` (0.3937 for inches, 0.01 for metres).

    Examples
    --------
    >>> m = as_family(synthetic_walk(n_strides=1).motion, "cmu")
    >>> m.skeleton.names[:4], m.skeleton.names[14:17], m.n_frames
    (('Hips', 'lowerback', 'Chest', 'lowerneck'), ('LHipJoint', 'LeftHip', 'LeftKnee'), 36)
    """
    if family not in _FAMILY_NAMES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    sk = motion.skeleton
    rename = _FAMILY_NAMES[family]
    extra = {below: name for name, below in _FAMILY_EXTRA[family]}
    names, parents, offsets, channels, ends, cols = [], [], [], [], [], []
    new_index: dict[int, int] = {}
    zero_col = motion.values.shape[1]

    def add(name, parent, offset, chans, end, src_cols):
        names.append(name)
        parents.append(parent)
        offsets.append(offset)
        channels.append(chans)
        ends.append(end)
        cols.extend(src_cols)
        return len(names) - 1

    for j in range(sk.n_joints):
        p = new_index.get(sk.parents[j], -1)
        start = int(sk.channel_start[j])
        own = list(range(start, start + len(sk.channels[j])))
        if sk.names[j] in extra:
            if p < 0:  # a dummy root above the root: it gets the root's channels at zero
                p = add(extra[sk.names[j]], -1, np.zeros(3), _ROOT, None, [zero_col] * len(_ROOT))
            else:
                p = add(extra[sk.names[j]], p, np.zeros(3), _ZXY, None, [zero_col] * 3)
        end = None if sk.end_sites[j] is None else sk.end_sites[j] * scale
        new_index[j] = add(
            rename.get(sk.names[j], sk.names[j]), p, sk.offsets[j] * scale, sk.channels[j], end, own
        )
    vals = np.concatenate([motion.values, np.zeros((motion.n_frames, 1))], axis=1)[:, cols]
    new_sk = Skeleton(
        names=tuple(names),
        parents=tuple(parents),
        offsets=np.array(offsets),
        channels=tuple(channels),
        end_sites=tuple(ends),
    )
    pos_cols = [k for k, c in enumerate(new_sk.channel_names()) if c.endswith("position")]
    vals[:, pos_cols] *= scale
    return Motion(new_sk, vals, motion.frame_time_s, name=f"{motion.name or 'walk'}_{family}")


def sliding_walk(*, glide: float = 0.8, **walk) -> SyntheticWalk:
    """:func:`synthetic_walk` with planted feet gliding backwards, as in a moonwalk-styled walk.

    The whole body is moved back by ``glide`` times the walk's forward speed
    (``2 * step_length / stride_frames`` per frame), so a planted foot slides
    backwards at that speed over the floor while the hips advance at
    ``1 - glide`` of it: a planted foot is never still, and the contacts and
    key poses are those of the walk it is made from (CMU 131_02's planted
    feet glide at up to 0.6 leg lengths a second; at the default 0.8 these
    glide at 0.9).

    Parameters
    ----------
    glide : float
        Backward slide of the planted feet, as a fraction of the forward speed.
    **walk
        Passed to :func:`synthetic_walk`.

    Examples
    --------
    >>> from videoloop.mocap.motion import forward_kinematics
    >>> w = sliding_walk(n_strides=2)
    >>> P = forward_kinematics(w.motion).positions
    >>> round(float(P[-1, 0, 2] - P[0, 0, 2]), 1)  # the hips advance about 0.2 of 2 strides of 60 cm
    23.7
    """
    w = synthetic_walk(**walk)
    stride = float(walk.get("stride_frames", 36.0))
    v = 2.0 * float(walk.get("step_length", 30.0)) / stride
    delta = np.zeros((w.motion.n_frames, 3))
    delta[:, 2] = -glide * v * np.arange(w.motion.n_frames)
    return dataclasses.replace(w, motion=shift_world(w.motion, delta))


def curving(motion: Motion, degrees_per_s: float) -> Motion:
    """A new motion whose walker turns steadily: heading ``degrees_per_s * t`` about the up axis.

    Each frame's root rotation is turned by the heading, and the root's
    frame-to-frame travel is turned with it, so the walker follows a curve
    (a circle for a straight walk) with the same pose relative to its body.

    Examples
    --------
    >>> m = curving(synthetic_walk(n_strides=2).motion, 30.0)
    >>> from videoloop.mocap.pose import facing
    >>> from videoloop.mocap.body import find_body
    >>> from videoloop.mocap.motion import forward_kinematics
    >>> f = facing(forward_kinematics(m).positions, find_body(m.skeleton), fps=m.fps, smooth_s=0)
    >>> round(float(np.degrees(np.arctan2(f[-1, 0], f[-1, 2]) - np.arctan2(f[0, 0], f[0, 2]))), 1)
    71.0
    """
    angle = np.deg2rad(degrees_per_s) * np.arange(motion.n_frames) / motion.fps
    R = Rotation.from_euler("XYZ"[UP_AXIS], angle[:, None])
    q = local_rotations(motion)
    tr = local_translations(motion)
    root = next(j for j, p in enumerate(motion.skeleton.parents) if p < 0)
    q[:, root] = (R * Rotation.from_quat(q[:, root])).as_quat()
    out = with_local_rotations(motion, q, joints=[root])
    step = np.diff(tr[:, root], axis=0, prepend=tr[:1, root])
    path = tr[0, root] + np.cumsum(R.apply(step), axis=0)
    path[:, UP_AXIS] = tr[:, root, UP_AXIS]
    return with_root_positions(out, path, joint=root)
