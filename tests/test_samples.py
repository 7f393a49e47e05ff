"""The promises of the synthetic sample generator and the committed clips."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import av
import numpy as np
import pytest

from samples import (
    WalkerSpec,
    iter_walker,
    render_background,
    render_nonperiodic,
    render_walker,
    walker_geometry,
)
from samples.make_samples import SAMPLES, SAMPLES_DIR, read_video_info
from videoloop.track import Box

CLEAN = dict(noise_sigma=0.0, flicker=0.0)
SMALL = WalkerSpec(width=160, height=120, n_frames=32, period_frames=16, mode="in_place", **CLEAN)
# wide enough that the walker stays whole for two cycles
CROSS = WalkerSpec(
    width=400,
    height=120,
    n_frames=40,
    period_frames=16,
    mode="cross",
    direction=-1,
    start_x_frac=0.8,
    **CLEAN,
)


@pytest.fixture(scope="module")
def small():
    return render_walker(SMALL)


@pytest.fixture(scope="module")
def cross():
    return render_walker(CROSS)


def _shift_x(image: np.ndarray, dx: int) -> np.ndarray:
    """``image`` moved right by ``dx`` columns (left if negative), zero-filled."""
    out = np.zeros_like(image)
    if dx >= 0:
        out[:, dx:] = image[:, : image.shape[1] - dx]
    else:
        out[:, :dx] = image[:, -dx:]
    return out


def _subject_colour_diff(clip, t0: int, t1: int) -> float:
    """Mean |RGB difference| over the pixels that are solid subject in both frames."""
    solid = (clip.alpha[t0] > 0.99) & (clip.alpha[t1] > 0.99)
    diff = np.abs(clip.frames[t0].astype(np.int16) - clip.frames[t1].astype(np.int16))
    return float(diff[solid].mean())


def _silhouette_diff(clip, t0: int, t1: int) -> float:
    return float(np.abs(clip.alpha[t0] - clip.alpha[t1]).mean() / clip.alpha[t0].mean())


# ----------------------------------------------------------------- arrays


def test_shapes_and_ranges(small):
    assert small.frames.shape == (32, 120, 160, 3) and small.frames.dtype == np.uint8
    assert small.alpha.shape == (32, 120, 160) and small.alpha.dtype == np.float32
    assert small.alpha.min() == 0.0 and small.alpha.max() == 1.0
    assert small.background_plate.shape == (120, 160, 3)
    assert small.period_frames == 16 and small.step_frames == 8
    # soft, anti-aliased edges: partial coverage exists
    assert ((small.alpha > 0.05) & (small.alpha < 0.95)).sum() > 50


def test_boxes_are_the_alpha_bounds(small):
    box = small.boxes[5]
    assert isinstance(box, Box)
    rows, cols = np.nonzero(small.alpha[5] > 0)
    assert box == Box(rows.min(), cols.min(), rows.max() + 1, cols.max() + 1)
    # a standing figure: taller than wide, about figure_height_frac of the frame
    assert box.height > 1.4 * box.width
    assert abs(box.height - 0.6 * 120) < 0.1 * 120


def test_iter_matches_render(small):
    for item in iter_walker(dataclasses.replace(SMALL, n_frames=6)):
        np.testing.assert_array_equal(item.frame, small.frames[item.index])
        np.testing.assert_array_equal(item.alpha, small.alpha[item.index])
        assert item.box == small.boxes[item.index]


# ------------------------------------------------------------ periodicity


def test_in_place_is_exactly_periodic(small):
    for t in range(16):
        np.testing.assert_array_equal(small.alpha[t], small.alpha[t + 16])
        np.testing.assert_array_equal(small.frames[t], small.frames[t + 16])
    # ... and it does move: consecutive frames differ
    assert _silhouette_diff(small, 0, 1) > 0.05


def test_cross_is_periodic_up_to_a_whole_pixel_shift(cross):
    geom = walker_geometry(CROSS)
    shift = int(round(geom.speed_px_per_frame * CROSS.period_frames))
    assert shift == -geom.stride_px and shift != 0
    for t in range(0, CROSS.n_frames - 16):
        np.testing.assert_array_equal(cross.alpha[t + 16], _shift_x(cross.alpha[t], shift))
        b0, b1 = cross.boxes[t], cross.boxes[t + 16]
        assert (b1.left, b1.right, b1.top) == (b0.left + shift, b0.right + shift, b0.top)


def test_cross_feet_do_not_slide(cross):
    """While the near foot is flat (phase 0.2-0.4, the other foot in the air),
    the floor contact pixels stay put although the body advances."""
    floor = int(walker_geometry(CROSS).floor_y)
    contact = [cross.alpha[t, floor - 2 : floor].max(axis=0) > 0.5 for t in (4, 5, 6)]  # phases 0.25-0.375
    for band in contact[1:]:
        np.testing.assert_array_equal(band, contact[0])
    assert contact[0].sum() >= 5
    assert cross.boxes[6].center_x < cross.boxes[4].center_x - 2  # walking left


def test_non_integer_period():
    spec = dataclasses.replace(SMALL, period_frames=12.5, n_frames=30)
    clip = render_walker(spec)
    np.testing.assert_allclose(clip.alpha[3 + 25], clip.alpha[3], atol=1e-3)  # two periods = 25 frames
    assert _silhouette_diff(clip, 3, 3 + 12) > 0.02  # one whole frame short of a period: not equal
    assert clip.step_frames == 6.25


def test_half_cycle_same_silhouette_other_colours(small):
    """One step apart the legs are swapped: the silhouette matches, the colours do not."""
    for t in (0, 3, 6):
        assert _silhouette_diff(small, t, t + 8) < 0.01
        assert _silhouette_diff(small, t, t + 4) > 0.1  # a quarter cycle is a different pose
        assert _subject_colour_diff(small, t, t + 8) > 20
        assert _subject_colour_diff(small, t, t + 16) == 0


def test_dark_clothes_are_the_hard_case(small):
    dark = render_walker(dataclasses.replace(SMALL, clothes="dark", n_frames=9))
    light_diff = _subject_colour_diff(small, 0, 8)
    dark_diff = _subject_colour_diff(dark, 0, 8)
    assert 0 < dark_diff < light_diff / 4


def test_direction_mirrors_the_walk():
    left = render_walker(dataclasses.replace(SMALL, n_frames=1, direction=-1))
    right = render_walker(dataclasses.replace(SMALL, n_frames=1, direction=1))
    mirrored = right.alpha[0][:, ::-1]
    # the same pose mirrored about the frame centre (to within a pixel column)
    assert min(np.abs(np.roll(mirrored, k, axis=1) - left.alpha[0]).mean() for k in (-1, 0, 1)) < 0.02


# --------------------------------------------------------- alpha, shadow


@pytest.mark.parametrize("background", ["green", "textured"])
def test_shadow_darkens_background_but_is_not_subject(background):
    spec = dataclasses.replace(SMALL, n_frames=3, background=background)
    clip = render_walker(spec)
    plain = render_walker(dataclasses.replace(spec, shadow=False))
    plate = clip.background_plate.astype(np.int16)
    for t in range(3):
        darker = (clip.frames[t].astype(np.int16).sum(-1) < plate.sum(-1) - 30) & (clip.alpha[t] == 0)
        assert darker.sum() > 40  # a visible cast shadow outside the subject
        rows = np.nonzero(darker)[0]
        assert rows.min() > clip.boxes[t].bottom - 0.3 * clip.boxes[t].height  # on the floor
        np.testing.assert_array_equal(clip.alpha[t], plain.alpha[t])  # alpha ignores the shadow
        off = plain.alpha[t] == 0
        np.testing.assert_array_equal(plain.frames[t][off], plain.background_plate[off])


def test_green_screen_plate_is_green_and_clothes_are_not():
    clip = render_walker(dataclasses.replace(SMALL, n_frames=1))
    plate = clip.background_plate.reshape(-1, 3).astype(int)
    assert (plate[:, 1] > plate[:, 0] + 60).all() and (plate[:, 1] > plate[:, 2] + 60).all()
    subject = clip.frames[0][clip.alpha[0] > 0.99].astype(int)
    assert (subject[:, 1] < subject[:, 0] + 10).all()  # no green clothes


def test_textured_plate_is_not_uniform():
    plate = render_background(dataclasses.replace(SMALL, background="textured")).astype(float)
    assert plate.std(axis=(0, 1)).min() > 10
    hues = {tuple(c // 64) for c in plate.reshape(-1, 3).astype(int)}
    assert len(hues) >= 6


def test_cut_off_frames_touch_the_frame_edge():
    spec = dataclasses.replace(SAMPLES[0].spec, n_frames=100)  # the committed crossing clip
    first, last = None, None
    for item in iter_walker(spec):
        if item.index == 0:
            first = item.box
        if item.index == spec.n_frames - 1:
            last = item.box
        if item.index == 50:
            middle = item.box
    assert first is not None and first.right == spec.width  # entering on the right, cut off
    assert last is not None and last.left == 0  # leaving on the left, cut off
    assert 0 < middle.left and middle.right < spec.width


# ------------------------------------------------------------ determinism


def test_same_seed_same_bytes_other_seed_other_noise():
    spec = dataclasses.replace(SMALL, n_frames=3, noise_sigma=2.0, flicker=0.02, background="textured")
    a, b = render_walker(spec), render_walker(spec)
    assert a.frames.tobytes() == b.frames.tobytes()
    assert a.alpha.tobytes() == b.alpha.tobytes()
    c = render_walker(dataclasses.replace(spec, seed=1))
    assert c.frames.tobytes() != a.frames.tobytes()
    np.testing.assert_array_equal(a.alpha, c.alpha)  # noise and scene change, the walker does not
    noise = a.frames.astype(float) - render_walker(dataclasses.replace(spec, **CLEAN)).frames
    assert 1.0 < noise[:, a.alpha[0] == 0].std() < 6.0


def test_bad_arguments_name_the_parameter():
    for field, value in [
        ("mode", "run"),
        ("period_frames", 4),
        ("direction", 0),
        ("background", "red"),
        ("clothes", "green"),
        ("width", 8),
    ]:
        with pytest.raises(ValueError, match=field):
            WalkerSpec(**{field: value})
    with pytest.raises(ValueError, match="background"):
        render_nonperiodic(background="blue")


# ------------------------------------------------------------ no good loop


def _best_seam_ratio(frames: np.ndarray, *, min_lag: int = 8) -> float:
    """Best (lowest) mean distance to a frame ``lag >= min_lag`` later, over the
    median distance between consecutive frames: ~1 or below for a loopable clip."""
    x = frames.reshape(len(frames), -1).astype(np.float32)
    step = np.median(np.abs(x[1:] - x[:-1]).mean(axis=1))
    best = min(np.abs(x[lag:] - x[:-lag]).mean(axis=1).min() for lag in range(min_lag, len(x) // 2))
    return float(best / step)


def test_nonperiodic_has_no_good_loop():
    frames = render_nonperiodic(width=160, height=120, n_frames=60, seed=0)
    assert frames.shape == (60, 120, 160, 3) and frames.dtype == np.uint8
    assert np.array_equal(frames, render_nonperiodic(width=160, height=120, n_frames=60, seed=0))
    clean = render_nonperiodic(width=160, height=120, n_frames=60, seed=0, noise_sigma=0.0)
    assert _best_seam_ratio(clean) > 2.0
    noisy = render_walker(dataclasses.replace(SMALL, noise_sigma=2.0, flicker=0.02))
    assert _best_seam_ratio(noisy.frames) < 1.0  # the measure can tell a loop


# --------------------------------------------------------- committed clips


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s.name)
def test_committed_clip_decodes_as_documented(sample):
    path = SAMPLES_DIR / sample.name
    assert path.exists(), "run python -m samples.make_samples"
    assert path.stat().st_size < 300_000
    n, width, height, fps = read_video_info(path)
    assert (n, width, height, round(fps)) == (sample.n_frames, sample.width, sample.height, sample.fps)
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frame = next(container.decode(stream))
        assert frame.format.name == "yuv420p"
    if sample.plate is not None:
        from PIL import Image

        plate = np.asarray(Image.open(SAMPLES_DIR / sample.plate).convert("RGB"))
        np.testing.assert_array_equal(plate, render_background(sample.spec))


def test_committed_walker_matches_its_spec():
    """The decoded clip is the rendered spec up to compression."""
    sample = SAMPLES[0]
    with av.open(str(SAMPLES_DIR / sample.name)) as container:
        decoded = [f.to_ndarray(format="rgb24") for _, f in zip(range(30), container.decode(video=0))]
    rendered = [item.frame for item in iter_walker(dataclasses.replace(sample.spec, n_frames=30))]
    err = np.abs(np.stack(decoded).astype(np.int16) - np.stack(rendered)).mean()
    assert err < 4.0


def test_readme_documents_every_sample():
    text = (Path(SAMPLES_DIR) / "README.md").read_text()
    for sample in SAMPLES:
        assert sample.name in text
