"""Every export, sheet, splice and composite example of the README runs as printed, on a sample."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess

import av
import click
import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from tests.conftest import ROOT, SAMPLES
from videoloop.cli import main


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def readme_examples() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Exporting a loop") : text.index("## The motion library")]
    block = re.search(r"These run as printed.*?```sh\n(.*?)```", section, re.S)
    assert block, "the README's export examples block is missing"
    return [line for line in block.group(1).splitlines() if line.strip()]


def _write_mp4(path, frames, fps=25):
    with av.open(str(path), "w") as c:
        s = c.add_stream("libx264", rate=fps)
        s.width, s.height, s.pix_fmt = frames[0].shape[1], frames[0].shape[0], "yuv420p"
        s.options = {"crf": "12"}
        for f in frames:
            for packet in s.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                c.mux(packet)
        for packet in s.encode():
            c.mux(packet)


def test_readme_export_examples_run_as_printed(tmp_path, monkeypatch):
    from samples.synthetic import WalkerSpec, render_walker

    shutil.copy(SAMPLES / "walker_green.mp4", tmp_path / "clip.mp4")
    take2 = render_walker(WalkerSpec(n_frames=80, seed=7, figure_height_frac=0.5, start_x_frac=0.9))
    _write_mp4(tmp_path / "take2.mp4", list(take2.frames))
    cv2.imwrite(str(tmp_path / "street.png"), np.full((240, 320, 3), (90, 140, 170), np.uint8))
    monkeypatch.chdir(tmp_path)
    examples = readme_examples()
    assert len(examples) >= 12
    for line in examples:
        argv = shlex.split(line)
        assert argv[0] == "videoloop"
        res = CliRunner().invoke(_videoloop, argv[1:], catch_exceptions=False)
        assert res.exit_code == 0, (line, res.output)
    for name in ("walk.loop/plate.pdf", "print/plate.pdf", "facing-right/plate.png", "clip.sheet.pdf",
                 "both.loop/report.json", "both.loop/loop.mp4", "scene.mp4", "inplace.gif"):  # fmt: skip
        assert (tmp_path / name).is_file(), name
    # the Blender command of the README, on the kit the examples made
    blender = re.search(
        r"`(blender -b --python walk\.loop/rotoscope/import_loop\.py[^`]*)`", (ROOT / "README.md").read_text()
    )
    assert blender
    if shutil.which("blender") is None:
        pytest.skip("Blender is not installed")
    argv = shlex.split(blender.group(1))
    proc = subprocess.run(
        [argv[0], "--factory-startup", *argv[1:]],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "PWD": str(tmp_path)},  # Blender resolves paths against $PWD
    )
    assert proc.returncode == 0 and (tmp_path / "walk.blend").is_file(), (
        proc.stdout[-2000:] + proc.stderr[-2000:]
    )


def help_examples(epilog: str) -> list[list[str]]:
    """The example commands of a --help epilog (continuation lines joined, comments dropped)."""
    text = epilog.replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = re.split(r"\s#\s", line, maxsplit=1)[0].strip()  # a comment, not '#202020'
        if line.startswith("videoloop "):
            out.append(shlex.split(line)[1:])
    return out


def test_splice_composite_sheet_help_examples_run_as_printed(tmp_path, monkeypatch):
    from samples.synthetic import WalkerSpec, render_walker
    from videoloop.cli.export import COMPOSITE_EPILOG, SPLICE_EPILOG
    from videoloop.cli.sheet import SHEET_EPILOG

    def run(args):
        res = CliRunner().invoke(_videoloop, args, catch_exceptions=False)
        assert res.exit_code == 0, (args, res.output)

    monkeypatch.chdir(tmp_path)
    shutil.copy(SAMPLES / "walker_green.mp4", "clip.mp4")
    take2 = render_walker(WalkerSpec(n_frames=80, seed=7, figure_height_frac=0.5, start_x_frac=0.9))
    frames = tmp_path / "frames"
    frames.mkdir()
    for k, f in enumerate(take2.frames):
        cv2.imwrite(str(frames / f"{k:04d}.png"), cv2.cvtColor(np.asarray(f), cv2.COLOR_RGB2BGR))
    run(["find", "clip.mp4", "-o", "walk.loop", "-q"])
    run(["find", "frames/%04d.png", "--fps", "25", "-o", "walk2.loop", "-q"])
    for name in ("walk1.loop", "run.loop"):
        shutil.copytree("walk.loop", name)
    for name in ("street.png", "studio.png", "field.png"):
        cv2.imwrite(name, np.full((300, 400, 3), 120, np.uint8))
    examples = help_examples(SPLICE_EPILOG) + help_examples(COMPOSITE_EPILOG) + help_examples(SHEET_EPILOG)
    assert len(examples) >= 10
    for args in examples:
        run(args)
