"""Compound loops obey the stride rule of plain loops, and a compound that cannot be built still writes its report."""

from __future__ import annotations

import json

import click
import pytest
from click.testing import CliRunner

from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import SHARED_DATA, write_sequence
from videoloop.cli import main
from videoloop.loop import LoopCandidate, compound_loop, stride_lengths_near, whole_strides


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


def _c(start, stop, cost=1.0):
    return LoopCandidate(start, stop, stop - start + 1, cost, 1.0, "primitive")


def test_half_cycle_primitives_are_not_used():
    half, stride = _c(30, 49, 0.2), _c(10, 49, 1.0)  # 20 frames (a step) and 40 (a stride)
    # without the rule, a step and a stride make 60 frames, one of its jumps swapping the legs
    assert compound_loop([half, stride], length=60).length == 60
    assert compound_loop([half, stride], length=60, period_frames=40) is None
    assert compound_loop([half, stride], length=80, period_frames=40).transitions == (stride, stride)
    assert whole_strides(39, 40) and whole_strides(81, 40) and not whole_strides(20, 40)
    assert stride_lengths_near(60, 40) == (40, 80)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    root = tmp_path_factory.mktemp("compound")
    clip = render_walker(WalkerSpec(period_frames=20, n_frames=100, mode="in_place"))
    return write_sequence(root / "frames", clip.frames)


def test_compound_of_whole_strides_and_a_report_when_none_fits(walk, tmp_path):
    res = run("find", walk, "--fps", "25", "--compound", "60", "-o", tmp_path / "ok.loop", "-q")
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "ok.loop" / "report.json").read_text())
    period = doc["period"]["frames"]
    assert all(whole_strides(t["length"], period) for t in doc["compound"]["transitions"])
    # 50 frames is two and a half strides: no compound loop of whole strides has that length
    res = run("find", walk, "--fps", "25", "--compound", "50", "-o", tmp_path / "no.loop")
    assert res.exit_code == 3, res.output
    doc = json.loads((tmp_path / "no.loop" / "report.json").read_text())  # the report is still written
    assert doc["compound"] is None and doc["loop"]["good"] is False
    assert "whole cycles" in doc["verdict"] and "try --compound 40 or 60" in doc["verdict"]
    assert "try --compound 40 or 60" in res.output
    assert not (tmp_path / "no.loop" / "loop.gif").exists()


def test_frostofree_compound_96_writes_the_report():
    clip = SHARED_DATA / "video" / "greenscreen" / "frostofree_greenscreen.mp4"
    if not clip.is_file():
        pytest.skip("shared data not present")
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "frost.loop"
        res = run("find", clip, "--compound", "96", "-o", out, "-q")
        assert res.exit_code == 3, res.output
        doc = json.loads((out / "report.json").read_text())
        assert doc["compound"] is None and "try --compound 76 or 114" in doc["verdict"]
        assert (out / "similarity.png").is_file()
