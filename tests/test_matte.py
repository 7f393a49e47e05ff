"""The matte stage: chroma key, difference matte, cleanup, unspill, metrics.

Synthetic walkers (``samples.synthetic``) come with their true alpha, clean
plate and a cast shadow that is not subject, so the mattes are scored with
the alphamatting.com SAD and MSE over whole frames. Bounds (per 240x180
frame, walker area about 1700 px): chroma SAD <= 0.06 and MSE <= 3e-4,
difference SAD <= 0.07 and MSE <= 4e-4. Measured when written: chroma
0.020-0.027 / 0.7-1.3e-4, difference 0.031-0.037 / 1.6-2.3e-4; an inverted
matte scores 43 and a matte that keeps the shadow 0.4.

Real clips in ../shared/data are used when present (skipped otherwise).
"""

from __future__ import annotations

import dataclasses
import functools
import json

import cv2
import numpy as np
import pytest

from samples.synthetic import SCREEN_RGB, WalkerSpec, render_walker
from tests.conftest import shared
from videoloop.errors import InputUnreadable
from videoloop.matte import MatteConfig, MatteError, estimate_key, fit_matte, matte_error, parse_key
from videoloop.matte.chroma import EDGE_SPILL_FRAC, border_pixels
from videoloop.matte.colour import chroma, hue_deg

CHROMA_SAD, CHROMA_MSE = 0.06, 3e-4
DIFF_SAD, DIFF_MSE = 0.07, 4e-4
N_FRAMES = 32


@functools.cache
def clip(background="green", clothes="light", **extra):
    """A 240x180 walker crossing the frame in two 16-frame cycles."""
    spec = WalkerSpec(
        width=240,
        height=180,
        n_frames=N_FRAMES,
        period_frames=16,
        background=background,
        clothes=clothes,
        **extra,
    )
    return render_walker(spec)


def per_frame(alpha, truth) -> MatteError:
    err = matte_error(alpha, truth)
    return MatteError(sad=err.sad / len(alpha), mse=err.mse)


def shadow_region(c) -> np.ndarray:
    """Pixels the cast shadow darkens by 20 % or more, away from the subject."""
    lum = c.frames.astype(np.float32).sum(-1)
    plate = c.background_plate.astype(np.float32).sum(-1)
    near = np.stack([cv2.dilate((a > 0).astype(np.uint8), np.ones((7, 7), np.uint8)) for a in c.alpha])
    return (lum < 0.8 * plate) & (near == 0)


# --- metrics ---------------------------------------------------------------


def test_matte_error_definitions():
    truth = np.zeros((20, 50), np.float32)
    truth[5:15, 10:30] = 1.0
    est = truth.copy()
    est[5:15, 10:20] = 0.5  # 100 pixels off by 0.5
    err = matte_error(est, truth)
    assert err.sad == pytest.approx(100 * 0.5 / 1000)
    assert err.mse == pytest.approx(100 * 0.25 / 1000)
    assert matte_error(truth, truth) == MatteError(0.0, 0.0)
    assert matte_error((truth * 255).astype(np.uint8), truth).sad == 0.0
    with pytest.raises(ValueError, match="truth"):
        matte_error(est, truth[:10])


# --- config ----------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value",
    [
        ("method", "magic"),
        ("key", "purple"),
        ("key", (0, 300, 0)),
        ("key", "#12345"),
        ("key", "#808080"),
        ("key", True),
        ("inner", -1.0),
        ("outer", float("nan")),
        ("min_area_frac", 0.9),
        ("max_hole_frac", -0.1),
        ("margin_frac", 0.5),
        ("edge_frac", "wide"),
        ("shadow_floor", 1.5),
        ("despill", "yes"),
        ("background", np.zeros((4, 4), np.uint8)),
        ("background", np.zeros((4, 4, 3), np.float32)),
    ],
)
def test_config_rejects_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        MatteConfig(**{field: value})


def test_config_normalises_keys_and_orders_tolerances():
    assert MatteConfig(key="#00FF00").key == (0, 255, 0)
    assert MatteConfig(key="Blue").key == "blue"
    assert parse_key([10, 20, 30]) == (10, 20, 30)
    with pytest.raises(ValueError, match="outer"):
        MatteConfig(inner=0.5, outer=0.4)
    with pytest.raises(ValueError, match="outer"):
        MatteConfig(inner=0.6).tolerances("chroma")  # default outer 0.55
    cfg = MatteConfig(background=np.zeros((8, 8, 3), np.uint8))
    assert cfg == MatteConfig()  # the plate is not compared
    assert not cfg.background.flags.writeable


