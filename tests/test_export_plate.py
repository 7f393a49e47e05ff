"""Plates: a ground that contrasts with the subject, and PDFs with vector text, lossless pictures, paper sizes."""

from __future__ import annotations

import re
import shutil
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from videoloop.export.pdf import PageConfig, page_size_pt
from videoloop.export.plate import (
    PlateConfig,
    _render,
    contrast_ground,
    plate_caption,
    plate_layout,
    plate_pdf,
    render_plate,
    write_plate,
)

H, W, GROUND = 90, 50, 84
DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "video"


def figure(t, *, body=(200, 80, 40), legs=(40, 40, 90)):
    f = np.zeros((H, W, 4), np.uint8)
    f[10:60, 20:30] = (*body, 255)
    x = 16 + t
    f[60:GROUND, x : x + 5] = (*legs, 255)
    f[60:GROUND, 30 - t : 35 - t] = (*legs, 255)
    return f


def cell_ground(plate, layout):
    box = layout.cells[0]
    corner = plate[box.top : box.top + 9, box.left : box.left + 9]  # above and beside the subject
    return np.median(corner.reshape(-1, 3), axis=0)  # the ground between the grid's rules


def test_dark_subject_gets_a_light_ground_and_bright_one_a_dark_ground():
    dark = [figure(t, body=(25, 25, 30), legs=(15, 15, 18)) for t in range(4)]
    bright = [figure(t, body=(230, 200, 60), legs=(200, 120, 90)) for t in range(4)]
    assert contrast_ground(dark)[0] == "light" and contrast_ground(bright)[0] == "dark"
    cfg = PlateConfig(cell_height=90, cols=4, labels=False)
    layout = plate_layout(4, H, W, config=cfg, caption_lines=0)
    on_dark_subject = cell_ground(render_plate(dark, ground_line=GROUND, config=cfg), layout)
    on_bright_subject = cell_ground(render_plate(bright, ground_line=GROUND, config=cfg), layout)
    assert on_dark_subject.mean() > 150 and on_bright_subject.mean() < 40
    # asked for explicitly, the ground is what was asked
    forced = render_plate(
        dark, ground_line=GROUND, config=PlateConfig(cell_height=90, cols=4, labels=False, ground="dark")
    )
    assert cell_ground(forced, layout).mean() < 40
    # the clean style stays white whatever the subject
    clean = render_plate(
        dark, ground_line=GROUND, config=PlateConfig(style="clean", cell_height=90, cols=4, labels=False)
    )
    assert tuple(cell_ground(clean, layout)) == (255.0, 255.0, 255.0)
    with pytest.raises(ValueError, match="ground"):
        PlateConfig(ground="grey")


def _matted(path, frames):
    """The subject of a few frames, matted as find mattes them (fitted on frames spread over the clip)."""
    from videoloop.matte import MatteConfig, fit_matte
    from videoloop.source import open_source

    with open_source(path) as src:
        samples = src.read_frames(src.spread_indices(30), max_side=400)
        model = fit_matte(samples, MatteConfig())
        out = []
        for frame in src.read_frames(frames, max_side=400):
            alpha = model.alpha(frame)
            rows, cols = np.flatnonzero(alpha.max(axis=1) > 0.5), np.flatnonzero(alpha.max(axis=0) > 0.5)
            box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
            rgb = model.unspill(frame, alpha)
            out.append(np.dstack([rgb[box], (alpha[box] * 255 + 0.5).astype(np.uint8)]))
    return out


@pytest.mark.parametrize(
    "clip, frames",
    [("greenscreen/izzy90_INPUT.avi", range(40, 80, 8)), ("casia_b/001-nm-01-090.avi", range(60, 80, 4))],
    ids=["izzy90", "casia"],
)
def test_real_dark_clothes_get_a_light_ground(clip, frames):
    """izzy90's black trousers and the CASIA suit: most of the subject would vanish on the dark ground."""
    path = DATA / clip
    if not path.is_file():
        pytest.skip(f"{path} not present")
    ground, visible = contrast_ground(_matted(path, list(frames)))
    assert ground == "light", visible
    assert visible["dark"] < 0.75 < visible["light"]


def _pdf_parts(data: bytes):
    """(MediaBox, the text shown, the picture as an array, its filter) of one of our PDFs."""
    media = [float(v) for v in re.search(rb"/MediaBox \[([^\]]+)\]", data).group(1).split()]
    shown = [s.decode("cp1252") for s in re.findall(rb"\((.*?)\) Tj", data)]
    head = re.search(
        rb"/Subtype /Image /Width (\d+) /Height (\d+)(.*?)/Length (\d+) >>\nstream\n", data, re.S
    )
    w, h, extra, n = int(head.group(1)), int(head.group(2)), head.group(3), int(head.group(4))
    raw = np.frombuffer(zlib.decompress(data[head.end() : head.end() + n]), np.uint8).reshape(h, 1 + 3 * w)
    assert (raw[:, 0] == 2).all()  # PNG "up" predictor on every row
    image = np.cumsum(raw[:, 1:], axis=0, dtype=np.uint8).reshape(h, w, 3)  # undo it (mod 256)
    return media, shown, image, extra


