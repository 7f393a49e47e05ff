"""Hardening, motion capture: BVH files nobody planned for, special files, render options,
a 100 000-frame capture (issue 13)."""

import os
import re

import numpy as np
import pytest

from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_USAGE
from videoloop.mocap.bvh import format_bvh
from videoloop.mocap.synth import synthetic_walk, turning_joint


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err and len(err) < 400


@pytest.fixture(scope="module")
def walk_text():
    return format_bvh(synthetic_walk(n_strides=2).motion)


@pytest.fixture(scope="module")
def chain_bvh(tmp_path_factory):
    """A 1000-joint chain (no feet, no hands): deep, wide, and not a biped."""
    lines = [
        "HIERARCHY",
        "ROOT J0",
        "{",
        "OFFSET 0 0 0",
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    ]
    for i in range(1, 1000):
        lines += [f"JOINT J{i}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * 1000
    lines += ["MOTION", "Frames: 20", "Frame Time: 0.0333"] + [" ".join(["0"] * (6 + 999 * 3))] * 20
    path = tmp_path_factory.mktemp("chain") / "chain.bvh"
    path.write_text("\n".join(lines) + "\n")
    return path


BROKEN = {
    "frames0": lambda t: re.sub(
        r"Frames: \d+\nFrame Time: ([^\n]*)\n(.|\n)*", r"Frames: 0\nFrame Time: \1\n", t
    ),
    "frame_time_3600": lambda t: re.sub(r"Frame Time: [^\n]*", "Frame Time: 3600", t),
    "frame_time_1e-300": lambda t: re.sub(r"Frame Time: [^\n]*", "Frame Time: 1e-300", t),
    "offset_1e300": lambda t: re.sub(r"OFFSET [^\n]*", "OFFSET 1e300 0 0", t, count=1),
    "value_1e300": lambda t: (
        t.rstrip("\n").rsplit("\n", 1)[0]
        + "\n"
        + t.rstrip("\n").rsplit("\n", 1)[1].replace(t.rstrip("\n").rsplit("\n", 1)[1].split()[0], "1e300", 1)
        + "\n"
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
@pytest.mark.parametrize("command", ["info", "gait", "render", "find"])
def test_broken_bvh_is_one_line_exit_4(tmp_path, capsys, walk_text, case, command, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / f"{case}.bvh"
    path.write_text(BROKEN[case](walk_text))
    before = path.read_bytes()
    args = {
        "info": ["mocap", "info", path],
        "gait": ["mocap", "gait", path],
        "render": ["mocap", "render", path, "-o", tmp_path / "r.mp4"],
        "find": ["find", path, "-o", tmp_path / "f.loop", "-q"],
    }[command]
    code, _, err = cli(args, capsys)
    assert code == EXIT_INPUT and one_line(err), err
    assert path.read_bytes() == before
    assert not (tmp_path / "r.mp4").exists() and not (tmp_path / "f.loop").exists()


@pytest.mark.parametrize("command", ["gait", "render", "find"])
def test_no_feet_and_1000_joint_chain_are_one_short_line(tmp_path, capsys, chain_bvh, command):
    nofeet = tmp_path / "nofeet.bvh"
    nofeet.write_text(format_bvh(turning_joint(n_frames=30)))
    for path in (nofeet, chain_bvh):
        args = {
            "gait": ["mocap", "gait", path],
            "render": ["mocap", "render", path, "-o", tmp_path / "r.mp4"],
            "find": ["find", path, "-o", tmp_path / "f.loop", "-q"],
        }[command]
        code, _, err = cli(args, capsys)
        assert code == EXIT_INPUT and one_line(err), err
        assert "J999" not in err  # the joints are not listed


def test_1000_joint_chain_info_works(capsys, chain_bvh):
    code, out, err = cli(["mocap", "info", chain_bvh, "--json"], capsys)
    assert code == 0, err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("command", ["info", "gait", "find"])
def test_a_fifo_where_a_bvh_is_expected_is_refused(tmp_path, capsys, command):
    fifo = tmp_path / "walk.bvh"
    os.mkfifo(fifo)
    args = {
        "info": ["mocap", "info", fifo],
        "gait": ["mocap", "gait", fifo],
        "find": ["find", fifo, "-q", "-o", tmp_path / "x"],
    }
    code, _, err = cli(args[command], capsys)  # returns at once: never opens the FIFO
    assert code == EXIT_INPUT and one_line(err) and "regular file" in err, err


def test_render_to_an_unknown_suffix_is_a_usage_error(tmp_path, capsys, walk_text):
    path = tmp_path / "walk.bvh"
    path.write_text(walk_text)
    code, _, err = cli(["mocap", "render", path, "-o", tmp_path / "out.txt"], capsys)
    assert code == EXIT_USAGE and "Traceback" not in err and ".txt" in err, err
    assert not (tmp_path / "out.txt").exists()


@pytest.mark.parametrize("size", ["100000x100000", "8193x100", "99999999999999x16"])
def test_render_size_is_capped(tmp_path, capsys, walk_text, size):
    path = tmp_path / "walk.bvh"
    path.write_text(walk_text)
    code, _, err = cli(["mocap", "render", path, "-o", tmp_path / "o.mp4", "--size", size], capsys)
    assert code == EXIT_USAGE and "16..8192" in err, err
    assert len(err) < 400


def test_long_capture_uses_the_band_not_a_dense_matrix(tmp_path, monkeypatch):
    """``find`` on a long BVH built a T x T matrix (37 GiB at 100 000 frames). Past the dense limit
    the heat map's distances come in lag form, as for video; the dense path is not taken."""
    import videoloop.mocap.find as mfind
    from videoloop.similarity import SimilarityConfig

    n = SimilarityConfig().dense_limit + 300
    motion = synthetic_walk(n_strides=n / 36).motion
    path = tmp_path / "long.bvh"
    path.write_text(format_bvh(motion, precision=3))

    def no_dense(*a, **k):
        raise AssertionError("dense distance matrix built for a long capture")

    monkeypatch.setattr(mfind, "distance_matrix", no_dense)
    result = mfind.find_mocap_loop(path)
    assert result.dp is None and result.dp_lags is not None
    assert result.dp_lags.shape[0] == motion.n_frames
    assert result.dp_lags.shape[1] < 200  # lags up to the longest loop, not the whole capture
    assert result.loop is not None and abs(result.loop.length - 36) <= 1
    # the heat map draws the band
    from videoloop.export.similarity_map import render_similarity_map

    img = render_similarity_map(result)
    assert img.ndim == 3 and img.dtype == np.uint8