def test_fit_rejects_bad_samples():
    with pytest.raises(ValueError, match="samples"):
        fit_matte(np.zeros((10, 10, 3), np.uint8), MatteConfig())
    with pytest.raises(ValueError, match="samples"):
        fit_matte(np.zeros((2, 10, 10, 3), np.float32), MatteConfig())
    with pytest.raises(ValueError, match="config"):
        fit_matte(np.zeros((2, 10, 10, 3), np.uint8), {"method": "chroma"})


# --- chroma ----------------------------------------------------------------


@pytest.mark.parametrize("background", ["green", "blue"])
@pytest.mark.parametrize("clothes", ["light", "dark"])
def test_chroma_matte_within_bounds(background, clothes):
    c = clip(background, clothes)
    model = fit_matte(c.frames[::2], MatteConfig())
    assert model.method == "chroma"
    alpha = model.alpha_batch(c.frames)
    assert alpha.dtype == np.float32 and alpha.shape == c.alpha.shape
    assert 0.0 <= alpha.min() and alpha.max() <= 1.0
    err = per_frame(alpha, c.alpha)
    assert err.sad <= CHROMA_SAD and err.mse <= CHROMA_MSE, err
    # the bounds can fail: an inverted matte and a matte that keeps the shadow
    assert per_frame(1.0 - alpha, c.alpha).sad > 100 * CHROMA_SAD
    with_shadow = np.maximum(alpha, shadow_region(c).astype(np.float32))
    assert per_frame(with_shadow, c.alpha).sad > 2 * CHROMA_SAD


def test_chroma_shadow_is_background():
    c = clip("green")
    shadow = shadow_region(c)
    assert shadow.sum() > 500  # the clip has a real shadow
    alpha = fit_matte(c.frames[::2], MatteConfig()).alpha_batch(c.frames)
    assert alpha[shadow].max() < 0.05
    # the box bottom is at the feet, not below them on the shadow
    for a, box in zip(alpha[::4], c.boxes[::4]):
        rows = np.flatnonzero(a.max(axis=1) >= 0.5)
        assert abs((rows[-1] + 1) - box.bottom) <= 1


@pytest.mark.parametrize("background", ["green", "blue"])
def test_key_is_estimated_from_the_borders(background):
    c = clip(background)
    truth = np.median(border_pixels(c.background_plate[None]), axis=0)
    samples = c.frames[::2].copy()
    samples[::2, :12, 100:160] = (200, 40, 40)  # a red subject crossing the top border
    model = fit_matte(samples, MatteConfig())
    key = np.array(model.key.rgb, float)
    assert np.abs(key - truth).max() <= 4
    nominal = chroma(SCREEN_RGB[background])
    assert abs(model.key.hue_deg - float(hue_deg(nominal))) < 2.0
    desc = model.describe()
    assert desc["key"] == model.key.hex and desc["key_hue"] == background
    # a given key is used as it is, and 'auto' checks it against the borders
    given = fit_matte(samples, MatteConfig(method="chroma", key=(10, 200, 30)))
    assert given.key.rgb == (10, 200, 30)
    other = {"green": "#2050c0", "blue": "#30a040"}[background]
    # a key that the borders do not match: auto scores the mattes without a screen instead
    assert fit_matte(samples, MatteConfig(key=other)).method in ("difference", "backdrop", "mog2", "knn")


def test_named_key_restricts_the_hue():
    c = clip("green")
    assert fit_matte(c.frames[::4], MatteConfig(key="green")).key.hue_name == "green"
    # no blue on the borders: the nominal blue, said so
    blue = estimate_key(border_pixels(c.frames[::4]), hue="blue")
    assert blue.rgb == (0, 0, 255) and not blue.found


@pytest.mark.parametrize(
    "background, method, words",
    [
        ("green", "chroma", "saturated green"),
        ("blue", "chroma", "saturated blue"),
        ("textured", "difference", "not a uniform"),
        ("plain", "difference", "not a uniform"),
    ],
)
def test_auto_picks_and_says_why(background, method, words):
    model = fit_matte(clip(background).frames[::2], MatteConfig(method="auto"))
    assert model.method == method
    desc = model.describe()
    assert desc["method"] == method and words in desc["picked"]
    json.dumps(desc)


