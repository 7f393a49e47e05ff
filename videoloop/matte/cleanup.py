"""From raw per-pixel alpha to the subject's matte: ramps, specks, holes, fringe.

The raw alpha of a keyer is noisy: compression specks, a flicker on the
screen, a hole where the subject shares the screen's hue. :func:`clean_alpha`
keeps the large connected pieces of the subject, fills its small holes,
drops the *garbage* (the fringe where the screen ends, found once per clip by
:func:`static_garbage`), and lets brightness mixing shape the soft edge only
in a thin band around what was kept, so that a dark subject's edges are soft
while a shadow further away stays background.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["soft_ramp", "clean_alpha", "static_garbage", "fringe_mask", "edge_radius"]

#: A pixel not background in at least this fraction of the samples is static.
STATIC_FRAC = 0.9
#: Fewer samples than this give no evidence of what is static: no garbage.
MIN_STATIC_SAMPLES = 5


def soft_ramp(distance: np.ndarray, inner: float, outer: float) -> np.ndarray:
    """Alpha 0 at or below `inner`, 1 at or above `outer`, linear between.

    Parameters
    ----------
    distance : ndarray of float32
    inner, outer : float
        ``outer > inner``.

    Returns
    -------
    ndarray of float32, same shape

    Examples
    --------
    >>> soft_ramp(np.array([0.1, 0.5, 0.625, 0.9], np.float32), 0.25, 0.75)
    array([0.  , 0.5 , 0.75, 1.  ], dtype=float32)
    """
    scale = np.float32(1.0 / (outer - inner))
    a = (distance - np.float32(inner)) * scale
    np.clip(a, 0.0, 1.0, out=a)
    return a.astype(np.float32, copy=False)


def edge_radius(shape: tuple[int, int], edge_frac: float) -> int:
    """Soft-edge band width in pixels for a frame of `shape` ``(H, W)``."""
    return int(round(edge_frac * min(shape[:2])))


def fringe_mask(shape: tuple[int, int], margin_frac: float) -> np.ndarray:
    """Boolean ``(H, W)`` mask of the frame's fringe of `margin_frac`.

    The band is ``margin_frac * H`` rows tall at the top and bottom and
    ``margin_frac * W`` columns wide at the left and right (at least one
    pixel when `margin_frac` > 0).
    """
    h, w = shape[:2]
    mask = np.zeros((h, w), dtype=bool)
    if margin_frac <= 0:
        return mask
    my = max(1, int(round(margin_frac * h)))
    mx = max(1, int(round(margin_frac * w)))
    mask[:my] = mask[h - my :] = True
    mask[:, :mx] = mask[:, w - mx :] = True
    return mask


def static_garbage(raw_alpha: np.ndarray, *, margin_frac: float, grow_px: int = 2) -> np.ndarray:
    """Where the screen ends: static non-background reaching the fringe.

    Parameters
    ----------
    raw_alpha : (K, H, W) ndarray of float32
        Uncleaned alpha of the K samples.
    margin_frac : float, keyword-only
        Fringe width (see :func:`fringe_mask`).
    grow_px : int, keyword-only
        Dilate the result by this many pixels to cover its blurred edge.

    Returns
    -------
    (H, W) ndarray of bool
        Pixels that are subject-like in at least ``STATIC_FRAC`` of the
        samples and connected, through such pixels, to the fringe. Empty
        with fewer than ``MIN_STATIC_SAMPLES`` samples or ``margin_frac=0``.
        A subject passing through the fringe is subject-like there only in a
        few samples, so it is never garbage.
    """
    k, h, w = raw_alpha.shape
    if k < MIN_STATIC_SAMPLES or margin_frac <= 0:
        return np.zeros((h, w), dtype=bool)
    static = ((raw_alpha >= 0.5).mean(axis=0) >= STATIC_FRAC).astype(np.uint8)
    n, labels = cv2.connectedComponents(static, connectivity=8)
    if n <= 1:
        return np.zeros((h, w), dtype=bool)
    touching = np.unique(labels[fringe_mask((h, w), margin_frac) & (static > 0)])
    touching = touching[touching > 0]
    lut = np.zeros(n, dtype=np.uint8)
    lut[touching] = 1
    garbage = lut[labels]
    if grow_px > 0 and garbage.any():
        garbage = cv2.dilate(garbage, np.ones((2 * grow_px + 1,) * 2, np.uint8))
    return garbage.astype(bool)


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def clean_alpha(
    alpha: np.ndarray,
    *,
    mix_alpha: np.ndarray | None = None,
    garbage: np.ndarray | None = None,
    min_area_frac: float,
    max_hole_frac: float,
    edge_px: int,
) -> np.ndarray:
    """Keep the subject's large pieces, fill small holes, soften the edge.

    Parameters
    ----------
    alpha : (H, W) ndarray of float32
        Raw soft alpha that treats shadows as background.
    mix_alpha : (H, W) ndarray of float32, keyword-only, optional
        Alpha that follows brightness mixing (right at soft edges, wrong on
        shadows); used only within `edge_px` of the kept subject.
    garbage : (H, W) ndarray of bool, keyword-only, optional
        Pixels that are never subject.
    min_area_frac : float, keyword-only
        Pieces (8-connected, alpha >= 0.5) smaller than this fraction of the
        frame are dropped.
    max_hole_frac : float, keyword-only
        Enclosed holes smaller than this fraction of the frame are filled.
    edge_px : int, keyword-only
        Width of the soft-edge band kept around the subject.

    Returns
    -------
    (H, W) ndarray of float32
        A new array in [0, 1]; 0 away from the kept pieces.

    Examples
    --------
    >>> a = np.zeros((40, 40), np.float32); a[10:30, 10:30] = 1; a[2, 2] = 1
    >>> a[20, 20] = 0                              # a one-pixel hole
    >>> out = clean_alpha(a, min_area_frac=0.01, max_hole_frac=0.01, edge_px=1)
    >>> float(out[2, 2]), float(out[20, 20]), float(out.sum())
    (0.0, 1.0, 400.0)
    """
    h, w = alpha.shape
    core = (alpha >= 0.5).astype(np.uint8)
    if garbage is not None:
        core[garbage] = 0
    n, labels, stats, _ = cv2.connectedComponentsWithStats(core, connectivity=8)
    lut = np.zeros(n, dtype=np.uint8)
    lut[1:] = stats[1:, cv2.CC_STAT_AREA] >= max(1.0, min_area_frac * h * w)
    kept = lut[labels]
    if not kept.any():
        return np.zeros((h, w), dtype=np.float32)
    holes = _small_holes(kept, max_hole_frac * h * w)
    region = kept | holes
    if edge_px > 0:
        region = cv2.dilate(region, _disk(edge_px))
    out = alpha if mix_alpha is None else np.maximum(alpha, mix_alpha)
    out = out * region.astype(np.float32)
    out[holes > 0] = 1.0
    if garbage is not None:
        out[garbage] = 0.0
    return out.astype(np.float32, copy=False)


def _small_holes(kept: np.ndarray, max_area: float) -> np.ndarray:
    """Background pieces (4-connected) enclosed by `kept` and smaller than `max_area`."""
    h, w = kept.shape
    if max_area < 1:
        return np.zeros_like(kept)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(1 - kept, connectivity=4)
    x, y = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    bw, bh = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
    inside = (x > 0) & (y > 0) & (x + bw < w) & (y + bh < h)
    small = stats[:, cv2.CC_STAT_AREA] < max_area
    lut = (inside & small).astype(np.uint8)
    lut[0] = 0
    return lut[labels]