def _plate_args():
    frames = [figure(t) for t in range(6)]
    caption = plate_caption("stick walk", total_frames=120, start=30, length=6, fps=25)
    return frames, caption


@pytest.mark.parametrize(
    "paper, orientation, expect",
    [
        ("a4", "portrait", (595.28, 841.89)),
        ("letter", "landscape", (792, 612)),
        ("a3", "auto", (841.89, 1190.55)),
    ],
)
def test_pdf_paper_vector_text_lossless_picture(paper, orientation, expect):
    """On A3 "auto" picks portrait: six tall cells in two rows fill it more than one row would."""
    frames, caption = _plate_args()
    config = PlateConfig(page=PageConfig(paper=paper, orientation=orientation, dpi=100))
    data, facts = plate_pdf(
        frames, caption=caption, config=config, source_frames=range(30, 36), ground_line=GROUND
    )
    media, shown, image, extra = _pdf_parts(data)
    assert media[2:] == pytest.approx(expect, abs=0.05)
    assert b"/DCTDecode" not in data and b"/FlateDecode" in extra  # lossless, not JPEG
    assert caption[1] in shown and "frame 35" in shown and "6" in shown  # the lettering is text
    assert b"/BaseFont /Helvetica" in data
    # the picture is exactly the plate rendered at the cell height chosen for the page
    h, w = image.shape[:2]
    assert facts["image_px"] == [w, h] and facts["dpi"] == 100
    # it fills the printable area (10 mm margins) on one side, within a cell's rounding
    area = [(v - 2 * 10 * 72 / 25.4) * 100 / 72 for v in media[2:]]
    assert w <= area[0] + 1 and h <= area[1] + 1
    assert max(w / area[0], h / area[1]) > 0.9
    # an exact copy: the same render, lettering left out
    cell_height = None
    for ch in range(16, 4000):
        cfg = PlateConfig(cell_height=ch, page=config.page)
        lay = plate_layout(6, H, W, config=cfg, caption_lines=3, aspect=area[0] / area[1])
        if (lay.width, lay.height) == (w, h):
            cell_height = ch
    assert cell_height is not None
    direct = _render(
        frames,
        caption=caption,
        config=PlateConfig(cell_height=cell_height, page=config.page),
        source_frames=range(30, 36),
        ground_line=GROUND,
        pivot_x=None,
        background=None,
        aspect=area[0] / area[1],
    ).image
    assert np.array_equal(direct, image)


def test_pdf_fit_page_is_the_plate_at_dpi(tmp_path):
    frames, caption = _plate_args()
    info = write_plate(
        frames,
        tmp_path / "p.png",
        tmp_path / "p.pdf",
        caption=caption,
        config=PlateConfig(cell_height=60, page=PageConfig(paper="fit", dpi=200)),
    )
    media, shown, image, _ = _pdf_parts(info.pdf.read_bytes())
    assert image.shape[:2] == (info.height, info.width)
    assert media[2:] == pytest.approx([info.width * 72 / 200, info.height * 72 / 200], abs=0.01)
    assert info.page["paper"] == "fit" and "stick walk" in shown
    with Image.open(info.png) as im:
        assert im.info["dpi"] == pytest.approx((200, 200), abs=0.01)


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="poppler-utils (pdftoppm) not installed")
def test_pdf_renders_with_poppler(tmp_path):
    frames, caption = _plate_args()
    info = write_plate(
        frames,
        tmp_path / "p.png",
        tmp_path / "p.pdf",
        source_frames=range(30, 36),
        caption=caption,
        ground_line=GROUND,
        config=PlateConfig(page=PageConfig(paper="a4", orientation="landscape", dpi=100)),
    )
    text = subprocess.run(
        ["pdftotext", str(info.pdf), "-"], capture_output=True, text=True, check=True
    ).stdout
    assert "Total frames: 120, best frames: 35-30, range: 5" in text and "frame 33" in text
    listing = subprocess.run(
        ["pdfimages", "-list", str(info.pdf)], capture_output=True, text=True, check=True
    ).stdout
    row = listing.splitlines()[-1].split()
    assert row[8] == "image" and row[5] == "rgb" and row[12] == "100"  # flate, not jpeg; 100 dpi on paper
    subprocess.run(["pdftoppm", "-r", "100", "-png", str(info.pdf), str(tmp_path / "r")], check=True)
    page = np.asarray(Image.open(tmp_path / "r-1.png").convert("RGB")).astype(int)
    assert page.shape[:2] == pytest.approx((827, 1169), abs=2)  # A4 landscape at 100 dpi
    _, _, image, _ = _pdf_parts(info.pdf.read_bytes())
    # the picture appears pixel for pixel (it is centred on the page)
    h, w = image.shape[:2]
    top, left = (page.shape[0] - h) // 2, (page.shape[1] - w) // 2
    best = min(
        np.abs(page[top + dy : top + dy + h, left + dx : left + dx + w] - image).mean()
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
        if page[top + dy : top + dy + h, left + dx : left + dx + w].shape == image.shape
    )
    assert best < 5  # the lettering drawn over it is all that differs
    assert page_size_pt("a4", "landscape")[0] > page_size_pt("a4", "landscape")[1]