def test_auto_with_a_plate_is_difference():
    c = clip("green")
    model = fit_matte(c.frames[::2], MatteConfig(background=c.background_plate))
    assert model.method == "difference" and "plate" in model.describe()["picked"]


def test_chroma_on_grey_borders_warns_and_uses_green():
    c = clip("plain")
    with pytest.warns(UserWarning, match="no saturated colour"):
        model = fit_matte(c.frames[::4], MatteConfig(method="chroma"))
    assert model.key.rgb == (0, 255, 0)


def test_unspill_removes_the_screen_from_edges():
    spec = dict(shadow=False, flicker=0.0)
    c, grey = clip("green", **spec), clip("plain", **spec)  # same walker, same noise
    model = fit_matte(c.frames[::2], MatteConfig())

    def edge_cast(colours, t, alpha):
        comp = colours.astype(np.float32) * alpha[..., None] + 128.0 * (1 - alpha[..., None])
        ref = grey.frames[t].astype(np.float32)
        edge = (c.alpha[t] > 0.05) & (c.alpha[t] < 0.95)
        cast = comp[..., 1] - np.maximum(comp[..., 0], comp[..., 2])
        cast_ref = ref[..., 1] - np.maximum(ref[..., 0], ref[..., 2])
        return float((cast - cast_ref)[edge].mean()), float(np.abs(comp - ref)[edge].mean())

    for t in (3, 11, 20):
        frame = c.frames[t]
        alpha = model.alpha(frame)
        raw_cast, raw_err = edge_cast(frame, t, alpha)
        cast, err = edge_cast(model.unspill(frame, alpha), t, alpha)
        assert raw_cast > 10 and abs(cast) < 3
        assert err < raw_err / 2 and err < 5
    assert model.unspill(frame, alpha).dtype == np.uint8
    off = fit_matte(c.frames[::2], MatteConfig(despill=False))
    assert np.array_equal(off.unspill(frame, alpha), frame)


# --- difference ------------------------------------------------------------


@pytest.mark.parametrize("plate", [True, False], ids=["plate", "median"])
@pytest.mark.parametrize("clothes", ["light", "dark"])
def test_difference_matte_within_bounds(plate, clothes):
    c = clip("textured", clothes)
    cfg = MatteConfig(
        method="difference", background=c.background_plate if plate else None, background_name="plate.png"
    )
    model = fit_matte(c.frames[::2], cfg)
    desc = model.describe()
    assert desc["background"] == ("plate" if plate else "median of 16 frames")
    alpha = model.alpha_batch(c.frames)
    err = per_frame(alpha, c.alpha)
    assert err.sad <= DIFF_SAD and err.mse <= DIFF_MSE, err
    assert alpha[shadow_region(c)].max() < 0.05
    # counting the shadow as subject (no shadow tolerance) breaks the bounds
    broken = fit_matte(c.frames[::2], dataclasses.replace(cfg, shadow_floor=1.0))
    assert per_frame(broken.alpha_batch(c.frames), c.alpha).sad > 2 * DIFF_SAD
    frame = c.frames[5]
    assert np.array_equal(model.unspill(frame, alpha[5]), frame)


def test_plate_of_another_shape():
    c = clip("textured")
    big = cv2.resize(c.background_plate, (480, 360), interpolation=cv2.INTER_CUBIC)
    model = fit_matte(c.frames[::2], MatteConfig(method="difference", background=big))
    assert per_frame(model.alpha_batch(c.frames), c.alpha).sad <= DIFF_SAD
    wide = np.zeros((180, 300, 3), np.uint8)
    with pytest.raises(InputUnreadable, match="aspect ratio"):
        fit_matte(c.frames[::2], MatteConfig(method="difference", background=wide, background_name="p.png"))


# --- cleanup ---------------------------------------------------------------


