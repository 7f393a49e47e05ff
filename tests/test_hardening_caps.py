"""Hardening, sizes from outside: every one has a cap checked before the work starts, and special
files are refused (issue 13). Each case returns at once with one line and a documented code."""

import json
import os
import shutil

import pytest

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_OK, EXIT_USAGE
from videoloop.mocap.bvh import format_bvh
from videoloop.mocap.synth import synthetic_walk


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def last_line(err: str) -> str:
    return err.strip().splitlines()[-1]


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err and len(err) < 400


@pytest.fixture(scope="module")
def loop_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("caps")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    with pytest.raises(SystemExit) as exc:
        main(["find", str(clip), "-o", str(root / "walk.loop"), "-q"])
    assert exc.value.code == EXIT_OK
    return root / "walk.loop"


@pytest.mark.parametrize(
    "args, says",
    [
        (["--movie", "--repeat", "100000000"], "--repeat must be in 1..1000"),
        (["--movie", "--duration", "1e9"], "--duration must be in (0, 3600]"),
    ],
)
def test_export_movie_length_is_capped(loop_dir, tmp_path, capsys, args, says):
    code, _, err = cli(["export", loop_dir, "-o", tmp_path / "out", *args], capsys)
    assert code == EXIT_USAGE and says in last_line(err), err
    assert not (tmp_path / "out").exists()


def test_compound_length_is_capped(tmp_path, capsys):
    code, _, err = cli(
        ["find", SAMPLES / "walker_green.mp4", "--compound", "1000000000", "-o", tmp_path / "c.loop"], capsys
    )
    assert code == EXIT_USAGE and "--compound must be in 2..20000" in last_line(err), err
    assert not (tmp_path / "c.loop").exists()


def test_report_with_200000_compound_frames_is_refused_before_writing(loop_dir, tmp_path, capsys):
    crafted = tmp_path / "crafted.loop"
    shutil.copytree(loop_dir, crafted)
    d = json.loads((crafted / "report.json").read_text())
    lp = d["loop"]
    d["compound"] = {
        "length": 200000,
        "seconds": 8000.0,
        "cost": 1.0,
        "worst_seam_ratio": 0.1,
        "good": True,
        "transitions": [lp],
        "frames": [lp["start"]] * 200000,
    }
    (crafted / "report.json").write_text(json.dumps(d))
    before = (crafted / "report.json").read_bytes()
    code, _, err = cli(["export", crafted, "--gif", "--plate", "-o", tmp_path / "out"], capsys)
    assert code == EXIT_INPUT and one_line(err) and "200000 frames" in err, err
    assert not (tmp_path / "out").exists()
    assert (crafted / "report.json").read_bytes() == before


@pytest.fixture(scope="module")
def walks(tmp_path_factory):
    root = tmp_path_factory.mktemp("styles")
    (root / "n.bvh").write_text(format_bvh(synthetic_walk(n_strides=3).motion))
    (root / "o.bvh").write_text(
        format_bvh(synthetic_walk(n_strides=3, lean_deg=15, stride_frames=40, step_length=24).motion)
    )
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "style",
                "learn",
                str(root / "n.bvh"),
                str(root / "o.bvh"),
                "--name",
                "old",
                "--library",
                str(root / "lib"),
                "-q",
            ]
        )
    assert exc.value.code == EXIT_OK
    return root


def _preset(walks, tmp_path, change):
    d = json.loads((walks / "lib" / "styles" / "old.json").read_text())
    change(d)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize(
    "change, says",
    [
        (lambda d: d["timing"].__setitem__("ratio", 1e6), "timing.ratio must be in 0.1..10"),
        (lambda d: d["timing"].__setitem__("ratio", 1e-6), "timing.ratio must be in 0.1..10"),
        (lambda d: d.__setitem__("channels", []), "no channel maps"),
    ],
)
def test_preset_caps(walks, tmp_path, capsys, change, says):
    """A preset with timing.ratio 1e6 took 8 GB and two minutes; one with no channels crashed."""
    preset = _preset(walks, tmp_path, change)
    code, _, err = cli(
        ["style", "embed", walks / "n.bvh", "--style", preset, "-o", tmp_path / "s.bvh"], capsys
    )
    assert code == EXIT_INPUT and one_line(err) and says in err, err
    assert not (tmp_path / "s.bvh").exists()


def test_preset_nested_100000_deep_is_one_line(walks, tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    code, _, err = cli(["style", "embed", walks / "n.bvh", "--style", deep, "-o", tmp_path / "s.bvh"], capsys)
    assert code == EXIT_INPUT and one_line(err), err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_where_a_preset_is_expected_is_refused(walks, tmp_path, capsys):
    fifo = tmp_path / "p.json"
    os.mkfifo(fifo)
    code, _, err = cli(["style", "embed", walks / "n.bvh", "--style", fifo, "-o", tmp_path / "s.bvh"], capsys)
    assert code == EXIT_INPUT and one_line(err) and "regular file" in err, err
