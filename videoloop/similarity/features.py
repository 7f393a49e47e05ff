"""Per-frame feature vectors: each aligned, matted crop as a small float32 vector.

The crop is composited on a neutral grey so that the background never
counts, downscaled so its longer side is ``size`` pixels, and kept in colour:
near and far limbs differ in shading, which is what tells a full walk cycle
from half of one.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import cv2
import numpy as np

__all__ = [
    "FeatureConfig",
    "feature_scale",
    "thumbnail",
    "assemble_features",
    "features_from_thumbnails",
    "NEUTRAL_GREY",
]

NEUTRAL_GREY = 128


@dataclasses.dataclass(frozen=True)
class FeatureConfig:
    """How crops become vectors.

    Attributes
    ----------
    size : int
        Longer side of the feature image in pixels (64-96 is typical).
    colour : bool
        Keep RGB (True) or use luminance only.
    """

    size: int = 80
    colour: bool = True

    #: Allowed ``size`` (the CLI's ``--feature-size`` takes its bounds from here).
    SIZE_RANGE: ClassVar[tuple[int, int]] = (8, 512)

    def __post_init__(self):
        lo, hi = self.SIZE_RANGE
        if not lo <= self.size <= hi:
            raise ValueError(f"size must be in {lo}..{hi}, got {self.size!r}")


def feature_scale(crop_width: int, crop_height: int, *, size: int) -> float:
    """The factor that brings a crop's longer side to ``size``."""
    return size / float(max(crop_width, crop_height))


def thumbnail(
    frame: np.ndarray, alpha: np.ndarray, box, *, scale: float, premultiplied: bool = False
) -> np.ndarray:
    """The box region of a frame as a small premultiplied RGBA float32 patch.

    Parameters
    ----------
    frame : (H, W, 3) ndarray of uint8
        Or float32 colours already premultiplied by `alpha`, with
        ``premultiplied=True``.
    alpha : (H, W) ndarray of float32
    box : Box
        In the frame's coordinates.
    scale : float
        Resize factor (the feature scale in these coordinates).
    premultiplied : bool, keyword-only
        Whether `frame` is premultiplied colour.

    Returns
    -------
    (h, w, 4) ndarray of float32
        Colour premultiplied by alpha (values 0..255) and alpha (0..1).
    """
    rgb = frame[box.top : box.bottom, box.left : box.right].astype(np.float32, copy=False)
    a = alpha[box.top : box.bottom, box.left : box.right].astype(np.float32, copy=False)
    patch = np.dstack([rgb if premultiplied else rgb * a[..., None], a])
    w = max(1, int(round(box.width * scale)))
    h = max(1, int(round(box.height * scale)))
    return cv2.resize(patch, (w, h), interpolation=cv2.INTER_AREA)


def assemble_features(
    thumbs,
    placements,
    *,
    canvas_size: tuple[int, int],
    config: FeatureConfig,
    n: int | None = None,
    dtype=np.float32,
) -> np.ndarray:
    """Place each thumbnail on one aligned canvas and flatten.

    Parameters
    ----------
    thumbs : iterable of ((h, w, 4) ndarray or None)
        From :func:`thumbnail`; None for frames with no subject. May be a
        generator, so the caller can free each thumbnail once it is used.
    placements : sequence of (int, int)
        ``(top, left)`` of each thumbnail on the canvas.
    canvas_size : (int, int)
        ``(width, height)`` of the canvas, at feature scale.
    n : int, optional
        Number of thumbnails (default ``len(placements)``).
    dtype : {np.float32, np.float16}
        Storage of the result (float16 halves the memory of long clips).

    Returns
    -------
    (N, d) ndarray of ``dtype``
        Zero rows for missing thumbnails.
    """
    cw, ch = canvas_size
    channels = 3 if config.colour else 1
    n = len(placements) if n is None else n
    out = np.zeros((n, ch * cw * channels), dtype)
    canvas = np.empty((ch, cw, 4), np.float32)
    for k, (t, (top, left)) in enumerate(zip(thumbs, placements)):
        if t is None:
            continue
        canvas[...] = 0.0
        th, tw = t.shape[:2]
        y0, x0 = max(top, 0), max(left, 0)
        y1, x1 = min(top + th, ch), min(left + tw, cw)
        if y1 > y0 and x1 > x0:
            canvas[y0:y1, x0:x1] = t[y0 - top : y1 - top, x0 - left : x1 - left]
        rgb = canvas[..., :3] + NEUTRAL_GREY * (1.0 - canvas[..., 3:4])
        if not config.colour:
            rgb = rgb @ np.array([0.299, 0.587, 0.114], np.float32)
        out[k] = rgb.reshape(-1) / 255.0
    return out


#: Features larger than this are stored as float16 (distances are still computed in float32).
FLOAT16_ABOVE_BYTES = 256 * 1024 * 1024


def features_from_thumbnails(
    thumbs: list, placements, *, canvas_size: tuple[int, int], config: FeatureConfig
) -> np.ndarray:
    """The analysis pass's uint8 premultiplied thumbnails, placed on one canvas and flattened.

    Parameters
    ----------
    thumbs : list of ((h, w, 4) ndarray of uint8 or None)
        Colour premultiplied by alpha, alpha in 0..255; None: no subject.
        Emptied as it goes, so thumbnails and features never both sit in
        memory in full.
    placements : sequence of (int, int)
        ``(top, left)`` of each thumbnail on the canvas (feature scale).
    canvas_size : (int, int)
        ``(width, height)`` at feature scale.

    Returns
    -------
    (N, d) ndarray of float32, or of float16 above ``FLOAT16_ABOVE_BYTES``
    """
    to_unit = np.array([1, 1, 1, 1 / 255.0], np.float32)

    def patches():
        for k in range(len(thumbs)):
            t, thumbs[k] = thumbs[k], None
            yield None if t is None else t.astype(np.float32) * to_unit

    d = canvas_size[0] * canvas_size[1] * (3 if config.colour else 1)
    dtype = np.float16 if len(thumbs) * d * 4 > FLOAT16_ABOVE_BYTES else np.float32
    return assemble_features(
        patches(), placements, canvas_size=canvas_size, config=config, n=len(thumbs), dtype=dtype
    )
