"""GIF and RGBA-sequence writers on tiny synthetic loops with known answers."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from PIL import Image

from videoloop.errors import OutputRefused
from videoloop.export import (
    compose_background,
    gif_delays_ms,
    inspect_gif,
    resolve_background,
    write_frames,
    write_gif,
)

H, W, GROUND = 60, 40, 54


def walker(n=24, *, h=H, w=W):
    """A box 'subject' moving its 'leg' across frames; feet on GROUND, opaque body, transparent rest."""
    frames = []
    for t in range(n):
        f = np.zeros((h, w, 4), np.uint8)
        f[10:GROUND, 15:25, :3] = (200, 60, 30)
        f[10:GROUND, 15:25, 3] = 255
        x = 5 + (t * 3) % 28
        f[40:GROUND, x : x + 4, :3] = (30, 90 + t, 220)  # a 'leg' that changes colour slightly
        f[40:GROUND, x : x + 4, 3] = 255
        f[10:12, 15:25, 3] = 100  # a soft edge, under the alpha threshold
        frames.append(f)
    return frames


def decode_gif(path):
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGBA")).copy())
    return out


def test_delays_alternate_and_keep_rate():
    assert gif_delays_ms(3, 30) == [30, 40, 30]
    assert gif_delays_ms(4, 25) == [40] * 4
    for n, fps in [(41, 30), (38, 29.97), (11, 10), (24, 24), (33, 12.5)]:
        d = gif_delays_ms(n, fps)
        assert all(x % 10 == 0 for x in d)
        assert abs(sum(d) / 1000 - n / fps) <= 0.005 + 1e-9


def test_transparent_gif_loops_with_one_palette_and_true_duration(tmp_path):
    frames = walker(24)
    info = write_gif(iter(frames), tmp_path / "loop.gif", fps=30)
    s = inspect_gif(info.path)
    assert info.n_frames == s.n_frames == 24
    assert s.loop_count == 0  # loops forever
    assert abs(sum(s.delays_ms) / 1000 - 24 / 30) <= 0.01 * 24 / 30
    assert set(s.delays_ms) == {30, 40}
    assert s.global_palette_size > 0 and s.local_palettes == 0
    assert set(s.disposals) == {2}
    assert len(set(s.transparent_indices)) == 1 and s.transparent_indices[0] is not None
    assert info.size_bytes == info.path.stat().st_size
    decoded = decode_gif(info.path)
    for src, got in zip(frames, decoded):
        # alpha threshold 0.5: the soft edge (alpha 100) is transparent, opaque stays opaque
        np.testing.assert_array_equal(got[..., 3] > 0, src[..., 3] >= 128)
    # the body colour is the same in every frame: one palette, no flicker
    body = {tuple(f[30, 20, :3]) for f in decoded}
    assert len(body) == 1
    assert np.abs(np.subtract(body.pop(), (200, 60, 30), dtype=int)).max() <= 8


def test_opaque_background_and_max_size(tmp_path):
    info = write_gif(walker(10), tmp_path / "bg.gif", fps=12, background="#ffffff", max_size=30)
    assert (info.width, info.height) == (20, 30)
    s = inspect_gif(info.path)
    assert set(s.transparent_indices) == {None}
    assert abs(info.duration_s - 10 / 12) <= 0.01 * 10 / 12
    first = decode_gif(info.path)[0]
    assert first[..., 3].min() == 255
    assert tuple(first[2, 2, :3]) == (255, 255, 255)


def test_gif_refuses_existing_output_and_bad_input(tmp_path):
    dest = tmp_path / "x.gif"
    write_gif(walker(3), dest, fps=10)
    with pytest.raises(OutputRefused):
        write_gif(walker(3), dest, fps=10)
    write_gif(walker(4), dest, fps=10, force=True)
    assert inspect_gif(dest).n_frames == 4
    with pytest.raises(ValueError, match="frames_rgba"):
        write_gif([np.zeros((4, 4, 3), np.uint8)], tmp_path / "y.gif", fps=10)
    with pytest.raises(ValueError, match="same size"):
        write_gif(walker(2) + walker(1, h=20), tmp_path / "z.gif", fps=10)
    assert not (tmp_path / "z.gif").exists()
    with pytest.raises(ValueError, match="alpha_threshold"):
        write_gif(walker(2), tmp_path / "w.gif", fps=10, alpha_threshold=0)


def test_high_fps_warns(tmp_path):
    with pytest.warns(UserWarning, match="20 ms"):
        write_gif(walker(6), tmp_path / "fast.gif", fps=60)


def test_write_frames_streams_numbered_rgba_with_sidecar(tmp_path):
    frames = walker(5)
    out = write_frames(
        (f for f in frames),
        tmp_path / "frames",
        fps=30,
        ground_line=GROUND,
        pivot_x=20,
        source_frames=[40, 41, 42, 43, 44],
    )
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))  # not fsutil's marker
    assert names == [f"loop.{k:04d}.png" for k in range(1, 6)] + ["loop.json"]
    meta = json.loads((out / "loop.json").read_text())
    assert meta["n_frames"] == 5 and meta["fps"] == 30
    assert (meta["width"], meta["height"], meta["ground_line"], meta["pivot_x"]) == (W, H, GROUND, 20)
    assert meta["source_frames"] == [40, 41, 42, 43, 44]
    for k, src in enumerate(frames, start=1):
        bgra = cv2.imread(str(out / f"loop.{k:04d}.png"), cv2.IMREAD_UNCHANGED)
        rgba = cv2.cvtColor(bgra, cv2.COLOR_BGRA2RGBA)
        np.testing.assert_array_equal(rgba, src)  # lossless, real alpha
        rows = np.flatnonzero(rgba[..., 3].max(axis=1) > 0)
        assert rows.max() + 1 == meta["ground_line"]  # feet on the recorded ground line


def test_write_frames_rejects_changing_size_and_leaves_nothing(tmp_path):
    with pytest.raises(ValueError, match="same size"):
        write_frames(
            walker(2) + walker(1, w=30),
            tmp_path / "f",
            fps=30,
            ground_line=GROUND,
            pivot_x=20,
            source_frames=[0, 1, 2],
        )
    with pytest.raises(ValueError, match="source_frames"):
        write_frames(walker(2), tmp_path / "f", fps=30, ground_line=GROUND, pivot_x=20, source_frames=[0])
    assert list(tmp_path.iterdir()) == []


def test_compose_background_kinds(tmp_path):
    rgba = np.zeros((4, 6, 4), np.uint8)
    rgba[:, :3] = (255, 0, 0, 255)
    assert compose_background(rgba, "transparent") is rgba
    out = compose_background(rgba, "#00ff00")
    assert out.shape == (4, 6, 3)
    assert tuple(out[0, 0]) == (255, 0, 0) and tuple(out[0, 5]) == (0, 255, 0)
    assert tuple(compose_background(rgba, (1, 2, 3))[0, 5]) == (1, 2, 3)
    # an image is scaled to cover and centre-cropped: a 2x1 image of two halves
    img = np.zeros((2, 4, 3), np.uint8)
    img[:, 2:] = 255
    path = tmp_path / "bg.png"
    Image.fromarray(img).save(path)
    got = compose_background(rgba, str(path))
    assert got.shape == (4, 6, 3) and tuple(got[0, 5]) == (255, 255, 255)
    with pytest.raises(ValueError, match="background"):
        resolve_background("#12")


def test_a_delay_past_the_formats_16_bits_is_a_bad_option():
    from videoloop.errors import BadOption
    from videoloop.export.gif import MAX_DELAY_CS, gif_delays_ms

    assert max(gif_delays_ms(3, 100 / MAX_DELAY_CS)) == 10 * MAX_DELAY_CS
    with pytest.raises(BadOption, match="at most 655.35 s"):
        gif_delays_ms(3, 0.001)  # 1000 s a frame
