"""Speed changes that must not change any output (issue 15), and the benchmark's target checks."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from videoloop.matte import cleanup


def _ambiguous_reference(kept, cand, frame):
    """``cleanup._ambiguous`` as it was: sums over every pixel of the window."""
    n, labels = cv2.connectedComponents(cand, connectivity=8)
    if n <= 1:
        return np.zeros_like(kept)
    f = frame.reshape(-1, 3).astype(np.float64)
    flat = labels.reshape(-1)
    count = np.bincount(flat, minlength=n).astype(np.float64)
    mean_in = np.stack([np.bincount(flat, f[:, c], minlength=n) for c in range(3)], axis=1)
    ring = cv2.dilate(labels.astype(np.float32), cleanup._disk(3)).astype(np.int32).reshape(-1)
    ring = np.where(kept.reshape(-1) > 0, ring, 0)
    ring_count = np.bincount(ring, minlength=n).astype(np.float64)
    mean_ring = np.stack([np.bincount(ring, f[:, c], minlength=n) for c in range(3)], axis=1)
    ok = (count > 0) & (ring_count > 0)
    ok[0] = False
    diff = np.full(n, np.inf)
    diff[ok] = np.linalg.norm(mean_in[ok] / count[ok, None] - mean_ring[ok] / ring_count[ok, None], axis=1)
    lut = (diff <= cleanup.AMBIGUOUS_RGB).astype(np.uint8)
    lut[0] = 0
    return lut[labels]


@pytest.mark.parametrize("seed", range(12))
def test_ambiguous_pieces_are_those_of_the_whole_window_sums(seed):
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(30, 160, 2))
    blob = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 4)
    kept = (blob > np.quantile(blob, 0.4)).astype(np.uint8)
    cand = ((blob > np.quantile(blob, 0.25)) & (kept == 0)).astype(np.uint8)
    # body and holes of close colours, so that some pieces are filled and some not
    frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    frame[kept > 0] = rng.integers(90, 110, 3, dtype=np.uint8)
    frame[cand > 0] //= 2
    frame[cand > 0] += rng.integers(40, 60, dtype=np.uint8)
    frame = frame[:, :]  # a view, as subject_mask passes frame[win]
    got = cleanup._ambiguous(kept, cand, frame)
    want = _ambiguous_reference(kept, cand, frame)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def test_ambiguous_fills_some_and_keeps_some():
    """The cases above are not trivial: a hole of the body's colour is filled, a different one is not."""
    kept = np.ones((40, 80), np.uint8)
    cand = np.zeros_like(kept)
    cand[10:20, 10:20] = 1
    cand[10:20, 50:60] = 1
    kept[cand > 0] = 0
    frame = np.full((40, 80, 3), 100, np.uint8)
    frame[10:20, 50:60] = (0, 255, 0)
    got = cleanup._ambiguous(kept, cand, frame)
    assert got[15, 15] == 1 and got[15, 55] == 0
    assert np.array_equal(got, _ambiguous_reference(kept, cand, frame))


