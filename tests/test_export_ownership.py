"""Exports into the loop folder replace what videoloop made there, refuse the user's own files, and the
``--help`` examples of ``export`` run as printed."""

from __future__ import annotations

import re
import shlex
import shutil

import click
import pytest
from click.testing import CliRunner
from PIL import Image

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.cli.export import EXPORT_EPILOG
from videoloop.export.ownership import fingerprint, made_by_videoloop, record_exports
from videoloop.report import load_report


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture
def found(tmp_path):
    clip = tmp_path / "walker.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    res = run("find", clip, "-o", tmp_path / "walk.loop", "-q")
    assert res.exit_code == 0, res.output
    return tmp_path / "walk.loop"


def test_export_replaces_what_find_made_and_earlier_exports(found):
    gif_by_find = fingerprint(found / "loop.gif")
    res = run("export", found, "--plate", "--gif")  # the first export a user types
    assert res.exit_code == 0, res.output
    assert fingerprint(found / "loop.gif") != gif_by_find and (found / "plate.pdf").is_file()
    res = run("export", found, "--gif", "--every", "3", "--start-at", "contact", "--max-size", "320")
    assert res.exit_code == 0, res.output  # replaces the previous export's GIF too
    res = run("export", found, "--frames", "--plate")
    assert res.exit_code == 0, res.output  # find's frames/, the earlier plate


def test_export_refuses_the_users_own_and_changed_files(found):
    Image.new("RGB", (8, 8), "red").save(found / "plate.png")  # the user's own plate.png
    res = run("export", found, "--plate")
    assert res.exit_code == 6 and "not one videoloop made" in res.output
    with Image.open(found / "plate.png") as im:
        assert im.size == (8, 8)
    assert run("export", found, "--plate", "--force").exit_code == 0
    # find's loop.gif, changed by the user since: theirs now
    (found / "loop.gif").write_bytes((found / "loop.gif").read_bytes() + b"\0")
    res = run("export", found, "--gif")
    assert res.exit_code == 6
    # an output folder elsewhere: nothing there is videoloop's until an export writes it
    report = load_report(found)
    other = found.parent / "elsewhere"
    other.mkdir()
    (other / "loop.gif").write_bytes(b"GIF89a")
    assert not made_by_videoloop(report, other / "loop.gif")
    record_exports(other, [other / "loop.gif"])
    assert made_by_videoloop(report, other / "loop.gif")
    assert made_by_videoloop(report, other / "missing.gif")


def _examples(epilog: str, command: str) -> list[list[str]]:
    out = []
    for line in epilog.splitlines():
        line = re.split(r"\s#\s", line, maxsplit=1)[0].strip()  # a comment, not '#202020'
        if line.startswith(f"videoloop {command} "):
            out.append(shlex.split(line)[1:])
    return out


def test_every_export_help_example_runs(found, tmp_path, monkeypatch):
    examples = _examples(EXPORT_EPILOG, "export")
    assert len(examples) >= 7
    moved = tmp_path / "new" / "place" / "clip.mp4"
    moved.parent.mkdir(parents=True)
    shutil.copy(SAMPLES / "walker_green.mp4", moved)
    monkeypatch.chdir(tmp_path)
    for args in examples:  # in order, in one loop folder, as a user would type them
        args = [
            {
                "walk.loop": str(found),
                "~/shots/walk": str(tmp_path / "shots"),
                "/new/place/clip.mp4": str(moved),
            }.get(a, a)
            for a in args
        ]
        res = run(*args)
        assert res.exit_code == 0, (args, res.output)
