"""find's default folder (no frames/): the GIF preview from crops matted at about its own size (issue 15).

The preview path decodes the loop's frames small (the decoder's scaler) and
mattes them there; it must give the GIF that the full-resolution crops give,
up to resampling: the same frames, timing and size, the same silhouettes.
"""

from __future__ import annotations

import av
import numpy as np
import pytest
from PIL import Image, ImageSequence

from samples.synthetic import WalkerSpec, iter_walker
from videoloop.export._image import capped_size, resize_rgba
from videoloop.export.loop_folder import PREVIEW_MAX_SIZE, write_loop_folder, write_loop_frames
from videoloop.pipeline import FindConfig, find_loop
from videoloop.report import LoopReport, load_report
from videoloop.reread import iter_loop_rgba


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    """A 1280x720 walker (its crop is taller than the 360 px preview), found once."""
    root = tmp_path_factory.mktemp("preview")
    path = root / "walk720.mp4"
    spec = WalkerSpec(width=1280, height=720, n_frames=40, period_frames=16, mode="in_place", seed=3)
    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=25)
        stream.width, stream.height, stream.pix_fmt = 1280, 720, "yuv420p"
        stream.options = {"crf": "16", "preset": "veryfast"}
        for item in iter_walker(spec):
            for packet in stream.encode(av.VideoFrame.from_ndarray(item.frame, format="rgb24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    result = find_loop(str(path), FindConfig())
    assert result.good and result.loop.length == 16
    plain = root / "plain.loop"
    full = root / "full.loop"
    write_loop_folder(result, plain)
    write_loop_folder(result, full, frames=True)
    return root, result, plain, full


def _gif_frames(path):
    frames, delays = [], []
    with Image.open(path) as im:
        for f in ImageSequence.Iterator(im):
            frames.append(np.asarray(f.convert("RGB")).astype(np.int16))
            delays.append(f.info.get("duration"))
    return frames, delays


def test_default_folder_has_no_frames_and_the_same_gif_as_with_them(big):
    _, result, plain, full = big
    assert not (plain / "frames").exists() and (full / "frames" / "loop.json").is_file()
    assert "frames" not in load_report(plain).report.files and load_report(full).report.files["frames"]
    a, da = _gif_frames(plain / "loop.gif")
    b, db = _gif_frames(full / "loop.gif")
    assert len(a) == len(b) == result.loop.length and da == db
    crop = result.crop
    assert a[0].shape == b[0].shape == (*capped_size(crop.height, crop.width, PREVIEW_MAX_SIZE), 3)
    assert max(crop.height, crop.width) > PREVIEW_MAX_SIZE  # the small path was taken
    grey = np.array([0xD9, 0xD9, 0xD4], np.int16)
    for x, y in zip(a, b):
        assert np.abs(x - y).mean() < 2.0  # grey levels: resampling differences at the edges only
        sx, sy = np.abs(x - grey).sum(-1) > 30, np.abs(y - grey).sum(-1) > 30
        assert (sx & sy).sum() / (sx | sy).sum() > 0.95


def test_small_crops_are_the_full_crops_scaled(big):
    _, result, plain, full = big
    loaded = load_report(plain)
    crop = result.crop
    small = list(iter_loop_rgba(loaded, model=result.matte, crop_side=PREVIEW_MAX_SIZE))
    whole = list(iter_loop_rgba(loaded, model=result.matte))
    assert [i for i, _ in small] == [i for i, _ in whole] == result.loop_frames()
    shapes = {s.shape for _, s in small}
    assert len(shapes) == 1
    h, w, _ = shapes.pop()
    assert abs(max(h, w) - PREVIEW_MAX_SIZE) <= 2 and abs(h / w - crop.height / crop.width) < 0.01
    for (_, s), (_, f) in zip(small, whole):
        g = resize_rgba(f, h, w)
        sa, ga = s[..., 3] > 127, g[..., 3] > 127
        assert (sa & ga).sum() / (sa | ga).sum() > 0.95  # same place: the windows scale with the frames
        assert np.abs(s[..., 3].astype(int) - g[..., 3]).mean() < 6


def test_crop_side_at_least_the_crop_is_full_resolution(big):
    _, result, plain, _ = big
    loaded = load_report(plain)
    n = max(result.crop.height, result.crop.width)
    frames = result.loop_frames()[:3]
    a = [f for _, f in iter_loop_rgba(loaded, frames=frames, model=result.matte, crop_side=n)]
    b = [f for _, f in iter_loop_rgba(loaded, frames=frames, model=result.matte)]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_frames_made_afterwards_are_those_find_frames_writes(big):
    root, result, plain, full = big
    made = write_loop_frames(
        LoopReport(path=plain / "report.json", report=load_report(plain).report), root / "f"
    )
    names = sorted(p.name for p in made.glob("loop.*.png"))
    assert names == sorted(p.name for p in (full / "frames").glob("loop.*.png")) and len(names) == 16
    for name in names:
        assert (made / name).read_bytes() == (full / "frames" / name).read_bytes()
