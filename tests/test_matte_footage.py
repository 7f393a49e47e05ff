"""Mattes without a screen on the footage people have (issue 12): backdrop key, exposure, jitter,
subtractors, holes, the auto candidates and their scores."""

import numpy as np
import pytest

from samples.footage import make_footage
from samples.synthetic import WalkerSpec, render_walker
from videoloop.matte import MatteConfig, fit_matte, matte_error
from videoloop.track import Box


@pytest.fixture(scope="module")
def black():
    return make_footage("inplace_black", n_frames=52)


@pytest.fixture(scope="module")
def white():
    return make_footage("inplace_white", n_frames=52)


def _err(model, clip, step=4):
    return matte_error(model.alpha_batch(clip.frames[::step]), clip.alpha[::step])


@pytest.mark.parametrize("which", ["black", "white"])
def test_backdrop_key_holds_where_the_subject_never_leaves_its_spot(which, request):
    clip = request.getfixturevalue(which)
    samples = clip.frames[::2]
    auto = fit_matte(samples, MatteConfig())
    assert auto.method == "backdrop", auto.picked
    assert "backdrop scored best" in auto.picked
    methods = {c["method"] for c in auto.candidates}
    assert {"difference", "backdrop", "mog2", "chroma"} <= methods
    err = _err(auto, clip)
    median = _err(fit_matte(samples, MatteConfig(method="difference")), clip)
    # matte error against the truth (dark on dark, light on light)
    assert err.mse < 0.0004, err
    assert err.mse < median.mse / 2, (err, median)


def test_backdrop_windowed_matte_equals_the_whole_frame(black):
    model = fit_matte(black.frames[::2], MatteConfig(method="backdrop"))
    frame = black.frames[7]
    whole = model.alpha(frame)
    ys, xs = np.nonzero(whole > 0)
    win = Box(max(0, ys.min() - 20), max(0, xs.min() - 20), ys.max() + 21, xs.max() + 21)
    part = model.alpha_in(frame, win)
    assert model.window_is_clear(part, win, frame.shape[:2])
    assert np.array_equal(part, whole[win.top : win.bottom, win.left : win.right])


@pytest.fixture(scope="module")
def flicker():
    spec = WalkerSpec(
        width=200, height=150, n_frames=40, background="textured", flicker=0.15, noise_sigma=2.0, seed=2
    )
    return render_walker(spec)


def test_exposure_flicker_is_divided_out(flicker):
    samples = flicker.frames[::2]
    on = fit_matte(samples, MatteConfig(method="difference"))
    off = fit_matte(samples, MatteConfig(method="difference", exposure="off"))
    assert on.describe()["exposure_corrected"] and not off.describe()["exposure_corrected"]
    e_on, e_off = _err(on, flicker, 2), _err(off, flicker, 2)
    assert e_on.mse < 0.6 * e_off.mse, (e_on, e_off)
    # the coarse look and the windowed matte use the same gain: windowed == whole
    frame = flicker.frames[9]
    whole = on.alpha(frame)
    ys, xs = np.nonzero(whole > 0)
    win = Box(max(0, ys.min() - 15), max(0, xs.min() - 15), min(150, ys.max() + 16), min(200, xs.max() + 16))
    assert np.array_equal(on.alpha_in(frame, win), whole[win.top : win.bottom, win.left : win.right])


@pytest.fixture(scope="module")
def shaky():
    return make_footage("shaky", n_frames=40)


def test_a_shaking_tripod_is_followed(shaky):
    samples = shaky.frames[::2]
    on = fit_matte(samples, MatteConfig(method="difference"))
    off = fit_matte(samples, MatteConfig(method="difference", jitter="off"))
    assert on.describe()["jitter_corrected"] and not off.describe()["jitter_corrected"]
    e_on, e_off = _err(on, shaky), _err(off, shaky)
    assert e_on.mse < 0.5 * e_off.mse, (e_on, e_off)
    # a still camera is not "corrected"
    still = render_walker(WalkerSpec(width=200, height=150, n_frames=30, background="textured"))
    assert not fit_matte(still.frames[::2], MatteConfig(method="difference")).describe()["jitter_corrected"]


def test_mog2_learns_then_applies_without_learning():
    clip = render_walker(WalkerSpec(width=200, height=150, n_frames=40, background="textured", seed=5))
    model = fit_matte(clip.frames[::2], MatteConfig(method="mog2"))
    a1 = model.alpha(clip.frames[5])
    a2 = model.alpha(clip.frames[5])
    assert np.array_equal(a1, a2)  # applying does not learn: re-reading gives the same matte
    assert model.describe()["background"].startswith("mog2 learnt on 20 frames")
    err = _err(model, clip, 2)
    # coarser than the median difference (about 0.008 against 0.0002 here), but on the subject
    assert err.mse < 0.02, err
    hit = (a1 > 0.5) & (clip.alpha[5] > 0.5)
    assert hit.sum() > 0.6 * (clip.alpha[5] > 0.5).sum()


