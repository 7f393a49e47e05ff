"""The matte's cheaper hot path (issue 15) gives the same arrays as the code it replaced.

Each reference below is the earlier code, kept here to compare with on
inputs chosen near the edges of the new shortcuts: holes at the size limits,
pieces on the window's sides, large closing radii, the 16-bit label limit.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from videoloop.matte import cleanup, colour
from videoloop.matte.backdrop import ShiftReference, frame_shift, shift_image
from videoloop.matte.chroma import spill_to_remove, unspill
from videoloop.matte.colour import _INV_BRIGHTNESS, KeyAxes
from videoloop.matte.difference import DifferenceBackground


def _blobs(rng, shape, sigma=3.0, level=0.5):
    noise = cv2.GaussianBlur(rng.random(shape).astype(np.float32), (0, 0), sigma)
    noise = (noise - noise.min()) / max(float(noise.max() - noise.min()), 1e-6)
    return (noise > level).astype(np.uint8)


# -- subject_mask: one labelling of the holes where there were two ------------------------------


def _small_holes_reference(kept, max_area):
    if max_area < 1:
        return np.zeros_like(kept)
    padded = cv2.copyMakeBorder(1 - kept, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(padded, connectivity=4)
    lut = (stats[:, cv2.CC_STAT_AREA] < max_area).astype(np.uint8)
    lut[0] = 0
    lut[labels[0, 0]] = 0
    return lut[labels[1:-1, 1:-1]]


def _subject_mask_reference(
    alpha, *, garbage, min_area_frac, max_hole_frac, frame_shape, enclosed_frac, close_frac, frame
):
    """``subject_mask`` as it was (two hole labellings, numpy reductions, OpenCV's closing)."""
    h, w = alpha.shape if frame_shape is None else frame_shape[:2]
    core = (alpha >= 0.5).astype(np.uint8)
    if garbage is not None:
        core[garbage] = 0
    kept = cleanup._large_pieces(core.copy(), min_area_frac, (h, w)).copy()
    rows = np.flatnonzero(kept.any(axis=1))
    if rows.size == 0:
        return kept
    cols = np.flatnonzero(kept.any(axis=0))
    roi = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
    kept[roi] |= _small_holes_reference(kept[roi], max_hole_frac * h * w)
    if (enclosed_frac > 0 or close_frac > 0) and frame is not None:
        radius = int(round(close_frac * (rows[-1] + 1 - rows[0])))
        top, left = max(0, rows[0] - radius), max(0, cols[0] - radius)
        bottom, right = min(kept.shape[0], rows[-1] + 1 + radius), min(kept.shape[1], cols[-1] + 1 + radius)
        win = (slice(top, bottom), slice(left, right))
        sub = kept[win]
        cand = np.zeros_like(sub)
        if radius >= 1:
            closed = cv2.morphologyEx(
                sub, cv2.MORPH_CLOSE, cleanup._disk(radius), borderType=cv2.BORDER_CONSTANT, borderValue=0
            )
            cand |= closed & (1 - sub)
        if enclosed_frac > 0:
            cand |= _small_holes_reference(sub, enclosed_frac * float(np.count_nonzero(sub)))
        if garbage is not None:
            cand[garbage[win]] = 0
        kept[win] |= cleanup._ambiguous(sub, cand, frame[win])
    return kept


def _holey_subject(rng, shape):
    """A soft alpha: a body with holes of many sizes (some at the fill limits), specks, and
    pieces cut by the sides."""
    h, w = shape
    alpha = np.zeros(shape, np.float32)
    alpha[h // 6 : h - h // 8, w // 4 : w - w // 5] = 1.0
    for _ in range(rng.integers(3, 12)):  # holes from one pixel to a few hundred
        r, c = rng.integers(h // 6 + 2, h - h // 8 - 2), rng.integers(w // 4 + 2, w - w // 5 - 2)
        s = int(rng.integers(1, 16))
        alpha[r : r + s, c : c + int(rng.integers(1, 16))] = 0.0
    alpha[_blobs(rng, shape, 2.0, 0.8) > 0] = 0.0  # ragged gaps
    alpha[_blobs(rng, shape, 1.0, 0.9) > 0] = 1.0  # specks, some joined to the body
    if rng.random() < 0.5:
        alpha[: h // 3, : max(2, w // 10)] = 1.0  # a piece on the window's side
    return np.clip(alpha + rng.normal(0, 0.05, shape).astype(np.float32), 0, 1)


@pytest.mark.parametrize("seed", range(16))
def test_subject_mask_equals_the_two_labelling_version(seed):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(40, 160)), int(rng.integers(40, 160)))
    alpha = _holey_subject(rng, shape)
    frame = rng.integers(0, 255, (*shape, 3), dtype=np.uint8)
    frame[alpha >= 0.5] = (120, 60, 40)  # the body's colour, so that some holes match it
    garbage = None
    if seed % 4 == 3:
        garbage = np.zeros(shape, bool)
        garbage[:, -3:] = True
    frame_shape = None if seed % 2 else (shape[0] * 2, shape[1] + 17)  # a window of a larger frame
    kw = dict(
        garbage=garbage,
        min_area_frac=0.0003,
        max_hole_frac=[0.0002, 0.001, 0.004, 0.0][seed % 4],
        frame_shape=frame_shape,
        enclosed_frac=[0.1, 0.0, 0.02, 0.3][seed % 4],
        close_frac=[0.05, 0.1, 0.0, 0.15][(seed // 4) % 4],
        frame=frame,
    )
    want = _subject_mask_reference(alpha, **kw)
    got = cleanup.subject_mask(alpha, **kw)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def test_subject_mask_without_frame_and_without_subject():
    rng = np.random.default_rng(3)
    alpha = _holey_subject(rng, (90, 120))
    kw = dict(garbage=None, min_area_frac=0.0003, max_hole_frac=0.002, frame_shape=None, enclosed_frac=0.1)
    want = _subject_mask_reference(alpha, close_frac=0.05, frame=None, **kw)
    assert np.array_equal(cleanup.subject_mask(alpha, close_frac=0.05, **kw), want)
    empty = np.zeros((30, 40), np.float32)
    assert not cleanup.subject_mask(empty, min_area_frac=0.01, max_hole_frac=0.01).any()
    full = np.ones((30, 40), np.float32)  # no background at all: no hole to label
    got = cleanup.subject_mask(
        full,
        min_area_frac=0.01,
        max_hole_frac=0.01,
        enclosed_frac=0.1,
        close_frac=0.05,
        frame=np.zeros((30, 40, 3), np.uint8),
    )
    assert got.all()


# -- the closing by the disk's rectangles -------------------------------------------------------


@pytest.mark.parametrize("radius", [1, 5, cleanup.RECT_CLOSE_RADIUS - 1, cleanup.RECT_CLOSE_RADIUS, 17, 31])
def test_close_disk_equals_opencvs_closing(radius):
    rng = np.random.default_rng(radius)
    for trial in range(3):
        shape = (int(rng.integers(2 * radius, 6 * radius + 20)), int(rng.integers(radius, 5 * radius + 20)))
        mask = _blobs(rng, shape, sigma=1.0 + radius / 3, level=0.45 + 0.1 * trial)
        mask[0, :] = 1  # touching the border, where the zero border erodes
        want = cv2.morphologyEx(
            mask, cv2.MORPH_CLOSE, cleanup._disk(radius), borderType=cv2.BORDER_CONSTANT, borderValue=0
        )
        assert np.array_equal(cleanup.close_disk(mask, radius), want)


def test_disk_rectangles_cover_the_disk_exactly():
    for radius in range(1, 60):
        disk = cleanup._disk(radius)
        union = np.zeros_like(disk)
        for rect in cleanup._disk_rects(radius):
            rh, rw = rect.shape
            top, left = radius - rh // 2, radius - rw // 2
            union[top : top + rh, left : left + rw] = 1
        assert np.array_equal(union, disk), radius


# -- 16-bit labels only where they cannot overflow ----------------------------------------------


def test_label_type_is_16_bit_only_below_the_worst_case_count():
    # the most 4-connected pieces: a checkerboard; 8-connected: one pixel per 2x2 block
    for shape, conn in [((361, 362), 4), ((362, 362), 4), ((511, 511), 8), ((512, 512), 8), ((514, 512), 8)]:
        yy, xx = np.mgrid[: shape[0], : shape[1]]
        worst = ((yy + xx) % 2 == 0) if conn == 4 else ((yy % 2 == 0) & (xx % 2 == 0))
        n = cv2.connectedComponents(worst.astype(np.uint8), connectivity=conn, ltype=cv2.CV_32S)[0]
        if cleanup._label_type(worst, conn) == cv2.CV_16U:
            assert n <= 0xFFFF
            n16, lab16, st16, _ = cv2.connectedComponentsWithStats(
                worst.astype(np.uint8), connectivity=conn, ltype=cv2.CV_16U
            )
            n32, lab32, st32, _ = cv2.connectedComponentsWithStats(
                worst.astype(np.uint8), connectivity=conn, ltype=cv2.CV_32S
            )
            assert n16 == n32 and np.array_equal(lab16, lab32) and np.array_equal(st16, st32)
        else:
            assert n > 0xFFFF - 2 or shape == (514, 512)


# -- colour, spill, difference score, shift: the same float32 operations -----------------------


def _distance_reference(axes, frame):
    s_raw, t_raw = axes.st_raw(frame)
    r, g, b = cv2.split(frame)
    inv = cv2.LUT(cv2.max(cv2.max(r, g), b), _INV_BRIGHTNESS)
    along = np.float32(axes.chroma_len) - s_raw * inv
    np.maximum(along, 0.0, out=along)
    across = t_raw * inv
    out = cv2.magnitude(along, across, colour._aligned_like(along))  # see the test below
    return out * np.float32(1.0 / axes.chroma_len)


@pytest.mark.parametrize("key", [(0, 200, 0), (20, 60, 230), (90, 180, 70)])
def test_distance_on_windows_and_colour_lists(key):
    rng = np.random.default_rng(7)
    frame = rng.integers(0, 256, (60, 90, 3), dtype=np.uint8)
    axes = KeyAxes(key)
    for x in (frame, frame[5:50, 11:73], frame.reshape(-1, 1, 3)):
        got, want = axes.distance(x), _distance_reference(axes, np.ascontiguousarray(x))
        assert got.shape == want.shape and got.dtype == want.dtype and np.array_equal(got, want)


def test_distance_does_not_depend_on_where_its_output_lands():
    # cv2.magnitude rounds a few values' last bit by its output's address (mod 32 bytes here):
    # distance gives it an aligned output, so the same frame always gives the same alpha
    rng = np.random.default_rng(3)  # values where the two roundings differ (data-dependent)
    a = rng.standard_normal((45, 62)).astype(np.float32)
    b = rng.standard_normal((45, 62)).astype(np.float32)
    buf = np.empty(a.size + 64, np.float32)
    start = (-buf.ctypes.data % 64) // 4
    moved = [
        cv2.magnitude(a, b, buf[start + k : start + k + a.size].reshape(a.shape)).copy() for k in range(16)
    ]
    assert any(not np.array_equal(m, moved[0]) for m in moved)  # the premise: it does depend
    axes = KeyAxes((0, 200, 0))
    frame = rng.integers(0, 256, (60, 90, 3), dtype=np.uint8)
    first = axes.distance(frame[3:57, 5:80])
    for size in range(1, 40):
        clutter = [np.empty(size * 7 + k, np.float32) for k in range(3)]  # shift the allocator about
        assert np.array_equal(axes.distance(frame[3:57, 5:80]), first)
        del clutter


def _spill_reference(f, alpha, axes):
    import math

    from videoloop.matte import chroma as ch

    s_raw, t_raw = axes.st_raw(f)
    gentle = np.maximum(s_raw - np.abs(t_raw) * np.float32(1.0 / ch.SQRT3), 0.0)
    rows = np.flatnonzero((alpha > 0.5).any(axis=1))
    if rows.size == 0:
        return gentle
    band = max(3.0, ch.EDGE_SPILL_FRAC * float(rows[-1] - rows[0] + 1))
    solid = np.ascontiguousarray(alpha > 0.5, dtype=np.uint8)
    if solid.all():
        return gentle
    dist = cv2.distanceTransform(solid, cv2.DIST_L2, 3)
    near_edge = np.clip(4.0 - dist * np.float32(4.0 / band), 0.0, 1.0)
    toward_skin = np.float32(1.0 if math.sin(math.radians(ch.SKIN_HUE_DEG - axes.hue)) >= 0 else -1.0)
    brightness = f.max(axis=2) + np.float32(ch.EPS)
    warm = np.clip(toward_skin * t_raw / (brightness * np.float32(ch.WARM_CHROMA)), 0.0, 1.0)
    strong = np.maximum(s_raw, 0.0)
    return gentle + near_edge * warm * (strong - gentle)


def test_spill_to_remove_and_unspill_edge_cases():
    rng = np.random.default_rng(11)
    axes = KeyAxes((10, 210, 30))
    f = rng.uniform(0, 255, (50, 70, 3)).astype(np.float32)
    soft = cv2.GaussianBlur(_blobs(rng, (50, 70), 4.0).astype(np.float32), (0, 0), 1.5)
    for alpha in (soft, np.zeros((50, 70), np.float32), np.ones((50, 70), np.float32), soft * 0.4):
        assert np.array_equal(spill_to_remove(f, alpha, axes), _spill_reference(f, alpha, axes))
    frame = rng.integers(0, 256, (50, 70, 3), dtype=np.uint8)
    assert np.array_equal(unspill(frame, np.zeros((50, 70), np.float32), axes), frame)
    one = np.zeros((50, 70), np.float32)
    one[0, 69] = 0.5  # a single edge pixel in a corner: the box reaches the sides
    out = unspill(frame, one, axes)
    assert np.array_equal(out[20:, :50], frame[20:, :50]) and not np.array_equal(out, frame)


def _score_reference(bg, frame, window=None, gain=None):
    win = (slice(None), slice(None)) if window is None else window
    bw, bb = bg._bw[win], bg._bb[win]
    inv = bg._inv_sigma_img[win]
    if gain is not None:
        inv = inv / np.asarray(gain, np.float32).reshape(1, 1, 3)
    iw = cv2.multiply(frame.astype(np.float32), inv)
    ones = np.ones((1, 3), np.float32)
    ib = cv2.transform(cv2.multiply(iw, bw), ones)
    ii = cv2.transform(cv2.multiply(iw, iw), ones)
    beta = ib / bb
    chroma2 = np.maximum(ii - beta * ib, 0.0)
    out_of_range = np.maximum(np.float32(bg.shadow_floor) - beta, 0.0) + np.maximum(beta - 1.0, 0.0)
    bright = bg._bnorm[win] * out_of_range
    return np.sqrt(chroma2 + bright * bright).astype(np.float32, copy=False)


def test_difference_score_and_its_moved_background():
    rng = np.random.default_rng(5)
    image = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    bg = DifferenceBackground(image, (2.0, 3.0, 1.5), shadow_floor=0.4)
    frame = np.clip(image.astype(np.int16) + rng.integers(-40, 40, image.shape), 0, 255).astype(np.uint8)
    frame[10:30, 20:40] = (image[10:30, 20:40] * 0.6).astype(np.uint8)  # a shadow
    win = (slice(5, 40), slice(9, 50))
    assert np.array_equal(bg.score(frame), _score_reference(bg, frame))
    assert np.array_equal(
        bg.score(frame[win], window=win, gain=(1.1, 0.9, 1.0)),
        _score_reference(bg, frame[win], win, (1.1, 0.9, 1.0)),
    )
    moved = bg.shifted(1.5, -0.75)
    fresh = DifferenceBackground(moved.image, bg.sigma, shadow_floor=bg.shadow_floor)
    assert np.array_equal(moved.score(frame), fresh.score(frame))


def _frame_shift_reference(frame, background):
    grey = lambda x: cv2.cvtColor(x, cv2.COLOR_RGB2GRAY).astype(np.float32)  # noqa: E731
    a, b = grey(background), grey(frame)
    win = cv2.createHanningWindow((a.shape[1], a.shape[0]), cv2.CV_32F)
    dx = dy = 0.0
    for _ in range(3):
        moved = shift_image(a, dx, dy) if (dx or dy) else a
        far = cv2.dilate((np.abs(b - moved) > 24.0).astype(np.uint8), np.ones((5, 5), np.uint8))
        (dx, dy), _ = cv2.phaseCorrelate(a, np.where(far > 0, moved, b), win)
    return float(dx), float(dy)


def test_frame_shift_from_a_made_reference():
    rng = np.random.default_rng(2)
    bg = cv2.GaussianBlur(rng.integers(0, 255, (72, 96, 3), dtype=np.uint8), (0, 0), 2)
    ref = ShiftReference(bg)
    for dx, dy in [(0.0, 0.0), (1.4, -2.2), (-3.0, 0.6)]:
        frame = shift_image(bg, dx, dy)
        frame[20:50, 30:60] = (200, 40, 90)  # a subject, left out of the estimate
        want = _frame_shift_reference(frame, bg)
        assert ref.shift_of(frame) == want == frame_shift(frame, bg)


def test_holes_at_exactly_the_size_limits():
    # a hole of exactly max_hole_frac of the frame is not filled, nor one of exactly
    # enclosed_frac of the subject (both limits are strict), one pixel less is
    alpha = np.zeros((100, 100), np.float32)
    alpha[20:80, 30:70] = 1.0  # 2400 px
    alpha[30:33, 40:43] = 0.0  # 9 px: max_hole_frac 0.0009 of 100x100 is 9.0
    alpha[50:52, 40:42] = 0.0  # 4 px: filled as a small hole
    alpha[60:62, 50:55] = 0.0  # 10 px
    frame = np.full((100, 100, 3), 30, np.uint8)
    frame[20:80, 30:70] = (150, 90, 60)  # the holes have the body's colour: ambiguous when candidates
    enclosed = 9 / 2381  # of the 2381 px after the small hole is filled: exactly 9.0
    assert enclosed * 2381.0 == 9.0
    kw = dict(
        garbage=None,
        min_area_frac=0.0003,
        max_hole_frac=0.0009,
        frame_shape=(100, 100),
        enclosed_frac=enclosed,
        close_frac=0.0,
        frame=frame,
    )
    got = cleanup.subject_mask(alpha, **kw)
    assert np.array_equal(got, _subject_mask_reference(alpha, **kw))
    assert got[50:52, 40:42].all() and not got[30:33, 40:43].any() and not got[60:62, 50:55].any()
    kw["enclosed_frac"] = 10.5 / 2381  # now the 9 and 10 px holes are candidates, and filled
    got = cleanup.subject_mask(alpha, **kw)
    assert np.array_equal(got, _subject_mask_reference(alpha, **kw)) and got[20:80, 30:70].all()


@pytest.mark.parametrize("outer", [80, 200])
def test_ambiguous_ring_reaches_three_pixels_past_the_pieces(outer):
    # the ring is the body within 3 px of a piece: its far part decides here
    kept = np.zeros((40, 40), np.uint8)
    kept[5:35, 5:35] = 1
    cand = np.zeros_like(kept)
    cand[18:23, 18:23] = 1
    kept[cand > 0] = 0
    frame = np.zeros((40, 40, 3), np.uint8)
    frame[...] = outer  # the ring 2-3 px out (and the rest of the body)
    frame[17:24, 17:24] = 150  # the ring 1 px out
    frame[18:23, 18:23] = 100  # the piece
    got = cleanup._ambiguous(kept, cand, frame)
    # all of the ring: about (24 x 150 + 56 x 80) / 80 = 101, close to the piece's 100; with 200 far
    assert bool(got[20, 20]) == (outer == 80)
    assert got.sum() == (25 if outer == 80 else 0)
