"""Backgrounds behind a matted subject: transparent, a flat colour, or an image.

A *background* is one of

- ``'transparent'``: keep the alpha channel;
- a colour: ``'#rrggbb'`` (or ``'#rgb'``) or an ``(r, g, b)`` tuple of ints in 0..255;
- an image: an ``(H, W, 3)`` uint8 RGB array, or the path of an image file,
  scaled to cover the frame and cropped at the centre.

:func:`resolve_background` turns any of these into one of the three
normalised forms (``'transparent'``, an ``(r, g, b)`` tuple, an array);
:func:`compose_background` lays an RGBA frame over it.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..errors import InputUnreadable
from ..source import check_image_size

__all__ = ["Background", "resolve_background", "compose_background", "fill_image"]

Background = str | tuple | np.ndarray | Path


def _parse_hex(spec: str) -> tuple[int, int, int]:
    text = spec.strip().lstrip("#")
    if len(text) == 3:
        text = "".join(c * 2 for c in text)
    if len(text) != 6:
        raise ValueError(f"background: expected '#rrggbb', got {spec!r}")
    try:
        return (int(text[0:2], 16), int(text[2:4], 16), int(text[4:6], 16))
    except ValueError:
        raise ValueError(f"background: expected '#rrggbb', got {spec!r}") from None


def _load_image(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    check_image_size(path)
    try:
        with Image.open(path) as im:
            if im.mode in ("RGBA", "LA", "P", "PA"):
                rgba = np.asarray(im.convert("RGBA"), dtype=np.float32)
                rgb = rgba[..., :3] * (rgba[..., 3:] / 255.0)  # over black
                return np.clip(rgb + 0.5, 0, 255).astype(np.uint8)
            return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
    except FileNotFoundError:
        raise InputUnreadable(path, "background image not found") from None
    except (UnidentifiedImageError, OSError) as err:
        raise InputUnreadable(path, f"not a readable image ({err})") from err


def resolve_background(background: Background):
    """Normalise a background to ``'transparent'``, an ``(r, g, b)`` tuple or an image.

    Parameters
    ----------
    background : {'transparent'} or str or (r, g, b) or (H, W, 3) ndarray of uint8 or Path
        ``'#rrggbb'``/``'#rgb'`` strings are colours; any other string or a
        :class:`~pathlib.Path` is an image file to load.

    Returns
    -------
    'transparent' or tuple of 3 int or (H, W, 3) ndarray of uint8

    Raises
    ------
    ValueError
        For a malformed colour or array.
    InputUnreadable
        When an image file cannot be read.

    Examples
    --------
    >>> resolve_background('#ff8000')
    (255, 128, 0)
    >>> resolve_background('transparent')
    'transparent'
    """
    if isinstance(background, np.ndarray):
        if background.ndim == 3 and background.shape[2] == 4:
            background = background[..., :3]
        if background.ndim != 3 or background.shape[2] != 3 or background.dtype != np.uint8:
            raise ValueError(
                f"background: expected an (H, W, 3) uint8 image, got shape "
                f"{background.shape!r} dtype {background.dtype}"
            )
        if background.shape[0] == 0 or background.shape[1] == 0:
            raise ValueError(f"background: empty image of shape {background.shape!r}")
        return background
    if isinstance(background, Path):
        return _load_image(background)
    if isinstance(background, str):
        if background.strip().lower() == "transparent":
            return "transparent"
        if background.strip().startswith("#"):
            return _parse_hex(background)
        return _load_image(Path(background))
    if isinstance(background, (tuple, list)) and len(background) == 3:
        values = tuple(int(v) for v in background)
        if any(v < 0 or v > 255 for v in values) or any(v != c for v, c in zip(values, background)):
            raise ValueError(f"background: colour components must be ints in 0..255, got {background!r}")
        return values
    raise ValueError(
        f"background: expected 'transparent', '#rrggbb', (r, g, b), an image array or path, "
        f"got {background!r}"
    )


def fill_image(image: np.ndarray, height: int, width: int) -> np.ndarray:
    """Scale ``image`` to cover ``height`` x ``width`` and crop it at the centre.

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
    height, width : int

    Returns
    -------
    (height, width, 3) ndarray of uint8

    Examples
    --------
    >>> fill_image(np.zeros((10, 40, 3), np.uint8), 20, 20).shape
    (20, 20, 3)
    """
    if height <= 0 or width <= 0:
        raise ValueError(f"height/width: must be positive, got {height!r}x{width!r}")
    h, w = image.shape[:2]
    if (h, w) == (height, width):
        return image
    scale = max(height / h, width / w)
    new_h, new_w = max(height, round(h * scale)), max(width, round(w * scale))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    resized = cv2.resize(image, (new_w, new_h), interpolation=interp)
    top, left = (new_h - height) // 2, (new_w - width) // 2
    return np.ascontiguousarray(resized[top : top + height, left : left + width])


def compose_background(rgba: np.ndarray, background: Background) -> np.ndarray:
    """Lay an RGBA frame (straight alpha) over a background.

    Parameters
    ----------
    rgba : (h, w, 4) ndarray of uint8
    background : {'transparent'} or '#rrggbb' or (r, g, b) or (H, W, 3) ndarray of uint8 or path
        An image is scaled to cover the frame and cropped at the centre.

    Returns
    -------
    (h, w, 3) ndarray of uint8
        The composite; for ``'transparent'`` the input ``rgba`` itself,
        ``(h, w, 4)``, unchanged.

    Examples
    --------
    >>> px = np.array([[[255, 0, 0, 128]]], np.uint8)
    >>> compose_background(px, '#0000ff').tolist()
    [[[128, 0, 127]]]
    """
    if rgba.ndim != 3 or rgba.shape[2] != 4 or rgba.dtype != np.uint8:
        raise ValueError(f"rgba: expected (h, w, 4) uint8, got shape {rgba.shape!r} dtype {rgba.dtype}")
    bg = resolve_background(background)
    if isinstance(bg, str):
        return rgba
    h, w = rgba.shape[:2]
    alpha = rgba[..., 3:].astype(np.float32) * (1.0 / 255.0)
    if isinstance(bg, tuple):
        under = np.asarray(bg, np.float32).reshape(1, 1, 3)
    else:
        under = fill_image(bg, h, w).astype(np.float32)
    out = rgba[..., :3].astype(np.float32) * alpha + under * (1.0 - alpha)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)
