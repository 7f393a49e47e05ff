"""From raw per-pixel alpha to the subject's matte: ramps, specks, holes, edges.

The raw alpha of a keyer is noisy: compression specks, a flicker on the
screen, a hole where the subject shares the screen's hue. :func:`subject_mask`
keeps the large connected pieces of the subject and fills its small holes,
leaving out the *garbage* (the fringe where the screen ends, found once per
clip by :func:`static_garbage`). :func:`refine_edges` then sets alpha to 1
inside, 0 away from the subject, and to the local mixing ratio of subject
and background colour on a thin band along the outline: a dark subject's
edge blends into the screen by brightness, which the brightness-free raw
alpha cannot see, while a shadow further away stays background.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

__all__ = ["soft_ramp", "subject_mask", "refine_edges", "static_garbage", "fringe_mask", "edge_radius"]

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


@functools.lru_cache(maxsize=64)
def _disk(radius: int) -> np.ndarray:
    """The elliptic structuring element of `radius` (made once per radius; not to be written to)."""
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    disk.flags.writeable = False
    return disk


#: From this radius on, :func:`close_disk` closes by the disk's rectangles (faster than OpenCV's
#: general kernel there; below it, slower).
RECT_CLOSE_RADIUS = 12


@functools.lru_cache(maxsize=64)
def _disk_rects(radius: int) -> tuple[np.ndarray, ...]:
    """Rectangles whose union is ``_disk(radius)``: one per distinct row width, as tall as the
    rows at least that wide (the disk is convex and symmetric, so each lies inside it)."""
    disk = _disk(radius)
    half = radius
    reach: dict[int, int] = {}  # half-width -> the largest |row offset| of a row at least that wide
    for i, row in enumerate(disk):
        cols = np.flatnonzero(row)
        if cols.size:
            w = half - int(cols[0])
            reach[w] = max(reach.get(w, 0), abs(i - half))
    rects = []
    for w in sorted(reach):
        tall = max(r for ww, r in reach.items() if ww >= w)
        rects.append(cv2.getStructuringElement(cv2.MORPH_RECT, (2 * w + 1, 2 * tall + 1)))
    return tuple(rects)


def close_disk(mask: np.ndarray, radius: int) -> np.ndarray:
    """``cv2.morphologyEx(mask, MORPH_CLOSE, _disk(radius))`` with a zero border, the same array.

    A dilation by a union of rectangles is the maximum of the dilations by
    each, an erosion the minimum of the erosions: exact, and cheaper than
    OpenCV's general kernel for a large disk (each rectangle is separable).

    Parameters
    ----------
    mask : (H, W) ndarray of uint8
    radius : int
        >= 1.

    Returns
    -------
    (H, W) ndarray of uint8
    """
    if radius < RECT_CLOSE_RADIUS:
        return cv2.morphologyEx(
            mask, cv2.MORPH_CLOSE, _disk(radius), borderType=cv2.BORDER_CONSTANT, borderValue=0
        )
    rects = _disk_rects(radius)
    grown = None
    for rect in rects:
        d = cv2.dilate(mask, rect, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        grown = d if grown is None else cv2.max(grown, d, dst=grown)
    closed = None
    for rect in rects:
        e = cv2.erode(grown, rect, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        closed = e if closed is None else cv2.min(closed, e, dst=closed)
    return closed


#: Pieces are labelled on a copy of the mask pooled down to about this many
#: pixels on its longer side (any subject pixel marks its block), which makes
#: labelling several times cheaper at full resolution and the result nearly
#: independent of the resolution.
LABEL_SIDE = 400


def subject_mask(
    alpha: np.ndarray,
    *,
    garbage: np.ndarray | None = None,
    min_area_frac: float,
    max_hole_frac: float,
    frame_shape: tuple[int, int] | None = None,
    enclosed_frac: float = 0.0,
    close_frac: float = 0.0,
    frame: np.ndarray | None = None,
) -> np.ndarray:
    """The subject's large pieces, with their small holes and notches filled.

    Parameters
    ----------
    alpha : (H, W) ndarray of float32
        Raw soft alpha.
    garbage : (H, W) ndarray of bool, keyword-only, optional
        Pixels that are never subject.
    min_area_frac : float, keyword-only
        Pieces (8-connected, alpha >= 0.5) smaller than this fraction of the
        frame are dropped as specks. Pieces are found on a copy pooled to
        about ``LABEL_SIDE`` pixels, so specks within a block of a large
        piece stay with it.
    max_hole_frac : float, keyword-only
        Enclosed holes (4-connected, at full resolution) smaller than this
        fraction of the frame are filled.
    frame_shape : (int, int), keyword-only, optional
        ``(H, W)`` of the whole frame when `alpha` is a window of it: the
        fractions above are of the whole frame's area (default: `alpha`'s
        own shape).
    frame : (H, W, 3) ndarray of uint8, keyword-only, optional
        The frame (or window) `alpha` is of.
    enclosed_frac : float, keyword-only
        Enclosed holes smaller than this fraction of the subject's area are
        filled too when the frame's colour in the hole is close to the
        subject's around it (within ``AMBIGUOUS_RGB``): where a dark suit
        crosses a dark post the matte cannot tell, and the body goes on. A
        gap whose colour differs from the body's (the background seen
        between the legs) stays. Needs `frame`.
    close_frac : float, keyword-only
        What a morphological closing with a disk of this fraction of the
        subject's height adds (notches cut into the outline, gaps across a
        limb) is filled where its colour matches the body's around it, as
        for `enclosed_frac`. Needs `frame`.

    Returns
    -------
    (H, W) ndarray of uint8
        1 on the subject, 0 elsewhere.

    Examples
    --------
    >>> a = np.zeros((40, 40), np.float32); a[10:30, 10:30] = 1; a[2, 2] = 1
    >>> a[20, 20] = 0                              # a one-pixel hole
    >>> m = subject_mask(a, min_area_frac=0.01, max_hole_frac=0.01)
    >>> int(m[2, 2]), int(m[20, 20]), int(m.sum())
    (0, 1, 400)
    """
    h, w = alpha.shape if frame_shape is None else frame_shape[:2]
    core = np.greater_equal(alpha, 0.5).view(np.uint8)  # 0/1, no copy
    if garbage is not None:
        core[garbage] = 0
    kept = _large_pieces(core, min_area_frac, (h, w))
    x, y, bw, bh = cv2.boundingRect(kept)
    if bw == 0:
        return kept
    rows, cols = (y, y + bh - 1), (x, x + bw - 1)
    roi = (slice(y, y + bh), slice(x, x + bw))
    refill = (enclosed_frac > 0 or close_frac > 0) and frame is not None
    labels, areas, outside = _holes(kept[roi])
    max_area = max_hole_frac * h * w
    if labels is not None and max_area >= 1:
        small = areas < max_area
        small[0] = small[outside] = False
        if small.any():
            kept[roi] |= small.view(np.uint8)[labels]
    if refill:
        radius = int(round(close_frac * (rows[-1] + 1 - rows[0])))
        top, left = max(0, rows[0] - radius), max(0, cols[0] - radius)
        bottom, right = min(kept.shape[0], rows[-1] + 1 + radius), min(kept.shape[1], cols[-1] + 1 + radius)
        win = (slice(top, bottom), slice(left, right))
        sub = kept[win]
        if radius >= 1:
            cand = cv2.subtract(close_disk(sub, radius), sub)  # 0/1: closed & (1 - sub)
        else:
            cand = np.zeros_like(sub)
        if enclosed_frac > 0 and labels is not None:
            # the holes of `sub` are those of kept[roi] (all of `sub` outside
            # the roi is background joined to the outside), less the small
            # ones filled above: no second labelling
            limit = enclosed_frac * float(cv2.countNonZero(sub))
            if limit >= 1:
                enclosed = areas < limit
                enclosed[0] = enclosed[outside] = False
                if max_area >= 1:
                    enclosed &= ~small
                if enclosed.any():
                    cand[
                        roi[0].start - top : roi[0].stop - top, roi[1].start - left : roi[1].stop - left
                    ] |= enclosed.view(np.uint8)[labels]
        if garbage is not None:
            cand[garbage[win]] = 0
        kept[win] |= _ambiguous(sub, cand, frame[win])
    return kept


def _holes(kept: np.ndarray):
    """The background pieces of `kept` (4-connected): labels, areas, and the label of the outside.

    ``(None, None, None)`` when `kept` has no background pixel.
    """
    if cv2.countNonZero(kept) == kept.size:
        return None, None, None
    padded = cv2.copyMakeBorder(1 - kept, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(
        padded, connectivity=4, ltype=_label_type(padded, 4)
    )
    return labels[1:-1, 1:-1], stats[:, cv2.CC_STAT_AREA], labels[0, 0]


def _label_type(image: np.ndarray, connectivity: int) -> int:
    """16-bit labels where they cannot overflow: the same pieces, found several
    times faster with their stats than with 32-bit labels.

    An image holds at most one 8-connected piece per 2x2 block, and one
    4-connected piece on every other pixel (a checkerboard); label 0 is one more.
    """
    h, w = image.shape[:2]
    most = -(-h // 2) * -(-w // 2) if connectivity == 8 else -(-(h * w) // 2)
    return cv2.CV_16U if most + 1 <= 0xFFFF else cv2.CV_32S


#: A hole or notch whose mean colour is within this distance (0..255 RGB)
#: of the subject's colour around it is the matte failing, not a gap.
AMBIGUOUS_RGB = 28.0


def _ambiguous(kept: np.ndarray, cand: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """The pieces of `cand` whose mean colour matches the body's around them."""
    if not cv2.countNonZero(cand):
        return np.zeros_like(kept)
    n, labels = cv2.connectedComponents(cand, connectivity=8)
    if n <= 1:
        return np.zeros_like(kept)
    # everything below looks only at the pieces' box grown by the ring's reach
    # (3 px): label 0 lies all round it, and the ring's dilation of labels >= 0
    # sees the same maximum inside it (integer sums: the same in any order)
    x, y, bw, bh = cv2.boundingRect(cand)
    h, w = cand.shape
    box = (slice(max(0, y - 3), min(h, y + bh + 3)), slice(max(0, x - 3), min(w, x + bw + 3)))
    labels_box = labels[box]
    flat = labels_box.reshape(-1)
    pixels = frame[box].reshape(-1, 3)
    # only the pixels of a piece (or of a ring) are summed: label 0's are
    # never used, and leaving them out adds the same values in the same order
    # (identical sums) at a fraction of the cost on a full-resolution window
    at = np.flatnonzero(flat)
    count = np.bincount(flat[at], minlength=n).astype(np.float64)
    f = pixels[at].astype(np.float64)
    mean_in = np.stack([np.bincount(flat[at], f[:, c], minlength=n) for c in range(3)], axis=1)
    # the ring of body pixels around each piece, labelled by the nearest piece
    ring = cv2.dilate(labels_box.astype(np.float32), _disk(3)).astype(np.int32).reshape(-1)
    ring = np.where(kept[box].reshape(-1) > 0, ring, 0)
    at = np.flatnonzero(ring)
    ring_count = np.bincount(ring[at], minlength=n).astype(np.float64)
    f = pixels[at].astype(np.float64)
    mean_ring = np.stack([np.bincount(ring[at], f[:, c], minlength=n) for c in range(3)], axis=1)
    ok = (count > 0) & (ring_count > 0)
    ok[0] = False
    diff = np.full(n, np.inf)
    diff[ok] = np.linalg.norm(mean_in[ok] / count[ok, None] - mean_ring[ok] / ring_count[ok, None], axis=1)
    lut = (diff <= AMBIGUOUS_RGB).astype(np.uint8)
    lut[0] = 0
    out = np.zeros_like(kept)
    out[box] = lut[labels_box]
    return out


