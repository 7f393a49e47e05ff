"""``videoloop sheet``: contact sheets of any clip at an interval or count, with timestamps and a header."""

from __future__ import annotations

import json
import re
import zlib

import av
import click
import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.export.plate import PlateConfig, plate_layout
from videoloop.export.sheet import SheetConfig, Span, parse_span, sheet_indices, timestamp

WALKER = SAMPLES / "walker_green.mp4"  # 100 frames, 25 fps, 320x240


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    """``videoloop`` as the console script runs it (errors -> one line + exit code)."""
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


def test_indices_by_interval_count_and_range():
    assert sheet_indices(100, 25, SheetConfig(every=Span(0.5))) == [0, 12, 25, 37, 50, 62, 75, 87]
    assert sheet_indices(100, 25, SheetConfig(every=Span(30, "f"))) == [0, 30, 60, 90]
    assert sheet_indices(100, 25, SheetConfig(count=5)) == [0, 24, 49, 74, 99]
    assert sheet_indices(100, 25, SheetConfig()) == sorted(set(sheet_indices(100, 25, SheetConfig(count=24))))
    got = sheet_indices(100, 25, SheetConfig(every=Span(1.0), start=Span(1.0), end=Span(80, "f")))
    assert got == [25, 50, 75]
    # a GIF's own delays: frames at 0, 0.1, 0.4, 0.5 s
    delays = [0.1, 0.3, 0.1, 0.5]
    assert sheet_indices(4, 4 / 1.0, SheetConfig(every=Span(0.2)), delays_s=delays) == [0, 1, 2]
    assert sheet_indices(4, 4 / 1.0, SheetConfig(every=Span(0.1)), delays_s=delays) == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="more than"):
        sheet_indices(100_000, 25, SheetConfig(every=Span(1, "f")))
    with pytest.raises(ValueError, match="empty"):
        sheet_indices(100, 25, SheetConfig(start=Span(3.0), end=Span(1.0)))
    with pytest.raises(ValueError, match="past the clip"):
        sheet_indices(100, 25, SheetConfig(start=Span(9.0)))
    with pytest.raises(ValueError):
        SheetConfig(every=Span(1.0), count=3)


def test_parse_span_and_timestamp():
    assert parse_span("0.5s") == Span(0.5, "s") and parse_span("12") == Span(12, "f")
    assert parse_span("1:30") == Span(90.0, "s")
    for bad in ("abc", "-1", "1.5"):
        with pytest.raises(ValueError):
            parse_span(bad)
    assert timestamp(0.48) == "0:00.48" and timestamp(3725.25) == "1:02:05.25"


def decode(path):
    with av.open(str(path)) as c:
        return [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]


def test_cli_sheet_every_half_second(tmp_path):
    png = tmp_path / "walk.sheet.png"
    res = run(
        "sheet", WALKER, "--every", "0.5s", "--cell-height", "90", "--cols", "4", "-o", png, "--pdf", "--json"
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["frames"] == [0, 12, 25, 37, 50, 62, 75, 87]
    assert doc["times_s"] == pytest.approx([i / 25 for i in doc["frames"]])
    # each cell shows its frame of the clip, whole (not matted), under the header
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    cfg = PlateConfig(cell_height=90, cols=4, caption_position="top", ground="dark")
    layout = plate_layout(8, 240, 320, config=cfg, caption_lines=3)
    assert image.shape[:2] == (layout.height, layout.width) and (layout.cols, layout.rows) == (4, 2)
    assert layout.caption.bottom <= layout.cells[0].top  # the header is on top
    clip = decode(WALKER)
    for k, i in enumerate(doc["frames"]):
        box = layout.cells[k]
        want = cv2.resize(clip[i], (box.width, box.height), interpolation=cv2.INTER_AREA).astype(int)
        got = image[box.top : box.bottom, box.left : box.right]
        assert np.abs(got - want).mean() < 4, (k, i)
        if k:  # and not its neighbour's
            other = cv2.resize(
                clip[doc["frames"][k - 1]], (box.width, box.height), interpolation=cv2.INTER_AREA
            )
            assert np.abs(got - other.astype(int)).mean() > np.abs(got - want).mean()
    # the PDF's lettering is text: timestamps, frame numbers and the header
    data = (tmp_path / "walk.sheet.pdf").read_bytes()
    shown = [s.decode("cp1252") for s in re.findall(rb"\((.*?)\) Tj", data)]
    assert {"0:00.48", "frame 12", "0:03.48", "frame 87", "walker_green.mp4"} <= set(shown)
    assert any(s.startswith("320x240, 25 fps, 100 frames") for s in shown)
    assert b"/DCTDecode" not in data
    head = re.search(rb"/Length (\d+) >>\nstream\n", data[data.index(b"/Subtype /Image") :])
    assert head is not None and zlib  # a Flate image stream


def test_cli_sheet_range_and_count_default_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run("sheet", WALKER, "--count", "4", "--start", "1s", "--end", "60")
    assert res.exit_code == 0, res.output
    assert "4 frames (25..60)" in res.output and (tmp_path / "walker_green.sheet.png").is_file()
    res = run("sheet", WALKER, "--count", "4")
    assert res.exit_code == 6 and "already exists" in res.output
    assert run("sheet", WALKER, "--count", "4", "--force").exit_code == 0


@pytest.mark.parametrize(
    "args, code, message",
    [
        (["--every", "1s", "--count", "3"], 2, "not both"),
        (["--every", "soon"], 2, "expected seconds"),
        (["--every", "1", "--max-cells", "10"], 2, "more than 10"),
        (["--start", "9s"], 2, "past the clip"),
        (["-o", "x.jpg"], 2, ".png"),
    ],
)
def test_cli_sheet_bad_usage(tmp_path, args, code, message):
    res = run("sheet", WALKER, *args, *([] if "-o" in args else ["-o", tmp_path / "s.png"]))
    assert res.exit_code == code and message in res.output, res.output


def test_cli_sheet_unreadable_source(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video")
    res = run("sheet", bad, "-o", tmp_path / "s.png")
    assert res.exit_code == 4, res.output
