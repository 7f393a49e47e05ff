"""The chroma plane the keyer works in.

Glossary
--------
raw chroma ``(a, b)``
    The hexagonal opponent plane of HSV/HSL: ``a = R - (G + B) / 2``,
    ``b = sqrt(3) / 2 * (G - B)``, in 0..255 units. Grey is the origin; the
    angle is the hue in degrees (red 0, green 120, blue 240); the length is
    about ``max(R, G, B) - min(R, G, B)``.
chroma ``c``
    Raw chroma divided by ``max(R, G, B) + EPS``: independent of brightness
    (a shadow on the screen keeps the screen's chroma), about the HSV
    saturation in length. ``EPS`` keeps very dark pixels, whose hue is only
    noise, near grey.
key axes ``(s, t)``
    Chroma resolved along the key's hue (``s``) and across it (``t``).
spill
    ``max(0, s_raw - |t_raw| / sqrt(3))``: how far a colour's key component
    exceeds what its other channels explain; for a pure green key it is
    ``G - max(R, B)``, the classic colour-difference despill.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = [
    "EPS",
    "SQRT3",
    "raw_chroma",
    "chroma",
    "hue_deg",
    "KeyAxes",
    "hue_name",
]

#: Brightness offset (0..255 units) in the chroma normalisation.
EPS = 16.0
SQRT3 = math.sqrt(3.0)

# rows: a, b  (applied to RGB)
_INV_BRIGHTNESS = (1.0 / (np.arange(256) + EPS)).astype(np.float32)
_AB = np.array([[1.0, -0.5, -0.5], [0.0, SQRT3 / 2, -SQRT3 / 2]], dtype=np.float64)


def raw_chroma(rgb) -> np.ndarray:
    """Raw chroma ``(a, b)`` of colours.

    Parameters
    ----------
    rgb : (..., 3) array_like
        Colours in 0..255.

    Returns
    -------
    (..., 2) ndarray of float64

    Examples
    --------
    >>> np.round(raw_chroma([0, 255, 0]), 1)
    array([-127.5,  220.8])
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return np.stack([r - 0.5 * (g + b), (SQRT3 / 2) * (g - b)], axis=-1)


