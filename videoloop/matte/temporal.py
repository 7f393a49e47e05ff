"""Temporal consistency: a part that blinks out of the matte for a frame or two is filled from its neighbours.

A limb crossing a background of its own colour (a dark sleeve over a dark
post), a compression burst or a noisy frame can make the matte lose a part
of the subject, or open a hole in it, for a frame or two, while the frames
around see it. :func:`fill_blinks` looks at the frames within ``reach`` of a
frame, lines each up with it twice, by the subject's motion (a point on its head
and torso, :func:`subject_anchor`, at constant velocity) and as it is (a
planted foot stays put while the body moves on), and restores a pixel when

- the subject covers it on *both* sides in time (in at least one frame
  before and one after: a part that moved away is covered on one side only,
  so a moving subject is not smeared), and
- its colour in this frame is within ``colour_tol`` (0..255, largest channel
  difference) of the subject's colour there in the nearest covering frame
  on either side (the part is still there and looks the same; where the
  background shows through, it does not).

Restored alpha is the smaller of the two sides' cover, so edges stay soft.
:class:`BlinkFilter` does this on a stream (a window of ``2 * reach + 1``
frames, ``reach`` frames behind), :func:`fill_sequence` on an iterator of
consecutive crops.
"""

from __future__ import annotations

import collections
import threading
from collections.abc import Iterable, Iterator

import cv2
import numpy as np

__all__ = [
    "subject_anchor",
    "alpha_shift",
    "fill_blinks",
    "BlinkFilter",
    "fill_sequence",
    "with_context",
    "fill_rgba",
    "MAX_SHIFT_FRAC",
]

#: :func:`fill_blinks` restores only parts wider than about twice this fraction of the frame's shorter side.
RIM_FRAC = 0.004
#: ... and whose farthest pixel is at least this many rims from the frame's own silhouette.
_REACH_RIMS = 3.5
#: :func:`fill_blinks`' optical flow runs on the silhouettes blurred by this sigma (px).
_FLOW_BLUR = 2.0
#: Flow that does not come back to within this many px of where it started is not trusted.
_FLOW_CHECK_PX = 1.0
#: A neighbour that moved by more than this fraction of the frame's longer side is not used.
MAX_SHIFT_FRAC = 0.15


def subject_anchor(alpha: np.ndarray, *, threshold: float = 0.5) -> tuple[float, float] | None:
    """A point that moves with the subject's body: ``(x, y)``.

    x is the median column of the subject's pixels in the upper half of its
    box (head and torso move together; the legs scissor), y the box's top.
    None without a subject.

    Examples
    --------
    >>> a = np.zeros((60, 80), np.float32); a[10:50, 20:30] = 1; a[40:50, 30:60] = 1  # a leg out
    >>> subject_anchor(a)
    (25.0, 10.0)
    """
    if type(threshold) in (int, float) and threshold >= _SOME:
        # a plain number compares in the alpha's float32, as ``_SOME`` does: every pixel over
        # the threshold is in the box of the faint ones
        return _anchor_in(alpha, _rect(alpha), threshold)
    return _anchor_in(alpha, (0, 0, alpha.shape[1], alpha.shape[0]), threshold)


#: An alpha above this is "some subject" (the boxes of :func:`_region`).
_SOME = 0.05


def _rect(alpha: np.ndarray) -> tuple[int, int, int, int]:
    """``cv2.boundingRect`` ``(x, y, w, h)`` of ``alpha > _SOME``; zero size where there is none."""
    return cv2.boundingRect((alpha > _SOME).view(np.uint8))


