"""``--crossfade N`` (the seam blended with the footage next to the loop, length kept) and ``--flip``."""

from __future__ import annotations

import json
import shutil
import types

import click
import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from tests.conftest import SAMPLES
from videoloop.cli import cli, main
from videoloop.export.crossfade import blend_rgba, crossfade_frames, seam_neighbours
from videoloop.export.mirror import flip_frames, flip_loop
from videoloop.export.run import LoopFrames


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def bar(x, *, h=20, w=40):
    f = np.zeros((h, w, 4), np.uint8)
    f[4:18, x : x + 4] = (200, 100, 50, 255)
    return f


def test_blend_is_premultiplied():
    red = np.zeros((1, 2, 4), np.uint8)
    red[0, 0] = (255, 0, 0, 255)
    blue = np.zeros((1, 2, 4), np.uint8)
    blue[0, 0] = (0, 0, 255, 255)
    blue[0, 1] = (0, 0, 255, 255)
    out = blend_rgba(red, blue, 0.25)
    assert out[0, 0].tolist() == [191, 0, 64, 255]
    assert out[0, 1].tolist() == [0, 0, 255, 64]  # half-covered: colour kept, not darkened
    with pytest.raises(ValueError):
        blend_rgba(red, blue[:, :1], 0.5)


def test_crossfade_keeps_length_and_blends_the_continuation_in():
    loop = [bar(2 * t) for t in range(12)]
    after = [bar(2 * k + 1) for k in range(3)]  # what followed: a cycle on, a pixel off
    out = crossfade_frames(loop, after, side="after")
    assert len(out) == 12 and all(np.array_equal(a, b) for a, b in zip(out[3:], loop[3:]))
    for k in range(3):
        assert np.array_equal(out[k], blend_rgba(after[k], loop[k], (k + 1) / 4))
    before = [bar(30), bar(32), bar(34)]
    out = crossfade_frames(loop, before, side="before")
    assert all(np.array_equal(a, b) for a, b in zip(out[:9], loop[:9]))
    assert np.array_equal(out[11], blend_rgba(loop[11], before[2], 0.75))
    for bad in ([], loop):
        with pytest.raises(ValueError):
            crossfade_frames(loop, bad, side="after")


def _report(usable):
    frames = list(usable)
    return types.SimpleNamespace(
        usable=lambda: {i: True for i in frames}, boxes=lambda: {i: (0, 0, 1, 1) for i in frames}
    )


def test_seam_neighbours_after_then_before():
    loop = list(range(20, 30))
    assert seam_neighbours(_report(range(0, 40)), loop, 3) == ("after", [30, 31, 32])
    assert seam_neighbours(_report(range(0, 31)), loop, 3) == ("before", [17, 18, 19])
    with pytest.raises(ValueError, match="no 3 usable frames"):
        seam_neighbours(_report(range(20, 31)), loop, 3)
    with pytest.raises(ValueError, match="not shorter"):
        seam_neighbours(_report(range(0, 40)), loop, 10)


def test_flip_mirrors_frames_and_pivot():
    loop = LoopFrames((bar(3), bar(10)), (5, 6), 25.0, ground_line=18, pivot_x=15)
    flipped = flip_loop(loop)
    assert flipped.pivot_x == 40 - 15 and flipped.ground_line == 18
    assert np.array_equal(flipped.frames[0], bar(3)[:, ::-1]) and flipped.source_frames == (5, 6)
    assert np.array_equal(flip_frames(flipped.frames)[1], bar(10))


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    root = tmp_path_factory.mktemp("walk")
    clip = root / "walker.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    res = run("find", clip, "-o", root / "walker.loop", "-q")
    assert res.exit_code == 0, res.output
    res = run("export", root / "walker.loop", "--frames", "-o", root / "plain", "-q")
    assert res.exit_code == 0, res.output
    return root / "walker.loop", root / "plain"


def frames_of(folder):
    return [cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in sorted((folder / "frames").glob("loop.*.png"))]


def _over_grey(f):
    a = f[..., 3:].astype(float) / 255
    return f[..., :3] * a + 128 * (1 - a)


def _step(a, b):
    """Mean difference of two frames as seen (over grey; colour under alpha 0 does not count)."""
    return float(np.abs(_over_grey(a) - _over_grey(b)).mean())


