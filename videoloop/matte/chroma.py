"""Chroma keying: the key colour from the frame borders, and unspilling.

The key is estimated from the top, left and right border bands of the
samples (the bottom is often floor), and from a second ring of such bands
set ``INSET_FRAC`` into the frame, past a strip where the screen may end.
Border pixels are pooled over time; the saturated ones vote for a hue, and
the key is the per-channel median of the pixels near the winning hue. A
subject crossing a border is outvoted, since it covers a border only in a
few samples and rarely has the screen's hue.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from .cleanup import box_sums_at
from .colour import EPS, SQRT3, KeyAxes, chroma, hue_deg, hue_name

__all__ = [
    "KeyEstimate",
    "border_pixels",
    "INSET_FRAC",
    "estimate_key",
    "NOMINAL_KEYS",
    "unspill",
    "unmix_edges",
    "spill_to_remove",
]

#: Key used for ``key='green'`` / ``'blue'`` when the borders hold no such hue.
NOMINAL_KEYS = {"green": (0, 255, 0), "blue": (0, 0, 255)}
_NAMED_HUES = {"green": 120.0, "blue": 240.0}

BORDER_FRAC = 0.03  # width of the border bands, fraction of the shorter side
INSET_FRAC = 0.08  # the inner ring of bands, for a screen that ends near the edge
MIN_SATURATION = 0.2  # chroma length a border pixel needs to vote for a hue
HUE_WINDOW_DEG = 15.0  # pixels this close to the winning hue make the key
NAMED_WINDOW_DEG = 45.0  # 'green' / 'blue': search this close to 120 / 240 degrees
MIN_SUPPORT = 0.1  # fewer border pixels than this near the winning hue: no screen
MAX_BORDER_PIXELS = 200_000


@dataclasses.dataclass(frozen=True)
class KeyEstimate:
    """A key colour found on the frame borders.

    Attributes
    ----------
    rgb : (int, int, int)
        The key colour.
    hue_deg : float
        Its hue, degrees (green 120, blue 240).
    saturation : float
        Its brightness-free chroma length (about the HSV saturation).
    support : float
        Fraction of the border pixels near the key's hue that made it.
    found : bool
        False when no border pixel had the requested hue and a nominal key
        was used instead.
    """

    rgb: tuple[int, int, int]
    hue_deg: float
    saturation: float
    support: float
    found: bool = True

    @property
    def hex(self) -> str:
        """The key as ``'#rrggbb'``."""
        return "#" + "".join(f"{v:02x}" for v in self.rgb)

    @property
    def hue_name(self) -> str:
        """'green', 'blue', ... (the nearest of six hue names)."""
        return hue_name(self.hue_deg)


def border_pixels(
    samples: np.ndarray, *, band_frac: float = BORDER_FRAC, inset_frac: float = 0.0
) -> np.ndarray:
    """The pixels of the top, left and right border bands of every sample.

    Parameters
    ----------
    samples : (K, H, W, 3) ndarray of uint8
    band_frac : float, keyword-only
        Band width as a fraction of the shorter side (at least 2 pixels).
    inset_frac : float, keyword-only
        Move the bands this fraction of the height (top) and width (sides)
        into the frame, past a strip where the screen may end.

    Returns
    -------
    (N, 3) ndarray of uint8
        Evenly thinned to at most ``MAX_BORDER_PIXELS`` pixels.
    """
    _, h, w, _ = samples.shape
    band = max(2, int(round(band_frac * min(h, w))))
    y0 = int(round(inset_frac * h))
    x0 = int(round(inset_frac * w))
    x1 = w - x0
    parts = [
        samples[:, y0 : y0 + band, x0:x1].reshape(-1, 3),
        samples[:, y0 + band :, x0 : x0 + band].reshape(-1, 3),
        samples[:, y0 + band :, x1 - band : x1].reshape(-1, 3),
    ]
    pixels = np.concatenate(parts)
    step = max(1, -(-len(pixels) // MAX_BORDER_PIXELS))
    return pixels[::step]


def _circular_mode(hues: np.ndarray) -> float:
    bins = np.bincount((hues // 5.0).astype(np.int64) % 72, minlength=72).astype(np.float64)
    smooth = sum(np.roll(bins, k) for k in (-2, -1, 0, 1, 2))
    peak = int(np.argmax(smooth))
    near = hues[np.abs((hues - (peak * 5.0 + 2.5) + 180.0) % 360.0 - 180.0) <= 12.5]
    ang = np.radians(near)
    return float(np.degrees(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) % 360.0)


def estimate_key(pixels: np.ndarray, *, hue=None) -> KeyEstimate:
    """Estimate the screen's key colour from border pixels.

    Parameters
    ----------
    pixels : (N, 3) ndarray of uint8
        Border pixels pooled over time (see :func:`border_pixels`).
    hue : {None, 'green', 'blue'}, keyword-only
        Restrict the search to hues within 45 degrees of green or blue.

    Returns
    -------
    KeyEstimate
        With ``found=False`` when fewer than ``MIN_SUPPORT`` of the pixels
        are saturated and near one hue (no screen): the nominal pure green /
        blue when `hue` is given, else their median with saturation 0.

    Examples
    --------
    >>> px = np.tile(np.array([[30, 180, 50]], np.uint8), (500, 1))
    >>> px[:100] = (200, 40, 40)       # a red subject crossing the border
    >>> estimate_key(px).hex, estimate_key(px).hue_name
    ('#1eb432', 'green')
    """
    pixels = np.asarray(pixels).reshape(-1, 3)
    c = chroma(pixels)
    sat = np.hypot(c[:, 0], c[:, 1])
    hues = hue_deg(c)
    voters = sat >= MIN_SATURATION
    if hue is not None:
        centre = _NAMED_HUES[hue]
        voters &= np.abs((hues - centre + 180.0) % 360.0 - 180.0) <= NAMED_WINDOW_DEG
    mode = _circular_mode(hues[voters]) if voters.any() else 0.0
    near = voters & (np.abs((hues - mode + 180.0) % 360.0 - 180.0) <= HUE_WINDOW_DEG)
    if near.sum() < MIN_SUPPORT * len(pixels):
        voters[:] = False
    if not voters.any():
        if hue is not None:
            rgb = NOMINAL_KEYS[hue]
            axes = KeyAxes(rgb)
            return KeyEstimate(rgb, axes.hue, axes.chroma_len, 0.0, found=False)
        med = tuple(int(v) for v in np.median(pixels, axis=0))
        return KeyEstimate(med, 0.0, 0.0, 0.0, found=False)
    rgb = tuple(int(round(v)) for v in np.median(pixels[near], axis=0))
    c_key = chroma(rgb)
    return KeyEstimate(
        rgb=rgb,
        hue_deg=float(hue_deg(c_key)),
        saturation=float(np.hypot(*c_key)),
        support=float(near.sum() / len(pixels)),
    )


MIN_UNMIX_ALPHA = 0.2
UNSPILL_PAD = 4
UNMIX_RADIUS = 4
#: Width of the edge band where spill is removed down to the mean of the other
#: two channels, as a fraction of the subject's height (at least 3 pixels).
EDGE_SPILL_FRAC = 0.025
#: Hue of skin (degrees): the side of the key where the edge band's stronger limit applies.
SKIN_HUE_DEG = 25.0
#: Normalised chroma across the key, toward skin, at which that limit is fully applied.
WARM_CHROMA = 0.15


def unspill(frame: np.ndarray, alpha: np.ndarray, axes: KeyAxes) -> np.ndarray:
    """The subject's own colours: the screen taken out of edges, spill removed.

    A partly transparent edge pixel is a mix ``I = a F + (1 - a) B`` of
    the subject's colour ``F`` and the screen's ``B``. ``B`` is the mean of
    the fully transparent pixels nearby (the key where there are none) and
    ``F = (I - (1 - a) B) / a``; where ``a`` is small that estimate is noise,
    so it is blended toward the mean colour of the nearby opaque subject.
    Then spill (screen light on the subject) is subtracted along the key's
    colour, for a green key lowering ``G`` to ``max(R, B)``. Near the
    silhouette's edge (a band ``EDGE_SPILL_FRAC`` of the subject's height:
    fingers, hair, the rim of a face, where screen light wraps round) and on
    the warm side of the key (skin, hair, wood: for a green key where
    ``R > B``), ``G`` is lowered further, toward ``(R + B) / 2``: lit skin
    such as ``(136, 128, 78)`` has no ``G`` above ``max(R, B)`` yet is olive,
    and comes out ``(136, 107, 78)``. The interior keeps the gentler limit,
    which leaves yellow and cyan clothes their colour; a yellow garment's
    outline turns a little orange.

    Only the box around ``alpha > 0``, grown by ``UNSPILL_PAD`` pixels, is
    processed; pixels further out are fully transparent and keep the
    frame's colours.

    Parameters
    ----------
    frame : (H, W, 3) ndarray of uint8
    alpha : (H, W) ndarray of float32
        The frame's matte, in [0, 1].
    axes : KeyAxes
        The key.

    Returns
    -------
    (H, W, 3) ndarray of uint8
        New colours (the input is not modified).
    """
    out = frame.copy()
    found = unmix_edges(frame, alpha, axes.rgb)
    if found is None:
        return out
    roi, f, a_roi = found
    f -= spill_to_remove(f, a_roi, axes)[..., None] * axes.spill_dir.astype(np.float32)
    np.clip(f, 0.0, 255.0, out=f)
    out[roi] = (f + 0.5).astype(np.uint8)
    return out


def unmix_edges(frame: np.ndarray, alpha: np.ndarray, screen_rgb):
    """The partly transparent pixels' own colours, the background taken out (see :func:`unspill`).

    ``F = (I - (1 - a) B)`` over ``max(a, MIN_UNMIX_ALPHA)``, with ``B`` the
    mean of the fully transparent pixels within ``UNMIX_RADIUS`` (`screen_rgb`
    where there are none), blended toward the mean of the nearby opaque ones
    where ``a`` is small. Works on the box around ``alpha > 0`` grown by
    ``UNSPILL_PAD + UNMIX_RADIUS`` pixels.

    Parameters
    ----------
    frame : (H, W, 3) ndarray of uint8
    alpha : (H, W) ndarray of float32
    screen_rgb : (3,) array-like
        The background's colour where no transparent pixel is near.

    Returns
    -------
    (roi, colours, alpha_roi) or None
        ``roi`` a pair of slices of the frame; ``colours`` ``(h, w, 3)`` float32
        (unclipped; opaque and transparent pixels keep the frame's values);
        ``alpha_roi`` the alpha there. None when alpha is 0 everywhere.
    """
    x, y, bw, bh = cv2.boundingRect(np.greater(alpha, 0).view(np.uint8))  # the box of alpha > 0
    if bw == 0:
        return None
    h, w = alpha.shape
    pad = UNSPILL_PAD + UNMIX_RADIUS
    roi = (
        slice(max(y - pad, 0), min(y + bh + pad, h)),
        slice(max(x - pad, 0), min(x + bw + pad, w)),
    )
    f = frame[roi].astype(np.float32)
    a_roi = alpha[roi]
    edge = np.flatnonzero((a_roi > 0.0) & (a_roi < 1.0))
    if edge.size:
        flat = f.reshape(-1, 3)
        a = a_roi.reshape(-1)[edge][:, None]
        colour = flat[edge]
        pixels = np.ascontiguousarray(frame[roi])  # uint8: the sums are exact integers, and fast
        screen = _local_mean(pixels, a_roi <= 0.0, edge, default=screen_rgb)
        inside = _local_mean(pixels, a_roi >= 1.0, edge, default=None)
        unmixed = (colour - (1.0 - a) * screen) / np.maximum(a, MIN_UNMIX_ALPHA)
        if inside is not None:
            trust = np.clip((a - MIN_UNMIX_ALPHA) / (0.5 - MIN_UNMIX_ALPHA), 0.0, 1.0)
            known = ~np.isnan(inside[:, 0])
            blend = trust * unmixed + (1.0 - trust) * np.where(known[:, None], inside, unmixed)
            unmixed = np.where(known[:, None], blend, unmixed)
        flat[edge] = np.clip(unmixed, 0.0, 255.0)
    return roi, f, a_roi


def spill_to_remove(f: np.ndarray, alpha: np.ndarray, axes: KeyAxes) -> np.ndarray:
    """Spill to remove from each pixel, along ``axes.spill_dir``: see :func:`unspill`.

    The gentle limit is ``max(0, s - |t| / sqrt(3))`` (``G - max(R, B)``);
    the edge band's is ``max(0, s)`` (``G - (R + B) / 2``), weighted by the
    distance from the transparent side and by how warm the colour is, so
    the result is continuous in colour and in position.

    Parameters
    ----------
    f : (H, W, 3) ndarray of float32
        Colours (straight or premultiplied: the limits scale with them).
    alpha : (H, W) ndarray of float32
    axes : KeyAxes

    Returns
    -------
    (H, W) ndarray of float32
        >= 0, in 0..255 units.
    """
    s_raw, t_raw = axes.st_raw(f)
    gentle = np.maximum(s_raw - np.abs(t_raw) * np.float32(1.0 / SQRT3), 0.0)
    solid = np.greater(alpha, 0.5).view(np.uint8)  # 0/1
    _, _, bw, bh = cv2.boundingRect(solid)
    if bw == 0:
        return gentle
    band = max(3.0, EDGE_SPILL_FRAC * float(bh))
    if bw * bh == solid.size and cv2.countNonZero(solid) == solid.size:
        return gentle  # no transparent pixel in view: no edge band
    dist = cv2.distanceTransform(solid, cv2.DIST_L2, 3)
    near_edge = np.clip(4.0 - dist * np.float32(4.0 / band), 0.0, 1.0)  # 1 to 3/4 of the band, 0 at its end
    # t points +90 degrees from the key's hue: its sign toward skin says which side is warm
    toward_skin = np.float32(1.0 if math.sin(math.radians(SKIN_HUE_DEG - axes.hue)) >= 0 else -1.0)
    # beyond the band near_edge is 0 and the warm term adds nothing (a finite value times 0):
    # it is computed on the band's pixels alone, with the same operations
    at = np.flatnonzero(near_edge)
    out = gentle.reshape(-1)
    if at.size:
        col = f.reshape(-1, 3)[at]
        brightness = np.maximum(np.maximum(col[:, 0], col[:, 1]), col[:, 2])  # the values of max(axis=1)
        brightness += np.float32(EPS)
        warm = np.clip(toward_skin * t_raw.reshape(-1)[at] / (brightness * np.float32(WARM_CHROMA)), 0.0, 1.0)
        strong = np.maximum(s_raw.reshape(-1)[at], 0.0)
        g = out[at]
        out[at] = g + near_edge.reshape(-1)[at] * warm * (strong - g)
    return gentle


def _local_mean(img, where, flat_idx, *, default):
    """Mean colour of the `where` pixels within ``UNMIX_RADIUS`` of each indexed pixel.

    Rows with no such pixel get `default` (NaN rows when `default` is None).
    """
    mask = where.astype(np.uint8)
    total = box_sums_at(img, flat_idx, UNMIX_RADIUS, mask)
    count = box_sums_at(mask, flat_idx, UNMIX_RADIUS)[:, 0]
    mean = total / np.maximum(count, 1.0)[:, None]
    fill = np.full(3, np.nan) if default is None else np.asarray(default, np.float32)
    return np.where((count > 0)[:, None], mean, fill).astype(np.float32)