def _large_pieces(core: np.ndarray, min_area_frac: float, frame_shape: tuple[int, int]) -> np.ndarray:
    h, w = core.shape
    factor = max(1, int(round(max(frame_shape) / LABEL_SIDE)))
    small = core
    if factor > 1:
        # exact factor x factor blocks (the last ones padded with background),
        # so a window that starts on a block boundary sees the frame's blocks
        ph, pw = -(-h // factor) * factor, -(-w // factor) * factor
        padded = cv2.copyMakeBorder(core, 0, ph - h, 0, pw - w, cv2.BORDER_CONSTANT, value=0)
        small = cv2.resize(padded, (pw // factor, ph // factor), interpolation=cv2.INTER_AREA) > 0
        small = small.astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(small, connectivity=8, ltype=_label_type(small, 8))
    min_area = max(1.0, min_area_frac * -(-frame_shape[0] // factor) * -(-frame_shape[1] // factor))
    big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= min_area) + 1
    if big.size == n - 1:
        if factor == 1:
            return core  # every piece kept: core & core
        keep = small
    elif big.size == 0:
        return np.zeros_like(core)
    elif big.size <= 4:
        keep = (labels == big[0]).astype(np.uint8)
        for label in big[1:]:
            keep |= (labels == label).astype(np.uint8)
    else:
        lut = np.zeros(n, dtype=np.uint8)
        lut[big] = 1
        keep = lut[labels]
    if factor > 1:
        keep = np.repeat(np.repeat(keep, factor, axis=0), factor, axis=1)[:h, :w]
    return keep & core


def _small_holes(kept: np.ndarray, max_area: float) -> np.ndarray:
    """Background pieces (4-connected) enclosed by `kept` and smaller than `max_area`."""
    h, w = kept.shape
    if max_area < 1:
        return np.zeros_like(kept)
    padded = cv2.copyMakeBorder(1 - kept, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(padded, connectivity=4)
    # the piece touching the padding (label of the corner) is the outside
    lut = (stats[:, cv2.CC_STAT_AREA] < max_area).astype(np.uint8)
    lut[0] = 0
    lut[labels[0, 0]] = 0
    return lut[labels[1:-1, 1:-1]]


#: Foreground and background colours closer than this (0..255 units) give
#: no usable mixing ratio; the raw alpha is kept there.
MIN_CONTRAST = 24.0


def refine_edges(
    frame: np.ndarray,
    alpha: np.ndarray,
    mask: np.ndarray,
    *,
    edge_px: int,
    background: np.ndarray | None = None,
    garbage: np.ndarray | None = None,
) -> np.ndarray:
    """Final alpha: 1 inside the subject, 0 away from it, mixing ratios at its edge.

    At the edge (within `edge_px` of the subject's outline) each pixel is
    taken as a mix of the subject's colour ``F`` and the background's ``B``
    there, and alpha is the projection ``(I - B) . (F - B) / |F - B|^2``.
    ``F`` is the mean colour of the nearby subject interior. ``B`` is the
    mean of the nearby definite background (for a screen: the local screen,
    shadowed or not), or, when a background image is given, that image
    scaled per channel by the nearby ratio of frame to background (which
    carries a shadow; 1 with no definite background nearby). Where ``F`` and ``B`` are too alike, or either is
    missing, the raw alpha is kept.

    Parameters
    ----------
    frame : (H, W, 3) ndarray of uint8
    alpha : (H, W) ndarray of float32
        Raw soft alpha.
    mask : (H, W) ndarray of uint8
        The subject (see :func:`subject_mask`).
    edge_px : int, keyword-only
        Width of the edge band on each side of the outline.
    background : (H, W, 3) ndarray, keyword-only, optional
        The background image (difference matte).
    garbage : (H, W) ndarray of bool, keyword-only, optional
        Set to 0 at the end.

    Returns
    -------
    (H, W) ndarray of float32
        A new array in [0, 1].
    """
    h, w = alpha.shape
    out = np.zeros((h, w), dtype=np.float32)
    x, y, bw, bh = cv2.boundingRect(mask if mask.dtype == np.uint8 else mask.astype(np.uint8))
    if bw == 0:
        return out
    radius = edge_px + 2
    pad = edge_px + radius + 1
    y0, y1 = max(y - pad, 0), min(y + bh + pad, h)
    x0, x1 = max(x - pad, 0), min(x + bw + pad, w)
    roi = (slice(y0, y1), slice(x0, x1))
    m, a = mask[roi], alpha[roi]
    if edge_px <= 0:
        out[roi] = np.where(m > 0, a, 0.0)
        return _drop(out, garbage)
    fg = cv2.erode(m, _disk(1))
    near = cv2.dilate(m, _disk(edge_px))
    band = np.flatnonzero(cv2.subtract(near, fg))
    res = fg.astype(np.float32)
    if band.size:
        res.reshape(-1)[band] = _mixing_alpha(
            frame[roi], a, fg, near, band, radius, None if background is None else background[roi]
        )
    out[roi] = res
    return _drop(out, garbage)


def box_sums_at(image: np.ndarray, flat_idx: np.ndarray, radius: int, mask=None) -> np.ndarray:
    """Sums over the ``(2 radius + 1)``-square around each indexed pixel (zero outside the image).

    Parameters
    ----------
    image : (H, W) or (H, W, C) ndarray of uint8 or float32
        uint8 is summed in integers: exact, and several times faster than
        float (the same sums, since float32 holds these integers exactly).
    flat_idx : (N,) ndarray of int
        Flat pixel indices.
    radius : int
    mask : (H, W) ndarray of uint8, optional
        Only pixels where it is nonzero count.

    Returns
    -------
    (N, C) ndarray of float32
    """
    if mask is not None:
        image = cv2.bitwise_and(image, image, mask=mask)
    k = (2 * radius + 1, 2 * radius + 1)
    depth = -1
    if image.dtype == np.uint8:
        depth = cv2.CV_16U if k[0] * k[1] * 255 < 1 << 16 else cv2.CV_32S
    summed = cv2.boxFilter(image, depth, k, normalize=False, borderType=cv2.BORDER_CONSTANT)
    return summed.reshape(-1, summed.shape[2] if summed.ndim == 3 else 1)[flat_idx].astype(np.float32)


def _mixing_alpha(frame, alpha, fg, near, band, radius, background) -> np.ndarray:
    """Alpha of the `band` pixels (flat indices) from the local subject and background colours."""
    frame = np.ascontiguousarray(frame)

    def local_sum(x, mask=None):
        return box_sums_at(x, band, radius, mask)

    bg = cv2.bitwise_and(cv2.compare(alpha, 0.02, cv2.CMP_LE), cv2.compare(near, 0, cv2.CMP_EQ))
    f_w = local_sum(cv2.min(fg, 1))  # uint8: fg > 0 as 0/1
    fg_col = local_sum(frame, fg) / np.maximum(f_w, 1.0)
    colour = frame.reshape(-1, 3)[band].astype(np.float32)
    if background is None:
        b_w = local_sum(cv2.min(bg, 1))
        bg_col = local_sum(frame, bg) / np.maximum(b_w, 1.0)
        usable = (f_w[:, 0] > 0) & (b_w[:, 0] > 0)
    else:
        plate = np.ascontiguousarray(background)
        num, den = local_sum(frame, bg), local_sum(plate, bg)
        gain = np.where(den > 1.0, num / np.maximum(den, 1.0), 1.0)
        bg_col = plate.reshape(-1, 3)[band].astype(np.float32) * np.clip(gain, 0.0, 1.5)
        usable = f_w[:, 0] > 0
    d = fg_col - bg_col
    dd = np.einsum("nc,nc->n", d, d)
    mixed = np.einsum("nc,nc->n", colour - bg_col, d) / np.maximum(dd, 1.0)
    usable &= dd >= MIN_CONTRAST**2
    return np.where(usable, np.clip(mixed, 0.0, 1.0), alpha.reshape(-1)[band]).astype(np.float32)


def _drop(alpha: np.ndarray, garbage: np.ndarray | None) -> np.ndarray:
    if garbage is not None:
        alpha[garbage] = 0.0
    return alpha