def _anchor_in(alpha: np.ndarray, rect, threshold: float = 0.5) -> tuple[float, float] | None:
    """:func:`subject_anchor`, looking only inside `rect` (``(x, y, w, h)``, every pixel over
    `threshold` in it); the same numbers as over the whole alpha (column sums of the band
    outside `rect` are zero, and the column index is added as an integer)."""
    x0, y0, w, h = rect
    if w <= 0 or h <= 0:
        return None
    mask = alpha[y0 : y0 + h, x0 : x0 + w] > threshold
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    top, bottom = int(rows[0]), int(rows[-1]) + 1
    band = mask[top : top + max(1, (bottom - top) // 2)]
    mass = np.count_nonzero(band, axis=0).astype(np.float64)
    cum = np.cumsum(mass)
    k = int(np.searchsorted(cum, cum[-1] / 2.0))
    before = cum[k - 1] if k > 0 else 0.0
    return float((x0 + k) + (cum[-1] / 2.0 - before) / mass[k]), float(y0 + top)


def alpha_shift(a: np.ndarray, b: np.ndarray) -> tuple[float, float] | None:
    """The subject's ``(dx, dy)`` motion from alpha `a` to alpha `b` (:func:`subject_anchor`).

    Parameters
    ----------
    a, b : (H, W) ndarray of float32
        Alphas of two frames (or two aligned crops) of one size.

    Returns
    -------
    (float, float) or None
        None when either is empty or the motion is implausibly large
        (``MAX_SHIFT_FRAC`` of the frame's longer side).

    Examples
    --------
    >>> a = np.zeros((60, 80), np.float32); a[10:40, 20:30] = 1
    >>> b = np.roll(a, (2, 5), axis=(0, 1))
    >>> [round(v) for v in alpha_shift(a, b)]
    [5, 2]
    """
    return _shift(subject_anchor(a), subject_anchor(b), a.shape)


def _shift(pa, pb, shape) -> tuple[float, float] | None:
    """:func:`alpha_shift` from the two anchors (None: no subject) in alphas of `shape`."""
    if pa is None or pb is None:
        return None
    dx, dy = pb[0] - pa[0], pb[1] - pa[1]
    if max(abs(dx), abs(dy)) > MAX_SHIFT_FRAC * max(shape):
        return None
    return dx, dy


def _moved(image: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """`image` moved by ``(dx, dy)``; zeros where it comes from outside."""
    if abs(dx) < 1e-3 and abs(dy) < 1e-3:
        return image
    h, w = image.shape[:2]
    m = np.float32([[1, 0, dx], [0, 1, dy]])
    return cv2.warpAffine(image, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)


_FLOW = threading.local()


def _flow(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dense motion from alpha `a` to alpha `b` (DIS optical flow on the blurred silhouettes), (h, w, 2)."""
    dis = getattr(_FLOW, "dis", None)
    if dis is None:
        dis = _FLOW.dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_FAST)

    def grey(x):
        return cv2.GaussianBlur(np.uint8(np.clip(x * 255.0 + 0.5, 0, 255)), (0, 0), _FLOW_BLUR)

    return dis.calc(grey(a), grey(b), None)


def _consistent(fwd: np.ndarray, back: np.ndarray) -> np.ndarray:
    """1.0 where following `fwd` and then `back` returns within ``_FLOW_CHECK_PX``, else 0.0 (float32)."""
    h, w = fwd.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    there = cv2.remap(
        back, xs + fwd[..., 0], ys + fwd[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    err = np.hypot(fwd[..., 0] + there[..., 0], fwd[..., 1] + there[..., 1])
    return (err <= _FLOW_CHECK_PX).astype(np.float32)


def _pulled(image: np.ndarray, flow: np.ndarray, frac: float) -> np.ndarray:
    """`image` moved `frac` of the way along `flow` (sampled where each pixel comes from)."""
    h, w = flow.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    mx = xs - np.float32(frac) * flow[..., 0]
    my = ys - np.float32(frac) * flow[..., 1]
    return cv2.remap(image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)


def _region(alphas, pad: int, rects=None):
    """The rows and columns where any of the alphas has subject, grown by `pad` (None: nowhere).

    `rects`: the alphas' :func:`_rect`, when known already.
    """
    rects = [_rect(a) for a in alphas] if rects is None else rects
    rects = [r for r in rects if r[2] > 0 and r[3] > 0]
    if not rects:
        return None
    h, w = alphas[0].shape
    top, left = min(r[1] for r in rects), min(r[0] for r in rects)
    bottom, right = max(r[1] + r[3] for r in rects), max(r[0] + r[2] for r in rects)
    return slice(max(0, top - pad), min(h, bottom + pad)), slice(max(0, left - pad), min(w, right + pad))


def _colour_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The largest channel difference of two (h, w, 3) uint8 images, (h, w) uint8."""
    d = cv2.absdiff(a, b)
    return np.maximum(np.maximum(d[..., 0], d[..., 1]), d[..., 2])


def _seen(a, moved_f, colour, centre, usable, *, gap, flow, colour_tol):
    """How much each pixel is seen in the frames around a blink (lined up), and whether its colour matches.

    For every pair ``i < centre < j`` at most ``gap`` frames apart inside, the
    smaller of the two alphas (moved along the flow between them), where
    none of the frames between sees it.
    """
    support = np.zeros(colour.shape[:2], np.float32)
    close = np.zeros(colour.shape[:2], bool)
    for i, j, between in _pairs(len(a), centre, usable, gap=gap):
        ai, aj, ci, cj = a[i], a[j], moved_f[i], moved_f[j]
        if flow:
            frac = (centre - i) / (j - i)
            fwd, back = _flow(ai, aj), _flow(aj, ai)
            trust = (_pulled(_consistent(fwd, back), fwd, frac) > 0.5) & (
                _pulled(_consistent(back, fwd), back, 1.0 - frac) > 0.5
            )
            ai, ci = _pulled(ai, fwd, frac), _pulled(ci, fwd, frac)
            aj, cj = _pulled(aj, back, 1.0 - frac), _pulled(cj, back, 1.0 - frac)
        seen = np.minimum(ai, aj)
        if flow:
            seen = np.where(trust, seen, 0.0)
        for k in between:
            seen = np.where(a[k] > 0.5, 0.0, seen)
        d = np.minimum(_colour_gap(colour, ci), _colour_gap(colour, cj))
        better = seen > support
        support = np.where(better, seen, support)
        close = np.where(better, d <= colour_tol, close)
    return support, close


def _pairs(n: int, centre: int, usable, *, gap: int):
    """``(i, j, between)`` for every pair ``i < centre < j`` of `n` frames with at most `gap` frames
    inside and every one of them usable; `between` the frames inside but the centre."""
    for i in range(centre - 1, -1, -1):
        for j in range(centre + 1, n):
            between = [k for k in range(i + 1, j) if k != centre]
            if j - i - 1 > gap or not all(usable[k] for k in (i, j, *between)):
                continue
            yield i, j, between


def fill_blinks(
    frames: np.ndarray,
    alphas: np.ndarray,
    centre: int,
    *,
    offsets=None,
    gap: int = 1,
    flow: bool = False,
    colour_tol: float = 24.0,
) -> np.ndarray:
    """The centre frame's alpha with the parts that blinked out restored from its neighbours.

    Parameters
    ----------
    frames : (N, H, W, 3) ndarray of uint8, or a sequence of N (H, W, 3) arrays
        Consecutive frames (or crops), the centre among them.
    alphas : (N, H, W) ndarray of float32, or a sequence of N (H, W) arrays
        Their alphas.
    centre : int
        Which of the N is filled.
    offsets : (N, 2) array_like of float or None, optional
        Each frame's subject motion ``(dx, dy)`` relative to the centre frame
        (NaN: do not use that frame); by default a constant velocity, the
        motion from the first frame to the last (:func:`alpha_shift`) over
        the frames between: the centre's own alpha, the one that may have
        lost a part, does not pull the estimate.
    gap : int
        The longest blink bridged, in frames: a part lost in the centre
        frame (and in at most ``gap - 1`` frames next to it) is restored
        when the frames just outside the blink see it.
    flow : bool
        After lining the neighbours up, move each pair of them toward the
        centre along the optical flow between their silhouettes (DIS, with a
        forward-backward check), the fraction of the way the centre lies
        between them. Off by default: on the ``blink`` and posts clips it
        restored no more than the two plain line-ups (the body's motion, and
        none) and cost six times as long (70 against 11 ms a 320x240 frame).
    colour_tol : float
        Largest channel difference (0..255) from the covering neighbour's colour.

    Returns
    -------
    (H, W) ndarray of float32
        ``>= alphas[centre]`` everywhere.

    Examples
    --------
    >>> f = np.full((3, 60, 80, 3), 200, np.uint8); f[:, 10:50, 10:40] = 60
    >>> a = np.zeros((3, 60, 80), np.float32); a[:, 10:50, 10:40] = 1
    >>> a[1, 10:50, 32:40] = 0          # the right side blinks out in the middle frame
    >>> float(fill_blinks(f, a, 1)[10:50, 32:40].min())
    1.0
    >>> f[1, 10:50, 32:40] = 200        # ... but there the background shows: it stays out
    >>> float(fill_blinks(f, a, 1)[10:50, 32:40].max())
    0.0
    """
    alphas = [np.asarray(a, np.float32) for a in alphas]
    return _fill(frames, alphas, centre, offsets, gap=gap, flow=flow, colour_tol=colour_tol)


def _fill(frames, alphas, centre, offsets, *, gap, flow, colour_tol, rects=None, exhaustive=False):
    """:func:`fill_blinks` of float32 `alphas` (their :func:`_rect` in `rects` when known).

    Without `flow`, the support (how much of each pixel the neighbours see) is
    found from the alphas alone, and the colours are looked at only when a
    part could be restored whatever they are: ``support > 0.5`` where the
    frame has no subject, at least ``2 * rim + 1`` px across and reaching
    ``_REACH_RIMS * rim`` from its silhouette. The colour test only takes
    pixels away from that part (and the opening and the reach are monotone),
    so a frame that fails it comes out as the full test would leave it:
    unchanged. On most frames nothing is restored. `exhaustive` looks at the
    colours of every frame (what the shortcut must equal: the tests).
    """
    n = len(alphas)
    out = alphas[centre]
    if centre == 0 or centre == n - 1:
        return out
    if offsets is None:
        shift = alpha_shift(alphas[0], alphas[-1])
        step = np.full(2, np.nan) if shift is None else np.asarray(shift) / (n - 1)
        offsets = (np.arange(n) - centre)[:, None] * step
    offsets = np.asarray(offsets, np.float64).reshape(n, 2)
    usable = [k == centre or bool(np.isfinite(offsets[k]).all()) for k in range(n)]
    # two ways to line the neighbours up: with the body's motion, and as they are (a planted
    # foot stays put while the body moves on); a part counts as seen when either sees it
    offsets[centre] = 0.0
    finite = np.isfinite(offsets).all(axis=1)
    ways = [np.zeros_like(offsets)]
    if finite.sum() > 1 and np.abs(offsets[finite]).max() > 0.5:
        ways.insert(0, offsets)
    usable = [True] * n if len(ways) == 1 else usable
    # everything happens in the box around the subject in all the frames, grown by the motion
    rim = max(1, int(round(RIM_FRAC * min(out.shape))))
    motion = int(np.ceil(np.abs(offsets[finite]).max())) if finite.any() else 0
    region = _region(alphas, pad=4 * rim + 2 + motion, rects=rects)
    if region is None:
        return out
    sub_a = [a[region] for a in alphas]  # views: every step below reads them pixel by pixel
    cur = sub_a[centre]
    far = None
    if flow:
        sub_f = [np.ascontiguousarray(f[region]) for f in frames]
        support, close = _flow_support(sub_a, sub_f, centre, usable, ways, gap=gap, colour_tol=colour_tol)
    else:
        # the alphas alone: the pixels of every line-up and pair, and the support they give
        per_way = []
        support = np.zeros_like(cur)
        for off in ways:
            a = [sub_a[k] if k == centre or not usable[k] else _moved(sub_a[k], *-off[k]) for k in range(n)]
            pairs = _seen_pairs(a, centre, usable, gap=gap)
            seen = np.zeros_like(cur)
            for _, _, s in pairs:
                seen = np.where(s > seen, s, seen)
            better = seen > support
            support = np.where(better, seen, support)
            per_way.append((off, pairs))
        near = (slice(None), slice(None))  # where the colours are compared
        if not exhaustive:  # could a part be restored whatever the colours?
            could = (support > 0.5) & (cur <= 0.5)
            if not could.any():
                return out
            # ... and outside the box of those pixels nothing is restored whatever they are
            x, y, w, h = cv2.boundingRect(could.view(np.uint8))
            near = slice(y, y + h), slice(x, x + w)
            kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rim + 1, 2 * rim + 1))
            could = cv2.morphologyEx(could.astype(np.uint8), cv2.MORPH_OPEN, kernel)
            if not could.any():
                return out
            far = cv2.distanceTransform(np.uint8(cur <= 0.5), cv2.DIST_L2, 3)
            if not (far[could > 0] >= _REACH_RIMS * rim).any():
                return out
        close = _colour_close(frames, region, centre, per_way, support, colour_tol=colour_tol, near=near)
    lost = (support > 0.5) & (cur <= 0.5) & close
    # a sliver along an outline is the neighbours' edge a pixel off: only a part at least
    # ``2 * rim + 1`` px across is restored
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rim + 1, 2 * rim + 1))
    lost = cv2.morphologyEx(lost.astype(np.uint8), cv2.MORPH_OPEN, kernel)
    if not lost.any():
        return out
    # ... and only a part reaching at least ``_REACH_RIMS * rim`` px from the frame's own
    # silhouette: a band along an edge is a limb's neighbours not quite lined up, not a lost part
    n_parts, labels = cv2.connectedComponents(lost, connectivity=8)
    if far is None:
        far = cv2.distanceTransform(np.uint8(cur <= 0.5), cv2.DIST_L2, 3)
    reach = np.zeros(n_parts, np.float32)
    np.maximum.at(reach, labels.ravel(), far.ravel())
    keep = reach >= _REACH_RIMS * rim
    keep[0] = False
    lost = keep[labels].astype(np.uint8)
    if not lost.any():
        return out
    grown = cv2.dilate(lost, np.ones((3, 3), np.uint8)) > 0  # with its soft edge
    out = out.copy()
    out[region] = np.where(grown & (support > cur), support, cur)
    return out