def _post_scene(with_subject: bool, gap: bool = False):
    """A grey wall with a dark post; a dark suit crosses the post (the CASIA case)."""
    plate = np.full((120, 160, 3), 170, np.uint8)
    plate[:, 72:78] = (40, 42, 40)  # the dark post
    frame = plate.copy()
    truth = np.zeros((120, 160), np.float32)
    if with_subject:
        frame[10:110, 60:90] = (42, 40, 44)  # the suit, as dark as the post
        truth[10:110, 60:90] = 1
        if gap:  # a real gap between arm and body: the wall shows through
            frame[50:60, 62:68] = plate[50:60, 62:68]
            truth[50:60, 62:68] = 0
    return plate, frame, truth


def test_holes_where_the_suit_crosses_a_dark_post_are_filled_and_real_gaps_stay():
    plate, frame, truth = _post_scene(True, gap=True)
    samples = np.stack([frame] * 6)
    cfg = MatteConfig(method="difference", background=plate)
    alpha = fit_matte(samples, cfg).alpha(frame)
    # the post's part across the body looks like the background, but the body is there
    assert alpha[15:105, 72:78].min() > 0.9
    assert alpha[52:58, 63:67].max() < 0.1  # the wall seen through the gap
    bare = fit_matte(
        samples, MatteConfig(method="difference", background=plate, enclosed_frac=0.0, close_frac=0.0)
    )
    assert bare.alpha(frame)[15:105, 72:78].min() < 0.1  # without the fill: a hole
    assert matte_error(alpha, truth).mse < matte_error(bare.alpha(frame), truth).mse


def test_auto_falls_back_to_the_whole_frame_only_when_the_clip_changes_as_a_whole():
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (8, 60, 80, 3), dtype=np.uint8)
    frames = np.concatenate([base, base, base])  # photographs that cycle, no subject to cut out
    model = fit_matte(frames, MatteConfig())
    assert model.method == "none" and "no matte is plausible" in model.picked
    assert model.describe()["candidates"][-1]["method"] == "none"
    # nothing moves at all: no subject (the difference matte says so), not a whole-frame "loop"
    still = np.repeat(base[:1], 12, axis=0)
    assert fit_matte(still, MatteConfig()).method == "difference"


@pytest.fixture(scope="module")
def shaky_h264(tmp_path_factory):
    """The whole ``shaky`` class through H.264 (crf 23, preset medium, as ``evaluation.deblock`` encodes it)."""
    from samples.make_samples import write_h264

    clip = make_footage("shaky")
    path = tmp_path_factory.mktemp("shaky") / "shaky.mp4"
    write_h264(path, clip.frames, fps=int(clip.fps), crf=23, preset="medium")
    return clip, path


def test_a_jump_of_the_camera_is_found_on_compressed_frames(shaky_h264):
    # every background edge is "far" until the shift is right: starting from no shift alone,
    # a quarter of these frames ended 2-4 px off (the PNG frames escaped)
    from videoloop.matte.backdrop import frame_shift
    from videoloop.source import open_source

    clip, path = shaky_h264
    with open_source(path) as src:
        frames = src.read_frames(range(len(clip.frames)))
    steady = frames[np.argmin(np.abs(clip.camera_shift).sum(axis=1))]
    est = np.array([frame_shift(f, steady) for f in frames])
    err = est - clip.camera_shift
    err -= np.median(err, axis=0)  # the reference frame's own shift
    off = np.hypot(err[:, 0], err[:, 1])
    # x264's output differs from one encode to the next (here, even on one thread): over repeated
    # encodes 1-5% of the frames were more than a pixel off, 0-2% more than two (one frame once
    # at 2.8 px); from no shift alone 26-30% and 25-26%, the worst 3.3-3.9 px
    far = (np.mean(off > 1.0), np.mean(off > 2.0))
    assert far[0] <= 0.1 and far[1] <= 0.05, far


def test_shaky_h264_gets_its_matte_and_its_loop(shaky_h264):
    from videoloop.pipeline import find_loop

    clip, path = shaky_h264
    result = find_loop(path)
    assert result.matte.method == "difference", result.matte.picked
    assert result.matte.describe()["jitter_corrected"]
    assert abs(len(result.loop_frames()) - clip.period_frames) <= 1
    truth = clip.alpha[::8]
    assert matte_error(result.matte.alpha_batch(clip.frames[::8]), truth).mse < 0.002
