"""Foot-slide repair after a path change (Lehtonen & Takala 3.2).

Multiplying frequency bands moves the legs, so planted feet slide. The
repair measures the support periods of each foot in the *original* motion
(:func:`videoloop.mocap.gait.foot_contacts`) and forces the feet to stay put
during them in the edited motion:

1. the hips' path is recomputed: in every frame the body is moved so that
   the supporting foot's ankle moves over the ground exactly as the
   original's did (still, for a foot that is really planted) and stands at
   the original's height; in double support the two feet share the say,
   the newly planted one taking over gradually;
2. where the other planted foot (double support) is still off its spot, or
   a foot's orientation differs from the original's while planted, a
   two-bone inverse kinematics of that leg (hip and knee rotations, knee in
   its own plane) puts the ankle on the spot and gives the foot the
   original's orientation; the correction fades in and out over
   :attr:`FeetConfig.fade_s` around each support period.

Only rotations and the travel joint's position change: bone lengths are
unchanged. :func:`foot_slide` measures what is left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from ...mocap.body import BodyMap, find_body
from ...mocap.conventions import UP_AXIS
from ...mocap.gait import FootContacts, foot_contacts
from ...mocap.motion import (
    Motion,
    forward_kinematics,
    from_rotvecs,
    local_rotations,
    quat_slerp,
    shift_world,
    with_local_rotations,
)
from ._rotations import between, matrices, quats_of, unit

__all__ = ["FeetConfig", "FootSlide", "support_runs", "repair_feet", "foot_slide"]

_HORIZ = [a for a in range(3) if a != UP_AXIS]


@dataclass(frozen=True)
class FeetConfig:
    """How the repair hands over between feet and fades its leg corrections.

    Parameters
    ----------
    hand_off_s : float
        Gaussian sigma (seconds) of the weights that share the hips' path
        between two feet planted together.
    fade_s : float
        The leg corrections fade in before and out after each support
        period over this many seconds.
    """

    hand_off_s: float = 0.033
    fade_s: float = 0.1

    def __post_init__(self):
        if not self.hand_off_s > 0:
            raise ValueError(f"hand_off_s must be positive, got {self.hand_off_s!r}")
        if not self.fade_s >= 0:
            raise ValueError(f"fade_s must be >= 0, got {self.fade_s!r}")


@dataclass(frozen=True)
class FootSlide:
    """Largest horizontal slide of each ankle during its support periods (file units).

    Measured against the reference motion's own displacement over the same
    frames (zero for a foot that is really planted there).
    """

    left: float
    right: float

    @property
    def worst(self) -> float:
        """The larger of the two."""
        return max(self.left, self.right)


def support_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` frames (inclusive) of each run of True.

    Examples
    --------
    >>> support_runs(np.array([0, 1, 1, 0, 1], bool))
    [(1, 2), (4, 4)]
    """
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(np.int8))
    return [(int(a), int(b) - 1) for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1))]


def _legs(body: BodyMap):
    return {"left": body.left_leg, "right": body.right_leg}


def _masks(contacts: FootContacts):
    return {"left": np.asarray(contacts.left, bool), "right": np.asarray(contacts.right, bool)}


def _hips_path(Po, Pe, masks, legs, sigma):
    """World offsets ``(T, 3)`` that make the supporting ankle follow the original's."""
    T = len(Po)
    w = {}
    for side, m in masks.items():
        w[side] = gaussian_filter1d(m.astype(np.float64), sigma=sigma, mode="nearest") * m
    total = w["left"] + w["right"]
    has = total > 1e-12
    delta = np.zeros((T, 3))
    # heights: absolute, the supporting ankle at the original's height
    num = sum(w[s] * (Po[:, legs[s].foot, UP_AXIS] - Pe[:, legs[s].foot, UP_AXIS]) for s in w)
    if has.any():
        frames = np.flatnonzero(has)
        delta[:, UP_AXIS] = np.interp(np.arange(T), frames, num[has] / total[has])
    # horizontal: increments, the supporting ankle moving as the original's
    wi = {s: np.minimum(w[s][1:], w[s][:-1]) for s in w}
    ti = wi["left"] + wi["right"]
    inc = np.zeros((T - 1, len(_HORIZ)))
    for s in w:
        a = legs[s].foot
        d = np.diff(Po[:, a][:, _HORIZ], axis=0) - np.diff(Pe[:, a][:, _HORIZ], axis=0)
        inc += wi[s][:, None] * d
    inc = np.where(ti[:, None] > 1e-12, inc / np.maximum(ti, 1e-12)[:, None], 0.0)
    delta[1:, _HORIZ] = np.cumsum(inc, axis=0)
    return delta


def _residuals(Po, Pn, mask, ankle, fade):
    """``(T, 3)`` ankle corrections and ``(T,)`` envelope for one foot."""
    T = len(Po)
    r = np.zeros((T, 3))
    env = np.zeros(T)
    for a, b in support_runs(mask):
        tgt = np.empty((b - a + 1, 3))
        tgt[:, _HORIZ] = Pn[a, ankle, _HORIZ] + Po[a : b + 1, ankle, _HORIZ] - Po[a, ankle, _HORIZ]
        tgt[:, UP_AXIS] = Po[a : b + 1, ankle, UP_AXIS]
        r[a : b + 1] = tgt - Pn[a : b + 1, ankle]
        env[a : b + 1] = 1.0
        for k in range(1, fade + 1):
            ramp = 0.5 + 0.5 * np.cos(np.pi * k / (fade + 1))
            if a - k >= 0 and not mask[a - k]:
                r[a - k] += ramp * r[a]
                env[a - k] = max(env[a - k], ramp)
            if b + k < T and not mask[b + k]:
                r[b + k] += ramp * r[b]
                env[b + k] = max(env[b + k], ramp)
    return r, env


