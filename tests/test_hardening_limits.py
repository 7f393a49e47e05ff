"""Hardening, more sizes from outside (issue 13): composite's length, export --every, a keyframe
style mix's timing ratio. Each is refused before any work, in one line, exit 2.

On old code the composite cases run for ever and the mixes take 7 GiB: try them with a timeout and
a memory limit (``ulimit -v``).
"""

from __future__ import annotations

import json
import shutil

import pytest

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_OK, EXIT_USAGE
from videoloop.export.composite import MAX_COMPOSITE_CYCLES, MAX_COMPOSITE_FRAMES
from videoloop.mocap.bvh import write_bvh
from videoloop.mocap.synth import synthetic_walk


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, err


def one_line(err: str) -> bool:
    return "Traceback" not in err and "internal error" not in err and len(err) < 600


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    root = tmp_path_factory.mktemp("limits")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    with pytest.raises(SystemExit) as exc:
        main(["find", str(clip), "-o", str(root / "walk.loop"), "-q"])
    assert exc.value.code == EXIT_OK
    return root


@pytest.mark.parametrize(
    "length, says",
    [
        (["--duration", "1e9"], "--duration must be in (0, 3600]"),
        (["--frames", "1000000000"], f"--frames must be in 1..{MAX_COMPOSITE_FRAMES}"),
        (["--cycles", "100000000"], f"--cycles must be in 1..{MAX_COMPOSITE_CYCLES}"),
        (["--duration", "1", "--fps", "1e9"], "--fps must be in 0.01..10000"),
        (["--cycles", "9000"], f"over the {MAX_COMPOSITE_FRAMES} frame cap"),  # 9000 x 24 frames
    ],
    ids=["duration", "frames", "cycles", "fps", "cycles-frames"],
)
def test_composite_length_is_capped(root, tmp_path, capsys, length, says):
    out = tmp_path / "scene.mp4"
    args = ["composite", "--background", SAMPLES / "walker_textured_plate.png", root / "walk.loop"]
    code, err = cli([*args, "--at", "100,200", *length, "-o", out], capsys)
    assert code == EXIT_USAGE and one_line(err) and says in err, err
    assert not out.exists()


def test_export_every_is_capped(root, tmp_path, capsys):
    code, err = cli(
        ["export", root / "walk.loop", "--gif", "--every", "100000000", "-o", tmp_path / "o"], capsys
    )
    assert code == EXIT_USAGE and one_line(err) and "--every must be in 1..100" in err, err
    assert not (tmp_path / "o").exists()


@pytest.fixture(scope="module")
def preset(root):
    """A keyframe preset learned from two synthetic walks, its timing ratio set to the cap (10)."""
    write_bvh(synthetic_walk(n_strides=3).motion, root / "n.bvh")
    write_bvh(synthetic_walk(n_strides=3, lean_deg=15, stride_frames=40).motion, root / "o.bvh")
    lib = root / "lib"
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
                str(lib),
                "-q",
            ]
        )
    assert exc.value.code == EXIT_OK
    d = json.loads((lib / "styles" / "old.json").read_text())
    d["timing"]["ratio"] = 10.0
    (root / "r10.json").write_text(json.dumps(d))
    return root / "r10.json"


@pytest.mark.parametrize(
    "how",
    [["--style", "{p}=5"], ["--style", "{p}", "--strength", "5"], ["--style", "{p}", "--strength", "1e9"]],
    ids=["weight", "strength", "strength-1e9"],
)
def test_a_keyframe_mix_beyond_the_timing_cap_is_refused(root, preset, tmp_path, capsys, how):
    out = tmp_path / "s.bvh"
    args = [a.format(p=preset) for a in how]
    code, err = cli(["style", "embed", root / "n.bvh", *args, "-o", out], capsys)
    assert code == EXIT_USAGE and one_line(err) and "timing ratio is outside 0.1..10" in err, err
    assert not out.exists()
    code, err = cli(["style", "embed", root / "n.bvh", "--style", preset, "--no-retime", "-o", out], capsys)
    assert code == EXIT_OK, err


@pytest.mark.parametrize(
    "option, value, top",
    [("--workers", "1000000", 256), ("--retries", "1000000", 100), ("--window", "100000000", 100_000)],
)
def test_batch_sizes_are_capped_before_the_cluster_starts(tmp_path, capsys, option, value, top):
    archive = tmp_path / "archive"
    archive.mkdir()
    shutil.copy(SAMPLES / "walker_green.mp4", archive / "walk.mp4")
    code, err = cli(["batch", archive, "--library", tmp_path / "lib", option, value, "-q"], capsys)
    assert code == EXIT_USAGE and one_line(err) and f"{option} must be at most {top}" in err, err
    assert not (tmp_path / "lib").exists()
