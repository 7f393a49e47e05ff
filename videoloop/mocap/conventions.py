"""The conventions of ``videoloop.mocap``, stated once.

Every other module of :mod:`videoloop.mocap` and :mod:`videoloop.style`
follows these; nothing else redefines them.

Axes and units
    World axes are those of the BVH file. The default up axis is +Y
    (:data:`UP_AXIS`), as in almost every BVH file (and in the Bandai Namco
    set: Y up, centimetres, walking toward +Z). Lengths are in the file's
    unit (centimetres for Bandai Namco, inches for CMU), never rescaled.
    Horizontal means "in the plane perpendicular to the up axis".
Time
    Frame indices are 0-based. A motion keeps the file's exact frame time
    (``frame_time_s``, seconds per frame); :func:`fps_from_frame_time`
    reports it as a rate, snapping a frame time written with 6-7 digits to
    the nominal rate it stands for (0.0333333 -> 30, 0.0333667 -> 29.97; NTSC
    rates are reported by their usual names 23.976, 29.97, 59.94, 119.88).
Rotations
    Euler angles in BVH channels are in **degrees**; everything computed is in
    radians or rotation objects. A joint's rotation channels, in the order they
    are listed, are *intrinsic* rotations: ``Zrotation Xrotation Yrotation``
    means ``R = Rz(a) @ Rx(b) @ Ry(c)``, which is scipy's upper-case order
    string ``"ZXY"`` (:func:`euler_order`). ``R`` maps a vector from the
    joint's frame to its parent's frame (column vectors:
    ``p_parent = R @ p_joint + t``).
Quaternions
    Scalar-last ``(x, y, z, w)``, scipy's order (:data:`QUAT_ORDER`). Arrays of
    them are ``(..., 4)`` float64.
Rotation vectors
    Axis times angle in radians, ``(..., 3)`` float64 (scipy's
    ``as_rotvec``).
Positions
    A joint's local translation is its OFFSET, except that position channels
    on a joint *replace* the OFFSET component they name (they are not added to
    it); world positions come from forward kinematics, ``(T, J, 3)``.
Left and right
    Side of the performer, not of the viewer. With +Y up and facing +Z, the
    performer's left is +X (right-handed axes).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "UP_AXIS",
    "QUAT_ORDER",
    "ROTATION_CHANNELS",
    "POSITION_CHANNELS",
    "KNOWN_CHANNELS",
    "NOMINAL_RATES",
    "euler_order",
    "fps_from_frame_time",
    "axis_vector",
]

#: Index of the up axis in world coordinates (0 = X, 1 = Y, 2 = Z).
UP_AXIS: int = 1

#: Quaternion component order used everywhere (scipy's, scalar last).
QUAT_ORDER: str = "xyzw"

ROTATION_CHANNELS: tuple[str, ...] = ("Xrotation", "Yrotation", "Zrotation")
POSITION_CHANNELS: tuple[str, ...] = ("Xposition", "Yposition", "Zposition")
KNOWN_CHANNELS: tuple[str, ...] = POSITION_CHANNELS + ROTATION_CHANNELS

#: Frame rates a frame time is snapped to when it matches within 2e-5 relative.
NOMINAL_RATES: tuple[float, ...] = (
    23.976,
    24.0,
    25.0,
    29.97,
    30.0,
    48.0,
    50.0,
    59.94,
    60.0,
    72.0,
    90.0,
    100.0,
    119.88,
    120.0,
    144.0,
    150.0,
    180.0,
    200.0,
    240.0,
    250.0,
    300.0,
    360.0,
    480.0,
    500.0,
    960.0,
    1000.0,
    10.0,
    12.0,
    15.0,
    20.0,
)


def euler_order(channels) -> str:
    """Return scipy's intrinsic order string for a joint's rotation channels.

    Parameters
    ----------
    channels : sequence of str
        The joint's channel names in file order; position channels are ignored.

    Returns
    -------
    str
        Upper-case axes in the order listed, e.g. ``"ZXY"``; ``""`` when the
        joint has no rotation channel.

    Examples
    --------
    >>> euler_order(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"])
    'ZXY'
    """
    return "".join(c[0].upper() for c in channels if c.lower().endswith("rotation"))


def axis_vector(axis: int) -> np.ndarray:
    """Unit vector ``(3,)`` float64 along world axis ``axis`` (0, 1 or 2).

    Examples
    --------
    >>> axis_vector(UP_AXIS)
    array([0., 1., 0.])
    """
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
    v = np.zeros(3)
    v[axis] = 1.0
    return v


def fps_from_frame_time(frame_time_s: float) -> float:
    """Frame rate for a BVH frame time, snapped to the nominal rate it stands for.

    BVH writers print the frame time with 6 or 7 significant digits, so
    ``1 / 0.0333333`` is 30.00003. A rate within 2e-5 (relative) of a
    nominal rate is returned as that rate; any other is returned as is.

    Examples
    --------
    >>> fps_from_frame_time(0.0333333)
    30.0
    >>> fps_from_frame_time(0.0333667), fps_from_frame_time(1001 / 30000)
    (29.97, 29.97)
    >>> fps_from_frame_time(0.0125)
    80.0
    """
    if not (frame_time_s > 0 and np.isfinite(frame_time_s)):
        raise ValueError(f"frame_time_s must be positive and finite, got {frame_time_s!r}")
    fps = 1.0 / frame_time_s
    for rate in NOMINAL_RATES:
        if abs(fps - rate) <= 2e-5 * rate:
            return float(rate)
    return float(fps)
