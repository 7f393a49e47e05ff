"""Posture from still poses (Lehtonen & Takala 3.3).

A posture change is the difference of joint rotations between a *neutral*
still pose and an *expressive* one: for each joint ``D = R_expressive @
R_neutral^T`` (in the parent's frame). Added to every frame of a motion
(``R'(t) = D^s @ R(t)``), scaled by a constant ``s`` (0 none, 1 as posed,
> 1 exaggerated, < 0 the opposite), it gives the motion that posture.

Poses are one-frame motions: a frame of a BVH file (:func:`pose_at`), a
walk's mean key pose (:func:`mean_key_pose`), or a named preset of the
paper's set built on the body's own proportions (:func:`preset_pose`,
:data:`POSTURE_PRESETS`): target points for hands, elbows and feet are
placed in units of the body's shoulder width, hip width and limb lengths, so
the same preset fits a tall or a small figure.

Fade-out: where the end of a limb (hand, foot, head) goes far from where it
is in the neutral pose (relative to the hips, in the body's frame), the
change is faded out over all the joints of that limb, so that a limb
reaching out is not twisted (:class:`FadeConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ...mocap.body import BodyMap, find_body, measure
from ...mocap.conventions import UP_AXIS
from ...mocap.gait import analyse_gait
from ...mocap.motion import (
    Motion,
    forward_kinematics,
    from_rotvecs,
    local_rotations,
    local_translations,
    to_rotvecs,
    translation_joint,
    with_local_rotations,
    with_root_positions,
)
from ...mocap.pose import body_positions, facing
from ._rotations import between, matrices, quats_of, unit

__all__ = [
    "POSTURE_PRESETS",
    "PostureChange",
    "FadeConfig",
    "pose_at",
    "mean_key_pose",
    "posture_difference",
    "preset_pose",
    "posture_preset",
    "fade_weights",
    "apply_posture",
]

#: Named posture presets (the paper's set and their opposites) and what they do.
POSTURE_PRESETS: dict[str, str] = {
    "hands_close": "hands close to the body: elbows in at the sides, hands in front of the belly",
    "hands_away": "opposite of hands_close: arms held away from the sides",
    "feet_close": "feet close to each other: ankles 0.2 hip widths apart (nearly on one line) or closer",
    "feet_apart": "feet more apart: each ankle half a hip width farther out, at least 2 hip widths apart",
    "head_down": "head looking down: neck and head bent 40 degrees forward",
    "head_up": "opposite of head_down: neck and head tilted 25 degrees back",
    "elbows_out": "elbows broadly out to the sides, hands near the hips",
    "elbows_in": "opposite of elbows_out: elbows pressed to the sides, forearms forward",
}


@dataclass(frozen=True, eq=False)
class PostureChange:
    """Per-joint rotation differences from a neutral pose to an expressive one.

    Parameters
    ----------
    name : str
    rotvecs : (J, 3) ndarray of float64
        Rotation vector of ``D_j = R_expressive @ R_neutral^T`` for each joint
        (parent frame); zero for joints above the hips, and the hips' turn
        about the vertical removed (only its tilt kept).
    neutral : Motion
        The neutral pose (one frame): the fade-out measures limbs from it.
    """

    name: str
    rotvecs: np.ndarray
    neutral: Motion


@dataclass(frozen=True)
class FadeConfig:
    """When a limb's change is faded out.

    The distance of a limb's end from its place in the neutral pose, as a
    fraction of the limb's length: below ``start`` the change is whole,
    above ``stop`` it is gone, smoothly in between.
    """

    start: float = 0.6
    stop: float = 1.2

    def __post_init__(self):
        if not 0 <= self.start < self.stop:
            raise ValueError(f"need 0 <= start < stop, got start={self.start!r}, stop={self.stop!r}")


def pose_at(motion: Motion, frame: int) -> Motion:
    """Frame ``frame`` of a motion as a one-frame pose (negative counts from the end)."""
    T = motion.n_frames
    if not -T <= frame < T:
        raise ValueError(f"frame must be in 0..{T - 1}, got {frame!r}")
    f = frame % T
    return motion.replace(values=motion.values[f : f + 1], name=f"{motion.name}:{f}")


def _mean_quats(q: np.ndarray) -> np.ndarray:
    """Mean of quaternions ``(N, J, 4)`` per joint: signs aligned to the first, averaged, normalised."""
    ref = q[:1]
    s = np.where(np.sum(q * ref, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    return unit((q * s).mean(axis=0))


def mean_key_pose(motion: Motion, *, body: BodyMap | None = None) -> Motion:
    """The mean of a walk's key poses (contact, down, passing, up of every step) as a pose.

    Falls back to the mean over all frames when no step is found. Rotations
    are averaged as quaternions, the travel joint's position linearly.
    """
    body = body or find_body(motion.skeleton)
    gait = analyse_gait(motion, body=body)
    frames = sorted({f for s in gait.steps for f in s.key_frames()}) or list(range(motion.n_frames))
    q = local_rotations(motion)[frames]
    one = motion.replace(values=motion.values[frames[:1]], name=f"{motion.name}:mean-key-pose")
    out = with_local_rotations(one, _mean_quats(q)[None])
    j = translation_joint(motion)
    return with_root_positions(out, local_translations(motion)[frames, j].mean(axis=0)[None], joint=j)


def _remove_turn(rotvec: np.ndarray) -> np.ndarray:
    """The swing part of a rotation about the up axis (its twist about the vertical removed)."""
    q = from_rotvecs(rotvec)
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    proj = (q[:3] @ up) * up
    twist = unit(np.concatenate([proj, q[3:]]))
    if np.linalg.norm(twist) < 1e-12:
        return rotvec
    swing = Rotation.from_quat(q) * Rotation.from_quat(twist).inv()
    return swing.as_rotvec()


def posture_difference(
    neutral: Motion, expressive: Motion, *, name: str = "pose", body: BodyMap | None = None
) -> PostureChange:
    """The posture change from a ``neutral`` pose to an ``expressive`` one (first frames).

    ``body`` (default: found on the neutral's skeleton) says which joint is the
    hips: joints above it get no change, and the hips' turn about the
    vertical is dropped.

    Raises
    ------
    ValueError
        The two poses' skeletons have different joint names.
    """
    if neutral.skeleton.names != expressive.skeleton.names:
        raise ValueError("the neutral and expressive poses must have the same joints (names and order)")
    body = body or find_body(neutral.skeleton)
    qn = local_rotations(neutral.replace(values=neutral.values[:1]))[0]
    qe = local_rotations(expressive.replace(values=expressive.values[:1]))[0]
    D = matrices(qe) @ np.swapaxes(matrices(qn), -1, -2)
    rv = to_rotvecs(quats_of(D))
    below = set(neutral.skeleton.descendants(body.hips))
    for j in range(len(rv)):
        if j not in below:
            rv[j] = 0.0
    rv[body.hips] = _remove_turn(rv[body.hips])
    return PostureChange(name=name, rotvecs=rv, neutral=neutral.replace(values=neutral.values[:1]))


# ------------------------------------------------------------------ presets


class _Poser:
    """A one-frame pose edited joint by joint in world terms."""

    def __init__(self, pose: Motion, body: BodyMap):
        self.pose = pose.replace(values=pose.values[:1])
        self.body = body
        self.sk = pose.skeleton
        self._fk()
        P = self.fk.positions
        fwd = facing(P, body, fps=1.0, smooth_s=0.0)[0]
        up = np.zeros(3)
        up[UP_AXIS] = 1.0
        self.up, self.fwd, self.left = up, fwd, np.cross(up, fwd)
        self.meas = measure(self.pose, body=body)

    def _fk(self):
        self.fk = forward_kinematics(self.pose)

    def p(self, j) -> np.ndarray:
        return self.fk.positions[0, j]

    def turn(self, j: int, rotvec: np.ndarray) -> None:
        """Rotate joint ``j`` (and everything below it) by a world rotation about the joint."""
        W = self.fk.rotations[0]
        par = self.sk.parents[j]
        Wp = W[par] if par >= 0 else np.eye(3)
        Wj = matrices(from_rotvecs(rotvec)) @ W[j]
        q = local_rotations(self.pose)
        q[0, j] = quats_of(Wp.T @ Wj)
        self.pose = with_local_rotations(self.pose, q, joints=[j])
        self._fk()

    def aim(self, j: int, child: int, target: np.ndarray) -> np.ndarray:
        """Turn joint ``j`` so its bone to ``child`` points at ``target``; returns the rotation vector."""
        rv = between(self.p(child) - self.p(j), target - self.p(j))
        self.turn(j, rv)
        return rv

    def point(self, lateral: float, up: float, fwd: float, *, side: str | None = None) -> np.ndarray:
        """A world point from body-frame coordinates about the hips (lateral outward for ``side``)."""
        sign = 1.0 if side in (None, "left") else -1.0
        return self.p(self.body.hips) + sign * lateral * self.left + up * self.up + fwd * self.fwd

    def coords(self, j: int, side: str | None = None):
        d = self.p(j) - self.p(self.body.hips)
        sign = 1.0 if side in (None, "left") else -1.0
        return sign * float(d @ self.left), float(d @ self.up), float(d @ self.fwd)


def _arms(P: _Poser, elbow_dir, hand_dir):
    """Point each upper arm along ``elbow_dir`` and forearm along ``hand_dir`` (out, up, forward)."""
    for side, arm in (("left", P.body.left_arm), ("right", P.body.right_arm)):
        sign = 1.0 if side == "left" else -1.0
        for j, child, d in ((arm.upper, arm.lower, elbow_dir), (arm.lower, arm.hand, hand_dir)):
            v = sign * d[0] * P.left + d[1] * P.up + d[2] * P.fwd
            P.aim(j, child, P.p(j) + unit(v) * np.linalg.norm(P.p(child) - P.p(j)))


def _hands_close(P: _Poser):
    sw, arm = P.meas.shoulder_width, P.meas.arm_length
    for side, a in (("left", P.body.left_arm), ("right", P.body.right_arm)):
        x, y, z = P.coords(a.upper, side)
        upper = np.linalg.norm(P.p(a.lower) - P.p(a.upper))
        P.aim(a.upper, a.lower, P.point(0.4 * sw, y - upper, z - 0.05 * arm, side=side))
        ex, ey, ez = P.coords(a.lower, side)
        P.aim(a.lower, a.hand, P.point(0.12 * sw, ey - 0.3 * arm, ez + 0.4 * arm, side=side))


def _hands_away(P: _Poser):
    _arms(P, (0.45, -1.0, 0.0), (0.5, -1.0, 0.05))


def _elbows_out(P: _Poser):
    sw, hw, arm = P.meas.shoulder_width, P.meas.hip_width, P.meas.arm_length
    for side, a in (("left", P.body.left_arm), ("right", P.body.right_arm)):
        x, y, z = P.coords(a.upper, side)
        upper = np.linalg.norm(P.p(a.lower) - P.p(a.upper))
        P.aim(a.upper, a.lower, P.point(x + 0.55 * upper, y - 0.8 * upper, z - 0.1 * arm, side=side))
        hx, hy, hz = P.coords(a.hand, side)
        P.aim(a.lower, a.hand, P.point(max(0.75 * hw, 0.5 * sw), hy, z + 0.1 * arm, side=side))


def _elbows_in(P: _Poser):
    sw, arm = P.meas.shoulder_width, P.meas.arm_length
    for side, a in (("left", P.body.left_arm), ("right", P.body.right_arm)):
        x, y, z = P.coords(a.upper, side)
        upper = np.linalg.norm(P.p(a.lower) - P.p(a.upper))
        P.aim(a.upper, a.lower, P.point(0.38 * sw, y - upper, z + 0.05 * arm, side=side))
        ex, ey, ez = P.coords(a.lower, side)
        P.aim(a.lower, a.hand, P.point(0.45 * sw, ey - 0.4 * arm, ez + 0.35 * arm, side=side))


def _feet(P: _Poser, lateral):
    """Move each ankle sideways to ``lateral(current)`` from the midline (hip abduction, sole kept)."""
    for side, leg in (("left", P.body.left_leg), ("right", P.body.right_leg)):
        a = P.p(leg.foot) - P.p(leg.upper)
        f = float(a @ P.fwd)
        hx = P.coords(leg.upper, side)[0]
        x_t = lateral(P.coords(leg.foot, side)[0]) - hx  # the ankle's lateral offset from its hip joint
        y2 = max(float(a @ a) - f * f - x_t * x_t, 1e-9)
        sign = 1.0 if side == "left" else -1.0
        target = sign * x_t * P.left - np.sqrt(y2) * P.up + f * P.fwd
        rv = between(a, target)
        P.turn(leg.upper, rv)
        P.turn(leg.foot, -rv)  # the sole stays as it was


def _head(P: _Poser, degrees: float):
    chain = list(P.body.neck)
    share = {j: 0.7 / len(chain) for j in chain} if chain else {}
    share[P.body.head] = 0.3 if chain else 1.0
    for j in chain + [P.body.head]:
        P.turn(j, np.deg2rad(degrees * share[j]) * P.left)


_PRESET_FNS = {
    "hands_close": _hands_close,
    "hands_away": _hands_away,
    "feet_close": lambda P: _feet(P, lambda x: min(x, 0.1 * P.meas.hip_width)),
    "feet_apart": lambda P: _feet(P, lambda x: max(x + 0.5 * P.meas.hip_width, 1.0 * P.meas.hip_width)),
    "head_down": lambda P: _head(P, 40.0),
    "head_up": lambda P: _head(P, -25.0),
    "elbows_out": _elbows_out,
    "elbows_in": _elbows_in,
}


def preset_pose(neutral: Motion, name: str, *, body: BodyMap | None = None) -> Motion:
    """The expressive pose of preset ``name`` built on a neutral pose (one frame) and its proportions."""
    if name not in _PRESET_FNS:
        raise ValueError(f"unknown posture preset {name!r}; choose from {', '.join(POSTURE_PRESETS)}")
    body = body or find_body(neutral.skeleton)
    P = _Poser(neutral, body)
    _PRESET_FNS[name](P)
    return P.pose.replace(name=f"{neutral.name}:{name}")


def posture_preset(name: str, neutral: Motion, *, body: BodyMap | None = None) -> PostureChange:
    """The posture change of preset ``name`` on this neutral pose (see :data:`POSTURE_PRESETS`)."""
    body = body or find_body(neutral.skeleton)
    return posture_difference(neutral, preset_pose(neutral, name, body=body), name=name, body=body)


# ------------------------------------------------------------------ applying


def _limbs(body: BodyMap, sk):
    out = []
    for arm in (body.left_arm, body.right_arm):
        first = arm.clavicle if arm.clavicle is not None else arm.upper
        out.append((tuple(sk.descendants(first)), arm.hand, "arm"))
    for leg in (body.left_leg, body.right_leg):
        first = leg.upper
        while sk.parents[first] != body.hips and sk.parents[first] >= 0:
            first = sk.parents[first]
        out.append((tuple(sk.descendants(first)), leg.foot, "leg"))
    head = tuple(body.parts["head_neck"])
    out.append((head, body.head, "head"))
    return out


def fade_weights(
    motion: Motion, neutral: Motion, *, config: FadeConfig = FadeConfig(), body: BodyMap | None = None
) -> np.ndarray:
    """How much of a posture change each joint gets in each frame: ``(T, J)`` in [0, 1].

    1 for joints outside the limbs (spine, hips); for the joints of a limb
    (each arm, each leg, head and neck) it falls from 1 to 0 as the limb's end
    goes from ``config.start`` to ``config.stop`` limb lengths away from its
    place in the neutral pose (relative to the hips, in the body's frame).
    """
    body = body or find_body(motion.skeleton)
    sk = motion.skeleton
    rel = body_positions(motion, body=body)
    rel_n = body_positions(neutral.replace(values=neutral.values[:1]), body=body)[0]
    meas = measure(neutral.replace(values=neutral.values[:1]), body=body)
    w = np.ones((motion.n_frames, sk.n_joints))
    for joints, end, kind in _limbs(body, sk):
        if kind == "arm":
            length = meas.arm_length
        elif kind == "leg":
            length = meas.leg_length
        else:
            root = body.neck[0] if body.neck else body.head
            length = max(
                float(np.linalg.norm(rel_n[body.head] - rel_n[sk.parents[root]])), 0.1 * meas.leg_length
            )
        d = np.linalg.norm(rel[:, end] - rel_n[end], axis=-1) / max(length, 1e-9)
        s = np.clip((d - config.start) / (config.stop - config.start), 0.0, 1.0)
        w[:, list(joints)] = (1.0 - s * s * (3.0 - 2.0 * s))[:, None]
    return w


def apply_posture(
    motion: Motion,
    changes,
    *,
    fade: FadeConfig | None = FadeConfig(),
    body: BodyMap | None = None,
) -> Motion:
    """A new motion with posture changes added to every frame.

    Parameters
    ----------
    motion : Motion
    changes : sequence of (PostureChange, float)
        Changes and their scales (0 none, 1 as posed, negative the
        opposite); several are composed in order. Their skeletons must have
        the motion's joint names.
    fade : FadeConfig or None
        Fade-out of limbs far from the first change's neutral pose (None:
        no fade-out).
    body : BodyMap, optional

    Returns
    -------
    Motion
    """
    changes = [(c, float(s)) for c, s in changes]
    if not changes:
        return motion.replace()
    sk = motion.skeleton
    for c, _ in changes:
        if c.neutral.skeleton.names != sk.names:
            raise ValueError(f"posture {c.name!r} was made on a skeleton with other joints than the motion's")
    body = body or find_body(sk)
    total = Rotation.identity(sk.n_joints)
    for c, s in changes:
        total = Rotation.from_rotvec(s * c.rotvecs) * total
    rv = total.as_rotvec()  # (J, 3)
    if fade is not None:
        w = fade_weights(motion, changes[0][0].neutral, config=fade, body=body)
    else:
        w = np.ones((motion.n_frames, sk.n_joints))
    joints = [j for j in range(sk.n_joints) if sk.rotation_order(j)]
    D = matrices(from_rotvecs(w[:, joints, None] * rv[None, joints]))
    q = local_rotations(motion)
    q[:, joints] = quats_of(D @ matrices(q[:, joints]))
    return with_local_rotations(motion, q, joints=joints)
