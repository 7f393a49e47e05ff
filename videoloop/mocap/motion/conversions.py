"""Rotation conversions: Euler angles without flips, quaternions, rotation vectors, slerp."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation


def _euler_alternatives(angles: np.ndarray, order: str) -> np.ndarray:
    """All equivalent 3-angle Euler triples (radians) modulo 2 pi: ``(2, ..., 3)``."""
    a = angles
    if len(order) != 3:
        return a[None]
    if order[0] == order[2]:  # proper Euler (ZXZ...): (a, b, c) ~ (a + pi, -b, c + pi)
        alt = np.stack([a[..., 0] + np.pi, -a[..., 1], a[..., 2] + np.pi], axis=-1)
    else:  # Tait-Bryan: (a, b, c) ~ (a + pi, pi - b, c + pi)
        alt = np.stack([a[..., 0] + np.pi, np.pi - a[..., 1], a[..., 2] + np.pi], axis=-1)
    return np.stack([a, alt])


def euler_nearest(angles_deg: np.ndarray, reference_deg: np.ndarray, order: str) -> np.ndarray:
    """The Euler triple equivalent to ``angles_deg`` that is nearest ``reference_deg``.

    Adds multiples of 360 degrees and, for 3-axis orders, also considers the
    second triple describing the same rotation, so a channel never jumps by
    360 (or flips through gimbal lock) where a nearby value exists.

    Parameters
    ----------
    angles_deg, reference_deg : (..., k) ndarray of float64
        Angles in degrees, ``k = len(order)``.
    order : str
        scipy intrinsic order string.

    Returns
    -------
    (..., k) ndarray of float64

    Examples
    --------
    >>> euler_nearest(np.array([179.0, 0, -179.0]), np.array([-178.0, 0, 178.0]), "ZXY")
    array([-181.,    0.,  181.])
    """
    a = np.deg2rad(np.asarray(angles_deg, dtype=np.float64))
    ref = np.deg2rad(np.asarray(reference_deg, dtype=np.float64))
    cands = _euler_alternatives(a, order)
    cands = ref + (cands - ref + np.pi) % (2 * np.pi) - np.pi
    dist = np.sum((cands - ref) ** 2, axis=-1)
    best = np.argmin(dist, axis=0)
    out = np.take_along_axis(cands, best[None, ..., None], axis=0)[0]
    return np.rad2deg(out)


def unwrap_euler(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Make a joint's Euler channels continuous over time.

    Each frame's triple is replaced by its equivalent nearest the previous
    frame's (see :func:`euler_nearest`); the first frame is kept.

    Parameters
    ----------
    angles_deg : (T, k) ndarray of float64
    order : str

    Returns
    -------
    (T, k) ndarray of float64
        The same rotations, without 360-degree jumps or gimbal flips.

    Examples
    --------
    >>> unwrap_euler(np.array([[170.0], [-175.0], [-160.0]]), "Z")
    array([[170.],
           [185.],
           [200.]])
    """
    out = np.array(angles_deg, dtype=np.float64, copy=True)
    for t in range(1, len(out)):
        out[t] = euler_nearest(out[t], out[t - 1], order)
    return out


def _as_euler(quats: np.ndarray, order: str) -> np.ndarray:
    """Euler angles (degrees) of quaternions for a 1-3 axis order."""
    full = order
    if len(order) < 3:
        full = order + "".join(a for a in "XYZ" if a not in order)[: 3 - len(order)]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Gimbal lock detected")
        e = Rotation.from_quat(quats.reshape(-1, 4)).as_euler(full, degrees=True)
    return e.reshape(quats.shape[:-1] + (3,))[..., : len(order)]


def to_rotvecs(quats: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (radians) of quaternions ``(..., 4)``."""
    q = np.asarray(quats, dtype=np.float64)
    return Rotation.from_quat(q.reshape(-1, 4)).as_rotvec().reshape(q.shape[:-1] + (3,))


def from_rotvecs(rotvecs: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` of rotation vectors ``(..., 3)`` (radians)."""
    r = np.asarray(rotvecs, dtype=np.float64)
    return Rotation.from_rotvec(r.reshape(-1, 3)).as_quat().reshape(r.shape[:-1] + (4,))


# ------------------------------------------------------------ resampling


def quat_slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation between quaternion arrays, elementwise.

    Parameters
    ----------
    q0, q1 : (..., 4) ndarray of float64
        Unit quaternions ``(x, y, z, w)``.
    u : (...) ndarray of float64
        Interpolation parameters in [0, 1], broadcast against the leading axes.

    Returns
    -------
    (..., 4) ndarray of float64
        Unit quaternions along the shorter arc.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-8
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(small, u, np.sin(u * theta) / safe)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