def _leg_ik(q, fk, fk_orig, leg, parent, target, env, frames):
    """Two-bone IK of one leg on ``frames``: new local quaternions written into ``q``."""
    P, W = fk.positions[frames], fk.rotations[frames]
    H, K, A = P[:, leg.upper], P[:, leg.lower], P[:, leg.foot]
    L1 = np.linalg.norm(K - H, axis=-1)
    L2 = np.linalg.norm(A - K, axis=-1)
    d = target[frames] - H
    r = np.linalg.norm(d, axis=-1)
    r = np.clip(r, np.abs(L1 - L2) + 1e-6, (L1 + L2) * (1 - 1e-6))
    u = unit(d)
    v = (K - H) - np.sum((K - H) * u, axis=-1, keepdims=True) * u
    weak = np.linalg.norm(v, axis=-1) < 1e-6 * L1
    if np.any(weak):  # a straight leg: bend toward where the foot points
        fwd = W[:, leg.foot] @ np.array([0.0, 0.0, 1.0])
        v[weak] = (fwd - np.sum(fwd * u, axis=-1, keepdims=True) * u)[weak]
    v = unit(v)
    cos_a = np.clip((L1**2 + r**2 - L2**2) / (2 * L1 * r), -1.0, 1.0)
    knee = H + L1[:, None] * (cos_a[:, None] * u + np.sqrt(1 - cos_a**2)[:, None] * v)
    R1 = matrices(from_rotvecs(between(K - H, knee - H)))
    ankle = H + r[:, None] * u
    R2 = matrices(from_rotvecs(between(np.einsum("tab,tb->ta", R1, A - K), ankle - knee)))
    W_thigh = R1 @ W[:, leg.upper]
    W_shin = R2 @ R1 @ W[:, leg.lower]
    q_edit = quats_of(W[:, leg.foot])
    q_orig = quats_of(fk_orig.rotations[frames, leg.foot])
    W_foot = matrices(quat_slerp(q_edit, q_orig, env[frames]))
    W_par = W[:, parent]
    q[frames, leg.upper] = quats_of(np.swapaxes(W_par, -1, -2) @ W_thigh)
    q[frames, leg.lower] = quats_of(np.swapaxes(W_thigh, -1, -2) @ W_shin)
    q[frames, leg.foot] = quats_of(np.swapaxes(W_shin, -1, -2) @ W_foot)


def repair_feet(
    edited: Motion,
    original: Motion,
    *,
    contacts: FootContacts | None = None,
    config: FeetConfig = FeetConfig(),
    body: BodyMap | None = None,
) -> Motion:
    """A new motion: ``edited`` with its feet held still during the original's support periods.

    Parameters
    ----------
    edited, original : Motion
        The same skeleton and number of frames (frame t of one is frame t of
        the other).
    contacts : FootContacts, optional
        The original's support periods (default: detected on ``original``).
    config : FeetConfig
    body : BodyMap, optional

    Returns
    -------
    Motion
        The hips' path and, around the support periods, the legs' rotations
        changed; bone lengths unchanged.

    Raises
    ------
    ValueError
        The motions differ in joints or number of frames.
    """
    if edited.n_frames != original.n_frames or edited.skeleton.names != original.skeleton.names:
        raise ValueError("edited and original must have the same joints and number of frames")
    if edited.n_frames < 2:
        return edited.replace()
    body = body or find_body(original.skeleton)
    fk_o = forward_kinematics(original)
    Po = fk_o.positions
    contacts = contacts or foot_contacts(original, body=body, positions=Po)
    masks, legs = _masks(contacts), _legs(body)
    fps = original.fps
    delta = _hips_path(Po, forward_kinematics(edited).positions, masks, legs, config.hand_off_s * fps)
    moved = shift_world(edited, delta)
    fk = forward_kinematics(moved)
    q = local_rotations(moved)
    fade = int(round(config.fade_s * fps))
    changed = []
    sk = edited.skeleton
    for side, leg in legs.items():
        r, env = _residuals(Po, fk.positions, masks[side], leg.foot, fade)
        frames = np.flatnonzero(env > 0)
        if frames.size == 0:
            continue
        target = fk.positions[:, leg.foot] + r
        _leg_ik(q, fk, fk_o, leg, sk.parents[leg.upper], target, env, frames)
        changed += [leg.upper, leg.lower, leg.foot]
    return with_local_rotations(moved, q, joints=changed) if changed else moved


def foot_slide(
    motion: Motion,
    contacts: FootContacts,
    *,
    reference: Motion | None = None,
    body: BodyMap | None = None,
) -> FootSlide:
    """How far each ankle slides horizontally during the support periods in ``contacts``.

    For each support period, the largest distance of the ankle from where it
    was at the period's first frame, less the reference's own displacement
    over the same frames (none when ``reference`` is None).

    Returns
    -------
    FootSlide
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    R = forward_kinematics(reference).positions if reference is not None else None
    out = {}
    for side, leg in _legs(body).items():
        worst = 0.0
        for a, b in support_runs(_masks(contacts)[side]):
            d = P[a : b + 1, leg.foot, :] - P[a, leg.foot, :]
            if R is not None:
                d = d - (R[a : b + 1, leg.foot, :] - R[a, leg.foot, :])
            worst = max(worst, float(np.linalg.norm(d[:, _HORIZ], axis=-1).max()))
        out[side] = worst
    return FootSlide(**out)
