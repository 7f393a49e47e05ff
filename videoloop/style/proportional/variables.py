"""The proportional variables of a walk (Romeo et al., section 4), frame by frame and at key poses.

Positions are measured in the **walk frame**: X the performer's left, Y up
(from the floor), Z forward, its origin on the hips' path smoothed over a
step (so ``ht``, the hip translation, is the hips' sway, surge and height).
With the body's own measures (``sw`` shoulder width, ``hw`` hip width, ``ll``
leg length, ``al`` arm length; :func:`videoloop.mocap.body.measure`), the
paper's equations for each side (``+hw/2`` on the left, ``-hw/2`` on the
right, the hip joint of that side)::

    wrist.x = (wt.x - (ht.x +- hw/2)) / sw     ankle.x = (at.x - (ht.x +- hw/2)) / hw
    wrist.y = (wt.y - ht.y) / al               ankle.y = at.y / al
    wrist.z = (wt.z - ht.z) / ll               ankle.z = (at.z - ht.z) / ll
    hip.x = ht.x / hw      hip.y = ht.y / ll   hip.z = ht.z / ll

as printed, with two readings made explicit: the printed ``wrist.x = wt.x -
(ht.x + hw/2)/sw`` is read with the parentheses of its neighbours, and
``hip.z`` (printed ``ht.z``, no divisor) is divided by the leg length, as
the paper says every parameter is a proportion (undivided it would be in
centimetres on one skeleton and inches on another). ``ankle.y`` is divided
by the arm length, as printed.

Rotations are those of the pelvis, the spine, the neck and the wrists. The
spine's is the concatenation of the spine joints' local rotations (pelvis to
chest), the neck's that of the neck joints (chest to head), the wrist's the
hand relative to the forearm. A style changes them by rotations expressed in
the walk frame (:func:`rotation_offsets`), which do not depend on how a
skeleton's joint axes are set up, so they carry over to any biped.

The five key poses of a step are contact, down, passing, up and second
contact (the other foot's strike, which ends the step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.transform import Rotation

from ...mocap.body import BodyMap, Measurements
from ...mocap.conventions import UP_AXIS
from ...mocap.gait import Gait, Step
from ...mocap.pose import facing

__all__ = [
    "KEY_POSES",
    "POSITION_VARIABLES",
    "ROTATION_VARIABLES",
    "WalkFrame",
    "walk_frame",
    "position_variables",
    "segment_rotations",
    "rotation_offsets",
    "usable_steps",
    "key_frames",
]

#: The five key poses of a step (Williams), in order.
KEY_POSES: tuple[str, ...] = ("contact", "down", "passing", "up", "second_contact")

#: The position variables, in the order of the value arrays.
POSITION_VARIABLES: tuple[str, ...] = tuple(
    f"{part}.{a}" for part in ("hip", "ankle_l", "ankle_r", "wrist_l", "wrist_r") for a in "xyz"
)

#: The rotated segments; each contributes a rotation vector (3 values, degrees).
ROTATION_VARIABLES: tuple[str, ...] = ("pelvis", "spine", "neck", "wrist_l", "wrist_r")


@dataclass(frozen=True, eq=False)
class WalkFrame:
    """The moving frame the variables are measured in.

    Parameters
    ----------
    origin : (T, 3) ndarray of float64
        World point under the smoothed hips path, on the floor.
    basis : (T, 3, 3) ndarray of float64
        Rows are the world directions of left, up, forward.
    floor : float
        Floor height (world, along the up axis).
    """

    origin: np.ndarray
    basis: np.ndarray
    floor: float

    def to_walk(self, world: np.ndarray) -> np.ndarray:
        """World points ``(T, ..., 3)`` in the walk frame (left, up from the floor, forward)."""
        v = world - self.origin.reshape(self.origin.shape[:1] + (1,) * (world.ndim - 2) + (3,))
        b = self.basis.reshape(self.basis.shape[:1] + (1,) * (world.ndim - 2) + (3, 3))
        return np.einsum("...ab,...b->...a", b, v)

    def vectors_to_world(self, walk: np.ndarray) -> np.ndarray:
        """Walk-frame vectors ``(T, 3)`` as world vectors."""
        return np.einsum("tba,tb->ta", self.basis, walk)

    def rotations_to_world(self, walk: np.ndarray) -> np.ndarray:
        """Walk-frame rotations ``(T, 3, 3)`` (acting on walk vectors) as world rotations."""
        return np.transpose(self.basis, (0, 2, 1)) @ walk @ self.basis


def _foot_points(body: BodyMap) -> list[int]:
    out = []
    for leg in (body.left_leg, body.right_leg):
        out += [leg.foot] + ([leg.toe] if leg.toe is not None else [])
    return out


def walk_frame(positions: np.ndarray, body: BodyMap, *, fps: float, step_frames: float) -> WalkFrame:
    """The walk frame of every frame.

    Parameters
    ----------
    positions : (T, J, 3) ndarray of float64
        World joint positions.
    body : BodyMap
    fps : float
    step_frames : float
        Typical step duration (frames): the smoothing of the path and the heading.

    Returns
    -------
    WalkFrame
    """
    P = positions
    step = float(step_frames) if np.isfinite(step_frames) and step_frames > 1 else fps * 0.5
    floor = float(np.percentile(P[:, _foot_points(body), UP_AXIS].min(axis=1), 2))
    hips = P[:, body.hips].copy()
    origin = gaussian_filter1d(hips, sigma=step, axis=0, mode="nearest") if len(P) > 1 else hips
    # heading: where the smoothed hips travel (edits of the upper body cannot turn it); the
    # facing of hips and shoulders where the walker stands still
    face = facing(P, body, fps=fps, smooth_s=max(0.25, step / fps))
    vel = np.gradient(origin, axis=0) * fps if len(P) > 1 else np.zeros_like(origin)
    vel[:, UP_AXIS] = 0.0
    speed = np.linalg.norm(vel, axis=1, keepdims=True)
    leg = float(np.median(np.linalg.norm(P[:, body.left_leg.upper] - P[:, body.left_leg.foot], axis=1)))
    w = np.clip(speed / (0.2 * leg) - 0.5, 0.0, 1.0)  # 0 below 0.1 leg lengths/s, 1 above 0.3
    fwd = w * vel / np.maximum(speed, 1e-12) + (1 - w) * face
    fwd[:, UP_AXIS] = 0.0
    fwd /= np.maximum(np.linalg.norm(fwd, axis=1, keepdims=True), 1e-12)
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    left = np.cross(up, fwd)
    basis = np.stack([left, np.broadcast_to(up, fwd.shape), fwd], axis=1)
    origin[:, UP_AXIS] = floor
    return WalkFrame(origin=origin, basis=basis, floor=floor)


def position_variables(positions: np.ndarray, body: BodyMap, frame: WalkFrame, m: Measurements) -> np.ndarray:
    """The fifteen position variables of every frame (:data:`POSITION_VARIABLES`).

    Parameters
    ----------
    positions : (T, J, 3) ndarray of float64
    body : BodyMap
    frame : WalkFrame
    m : Measurements
        The body's measures (file units).

    Returns
    -------
    (T, 15) ndarray of float64
        Proportions (no unit).
    """
    sw, hw, ll, al = m.shoulder_width, m.hip_width, m.leg_length, m.arm_length
    ht = frame.to_walk(positions[:, body.hips])
    out = [ht[:, 0] / hw, ht[:, 1] / ll, ht[:, 2] / ll]
    for sign, leg in ((1.0, body.left_leg), (-1.0, body.right_leg)):
        at = frame.to_walk(positions[:, leg.foot])
        out += [(at[:, 0] - (ht[:, 0] + sign * hw / 2)) / hw, at[:, 1] / al, (at[:, 2] - ht[:, 2]) / ll]
    for sign, arm in ((1.0, body.left_arm), (-1.0, body.right_arm)):
        wt = frame.to_walk(positions[:, arm.hand])
        out += [
            (wt[:, 0] - (ht[:, 0] + sign * hw / 2)) / sw,
            (wt[:, 1] - ht[:, 1]) / al,
            (wt[:, 2] - ht[:, 2]) / ll,
        ]
    return np.stack(out, axis=1)


def chest_joint(body: BodyMap) -> int:
    """The top of the spine (the joint the neck and arms hang from), or the hips."""
    return body.spine[-1] if body.spine else body.hips


def segment_rotations(rotations: np.ndarray, body: BodyMap, frame: WalkFrame) -> dict[str, np.ndarray]:
    """World orientations of the segments the rotation variables use, in the walk frame.

    Returns
    -------
    dict of str to (T, 3, 3) ndarray
        ``pelvis``, ``chest``, ``head``, ``forearm_l``, ``hand_l``, ``forearm_r``, ``hand_r``.
    """
    B = frame.basis
    joints = {
        "pelvis": body.hips,
        "chest": chest_joint(body),
        "head": body.head,
        "forearm_l": body.left_arm.lower,
        "hand_l": body.left_arm.hand,
        "forearm_r": body.right_arm.lower,
        "hand_r": body.right_arm.hand,
    }
    return {k: B @ rotations[:, j] for k, j in joints.items()}


def rotation_offsets(neutral: dict, styled: dict) -> np.ndarray:
    """The rotation variables' offsets from neutral to styled segment orientations.

    With ``dX = X_styled X_neutral^-1`` (a walk-frame rotation, the same
    whatever a skeleton's joint axes): pelvis ``dP``, spine ``dC dP^-1``
    (the change of the spine's concatenated local rotations), neck
    ``dH dC^-1``, wrists ``dHand dForearm^-1``.

    Parameters
    ----------
    neutral, styled : dict of str to (..., 3, 3) ndarray
        As :func:`segment_rotations` returns (any leading shape).

    Returns
    -------
    (..., 5, 3) ndarray of float64
        Rotation vectors in degrees, in :data:`ROTATION_VARIABLES` order.
    """
    d = {k: styled[k] @ np.swapaxes(neutral[k], -1, -2) for k in neutral}

    def inv(R):
        return np.swapaxes(R, -1, -2)

    parts = [
        d["pelvis"],
        d["chest"] @ inv(d["pelvis"]),
        d["head"] @ inv(d["chest"]),
        d["hand_l"] @ inv(d["forearm_l"]),
        d["hand_r"] @ inv(d["forearm_r"]),
    ]
    R = np.stack(parts, axis=-3)
    rv = Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec(degrees=True)
    return rv.reshape(R.shape[:-2] + (3,))


def usable_steps(gait: Gait, n_frames: int) -> list[Step]:
    """The steps of a walk worth measuring: within 0.6-1.6 x the median step duration."""
    steps = [s for s in gait.steps if s.end < n_frames and s.end - s.contact >= 4]
    if not steps:
        return []
    med = float(np.median([s.frames for s in steps]))
    return [s for s in steps if 0.6 * med <= s.frames <= 1.6 * med]


def key_frames(step: Step, hips_height: np.ndarray) -> tuple[int, int, int, int, int]:
    """The five key-pose frames of a step, strictly increasing where the step is long enough.

    The gait analysis's down and up are kept when they fall strictly between
    their neighbours; otherwise down is the pelvis' lowest frame strictly
    between contact and passing, and up its highest strictly between passing
    and the second contact (the midpoint when there is none).
    """
    c, p, e = step.contact, step.passing, step.end
    p = min(max(p, c + 2), e - 2) if e - c >= 4 else p

    def inner(a, b, pick, given):
        if a < given < b:
            return given
        if b - a < 2:
            return a
        seg = hips_height[a + 1 : b]
        return a + 1 + int(pick(seg))

    d = inner(c, p, np.argmin, step.down)
    u = inner(p, e, np.argmax, step.up)
    return (c, d, p, u, e)