def _seen_pairs(a, centre, usable, *, gap):
    """``[(i, j, seen), ...]``: for every pair ``i < centre < j`` at most ``gap`` frames apart inside,
    the smaller of their (lined-up) alphas `a`, where none of the frames between sees it; in
    :func:`_seen`'s order."""
    pairs = []
    for i, j, between in _pairs(len(a), centre, usable, gap=gap):
        seen = np.minimum(a[i], a[j])
        for k in between:
            seen = np.where(a[k] > 0.5, 0.0, seen)
        pairs.append((i, j, seen))
    return pairs


def _colour_close(frames, region, centre, per_way, support, *, colour_tol, near):
    """Whether each pixel's colour is within `colour_tol` of the neighbours' that give it its support.

    The colour of the first line-up and pair (in :func:`_seen`'s order) whose
    seen alpha is the largest, as :func:`_seen` and :func:`fill_blinks` pick
    it; compared inside the slices `near` of the region only (False outside).
    """
    colour = np.ascontiguousarray(frames[centre][region][near])
    sub_f = {}
    best = np.zeros_like(support[near])
    close = np.zeros(best.shape, bool)
    for off, pairs in per_way:
        moved = {}
        for k in sorted({k for i, j, _ in pairs for k in (i, j)}):
            if k not in sub_f:
                sub_f[k] = np.ascontiguousarray(frames[k][region])
            moved[k] = _moved(sub_f[k], *-off[k])[near]
        seen = np.zeros_like(best)
        nearby = np.zeros(best.shape, bool)
        for i, j, s in pairs:
            d = np.minimum(_colour_gap(colour, moved[i]), _colour_gap(colour, moved[j]))
            s = s[near]
            better = s > seen
            seen = np.where(better, s, seen)
            nearby = np.where(better, d <= colour_tol, nearby)
        better = seen > best
        best = np.where(better, seen, best)
        close = np.where(better, nearby, close)
    out = np.zeros(support.shape, bool)
    out[near] = close
    return out