def chroma(rgb) -> np.ndarray:
    """Brightness-free chroma ``c`` of colours (see the module glossary).

    Parameters
    ----------
    rgb : (..., 3) array_like
        Colours in 0..255.

    Returns
    -------
    (..., 2) ndarray of float64
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    return raw_chroma(rgb) / (rgb.max(axis=-1, keepdims=True) + EPS)


def hue_deg(ab) -> np.ndarray:
    """Hue in degrees [0, 360) of (raw or normalised) chroma ``(..., 2)``."""
    ab = np.asarray(ab, dtype=np.float64)
    return np.degrees(np.arctan2(ab[..., 1], ab[..., 0])) % 360.0


def hue_name(hue: float) -> str:
    """Nearest of the six primary/secondary hue names.

    Examples
    --------
    >>> hue_name(131.0), hue_name(235.0), hue_name(350.0)
    ('green', 'blue', 'red')
    """
    names = ("red", "yellow", "green", "cyan", "blue", "magenta")
    return names[int(round((hue % 360.0) / 60.0)) % 6]


#: cv2.magnitude rounds the last bit of a few values differently with its output's address
#: modulo this (its vector body and scalar ends differ): an output at this alignment always
#: gives the same values, so a frame mattes the same in ``find`` and in an export.
_MAGNITUDE_ALIGN = 64


def _aligned_like(a: np.ndarray) -> np.ndarray:
    """An uninitialised float32 array of `a`'s shape whose data starts on ``_MAGNITUDE_ALIGN`` bytes."""
    n = a.size
    buf = np.empty(n + _MAGNITUDE_ALIGN // 4, np.float32)
    start = (-buf.ctypes.data % _MAGNITUDE_ALIGN) // 4
    return buf[start : start + n].reshape(a.shape)


class KeyAxes:
    """A key colour and the per-frame quantities measured against it.

    Parameters
    ----------
    key : (3,) array_like
        The screen colour, RGB in 0..255. It must have a hue (not grey).

    Attributes
    ----------
    rgb : (3,) ndarray of float64
    chroma_len : float
        Length of the key's chroma ``|c_k|`` (about its HSV saturation).
    spill_key : float
        The key's own spill, in 0..255 units.
    spill_dir : (3,) ndarray of float64
        RGB direction subtracted by despill: the key's excess over its
        lowest channel, scaled so that one unit lowers spill by one.
    """

    def __init__(self, key) -> None:
        self.rgb = np.asarray(key, dtype=np.float64).reshape(3)
        ab = raw_chroma(self.rgb)
        norm = float(np.hypot(*ab))
        if norm < 1e-6:
            raise ValueError(f"key: a grey colour {tuple(self.rgb)} cannot be keyed")
        u = ab / norm
        # rows: s, t (applied to RGB), kept apart: two one-row cv2.transform
        # calls beat one two-row call, or one three-row call and a split
        st = np.stack([u @ _AB, np.array([-u[1], u[0]]) @ _AB])
        self._st = st.astype(np.float32)
        self._s_row, self._t_row = self._st[:1].copy(), self._st[1:].copy()
        self.hue = float(hue_deg(ab))
        self.chroma_len = norm / (float(self.rgb.max()) + EPS)
        self.spill_key = norm  # t = 0 for the key itself
        excess = self.rgb - self.rgb.min()
        self.spill_dir = excess / float(self._st[0] @ excess)

    def st_raw(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw chroma of a frame along (``s``) and across (``t``) the key hue.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8 or float32

        Returns
        -------
        s_raw, t_raw : (H, W) ndarray of float32
            In 0..255 units.
        """
        if frame.dtype != np.float32:
            frame = frame.astype(np.float32)
        return cv2.transform(frame, self._s_row), cv2.transform(frame, self._t_row)

    def distance(self, frame: np.ndarray) -> np.ndarray:
        """Chroma distance of each pixel from the key.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
            Or ``(N, 1, 3)`` for a list of colours.

        Returns
        -------
        (H, W) ndarray of float32
            Distance from the key in the chroma plane, divided by the key's
            chroma length: 0 at the key and at any darker or brighter shade
            of it (a shadow), 1 at grey. Colours more saturated than the key
            along its hue count as the key.
        """
        s_raw, t_raw = self.st_raw(frame)
        # numpy's maximum reads the channels of a (possibly strided) window in
        # place, where cv2.split would copy it first; the same values
        brightest = np.maximum(np.maximum(frame[..., 0], frame[..., 1]), frame[..., 2])
        inv = cv2.LUT(brightest, _INV_BRIGHTNESS)
        # the same float32 operations as ``chroma_len - s_raw * inv`` and ``t_raw * inv``, in place
        along = np.multiply(s_raw, inv, out=s_raw)
        np.subtract(np.float32(self.chroma_len), along, out=along)
        np.maximum(along, 0.0, out=along)
        across = np.multiply(t_raw, inv, out=t_raw)
        out = cv2.magnitude(along, across, _aligned_like(along))
        return np.multiply(out, np.float32(1.0 / self.chroma_len), out=out)

    def spill(self, frame: np.ndarray) -> np.ndarray:
        """Spill of each pixel, ``(H, W)`` float32 >= 0 (0..255 units)."""
        s_raw, t_raw = self.st_raw(frame)
        # in place, the same float32 operations as max(s_raw - |t_raw| / sqrt(3), 0)
        across = np.abs(t_raw, out=t_raw)
        spill = np.subtract(s_raw, np.multiply(across, np.float32(1.0 / SQRT3), out=across), out=s_raw)
        return np.maximum(spill, 0.0, out=spill)