def test_benchmark_targets_use_the_issue_limits():
    from benchmarks.run import targets

    def row(clip, frames, height, cli, export):
        return {
            "clip": clip,
            "frames": frames,
            "size": [height * 16 // 9, height],
            "ratio_to_decode": {"median": 1.0},
            "cli_ratio_to_ffmpeg": {"median": cli},
            "export_ms_per_frame": {"median": export},
        }

    res = {
        "end_to_end": [row("1080p-10s", 300, 1080, 1.9, 14.0), row("1080p-60s", 1800, 1080, 1.6, 16.0)],
        "startup": {"find's imports": {"wall_s": {"median": 0.31}}},
    }
    got = {t["target"]: t["pass"] for t in targets(res)}
    assert got["videoloop find (default outputs) <= 2.0x ffmpeg decode-only (1080p-10s)"] is True
    assert got["videoloop find (default outputs) <= 1.5x ffmpeg decode-only (1080p-60s)"] is False
    assert got["loop folder export <= 15 ms per 1080p output frame (1080p-10s)"] is True
    assert got["loop folder export <= 15 ms per 1080p output frame (1080p-60s)"] is False
    assert got["start-up and imports for find on a video <= 0.3 s"] is False


def test_frames_encoded_beside_the_caller_are_the_frames_given_even_from_a_reused_buffer(tmp_path):
    """PNGs are encoded in a thread while the caller makes the next frame: each file is its own frame."""
    from videoloop.export.frames import write_frames

    rng = np.random.default_rng(3)
    frames = [rng.integers(0, 256, (24, 16, 4), dtype=np.uint8) for _ in range(7)]
    buffer = np.empty_like(frames[0])

    def reused():
        for f in frames:
            buffer[...] = f  # a caller that fills one array again and again
            yield buffer

    out = write_frames(
        reused(), tmp_path / "frames", fps=30, ground_line=20, pivot_x=8, source_frames=range(7)
    )
    for k, f in enumerate(frames, start=1):
        got = cv2.imread(str(out / f"loop.{k:04d}.png"), cv2.IMREAD_UNCHANGED)
        assert np.array_equal(cv2.cvtColor(got, cv2.COLOR_BGRA2RGBA), f), k


@pytest.mark.parametrize("colour", ["#d9d9d4", "#ffffff", "#000000", "#7f3a01"])
def test_gif_background_by_table_is_compose_background_byte_for_byte(colour):
    """The GIF lays a plain colour under its frames by table lookup: every (value, alpha) pair as compose_background."""
    from videoloop.export.background import compose_background, resolve_background
    from videoloop.export.gif import _over_colour, _over_colour_lut

    bg = resolve_background(colour)
    a, v = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    px = np.stack([v, 255 - v, (v * 7) % 256, a], axis=-1).astype(np.uint8)  # all 65 536 pairs per channel
    got = _over_colour(px, _over_colour_lut(bg))
    assert got.dtype == np.uint8 and np.array_equal(got, compose_background(px, bg))


def test_benchmark_targets_of_the_command_alone_and_the_peer():
    """Rows of ``--only-cli`` runs (no in-process find) and the peer's whole-command speed-up are judged too."""
    from benchmarks.run import targets

    res = {
        "end_to_end": [
            {
                "clip": "1080p-180s",
                "frames": 5400,
                "size": [1920, 1080],
                "only_cli": True,
                "cli_ratio_to_ffmpeg": {"median": 1.4},
                "export_ms_per_frame": {"median": 20.0},
            }
        ],
        "peer": [
            {
                "clip": "frostofree 720p",
                "speedup": {"median": 64.0},
                "speedup_command": {"median": 43.0},
                "ours_true_cycle": True,
            }
        ],
    }
    got = {t["target"]: t["pass"] for t in targets(res)}
    assert got == {
        "videoloop find (default outputs) <= 1.5x ffmpeg decode-only (1080p-180s)": True,
        "loop folder export <= 15 ms per 1080p output frame (1080p-180s)": False,
        ">= 50x faster than moviepy (frostofree 720p)": True,
        ">= 50x moviepy, whole command (frostofree 720p)": False,
        "finds the cycle where moviepy does not (frostofree 720p)": True,
    }


def _rgb_frames(n, h, w, seed):
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    return [np.roll(base, 3 * k, axis=1) ^ np.uint8(k) for k in range(n)]


@pytest.mark.parametrize(
    ("n", "h", "w"),
    [(1, 9, 7), (5, 30, 20), (40, 12, 10), (33, 130, 100), (6, 300, 250)],
)
def test_palette_sample_taken_as_frames_arrive_is_the_whole_loops(n, h, w):
    """The GIF's palette sample gathered frame by frame (opaque frames) is _sample_pixels' own, pixel for pixel.

    Covers fewer frames than the sample's 32, more, and totals under and over its 400 000 pixels
    (the random choice among them).
    """
    import concurrent.futures

    from videoloop.export.gif import _sample_pixels, _StreamedSample

    frames = _rgb_frames(n, h, w, seed=n)
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        sample = _StreamedSample(n, h * w, pool)
        for k, f in enumerate(frames):
            sample.add(k, f)
        got = sample.result()
    want = _sample_pixels(frames, None)
    assert got.dtype == np.uint8 and np.array_equal(got, want)


@pytest.mark.parametrize("background", ["#d9d9d4", "transparent"])
def test_gif_streamed_with_its_count_is_the_gif_of_the_list(tmp_path, background):
    """write_gif from an iterator with n_frames (right or wrong) writes the file a list of the frames gives."""
    from videoloop.export.gif import write_gif

    rng = np.random.default_rng(7)
    yy, xx = np.mgrid[0:150, 0:110]
    frames = []
    for k in range(36):
        rgba = np.zeros((150, 110, 4), np.uint8)
        rgba[..., 0], rgba[..., 1], rgba[..., 2] = (xx * 2 + k) % 256, (yy + 5 * k) % 256, 90
        blob = (xx - 30 - k) ** 2 + (yy - 75) ** 2
        rgba[..., 3] = np.clip(255 - (blob - 600) // 3, 0, 255).astype(np.uint8)
        rgba[rng.random((150, 110)) < 0.01, 3] = 128
        frames.append(rgba)
    want = write_gif(frames, tmp_path / "list.gif", fps=30, background=background).path.read_bytes()
    for n in (36, 35, 40, None):
        got = write_gif(iter(frames), tmp_path / f"it{n}.gif", fps=30, background=background, n_frames=n)
        assert got.path.read_bytes() == want, n


class _SerialPool:
    """A stand-in for ThreadPoolExecutor that runs everything in the caller's thread, in order."""

    def __init__(self, *args, **kwargs):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args):
        import concurrent.futures

        done = concurrent.futures.Future()
        done.set_result(fn(*args))
        return done

    def map(self, fn, items):
        return [fn(x) for x in items]


@pytest.mark.parametrize("background", ["#d9d9d4", "transparent"])
def test_gif_made_by_threads_is_the_gif_made_in_one_thread(tmp_path, monkeypatch, background):
    """Frames mapped to the palette two at a time, the sample drawn beside: the bytes of a one-thread run."""
    import videoloop.export.gif as gif

    rng = np.random.default_rng(11)
    frames = [rng.integers(0, 256, (120, 90, 4), dtype=np.uint8) for _ in range(40)]
    for f in frames:
        f[..., 3] = np.where(f[..., 3] > 60, 255, f[..., 3])
    threaded = gif.write_gif(iter(frames), tmp_path / "a.gif", fps=30, background=background, n_frames=40)
    monkeypatch.setattr(gif.concurrent.futures, "ThreadPoolExecutor", _SerialPool)
    serial = gif.write_gif(iter(frames), tmp_path / "b.gif", fps=30, background=background, n_frames=40)
    assert threaded.path.read_bytes() == serial.path.read_bytes()


@pytest.fixture(scope="module")
def found_walker(tmp_path_factory):
    """A small walker clip found once (its default folder written)."""
    from samples.make_samples import write_h264
    from samples.synthetic import WalkerSpec, iter_walker
    from videoloop.export.loop_folder import write_loop_folder
    from videoloop.pipeline import find_loop

    root = tmp_path_factory.mktemp("export_speed")
    path = root / "walk.mp4"
    spec = WalkerSpec(width=640, height=360, n_frames=40, period_frames=16, mode="in_place", seed=5)
    write_h264(path, (item.frame for item in iter_walker(spec)), fps=25, crf=16, preset="veryfast")
    result = find_loop(str(path))
    assert result.good
    write_loop_folder(result, root / "walk.loop")
    return result, root / "walk.loop"


def test_folder_gif_is_the_gif_of_its_crops_made_one_step_after_another(found_walker, tmp_path):
    """The folder's GIF (heat map beside, palette sampled as frames arrive, fill in its own thread) is
    the GIF of the same crops collected first and written without any of that."""
    from videoloop.export._image import capped_size, resize_rgba
    from videoloop.export.gif import write_gif
    from videoloop.export.loop_folder import PREVIEW_BACKGROUND, PREVIEW_MAX_SIZE
    from videoloop.report import load_report
    from videoloop.reread import iter_loop_rgba

    result, folder = found_walker
    loaded = load_report(folder / "report.json")
    h, w = capped_size(loaded.report.crop.height, loaded.report.crop.width, PREVIEW_MAX_SIZE)
    crops = [resize_rgba(x, h, w) for _, x in iter_loop_rgba(loaded, crop_side=PREVIEW_MAX_SIZE)]
    assert len(crops) == result.loop.length
    plain = write_gif(
        iter(crops), tmp_path / "plain.gif", fps=loaded.report.fps, background=PREVIEW_BACKGROUND
    )
    assert (folder / "loop.gif").read_bytes() == plain.path.read_bytes()


def test_reading_stopped_early_ends_its_threads(found_walker):
    """A consumer that stops after one frame leaves no decoding or fill thread running."""
    import threading
    import time

    from videoloop.report import load_report
    from videoloop.reread import iter_loop_rgba

    _, folder = found_walker
    frames = iter_loop_rgba(load_report(folder / "report.json"), crop_side=120)
    next(frames)
    frames.close()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(t.name.startswith("videoloop-") for t in threading.enumerate()):
        time.sleep(0.05)
    assert not [t.name for t in threading.enumerate() if t.name.startswith("videoloop-")]
