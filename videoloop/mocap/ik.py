"""Two-bone inverse kinematics (legs, arms), vectorised over frames.

A limb is a chain root -> mid -> end (hip joint, knee, ankle; shoulder,
elbow, wrist). :func:`two_bone_ik` moves the end onto a target by turning
the two upper joints only, so the bone lengths cannot change: the knee
(elbow) stays in the plane it was in (the original mid joint is the pole),
the mid angle opens or closes until the end is as far from the root as the
target, and the chain then swings about the root onto the target. A target
out of reach is approached along the line to it (the limb straightens to
``reach`` of its full length).

Rotations are ``(..., 3, 3)`` world matrices (joint frame to world), as in
:class:`~videoloop.mocap.motion.Kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["swing", "LimbSolution", "two_bone_ik"]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n < 1e-12, 1.0, n)


def swing(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The smallest rotation turning direction ``u`` into direction ``v``.

    Parameters
    ----------
    u, v : (..., 3) ndarray of float64
        Non-zero vectors (need not be unit).

    Returns
    -------
    (..., 3, 3) ndarray of float64
        Rotation matrices ``R`` with ``R @ u / |u| == v / |v|``; identity where
        the two agree, a half turn about a perpendicular axis where opposite.

    Examples
    --------
    >>> R = swing(np.array([1.0, 0, 0]), np.array([0, 2.0, 0]))
    >>> np.round(R @ np.array([1.0, 0, 0]), 9).tolist()
    [0.0, 1.0, 0.0]
    """
    a, b = _unit(np.asarray(u, dtype=np.float64)), _unit(np.asarray(v, dtype=np.float64))
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=-1)
    c = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    # opposite vectors: any perpendicular axis
    perp = np.cross(a, np.array([1.0, 0.0, 0.0]))
    perp = np.where(np.linalg.norm(perp, axis=-1, keepdims=True) < 1e-6, np.cross(a, [0.0, 1.0, 0.0]), perp)
    k = np.where((s < 1e-12)[..., None], _unit(perp), axis / np.where(s < 1e-12, 1.0, s)[..., None])
    angle = np.arctan2(s, c)
    angle = np.where((s < 1e-12) & (c > 0), 0.0, angle)
    K = np.zeros(k.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    sa, ca = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + sa * K + (1.0 - ca) * (K @ K)


@dataclass(frozen=True, eq=False)
class LimbSolution:
    """Where a two-bone limb goes.

    Parameters
    ----------
    mid, end : (T, 3) ndarray of float64
        New world positions of the mid and end joints.
    upper, lower : (T, 3, 3) ndarray of float64
        New world rotations of the root (upper bone) and mid (lower bone) joints.
    reached : (T,) ndarray of bool
        False where the target was out of reach (the end stops short of it).
    """

    mid: np.ndarray
    end: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    reached: np.ndarray


def two_bone_ik(
    root: np.ndarray,
    mid: np.ndarray,
    end: np.ndarray,
    target: np.ndarray,
    *,
    upper: np.ndarray,
    lower: np.ndarray,
    reach: float = 0.9995,
) -> LimbSolution:
    """Turn a two-bone limb so that its end reaches ``target``.

    Parameters
    ----------
    root, mid, end : (T, 3) ndarray of float64
        Current world positions of the three joints (the root stays put).
    target : (T, 3) ndarray of float64
        Where the end should be.
    upper, lower : (T, 3, 3) ndarray of float64
        Current world rotations of the root joint and the mid joint.
    reach : float
        Largest fraction of the full length ``l1 + l2`` the limb stretches to
        (or its current extension, when that is more).

    Returns
    -------
    LimbSolution
        The bone lengths ``|mid - root|`` and ``|end - mid|`` are the current
        ones exactly (only rotations change).

    Examples
    --------
    >>> I = np.eye(3)[None]
    >>> s = two_bone_ik(np.zeros((1, 3)), np.array([[0.0, -1, 0.1]]), np.array([[0.0, -2, 0]]),
    ...                 np.array([[0.0, -1.5, 0.5]]), upper=I, lower=I)
    >>> np.round(s.end, 6).tolist(), round(float(np.linalg.norm(s.mid - s.end)), 6)
    ([[0.0, -1.5, 0.5]], 1.004988)
    """
    root, mid, end, target = (np.asarray(a, dtype=np.float64) for a in (root, mid, end, target))
    l1 = np.linalg.norm(mid - root, axis=-1)
    l2 = np.linalg.norm(end - mid, axis=-1)
    want = target - root
    d = np.linalg.norm(want, axis=-1)
    now = np.linalg.norm(end - root, axis=-1)  # a limb already straighter than ``reach`` may stay so
    lo = np.minimum(np.abs(l1 - l2) * 1.0005 + 1e-9, now)
    hi = np.maximum(reach * (l1 + l2), now)
    reached = (d >= lo) & (d <= hi)
    dc = np.clip(d, lo, hi)
    axis = _unit(want)
    # the bend plane: from the root toward the target and toward the current knee
    pole = (mid - root) - np.sum((mid - root) * axis, axis=-1, keepdims=True) * axis
    fallback = (end - mid) - np.sum((end - mid) * axis, axis=-1, keepdims=True) * axis
    pole = np.where(
        np.linalg.norm(pole, axis=-1, keepdims=True) < 1e-9 * (l1[..., None] + 1e-12), -fallback, pole
    )
    pole = _unit(pole)
    # law of cosines: the angle at the root between the target line and the upper bone
    cos_a = np.clip((l1**2 + dc**2 - l2**2) / (2 * l1 * dc + 1e-300), -1.0, 1.0)
    sin_a = np.sqrt(1.0 - cos_a**2)
    new_mid = root + l1[..., None] * (cos_a[..., None] * axis + sin_a[..., None] * pole)
    new_end = root + dc[..., None] * axis
    s1 = swing(mid - root, new_mid - root)
    turned_lower = np.einsum("tab,tb->ta", s1, end - mid)
    s2 = swing(turned_lower, new_end - new_mid)
    return LimbSolution(
        mid=new_mid,
        end=new_end,
        upper=s1 @ upper,
        lower=s2 @ s1 @ lower,
        reached=reached,
    )
