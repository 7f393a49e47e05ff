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

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .motion import Motion, Skeleton, unwrap_euler

__all__ = ["turning_joint", "synthetic_walk", "SyntheticWalk", "WalkStepTruth"]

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
