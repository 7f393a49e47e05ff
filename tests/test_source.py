import numpy as np
import pytest
from PIL import Image

from tests.conftest import SAMPLES, shared, write_sequence
from videoloop.errors import InputUnreadable
from videoloop.source import load_plate, open_source


def _frames(n=12, h=24, w=32):
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, (n, h, w, 3), dtype=np.uint8)


def test_video_counts_and_rereads_by_index():
    with open_source(SAMPLES / "walker_green.mp4") as src:
        assert (src.info.n_frames, src.info.width, src.info.height, src.info.fps) == (100, 320, 240, 25.0)
        frames = dict(src.iter_frames())
        assert src.decoded_frames == 100 and sorted(frames) == list(range(100))
        again = src.read_frames([57, 3, 99, 57])
        for k, i in enumerate([57, 3, 99, 57]):
            np.testing.assert_array_equal(again[k], frames[i])
        ahead = dict(src.iter_frames(prefetch=4))
        assert all(np.array_equal(ahead[i], frames[i]) for i in frames)
        small = src.read_frames([10], max_side=160)
        assert small.shape == (1, 120, 160, 3)


def test_trim_keeps_source_indices():
    with open_source(SAMPLES / "walker_green.mp4", start=40, end=45) as src:
        assert [i for i, _ in src.iter_frames()] == [40, 41, 42, 43, 44, 45]
    with pytest.raises(ValueError, match="start"):
        open_source(SAMPLES / "walker_green.mp4", start=100)


def test_image_sequence_folder_pattern_and_glob(tmp_path):
    frames = _frames()
    write_sequence(tmp_path / "seq", frames)
    for spec in (tmp_path / "seq", str(tmp_path / "seq" / "%04d.png"), str(tmp_path / "seq" / "*.png")):
        with open_source(spec, fps=12) as src:
            assert src.info.kind == "images" and src.info.n_frames == 12 and src.info.fps == 12
            got = np.stack([f for _, f in src.iter_frames()])
            np.testing.assert_array_equal(got, frames)
    with open_source(tmp_path / "seq") as src:
        assert src.info.fps_assumed and src.info.fps == 24


def test_image_sequence_errors(tmp_path):
    frames = _frames(4)
    write_sequence(tmp_path / "gap", frames)
    (tmp_path / "gap" / "0002.png").unlink()
    with pytest.raises(InputUnreadable, match="number 2 is missing"):
        open_source(tmp_path / "gap")
    write_sequence(tmp_path / "mixed", frames)
    Image.fromarray(frames[0][:10]).save(tmp_path / "mixed" / "0003.png")
    with open_source(tmp_path / "mixed") as src, pytest.raises(InputUnreadable, match="one size"):
        list(src.iter_frames())
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputUnreadable, match="no images"):
        open_source(tmp_path / "empty")
    with pytest.raises(InputUnreadable, match="single image"):
        open_source(tmp_path / "mixed" / "0000.png")
    with pytest.raises(InputUnreadable, match="no such"):
        open_source(tmp_path / "nothing.mp4")


def test_gif_delays_and_fps(tmp_path):
    frames = _frames(6)
    ims = [Image.fromarray(f) for f in frames]
    ims[0].save(
        tmp_path / "v.gif", save_all=True, append_images=ims[1:], duration=[40, 40, 80, 40, 40, 60], loop=0
    )
    with open_source(tmp_path / "v.gif") as src:
        assert src.info.kind == "gif" and src.info.n_frames == 6
        assert src.info.frame_delays_s == pytest.approx((0.04, 0.04, 0.08, 0.04, 0.04, 0.06))
        assert src.info.fps == pytest.approx(6 / 0.3)
        assert len(list(src.iter_frames())) == 6


def test_real_gif_with_varying_delays():
    with open_source(shared("video/classic/newtonscradle.gif")) as src:
        assert src.info.n_frames == 36 and src.info.frame_delays_s is not None
        assert len(list(src.iter_frames())) == 36


def test_load_plate_from_image_and_clip(tmp_path):
    frames = _frames(5)
    Image.fromarray(frames[0]).save(tmp_path / "p.png")
    np.testing.assert_array_equal(load_plate(tmp_path / "p.png"), frames[0])
    plate = load_plate(SAMPLES / "walker_green.mp4")
    assert plate.shape == (240, 320, 3)


def test_spread_samples_are_spread_and_readable_again():
    with open_source(SAMPLES / "walker_green.mp4") as src:
        spread = src.spread_indices(10)
        assert len(spread) == 10 and spread[0] == 0 and spread[-1] == 99
        got = src.read_available(spread, max_side=160)
        assert sorted(got) == spread
        again = src.read_frames(sorted(got), max_side=160)
        for k, i in enumerate(sorted(got)):
            np.testing.assert_array_equal(again[k], got[i])
    with open_source(SAMPLES / "walker_green.mp4", start=20, end=40) as src:
        assert all(20 <= i <= 40 for i in src.spread_indices(10))
        assert all(20 <= i <= 40 for i in src.keyframe_samples(10))


def test_rereads_across_long_gaps_seek_again(tmp_path):
    import av

    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, (900, 32, 48, 3), dtype=np.uint8)
    with av.open(str(tmp_path / "long.mp4"), "w") as c:
        s = c.add_stream("libx264", rate=25)
        s.width, s.height, s.pix_fmt = 48, 32, "yuv420p"
        s.options = {"g": "50"}  # a keyframe every 50 frames
        for f in frames:
            for p in s.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                c.mux(p)
        for p in s.encode():
            c.mux(p)
    with open_source(tmp_path / "long.mp4") as src:
        decoded = dict(src.iter_frames())
        wanted = [880, 3, 450, 451, 452, 899, 0, 700]
        again = src.read_frames(wanted)
        for k, i in enumerate(wanted):
            np.testing.assert_array_equal(again[k], decoded[i])
        keys = src.keyframe_samples(12)
        assert len(keys) >= 8 and all(np.array_equal(f, decoded[i]) for i, f in keys.items())
        # streamed in the order given (a compound loop plays ranges out of order)
        order = [300, 301, 301, 302, 40, 41, 899, 0]
        streamed = list(src.iter_selected(order))
        assert [i for i, _ in streamed] == order
        assert all(np.array_equal(f, decoded[i]) for i, f in streamed)
        # across a gap with a keyframe in it, reading seeks instead of decoding
        # on: to read 5 and 280 it decodes up to 5, then from the keyframe at
        # 250, not the 275 frames between
        decodes = []
        original = src._decode

        def counting(container, stream):
            for frame in original(container, stream):
                decodes.append(frame.pts)
                yield frame

        src._decode = counting
        assert [i for i, _ in src.iter_selected([5, 280])] == [5, 280]
        assert len(decodes) < 100, len(decodes)
        with pytest.raises(ValueError, match="outside"):
            list(src.iter_selected([3, 900]))