def test_specks_removed_and_small_holes_filled():
    c = clip("green")
    frames = c.frames.copy()
    rng = np.random.default_rng(1)
    ys, xs = rng.integers(5, 170, 40), rng.integers(5, 230, 40)
    frames[:, ys, xs] = (200, 60, 150)  # one-pixel specks
    t = 8
    box = c.boxes[t]
    cy, cx = box.top + box.height // 3, (box.left + box.right) // 2
    frames[t, cy : cy + 2, cx : cx + 2] = SCREEN_RGB["green"]  # a key-coloured fleck on the torso
    model = fit_matte(frames[::2], MatteConfig())
    alpha = model.alpha(frames[t])
    far = cv2.dilate((c.alpha[t] > 0).astype(np.uint8), np.ones((9, 9), np.uint8)) == 0
    assert alpha[ys, xs][far[ys, xs]].max() == 0.0
    assert alpha[cy : cy + 2, cx : cx + 2].min() == 1.0
    # without cleanup both would stay
    raw = fit_matte(frames[::2], MatteConfig(min_area_frac=0.0, max_hole_frac=0.0)).alpha(frames[t])
    assert raw[ys, xs][far[ys, xs]].max() > 0.5
    assert raw[cy : cy + 2, cx : cx + 2].min() < 0.5


def test_fringe_where_the_screen_ends_is_discarded_but_the_subject_at_the_edge_is_kept():
    c = clip("green", start_x_frac=1.02)  # enters at the right edge, walking left
    frames = c.frames.copy()
    frames[:, :, :6] = (120, 110, 100)  # the studio beyond the screen, left edge
    frames[:, :3, :] = (90, 90, 95)  # and a lamp bar along the top
    model = fit_matte(frames[::2], MatteConfig())
    assert model.method == "chroma"
    assert model.describe()["garbage_frac"] > 0.02
    alpha = model.alpha_batch(frames)
    assert alpha[:, :, :6].max() == 0.0 and alpha[:, :3].max() == 0.0
    cut = [t for t in range(N_FRAMES) if c.alpha[t, :, -1].max() > 0.9]
    assert cut, "the walker should be cut by the right edge in some frames"
    for t in cut:
        assert alpha[t, :, -1].max() > 0.9  # kept where it touches the edge
    assert per_frame(alpha, c.alpha).sad <= CHROMA_SAD
    # with no margin the off-screen strips are subject
    off = fit_matte(frames[::2], MatteConfig(margin_frac=0.0)).alpha(frames[0])
    assert off[:, :6].mean() > 0.5


# --- any resolution, batches, none -------------------------------------------


@pytest.mark.parametrize("background", ["green", "textured"])
def test_fit_small_apply_large(background):
    spec = WalkerSpec(width=480, height=360, n_frames=8, period_frames=16, background=background)
    big = render_walker(spec)
    small = np.stack([cv2.resize(f, (240, 180), interpolation=cv2.INTER_AREA) for f in big.frames])
    cfg = MatteConfig(background=big.background_plate if background == "textured" else None)
    model = fit_matte(small, cfg)
    for t in (1, 6):
        a_big = model.alpha(big.frames[t])
        a_small = model.alpha(small[t])
        assert a_big.shape == (360, 480)
        upscaled = cv2.resize(a_small, (480, 360), interpolation=cv2.INTER_LINEAR)
        assert np.abs(a_big - upscaled).mean() < 0.01
        # twice the outline of the small frame: twice the per-frame bound
        assert matte_error(a_big, big.alpha[t]).sad <= 2 * (
            DIFF_SAD if background == "textured" else CHROMA_SAD
        )
    with pytest.raises(ValueError, match="aspect"):
        model.alpha(np.zeros((100, 300, 3), np.uint8))


def test_alpha_batch_equals_per_frame_and_checks_input():
    c = clip("green")
    model = fit_matte(c.frames[::2], MatteConfig())
    batch = model.alpha_batch(c.frames[:5])
    for k in range(5):
        assert np.array_equal(batch[k], model.alpha(c.frames[k]))
    with pytest.raises(ValueError, match="frame"):
        model.alpha(c.frames[0].astype(np.float32))
    with pytest.raises(ValueError, match="frames"):
        model.alpha_batch(c.frames[0])
    with pytest.raises(ValueError, match="alpha"):
        model.unspill(c.frames[0], batch[0][:10])


def test_method_none():
    c = clip("green")
    model = fit_matte(c.frames[::4], MatteConfig(method="none"))
    assert model.method == "none" and model.describe()["method"] == "none"
    assert np.all(model.alpha(c.frames[0]) == 1.0)
    assert np.array_equal(model.unspill(c.frames[0], np.ones((180, 240), np.float32)), c.frames[0])


