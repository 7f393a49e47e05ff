"""Rotation helpers shared by the modifications (vectorised over frames).

Quaternions are scalar-last ``(x, y, z, w)`` and rotation vectors axis times
angle in radians, as in :mod:`videoloop.mocap.conventions`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["between", "matrices", "quats_of", "unit"]


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` divided by its length along the last axis (zero vectors stay zero)."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n < 1e-300, 1.0, n)


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking direction ``a`` to direction ``b``, as rotation vectors.

    Parameters
    ----------
    a, b : (..., 3) ndarray of float64
        Directions (need not be unit length).

    Returns
    -------
    (..., 3) ndarray of float64
        Zero where either is zero; about an axis perpendicular to ``a`` when
        they are opposite.
    """
    a, b = unit(a), unit(b)
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=-1)
    c = np.sum(a * b, axis=-1)
    angle = np.arctan2(s, c)
    out = unit(axis) * angle[..., None]
    opposite = (s < 1e-12) & (c < 0)
    if np.any(opposite):
        ref = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        out = np.where(opposite[..., None], unit(np.cross(a, ref)) * np.pi, out)
    return out


def matrices(quats: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)``."""
    q = np.asarray(quats, dtype=np.float64)
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(q.shape[:-1] + (3, 3))


def quats_of(mats: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` of rotation matrices ``(..., 3, 3)``."""
    m = np.asarray(mats, dtype=np.float64)
    return Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(m.shape[:-2] + (4,))