def _flow_support(sub_a, sub_f, centre, usable, ways, *, gap, colour_tol):
    """The support and colour test of :func:`fill_blinks` with ``flow=True`` (:func:`_seen` per line-up)."""
    n = len(sub_a)
    cur = sub_a[centre]
    colour = np.ascontiguousarray(sub_f[centre])
    support = np.zeros_like(cur)
    close = np.zeros(cur.shape, bool)
    for off in ways:
        a = np.stack(
            [sub_a[k] if k == centre or not usable[k] else _moved(sub_a[k], *-off[k]) for k in range(n)]
        )
        moved_f = {k: _moved(sub_f[k], *-off[k]) for k in range(n) if k != centre and usable[k]}
        seen, near = _seen(a, moved_f, colour, centre, usable, gap=gap, flow=True, colour_tol=colour_tol)
        better = seen > support
        support = np.where(better, seen, support)
        close = np.where(better, near, close)
    return support, close


class BlinkFilter:
    """:func:`fill_blinks` over a stream of consecutive frames, ``reach`` frames behind.

    :meth:`push` each frame with its alpha (and anything to carry along); it
    returns the items whose neighbours are all in, filled, in order;
    :meth:`flush` returns the rest at the end. The first and last frames are
    filled from the neighbours there are (at least one on each side).

    Parameters
    ----------
    reach : int
        The longest blink bridged (:func:`fill_blinks`' ``gap``), and the
        frames looked at on each side (0: alphas pass through unchanged).
    colour_tol : float

    Examples
    --------
    >>> f = np.full((60, 80, 3), 200, np.uint8); f[10:50, 10:40] = 60
    >>> a = np.zeros((60, 80), np.float32); a[10:50, 10:40] = 1
    >>> blink = a.copy(); blink[10:50, 32:40] = 0
    >>> bf = BlinkFilter(reach=1)
    >>> out = bf.push(f, a, "a") + bf.push(f, blink, "b") + bf.push(f, a, "c") + bf.flush()
    >>> [key for key, _, _ in out], float(out[1][2][10:50, 10:40].min())
    (['a', 'b', 'c'], 1.0)
    """

    def __init__(self, reach: int, colour_tol: float = 24.0, *, flow: bool = False):
        if reach < 0:
            raise ValueError(f"reach must be >= 0, got {reach!r}")
        self.reach, self.colour_tol, self.flow = int(reach), float(colour_tol), bool(flow)
        self._items: collections.deque = collections.deque()  # (key, frame, alpha, facts)
        self._done = 0  # how many of the items held have been returned

    def push(self, frame: np.ndarray, alpha: np.ndarray, key=None) -> list:
        """Add the next frame; returns ``[(key, frame, filled alpha), ...]`` now complete."""
        if self.reach == 0:
            return [(key, frame, alpha)]
        alpha = np.asarray(alpha, np.float32)
        # (key, frame, alpha, [its _rect, its anchor]): each alpha is a neighbour of up to
        # ``2 * reach`` frames, its box and anchor are found once
        self._items.append((key, frame, alpha, [_rect(alpha), _UNSET]))
        out = []
        # the item `reach` frames back now has all its neighbours
        while len(self._items) - 1 - self._done >= self.reach:
            out.append(self._emit(self._done))
            self._done += 1
            while self._done > self.reach:  # no longer needed as a neighbour
                self._items.popleft()
                self._done -= 1
        return out

    def flush(self) -> list:
        """The items not yet returned, filled from the neighbours they have."""
        out = []
        while self._done < len(self._items):
            out.append(self._emit(self._done))
            self._done += 1
        self._items.clear()
        self._done = 0
        return out

    def _emit(self, k: int):
        items = self._items
        lo, hi = max(0, k - self.reach), min(len(items), k + self.reach + 1)
        key, frame, alpha, _ = items[k]
        if k == lo or k == hi - 1 or not alpha.shape == items[lo][2].shape == items[hi - 1][2].shape:
            return key, frame, alpha
        # the subject's motion at constant velocity, from the farthest frames on either side:
        # the centre's own alpha (the one that may have lost a part) does not pull it
        shift = _shift(self._anchor(lo), self._anchor(hi - 1), alpha.shape)
        offsets = np.full((hi - lo, 2), np.nan)
        if shift is not None:
            offsets = (np.arange(lo, hi) - k)[:, None] * (np.asarray(shift) / (hi - 1 - lo))
        filled = _fill(
            [items[j][1] for j in range(lo, hi)],
            [items[j][2] for j in range(lo, hi)],
            k - lo,
            offsets,
            gap=self.reach,
            flow=self.flow,
            colour_tol=self.colour_tol,
            rects=[items[j][3][0] for j in range(lo, hi)],
        )
        return key, frame, filled

    def _anchor(self, k: int):
        """:func:`subject_anchor` of item `k`'s alpha (found once)."""
        _, _, alpha, facts = self._items[k]
        if facts[1] is _UNSET:
            facts[1] = _anchor_in(alpha, facts[0])
        return facts[1]