def test_cli_crossfade_smooths_the_seam_and_keeps_the_loop(walk, tmp_path):
    loop_dir, plain_dir = walk
    out = tmp_path / "cf"
    res = run("export", loop_dir, "--frames", "--gif", "--plate", "--crossfade", "4", "-o", out, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    report = json.loads((loop_dir / "report.json").read_text())
    stop = report["loop"]["stop"]
    variant = doc["outputs"]["variant"]
    assert variant["side"] == "after" and variant["blended_source_frames"] == list(range(stop + 1, stop + 5))
    assert sorted(variant["crossfaded"]) == ["frames", "gif"]
    plain, faded = frames_of(plain_dir), frames_of(out)
    assert len(faded) == len(plain) == report["loop"]["length"]  # never changes the loop's length
    assert all(np.array_equal(_over_grey(a), _over_grey(b)) for a, b in zip(plain[4:], faded[4:]))
    assert not np.array_equal(plain[0], faded[0])
    # the seam (last -> first) is smoother than before, compared with an ordinary step
    steps = np.median([_step(plain[k], plain[k + 1]) for k in range(len(plain) - 1)])
    assert _step(faded[-1], faded[0]) < _step(plain[-1], plain[0])
    assert _step(faded[-1], faded[0]) < 1.5 * steps
    sidecar = json.loads((out / "frames" / "loop.json").read_text())
    assert sidecar["n_frames"] == len(plain)
    from videoloop.export import inspect_gif

    assert inspect_gif(out / "loop.gif").n_frames == len(plain)


def test_cli_flip_mirrors_frames_plate_and_pivot(walk, tmp_path):
    loop_dir, plain_dir = walk
    out = tmp_path / "flip"
    res = run("export", loop_dir, "--frames", "--plate", "--flip", "-o", out)
    assert res.exit_code == 0, res.output
    assert "mirrored left to right" in res.output
    plain, flipped = frames_of(plain_dir), frames_of(out)
    assert all(np.array_equal(_over_grey(a)[:, ::-1], _over_grey(b)) for a, b in zip(plain, flipped))
    a = json.loads((plain_dir / "frames" / "loop.json").read_text())
    b = json.loads((out / "frames" / "loop.json").read_text())
    assert b["pivot_x"] == a["width"] - a["pivot_x"] and b["ground_line"] == a["ground_line"]
    assert (out / "plate.png").is_file()


def test_cli_crossfade_too_long_is_a_usage_error(walk, tmp_path):
    loop_dir, _ = walk
    length = json.loads((loop_dir / "report.json").read_text())["loop"]["length"]
    # through main(): the one error boundary maps BadOption to exit 2
    res = CliRunner().invoke(
        _videoloop, ["export", str(loop_dir), "--gif", "--crossfade", str(length), "-o", str(tmp_path / "x")]
    )
    assert res.exit_code == 2 and "not shorter than the loop" in res.output
    assert not (tmp_path / "x" / "loop.gif").exists()


def test_api_crossfade_and_flip_in_the_export_config(walk, tmp_path):
    """ExportConfig carries crossfade and flip, so the Python API and ``find``'s exports use them too."""
    from videoloop.analyse import find_to_folder
    from videoloop.export.run import ExportConfig, export_loop
    from videoloop.report import load_report

    loop_dir, _ = walk
    res = run("export", loop_dir, "--frames", "--crossfade", "3", "--flip", "-o", tmp_path / "cli", "-q")
    assert res.exit_code == 0, res.output
    config = ExportConfig(outputs=("frames",), crossfade=3, flip=True)
    result = export_loop(load_report(loop_dir), tmp_path / "api", config=config)
    assert result.outputs["variant"]["crossfade"] == 3 and result.outputs["variant"]["flip"]
    cli_frames, api_frames = frames_of(tmp_path / "cli"), frames_of(tmp_path / "api")
    assert len(api_frames) == len(cli_frames) and all(map(np.array_equal, cli_frames, api_frames))
    report = load_report(loop_dir)
    _, written = find_to_folder(report.source.path, tmp_path / "found.loop", exports=config)
    assert written.loop.start == report.loop.start and written.loop.length == report.loop.length
    found = frames_of(tmp_path / "found.loop")
    assert len(found) == len(cli_frames) and all(map(np.array_equal, cli_frames, found))
    with pytest.raises(ValueError, match="crossfade"):
        ExportConfig(outputs=("gif",), crossfade=-1)
