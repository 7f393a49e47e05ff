"""Small image helpers shared by the writers (private)."""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["check_rgba", "resize_rgba", "capped_size"]


def check_rgba(frame, *, name: str = "frames_rgba") -> np.ndarray:
    """Return ``frame`` as an (h, w, 4) uint8 array or raise ValueError naming ``name``."""
    arr = np.asarray(frame)
    if arr.ndim != 3 or arr.shape[2] != 4 or arr.dtype != np.uint8:
        raise ValueError(
            f"{name}: each frame must be an (h, w, 4) uint8 array, got shape {arr.shape!r} dtype {arr.dtype}"
        )
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name}: empty frame of shape {arr.shape!r}")
    return arr


def capped_size(height: int, width: int, max_size: int | None) -> tuple[int, int]:
    """(height, width) scaled down so that the longer side is at most ``max_size``."""
    if max_size is None or max(height, width) <= max_size:
        return height, width
    scale = max_size / max(height, width)
    return max(1, round(height * scale)), max(1, round(width * scale))


def resize_rgba(rgba: np.ndarray, height: int, width: int) -> np.ndarray:
    """Resize a straight-alpha RGBA frame without dark fringes (premultiplied resampling).

    Parameters
    ----------
    rgba : (h, w, 4) ndarray of uint8
    height, width : int

    Returns
    -------
    (height, width, 4) ndarray of uint8
    """
    h, w = rgba.shape[:2]
    if (h, w) == (height, width):
        return rgba
    interp = cv2.INTER_AREA if height < h or width < w else cv2.INTER_LINEAR
    a = rgba[..., 3]
    # colour x alpha / 255 and alpha x 255 / 255, in one OpenCV pass
    f = cv2.multiply(rgba, cv2.merge([a, a, a, np.full_like(a, 255)]), scale=1.0 / 255.0, dtype=cv2.CV_32F)
    small = cv2.resize(f, (width, height), interpolation=interp)
    a = small[..., 3]
    # un-premultiply: colour x 255 / alpha where there is any alpha, 0 elsewhere
    inv = np.float32(255.0) / np.maximum(a, np.float32(1e-3))
    inv[a <= 1e-3] = 0.0
    out = cv2.multiply(small, cv2.merge([inv, inv, inv, np.ones_like(a)]))
    return cv2.convertScaleAbs(out)  # rounded and saturated to uint8