# --- real clips (skipped without ../shared/data) ----------------------------


def read_video(path, *, every=1, max_side=None, keep=()):
    """Frames of a video with PyAV: every `every`-th (downscaled) plus `keep` at full size."""
    av = pytest.importorskip("av")
    small, full = [], {}
    with av.open(str(path)) as container:
        for i, frame in enumerate(container.decode(video=0)):
            if i % every and i not in keep:
                continue
            rgb = frame.to_ndarray(format="rgb24")
            if i in keep:
                full[i] = rgb
            if i % every == 0:
                if max_side and max(rgb.shape[:2]) > max_side:
                    s = max_side / max(rgb.shape[:2])
                    size = (round(rgb.shape[1] * s), round(rgb.shape[0] * s))
                    rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
                small.append(rgb)
    return np.stack(small), full


def test_real_izzy90_shadow_beside_the_feet_is_background():
    frames, full = read_video(shared("video/greenscreen/izzy90_INPUT.avi"), every=2, max_side=640, keep=(41,))
    model = fit_matte(frames, MatteConfig())
    assert model.method == "chroma" and model.key.hue_name == "green"
    frame = full[41]
    alpha = model.alpha(frame)
    rows = np.flatnonzero(alpha.max(axis=1) >= 0.5)
    cols = np.flatnonzero(alpha.max(axis=0) >= 0.5)
    feet = rows[-1] + 1
    # the shadow: a band of darkened screen right of the feet, down to below them
    band = frame[feet - 20 : feet + 15, cols[-1] + 20 :]
    shadow = band[..., 1] < 200
    assert shadow.sum() > 2000
    assert alpha[feet - 20 : feet + 15, cols[-1] + 20 :][shadow].max() < 0.05
    assert 640 <= feet <= 662  # the soles, not the shadow's lower edge
    assert cols[-1] - cols[0] <= 300  # a walking man, not man and shadow
    assert 260 <= rows[-1] - rows[0] <= 560  # a whole man, not a strip of floor


def test_real_frostofree_silhouette_against_its_mixing_truth():
    frames, full = read_video(
        shared("video/greenscreen/frostofree_greenscreen.mp4"), every=12, max_side=640, keep=(40, 200)
    )
    model = fit_matte(frames, MatteConfig())
    assert model.method == "chroma"
    # a pure black figure on a flat screen: alpha = 1 - G / G_screen exactly
    green = float(model.key.rgb[1])
    for t in (40, 200):
        small = cv2.resize(full[t], (640, 360), interpolation=cv2.INTER_AREA)
        truth = np.clip(1.0 - small[..., 1].astype(np.float32) / green, 0.0, 1.0)
        err = matte_error(model.alpha(small), truth)
        assert err.sad <= 0.15 and err.mse <= 5e-5, err
        binary = matte_error((truth >= 0.5).astype(np.float32), truth)
        assert err.sad < binary.sad / 3


@pytest.mark.parametrize("plate", [True, False], ids=["plate", "median"])
def test_real_casia_difference(plate):
    frames, _ = read_video(shared("video/casia_b/001-nm-01-090.avi"), every=3)
    cfg = MatteConfig()
    if plate:
        bg, _ = read_video(shared("video/casia_b/001-bkgrd-090.avi"), every=5)
        cfg = MatteConfig(background=np.median(bg, axis=0).astype(np.uint8), background_name="bkgrd")
    model = fit_matte(frames, cfg)
    assert model.method == "difference"
    walker_frames = [k for k in range(len(frames)) if 46 <= 3 * k <= 98]
    for k in walker_frames[::3]:
        alpha = model.alpha(frames[k])
        n, labels, stats, _ = cv2.connectedComponentsWithStats((alpha >= 0.5).astype(np.uint8))
        biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        height = stats[biggest, cv2.CC_STAT_HEIGHT]
        assert 125 <= height <= 160  # head to feet, about 145 px
        assert stats[biggest, cv2.CC_STAT_AREA] >= 0.85 * (alpha >= 0.5).sum()
        assert (alpha >= 0.5).mean() < 0.06


# --- a window of the frame (the analysis pass) -----------------------------


