"""Plates, movies and frame selection on tiny synthetic loops."""

from __future__ import annotations

import av
import numpy as np
import pytest
from PIL import Image

from videoloop.export.movie import fps_fraction, write_movie
from videoloop.export.plate import PlateConfig, plate_caption, plate_layout, render_plate, write_plate
from videoloop.export.sequence import contact_position, feet_spread, loop_order

H, W, GROUND = 90, 50, 84


def stick(t, n=20):
    """A stick figure whose legs open and close twice a cycle: widest at t = n/4 and 3n/4."""
    f = np.zeros((H, W, 4), np.uint8)
    f[10:60, 22:28] = (200, 80, 40, 255)
    spread = int(round(18 * abs(np.sin(2 * np.pi * t / n))))
    for x in (25 - spread, 25 + spread):
        f[60:GROUND, max(0, x - 2) : x + 2] = (40, 40, 90, 255)
    return f


def loop(n=20):
    return [stick(t, n) for t in range(n)]


def test_plate_size_cells_and_labels():
    frames = loop(20)
    cfg = PlateConfig(cell_height=120, cols=5)
    caption = plate_caption("stick", total_frames=200, start=30, length=20, fps=25)
    assert caption[1] == "Total frames: 200, best frames: 49-30, range: 19"
    plate = render_plate(frames, source_frames=range(30, 50), caption=caption, ground_line=GROUND, config=cfg)
    layout = plate_layout(20, H, W, config=cfg, caption_lines=3)
    assert plate.shape == (layout.height, layout.width, 3)
    assert (layout.cols, layout.rows, len(layout.cells)) == (5, 4, 20)
    cell = layout.cells[0]
    assert cell.height == 120 and cell.width == round(W * 120 / H)
    # each cell shows its frame: the subject's body colour is inside every cell
    for box in layout.cells:
        region = plate[box.top : box.bottom, box.left : box.right].reshape(-1, 3).astype(int)
        assert (np.abs(region - (200, 80, 40)).sum(axis=1) < 30).sum() > 100
    # labels and caption are drawn: their strips hold pixels far from the plate's paper colour
    paper = plate[1, 1].astype(int)
    for box in (layout.labels[0], layout.labels[19]):
        lab = plate[box.top : box.bottom, box.left : box.right].astype(int)
        assert (np.abs(lab - paper).sum(axis=2) > 150).sum() > 20
    # and without source frames only the numbers remain: less ink on the right half of the strip
    numbers_only = render_plate(frames, caption=caption, ground_line=GROUND, config=cfg)
    box = layout.labels[0]
    right = slice(box.left + box.width // 2, box.right)

    def ink(img):
        return (np.abs(img[box.top : box.bottom, right].astype(int) - paper).sum(axis=2) > 150).sum()

    assert ink(plate) > ink(numbers_only) + 30
    cap = layout.caption
    assert np.ptp(plate[cap.top : cap.bottom, cap.left : cap.right]) > 100


def test_muybridge_grid_behind_subject_and_clean_is_white():
    frames = loop(4)
    cfg = PlateConfig(cell_height=90, cols=4, labels=False, ground="dark")
    dark = render_plate(frames, ground_line=GROUND, config=cfg)
    box = plate_layout(4, H, W, config=cfg, caption_lines=0).cells[0]
    cell = dark[box.top : box.bottom, box.left : box.right].astype(int)
    assert np.median(cell) < 40  # a dark plate
    ground_row = cell[GROUND - 1 : GROUND + 2].max(axis=0).max(axis=1)
    assert (ground_row > 90).mean() > 0.5  # the ground rule runs across the cell...
    assert tuple(cell[30, 25]) == (200, 80, 40)  # ...behind the opaque subject
    clean = render_plate(
        frames, ground_line=GROUND, config=PlateConfig(style="clean", cell_height=90, cols=4, labels=False)
    )
    cell = clean[box.top : box.bottom, box.left : box.right]
    assert np.median(cell) == 255 and tuple(cell[30, 25]) == (200, 80, 40)


def test_write_plate_png_and_pdf(tmp_path):
    info = write_plate(
        loop(6),
        tmp_path / "p.png",
        tmp_path / "p.pdf",
        source_frames=range(6),
        caption=["x"],
        config=PlateConfig(cell_height=60),
    )
    assert info.n_cells == 6 and info.cols * info.rows >= 6
    with Image.open(info.png) as im:
        assert im.size == (info.width, info.height)
    assert info.pdf.read_bytes()[:5] == b"%PDF-"


def test_auto_cols_is_landscape():
    layout = plate_layout(24, H, W, config=PlateConfig(cell_height=100))
    assert layout.width > layout.height and layout.rows * layout.cols - 24 < layout.cols


def test_contact_is_the_widest_stance_and_order():
    frames = loop(20)
    assert feet_spread(frames[5][..., 3], ground_line=GROUND) > feet_spread(
        frames[0][..., 3], ground_line=GROUND
    )
    assert contact_position([f[..., 3] for f in frames], ground_line=GROUND) in (5, 15)
    assert loop_order(20, start=15, every=3) == [15, 18, 1, 4, 7, 10, 13]


def decode(path, *, alpha=False):
    with av.open(str(path)) as c:
        st = c.streams.video[0]
        ctx = av.CodecContext.create("libvpx-vp9", "r") if alpha else st.codec_context
        frames = []
        for packet in c.demux(st):
            for f in ctx.decode(packet):
                frames.append(f.to_ndarray(format="rgba" if alpha else "rgb24"))
        info = {
            "codec": st.codec_context.name,
            "pix_fmt": st.codec_context.pix_fmt,
            "rate": st.average_rate,
            "metadata": dict(st.metadata),
        }
        return info, frames


def test_mp4_is_h264_yuv420p_even_and_repeated(tmp_path):
    frames = [f[:-1, :-1] for f in loop(10)]  # odd size 89x49
    info = write_movie(frames, tmp_path / "l.mp4", fps=25, repeat=3)
    st, got = decode(info.path)
    assert st["codec"] == "h264" and st["pix_fmt"] == "yuv420p"
    assert len(got) == 30 and got[0].shape == (90, 50, 3)
    assert (info.width, info.height, info.n_frames) == (50, 90, 30)
    assert float(st["rate"]) == 25
    # white background by default of the caller; here black: the corner is dark, the body orange
    assert got[0][2, 2].max() < 30 and got[0][30, 25, 0] > 150


def test_duration_and_ntsc_rate(tmp_path):
    info = write_movie(loop(10), tmp_path / "d.mp4", fps=29.97, duration_s=1.0, background="#ffffff")
    st, got = decode(info.path)
    assert len(got) == 30 and st["rate"] == fps_fraction(29.97)


def test_webm_keeps_alpha(tmp_path):
    info = write_movie(loop(8), tmp_path / "a.webm", fps=25, background="transparent", repeat=2)
    st, got = decode(info.path, alpha=True)
    assert st["metadata"].get("alpha_mode") == "1" and info.pix_fmt == "yuva420p"
    assert len(got) == 16 and got[0].shape == (H, W, 4)
    assert got[0][2, 2, 3] < 10 and got[0][30, 25, 3] > 245  # real alpha: clear background, opaque body
    with pytest.raises(ValueError, match="alpha"):
        write_movie(loop(2), tmp_path / "x.mp4", fps=25, background="transparent")


def test_prores_4444_keeps_alpha(tmp_path):
    info = write_movie(loop(4), tmp_path / "a.mov", fps=24, background="transparent")
    st, got = decode(info.path)
    assert st["codec"] == "prores" and "yuva444" in st["pix_fmt"]
    assert len(got) == 4