_UNSET = object()


def fill_sequence(
    items: Iterable[tuple[int, np.ndarray, np.ndarray]], *, reach: int, colour_tol: float = 24.0
) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """:class:`BlinkFilter` over ``(index, frame, alpha)`` items, restarted wherever the index is not
    the previous one plus one (only consecutive source frames are neighbours)."""
    bf = BlinkFilter(reach, colour_tol)
    last, shape = None, None
    for index, frame, alpha in items:
        if last is not None and (index != last + 1 or frame.shape != shape):
            yield from bf.flush()
        last, shape = index, frame.shape
        yield from bf.push(frame, alpha, index)
    yield from bf.flush()


def with_context(wanted, available, gap: int) -> list[tuple[int, bool]]:
    """`wanted` frames with up to `gap` source frames before and after each run of consecutive ones.

    Parameters
    ----------
    wanted : sequence of int
        Source frames, in the order they are needed.
    available : container of int
        Frames that may be read as neighbours (those with a subject).
    gap : int

    Returns
    -------
    list of (int, bool)
        Each frame to read and whether it was wanted (False: a neighbour only).

    Examples
    --------
    >>> with_context([5, 6, 7, 2], available=range(10), gap=1)
    [(4, False), (5, True), (6, True), (7, True), (8, False), (1, False), (2, True), (3, False)]
    """
    out: list[tuple[int, bool]] = []
    wanted = [int(i) for i in wanted]
    k = 0
    while k < len(wanted):
        end = k + 1
        while end < len(wanted) and wanted[end] == wanted[end - 1] + 1:
            end += 1
        lo, hi = wanted[k], wanted[end - 1]
        before = []
        for i in range(lo - 1, lo - 1 - gap, -1):
            if i < 0 or i not in available:
                break
            before.insert(0, (i, False))
        out += before + [(i, True) for i in wanted[k:end]]
        for i in range(hi + 1, hi + 1 + gap):
            if i not in available:
                break
            out.append((i, False))
        k = end
    return out


