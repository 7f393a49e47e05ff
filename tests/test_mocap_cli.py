"""``videoloop mocap`` and ``videoloop style`` on the command line (CliRunner, tmp_path)."""

from __future__ import annotations

import json

import av
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from videoloop.cli import cli
from videoloop.errors import OutputRefused
from videoloop.mocap import read_bvh, write_bvh
from videoloop.mocap.synth import synthetic_walk


@pytest.fixture()
def walks(tmp_path):
    n = write_bvh(synthetic_walk(n_strides=5).motion.replace(name="neutral"), tmp_path / "neutral.bvh")
    old = synthetic_walk(n_strides=5, stride_frames=40, lean_deg=20, step_length=24).motion
    o = write_bvh(old, tmp_path / "old.bvh")
    return n, o


def _run(args, **kw):
    r = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kw)
    return r


def test_info_and_gait(walks):
    n, _ = walks
    r = _run(["mocap", "info", n, "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert (
        d["frames"] == 180 and d["fps"] == 30.0 and d["measurements_units"]["leg_length"] == pytest.approx(88)
    )
    r = _run(["mocap", "gait", n, "--json", "--no-cycle"])
    d = json.loads(r.output)
    assert [s["foot"] for s in d["steps"][:2]] == ["right", "left"] and d["step_frames"] == 18


def test_render_mp4_webm_and_frames(walks, tmp_path):
    n, _ = walks
    mp4 = tmp_path / "w.mp4"
    r = _run(["mocap", "render", n, "-o", mp4, "--size", "96x64", "--camera", "follow", "-q"])
    assert r.exit_code == 0, r.output
    with av.open(str(mp4)) as c:
        s = c.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(s)]
    assert len(frames) == 180 and frames[0].shape == (64, 96, 3)
    corner = frames[0][:4, :4].reshape(-1, 3).mean(axis=0)
    assert corner[1] > 150 and corner[0] < 40  # green screen
    webm = tmp_path / "w.webm"
    assert (
        _run(
            ["mocap", "render", n, "-o", webm, "--size", "64x64", "--background", "transparent", "-q"]
        ).exit_code
        == 0
    )
    assert webm.stat().st_size > 0
    out = tmp_path / "frames"
    assert (
        _run(
            ["mocap", "render", n, "-o", out, "--size", "64x48", "--background", "transparent", "-q"]
        ).exit_code
        == 0
    )
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == 180
    rgba = np.asarray(Image.open(pngs[0]))
    assert rgba.shape == (48, 64, 4) and rgba[..., 3].min() == 0 and rgba[..., 3].max() == 255
    with pytest.raises(OutputRefused):  # exists without --force (main() maps it to exit 6)
        _run(["mocap", "render", n, "-o", mp4, "--size", "96x64"])
    r = _run(["mocap", "render", n, "-o", tmp_path / "t.mp4", "--background", "transparent"])
    assert r.exit_code == 2 and "webm" in r.output


def test_learn_list_embed(walks, tmp_path):
    n, o = walks
    lib = tmp_path / "lib"
    r = _run(["style", "learn", n, o, "--name", "elderly", "--library", lib, "--licence", "CC0", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["timing_ratio"] == pytest.approx(40 / 36, abs=1e-3) and d["licence"] == "CC0"
    assert (lib / "styles" / "elderly.json").exists()
    r = _run(["style", "list", "--library", lib])
    assert "elderly" in r.output and "x1.111" in r.output
    out = tmp_path / "old_walk.bvh"
    r = _run(
        [
            "style",
            "embed",
            n,
            "--style",
            "elderly",
            "--start",
            "0",
            "--end",
            "43",  # inclusive: frames 0..43
            "-o",
            out,
            "--library",
            lib,
            "--json",
        ]
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["frames_out"] - d["frames_in"] == round(43 * 40 / 36) - 43
    assert read_bvh(out).n_frames == d["frames_out"]
    mix = tmp_path / "mix.bvh"
    r = _run(
        [
            "style",
            "embed",
            n,
            "--style",
            "elderly=0.6",
            "--style",
            str(lib / "styles" / "elderly.json") + "=0.4",
            "--parts",
            "arms,legs",
            "-o",
            mix,
            "--library",
            lib,
        ]
    )
    assert r.exit_code == 0, r.output
    r = _run(
        [
            "style",
            "embed",
            n,
            "--style",
            "elderly",
            "--parts",
            "tail",
            "-o",
            tmp_path / "x.bvh",
            "--library",
            lib,
        ]
    )
    assert r.exit_code == 2
    env_lib = {"VIDEOLOOP_LIBRARY": str(lib)}
    assert "elderly" in _run(["style", "list"], env=env_lib).output


def test_unreadable_inputs_exit_4(tmp_path):
    from videoloop.cli import main

    bad = tmp_path / "bad.bvh"
    bad.write_text(
        "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1\n"
    )
    with pytest.raises(SystemExit) as e:
        main(["mocap", "info", str(bad)])
    assert e.value.code == 4
    (tmp_path / "lib" / "styles").mkdir(parents=True)
    (tmp_path / "lib" / "styles" / "broken.json").write_text("{")
    with pytest.raises(SystemExit) as e:
        main(
            [
                "style",
                "embed",
                str(bad),
                "--style",
                "broken",
                "--library",
                str(tmp_path / "lib"),
                "-o",
                str(tmp_path / "o.bvh"),
            ]
        )
    assert e.value.code == 4
