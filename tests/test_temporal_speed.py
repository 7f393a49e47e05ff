"""Issue 15: temporal consistency's shortcuts give exactly what the plain algorithm gives.

:func:`_reference_fill` is ``fill_blinks`` as it was before the shortcuts
(commit 724c074, ``flow=False``): support and colours of every line-up and
pair on every frame. The fast path finds the support from the alphas alone
and returns early when no part could be restored whatever the colours;
these tests compare the two bit for bit, on random scenes and on parts just
at each edge of the early test (support 0.5, 2 * rim + 1 px across, reaching
``_REACH_RIMS * rim`` from the silhouette).
"""

import numpy as np
import pytest

from videoloop.matte import temporal
from videoloop.matte.temporal import (
    BlinkFilter,
    _fill,
    alpha_shift,
    fill_blinks,
    fill_rgba,
    subject_anchor,
    with_context,
)


def _reference_anchor(alpha, threshold=0.5):
    mask = alpha > threshold
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    top, bottom = int(rows[0]), int(rows[-1]) + 1
    band = mask[top : top + max(1, (bottom - top) // 2)]
    mass = np.count_nonzero(band, axis=0).astype(np.float64)
    cum = np.cumsum(mass)
    k = int(np.searchsorted(cum, cum[-1] / 2.0))
    before = cum[k - 1] if k > 0 else 0.0
    return float(k + (cum[-1] / 2.0 - before) / mass[k]), float(top)


def _reference_shift(a, b):
    pa, pb = _reference_anchor(a), _reference_anchor(b)
    if pa is None or pb is None:
        return None
    dx, dy = pb[0] - pa[0], pb[1] - pa[1]
    if max(abs(dx), abs(dy)) > temporal.MAX_SHIFT_FRAC * max(a.shape):
        return None
    return dx, dy


def _reference_fill(frames, alphas, centre, offsets=None, gap=1, colour_tol=24.0):
    import cv2

    alphas = [np.asarray(a, np.float32) for a in alphas]
    n = len(alphas)
    out = alphas[centre]
    if centre == 0 or centre == n - 1:
        return out
    if offsets is None:
        shift = _reference_shift(alphas[0], alphas[-1])
        step = np.full(2, np.nan) if shift is None else np.asarray(shift) / (n - 1)
        offsets = (np.arange(n) - centre)[:, None] * step
    offsets = np.asarray(offsets, np.float64).reshape(n, 2)
    usable = [k == centre or bool(np.isfinite(offsets[k]).all()) for k in range(n)]
    offsets[centre] = 0.0
    finite = np.isfinite(offsets).all(axis=1)
    ways = [np.zeros_like(offsets)]
    if finite.sum() > 1 and np.abs(offsets[finite]).max() > 0.5:
        ways.insert(0, offsets)
    usable = [True] * n if len(ways) == 1 else usable
    rim = max(1, int(round(temporal.RIM_FRAC * min(out.shape))))
    motion = int(np.ceil(np.abs(offsets[finite]).max())) if finite.any() else 0
    rects = [cv2.boundingRect(np.uint8(a > 0.05)) for a in alphas]
    rects = [r for r in rects if r[2] > 0 and r[3] > 0]
    if not rects:
        return out
    h, w = alphas[0].shape
    pad = 4 * rim + 2 + motion
    top, left = min(r[1] for r in rects), min(r[0] for r in rects)
    bottom, right = max(r[1] + r[3] for r in rects), max(r[0] + r[2] for r in rects)
    region = slice(max(0, top - pad), min(h, bottom + pad)), slice(max(0, left - pad), min(w, right + pad))
    sub_a = [np.ascontiguousarray(a[region]) for a in alphas]
    sub_f = [np.ascontiguousarray(f[region]) for f in frames]
    cur = sub_a[centre]
    colour = np.ascontiguousarray(sub_f[centre])
    support = np.zeros_like(cur)
    close = np.zeros(cur.shape, bool)
    for off in ways:
        moved = temporal._moved
        a = np.stack(
            [sub_a[k] if k == centre or not usable[k] else moved(sub_a[k], *-off[k]) for k in range(n)]
        )
        moved_f = {k: moved(sub_f[k], *-off[k]) for k in range(n) if k != centre and usable[k]}
        seen, near = temporal._seen(
            a, moved_f, colour, centre, usable, gap=gap, flow=False, colour_tol=colour_tol
        )
        better = seen > support
        support = np.where(better, seen, support)
        close = np.where(better, near, close)
    lost = (support > 0.5) & (cur <= 0.5) & close
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rim + 1, 2 * rim + 1))
    lost = cv2.morphologyEx(lost.astype(np.uint8), cv2.MORPH_OPEN, kernel)
    if not lost.any():
        return out
    n_parts, labels = cv2.connectedComponents(lost, connectivity=8)
    far = cv2.distanceTransform(np.uint8(cur <= 0.5), cv2.DIST_L2, 3)
    reach = np.zeros(n_parts, np.float32)
    np.maximum.at(reach, labels.ravel(), far.ravel())
    keep = reach >= temporal._REACH_RIMS * rim
    keep[0] = False
    lost = keep[labels].astype(np.uint8)
    if not lost.any():
        return out
    grown = cv2.dilate(lost, np.ones((3, 3), np.uint8)) > 0
    out = out.copy()
    out[region] = np.where(grown & (support > cur), support, cur)
    return out