def fill_rgba(items, plan: list[tuple[int, bool]], *, gap: int, colour_tol: float = 24.0):
    """Temporal consistency over a stream of aligned RGBA crops (an export's), neighbours dropped after.

    Parameters
    ----------
    items : iterable of (int, (h, w, 4) ndarray of uint8)
        The crops of the frames of `plan`, in its order. Crops that are
        lined up on the subject (the loop's crop windows) are moved by the
        body's residual motion only.
    plan : list of (int, bool)
        From :func:`with_context`.
    gap, colour_tol
        As :func:`fill_blinks`.

    Yields
    ------
    (int, (h, w, 4) ndarray of uint8)
        The wanted crops, their alpha filled where a part blinked out.
    """
    plan = list(plan)
    held = collections.deque()  # (crop, its alpha as float) in the order they come back

    def split():
        for (index, rgba), (planned, _) in zip(items, plan):
            if index != planned:
                raise ValueError(f"crop of frame {index} where frame {planned} was planned")
            alpha = rgba[..., 3].astype(np.float32) / 255.0
            held.append((rgba, alpha))
            yield index, rgba[..., :3], alpha

    keep = iter([w for _, w in plan])
    for index, rgb, alpha in fill_sequence(split(), reach=gap, colour_tol=colour_tol):
        rgba, alpha_in = held.popleft()
        if not next(keep):
            continue
        if alpha is alpha_in and rgba.dtype == np.uint8:
            # nothing filled: ``u / 255`` in float32 comes back to ``u`` for every byte
            yield index, rgba.copy(order="C")
            continue
        out = np.empty(rgb.shape[:2] + (4,), np.uint8)
        out[..., :3] = rgb
        out[..., 3] = np.clip(alpha * 255.0 + 0.5, 0, 255).astype(np.uint8)
        yield index, out