def _window_around(alpha, pad):
    from videoloop.track import Box, box_from_alpha

    box, _ = box_from_alpha(alpha)
    h, w = alpha.shape
    return Box(
        max(0, box.top - pad), max(0, box.left - pad), min(h, box.bottom + pad), min(w, box.right + pad)
    )


@pytest.mark.parametrize("background,method", [("green", "chroma"), ("textured", "difference")])
def test_alpha_in_a_window_equals_the_whole_frames(background, method):
    c = clip(background)
    model = fit_matte(c.frames[::2], MatteConfig(method=method))
    for t in (2, 9, 17, 30):
        frame = c.frames[t]
        whole = model.alpha(frame)
        win = _window_around(whole, 12)
        sub = model.alpha_in(frame, win)
        assert sub.shape == (win.height, win.width)
        assert model.window_is_clear(sub, win, frame.shape[:2])
        if method == "chroma":  # the textured plate's noise leaves specks anywhere
            assert not model.anything_outside(frame, win)
        assert np.array_equal(sub, whole[win.top : win.bottom, win.left : win.right])
        # a window that cuts through the subject is not clear
        cut = dataclasses.replace(win, right=win.left + win.width // 2)
        assert not model.window_is_clear(model.alpha_in(frame, cut), cut, frame.shape[:2])


@pytest.mark.parametrize("background,method", [("green", "chroma"), ("textured", "difference")])
def test_anything_outside_sees_a_new_piece_far_from_the_window(background, method):
    c = clip(background)
    model = fit_matte(c.frames[::2], MatteConfig(method=method))
    frame = c.frames[4].copy()
    win = _window_around(model.alpha(frame), 12)
    # a 10x10 red square where the window is not (a ball thrown into view)
    far_left = win.left > frame.shape[1] // 2
    cols = slice(5, 15) if far_left else slice(frame.shape[1] - 15, frame.shape[1] - 5)
    frame[20:30, cols] = (220, 30, 30)
    assert model.anything_outside(frame, win)
    assert model.alpha(frame)[20:30, cols].min() > 0.5  # and the whole-frame matte keeps it


def test_premultiplied_matches_unspill_on_the_subject():
    c = clip("green", shadow=False, flicker=0.0)
    model = fit_matte(c.frames[::2], MatteConfig())
    frame = c.frames[7]
    alpha = model.alpha(frame)
    pm = model.premultiplied(frame, alpha)
    assert pm.dtype == np.float32 and pm.shape == frame.shape
    assert np.all(pm >= 0) and np.all(pm <= 255.0 * alpha[..., None] + 1e-3)
    # opaque and past the edge band, where unspill lowers a warm colour's key further
    inner = cv2.distanceTransform((alpha > 0.5).astype(np.uint8), cv2.DIST_L2, 3)
    band = EDGE_SPILL_FRAC * np.ptp(np.flatnonzero((alpha > 0.5).any(axis=1)))
    opaque = (alpha >= 1.0) & (inner > band + 1)
    assert opaque.sum() > 100
    ref = model.unspill(frame, alpha).astype(np.float32)
    assert np.abs(pm[opaque] - ref[opaque]).max() <= 1.0
    assert np.all(pm[alpha <= 0] == 0)
    # the screen is gone from the edges: composited on grey they match the
    # same walker filmed on grey (as in the unspill test above)
    grey = clip("plain", shadow=False, flicker=0.0).frames[7].astype(np.float32)
    edge = (c.alpha[7] > 0.05) & (c.alpha[7] < 0.95)
    a = alpha[..., None]

    def cast_and_error(comp):
        cast = comp[..., 1] - np.maximum(comp[..., 0], comp[..., 2])
        cast_ref = grey[..., 1] - np.maximum(grey[..., 0], grey[..., 2])
        return float((cast - cast_ref)[edge].mean()), float(np.abs(comp - grey)[edge].mean())

    raw_cast, raw_err = cast_and_error(frame * a + 128.0 * (1 - a))
    cast, err = cast_and_error(pm + 128.0 * (1 - a))
    assert raw_cast > 10 and abs(cast) < 3
    assert err < raw_err / 2 and err < 6
    off = fit_matte(c.frames[::2], MatteConfig(despill=False))
    assert np.allclose(off.premultiplied(frame, alpha), frame * alpha[..., None])