def _scene(rng, n=3, h=90, w=120):
    """A random body with a limb, moving at a random velocity, the limb lost in some middle frames."""
    frames = np.empty((n, h, w, 3), np.uint8)
    frames[:] = rng.integers(0, 256, 3, dtype=np.uint8)
    alphas = np.zeros((n, h, w), np.float32)
    y0, x0 = rng.integers(10, 30), rng.integers(20, 50)
    bh, bw = rng.integers(25, 50), rng.integers(8, 25)
    ly, lh = y0 + rng.integers(0, bh - 6), rng.integers(1, 9)
    lw = rng.integers(1, 9)  # how far the limb reaches out of the body
    vx, vy = rng.uniform(-3, 3), rng.uniform(-1, 1)
    body = rng.integers(0, 256, 3)
    for k in range(n):
        dx, dy = int(round(vx * k)), int(round(vy * k))
        t, left = y0 + dy, x0 + dx
        alphas[k, t : t + bh, left : left + bw] = 1.0
        frames[k, t : t + bh, left : left + bw] = body
        alphas[k, ly + dy : ly + dy + lh, left + bw : left + bw + lw] = rng.choice([1.0, 0.5, 0.51, 0.8])
        frames[k, ly + dy : ly + dy + lh, left + bw : left + bw + lw] = body
    alphas = np.clip(alphas + rng.uniform(0, 0.3) * rng.random((n, h, w), np.float32) ** 8, 0, 1)
    for k in range(1, n - 1):
        if rng.random() < (0.8 if k == n // 2 else 0.3):  # the limb blinks out; its colour stays or not
            sl = slice(ly + int(round(vy * k)), ly + int(round(vy * k)) + lh)
            cs = slice(x0 + int(round(vx * k)) + bw, x0 + int(round(vx * k)) + bw + lw)
            alphas[k, sl, cs] = rng.choice([0.0, 0.2, 0.5])
            if rng.random() < 0.4:
                frames[k, sl, cs] = rng.integers(0, 256, 3)
    return frames, alphas


def _same(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


@pytest.mark.parametrize("n", [3, 5])
def test_random_scenes_fill_exactly_as_the_plain_algorithm(n):
    rng = np.random.default_rng(n)
    restored = 0
    for _ in range(150 if n == 3 else 100):
        frames, alphas = _scene(rng, n=n)
        centre = n // 2
        gap = int(rng.integers(1, 3))
        want = _reference_fill(frames, alphas, centre, gap=gap)
        assert _same(fill_blinks(frames, alphas, centre, gap=gap), want)
        fast = _fill(frames, list(alphas), centre, None, gap=gap, flow=False, colour_tol=24.0)
        slow = _fill(
            frames, list(alphas), centre, None, gap=gap, flow=False, colour_tol=24.0, exhaustive=True
        )
        assert _same(fast, want) and _same(slow, want)
        restored += not np.array_equal(want, alphas[centre])
    # the scenes are not all of one kind: many frames get a part back, many do not
    assert 10 <= restored <= (150 if n == 3 else 100) - 10


def _limb(reach_px, across_px, *, support=1.0, colour_same=True, rim_side=120):
    """Three frames of a still body whose limb (`across_px` tall, `reach_px` out of the body) is lost
    in the middle frame."""
    h, w = rim_side, 160
    frames = np.full((3, h, w, 3), 200, np.uint8)
    alphas = np.zeros((3, h, w), np.float32)
    frames[:, 30:90, 40:70] = 60
    alphas[:, 30:90, 40:70] = 1.0
    limb = (slice(50, 50 + across_px), slice(70, 70 + reach_px))
    frames[:, limb[0], limb[1]] = 60
    alphas[:, limb[0], limb[1]] = support
    alphas[1, limb[0], limb[1]] = 0.0
    if not colour_same:
        frames[1, limb[0], limb[1]] = 200
    return frames, alphas


@pytest.mark.parametrize("reach_px", [2, 3, 4, 5])
@pytest.mark.parametrize("across_px", [2, 3, 4])
@pytest.mark.parametrize("support", [0.5, np.nextafter(np.float32(0.5), np.float32(1)), 1.0])
@pytest.mark.parametrize("colour_same", [True, False])
def test_parts_at_the_edge_of_the_early_test(reach_px, across_px, support, colour_same):
    # rim is 1 px here: a part is kept from 3 px across and when reaching 3.5 rims (a
    # chamfer distance of 3.82 at 4 px straight out; 2.87 at 3 px)
    frames, alphas = _limb(reach_px, across_px, support=support, colour_same=colour_same)
    want = _reference_fill(frames, alphas, 1)
    got = fill_blinks(frames, alphas, 1)
    assert _same(got, want)
    restored = not np.array_equal(want, alphas[1])
    # the cases straddle each edge: just inside, restored; just outside, not
    assert restored == (reach_px >= 4 and across_px >= 3 and support > 0.5 and colour_same)


def _reference_stream(frames, alphas, gap):
    """The plain algorithm over a stream, as :class:`BlinkFilter` runs it."""
    n = len(alphas)
    for k in range(n):
        lo, hi = max(0, k - gap), min(n, k + gap + 1)
        if k in (lo, hi - 1):
            yield np.asarray(alphas[k], np.float32)
            continue
        shift = _reference_shift(alphas[lo], alphas[hi - 1])
        offsets = np.full((hi - lo, 2), np.nan)
        if shift is not None:
            offsets = (np.arange(lo, hi) - k)[:, None] * (np.asarray(shift) / (hi - 1 - lo))
        yield _reference_fill(frames[lo:hi], alphas[lo:hi], k - lo, offsets=offsets, gap=gap)


def test_the_filter_on_a_stream_is_the_plain_algorithm_frame_by_frame():
    rng = np.random.default_rng(7)
    for gap in (1, 2, 1, 2):
        frames, alphas = _scene(rng, n=24)
        # faint specks near the threshold of the body's anchor, here and there
        specks = rng.uniform(0.45, 0.55, alphas.shape).astype(np.float32) * (rng.random(alphas.shape) < 0.002)
        alphas = np.maximum(alphas, specks)
        bf = BlinkFilter(gap)
        out = []
        for k, (f, a) in enumerate(zip(frames, alphas)):
            out += bf.push(f, a, k)
        out += bf.flush()
        assert [k for k, _, _ in out] == list(range(24))
        for (k, _, got), want in zip(out, _reference_stream(frames, alphas, gap)):
            assert _same(got, want), k


def test_an_export_s_crops_are_filled_as_before():
    # a body and limb moving 1.5 px a frame; the limb blinks out in frames 4, 9 and 13, in 9 with
    # the background's colour (it really went)
    frames = np.full((20, 90, 120, 3), 220, np.uint8)
    alphas = np.zeros((20, 90, 120), np.float32)
    for k in range(20):
        x = 20 + int(round(1.5 * k))
        frames[k, 20:80, x : x + 25], alphas[k, 20:80, x : x + 25] = 50, 1.0
        frames[k, 40:48, x + 25 : x + 37], alphas[k, 40:48, x + 25 : x + 37] = 90, 0.9
        if k in (4, 9, 13):
            alphas[k, 40:48, x + 25 : x + 37] = 0.0
            frames[k, 40:48, x + 25 : x + 37] = 220 if k == 9 else 90
    crops = np.concatenate([frames, np.uint8(np.round(alphas * 255))[..., None]], axis=3)
    plan = with_context(list(range(2, 17)), range(20), 1)
    items = [(i, crops[i]) for i, _ in plan]
    got = list(fill_rgba(iter(items), plan, gap=1))
    used = [i for i, _ in plan]
    a = crops[used, ..., 3].astype(np.float32) / 255.0
    want = list(_reference_stream(frames[used], a, 1))
    changed = 0
    for (index, rgba), (k, (i, wanted)) in zip(got, [(k, p) for k, p in enumerate(plan) if p[1]]):
        assert index == i and wanted
        assert rgba.dtype == np.uint8 and rgba.flags.c_contiguous
        assert np.array_equal(rgba[..., :3], crops[i, ..., :3])
        assert np.array_equal(rgba[..., 3], np.clip(want[k] * 255.0 + 0.5, 0, 255).astype(np.uint8))
        assert not np.shares_memory(rgba, crops)
        changed += not np.array_equal(rgba[..., 3], crops[i, ..., 3])
    assert len(got) == 15 and changed == 2


def test_subject_anchor_looks_in_the_box_and_finds_the_same_point():
    rng = np.random.default_rng(3)
    edge = np.float32(0.05)
    for _ in range(200):
        a = np.zeros((rng.integers(5, 60), rng.integers(5, 80)), np.float32)
        h, w = a.shape
        for _ in range(rng.integers(0, 4)):
            t, lft = rng.integers(0, h), rng.integers(0, w)
            a[t : t + rng.integers(1, 30), lft : lft + rng.integers(1, 30)] = rng.choice(
                [1.0, 0.5, 0.51, 0.06, edge, np.nextafter(edge, np.float32(1))]
            )
        for threshold in (0.5, 0.3, 0.05, 0.0, -1.0, np.float64(0.05), 1):
            assert subject_anchor(a, threshold=threshold) == _reference_anchor(a, threshold)
        b = np.roll(a, (int(rng.integers(-3, 4)), int(rng.integers(-3, 4))), axis=(0, 1))
        assert alpha_shift(a, b) == _reference_shift(a, b)


def test_a_tie_between_the_two_line_ups_goes_to_the_body_s_motion_as_before():
    # a limb moving 2 px a frame with the body, its colour changing 30 levels a pixel along it:
    # lined up by the motion its colours match; as they are, both neighbours cover its middle
    # too (alpha 1 both ways: a tie), with other colours there
    h, w = 90, 160
    frames = np.full((3, h, w, 3), 250, np.uint8)
    alphas = np.zeros((3, h, w), np.float32)
    ramp = (np.arange(14) * 17).astype(np.uint8)
    for k in range(3):
        x = 40 + 2 * k
        frames[k, 30:90, x : x + 30] = 60
        alphas[k, 30:90, x : x + 30] = 1.0
        frames[k, 50:58, x + 30 : x + 44] = ramp[None, :, None]
        alphas[k, 50:58, x + 30 : x + 44] = 1.0
    alphas[1, 50:58, 72:86] = 0.0
    want = _reference_fill(frames, alphas, 1)
    assert _same(fill_blinks(frames, alphas, 1), want)
    assert want[51:57, 76:82].min() == 1.0  # restored where the line-ups tie
