"""``videoloop style modify`` and the procedural part of ``style list`` (CliRunner, tmp_path)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from videoloop.cli import cli, main
from videoloop.mocap import local_rotations, read_bvh, write_bvh
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.modify import POSTURE_PRESETS, RECIPES, modify, recipe_config


@pytest.fixture(scope="module")
def walk_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("walks")
    return write_bvh(synthetic_walk(n_strides=3).motion.replace(name="walk"), d / "walk.bvh")


def _run(args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def _exit_code(args, capsys):
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in args])
    err = capsys.readouterr().err.strip().splitlines()
    return e.value.code, err


def test_recipe_written_equals_the_api(walk_file, tmp_path):
    out = tmp_path / "sad.bvh"
    r = _run(["style", "modify", walk_file, "--recipe", "sad", "-o", out, "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert info["recipe"] == "sad" and info["paths"]["gain"] == 0.5 and info["feet_repair"]
    assert [p["name"] for p in info["postures"]] == ["head_down"]
    assert info["paths"]["bands_hz"][0] == [7.5, 15.0]  # 30 fps: the bands follow the frame rate
    api = modify(read_bvh(walk_file), config=recipe_config("sad"))
    np.testing.assert_allclose(read_bvh(out).values, api.values, atol=1e-4)  # the file's 6 digits


def test_options_override_and_add_to_a_recipe(walk_file, tmp_path):
    out = tmp_path / "x.bvh"
    r = _run(
        ["style", "modify", walk_file, "--recipe", "strong", "--paths", "1.2", "--timing", "constant=0.5"]
        + ["--posture", "head_up=0.5", "--no-feet", "-o", out, "--json"]
    )
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert info["paths"]["gain"] == 1.2 and not info["feet_repair"]
    assert info["timing"] == {"mode": "constant", "amount": 0.5}
    assert info["postures"] == [{"name": "elbows_out", "scale": 1.0}, {"name": "head_up", "scale": 0.5}]


def test_pose_from_a_bvh_frame(walk_file, tmp_path):
    out = tmp_path / "posed.bvh"
    r = _run(
        ["style", "modify", walk_file, "--pose", f"{walk_file}:20", "--neutral", f"{walk_file}:20", "-o", out]
    )
    assert r.exit_code == 0, r.output
    # the same frame as neutral and expressive: no change
    np.testing.assert_allclose(read_bvh(out).values, read_bvh(walk_file).values, atol=1e-4)
    r = _run(["style", "modify", walk_file, "--pose", f"{walk_file}:20=0.5", "-o", tmp_path / "p2.bvh"])
    assert r.exit_code == 0, r.output
    q0, q1 = local_rotations(read_bvh(walk_file)), local_rotations(read_bvh(tmp_path / "p2.bvh"))
    assert np.abs(np.abs(np.sum(q0 * q1, axis=-1)) - 1).max() > 1e-4  # the posture changed
    # a walk's own mean key pose against itself (the default neutral): no change either
    r = _run(
        ["style", "modify", walk_file, "--pose", f"{walk_file}:mean", "-o", tmp_path / "p3.bvh", "--json"]
    )
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["postures"][0]["name"].endswith("mean-key-pose")
    np.testing.assert_allclose(read_bvh(tmp_path / "p3.bvh").values, read_bvh(walk_file).values, atol=1e-4)


def test_existing_output_needs_force(walk_file, tmp_path, capsys):
    out = tmp_path / "o.bvh"
    out.write_text("keep me")
    code, err = _exit_code(["style", "modify", walk_file, "--paths", "0.5", "-o", out], capsys)
    assert code == 6 and len(err) == 1 and "--force" in err[0]
    assert out.read_text() == "keep me"
    code, _ = _exit_code(["style", "modify", walk_file, "--paths", "0.5", "-o", out, "--force", "-q"], capsys)
    assert code == 0 and read_bvh(out).n_frames == read_bvh(walk_file).n_frames


@pytest.mark.parametrize(
    "extra",
    [
        ["--timing", "fast"],
        ["--timing", "constant=2"],
        ["--bands", "5-2"],
        ["--posture", "grin"],
        ["--recipe", "happy"],
        ["--paths", "-1"],
        ["--pose", "nocolon.bvh"],
    ],
)
def test_bad_values_are_usage_errors(walk_file, tmp_path, capsys, extra):
    code, err = _exit_code(["style", "modify", walk_file, *extra, "-o", tmp_path / "x.bvh"], capsys)
    assert code == 2 and not (tmp_path / "x.bvh").exists()
    assert not any("Traceback" in line for line in err)


def test_missing_or_foreign_inputs(walk_file, tmp_path, capsys):
    code, err = _exit_code(["style", "modify", tmp_path / "nope.bvh", "-o", tmp_path / "x.bvh"], capsys)
    assert code == 4 and len(err) == 1
    from videoloop.mocap.synth import turning_joint

    chain = write_bvh(turning_joint(n_frames=5), tmp_path / "chain.bvh")
    code, err = _exit_code(["style", "modify", chain, "-o", tmp_path / "x.bvh"], capsys)
    assert code == 4 and len(err) == 1 and "biped" in err[0]
    code, err = _exit_code(
        ["style", "modify", walk_file, "--pose", f"{chain}:0", "-o", tmp_path / "x.bvh"], capsys
    )
    assert code == 2 and not (tmp_path / "x.bvh").exists()


def test_style_list_shows_recipes_and_presets(tmp_path):
    r = _run(["style", "list", "--library", tmp_path])
    assert r.exit_code == 0, r.output
    for name in list(RECIPES) + list(POSTURE_PRESETS):
        assert f"  {name} " in r.output
    assert "B H" in r.output  # sad = short paths + head down


def test_a_joint_map_for_a_skeleton_named_otherwise(walk_file, tmp_path, capsys):
    from videoloop.mocap import Skeleton

    m = read_bvh(walk_file)
    sk = m.skeleton
    odd = m.replace(
        skeleton=Skeleton(
            names=tuple(f"jnt{j:02d}" for j in range(sk.n_joints)),
            parents=sk.parents,
            offsets=sk.offsets,
            channels=sk.channels,
            end_sites=sk.end_sites,
        )
    )
    bvh = write_bvh(odd, tmp_path / "odd.bvh")
    idx = {n: f"jnt{j:02d}" for j, n in enumerate(sk.names)}
    mapping = {
        "left_foot": idx["Foot_L"],
        "right_foot": idx["Foot_R"],
        "left_hand": idx["Hand_L"],
        "right_hand": idx["Hand_R"],
        "head": idx["Head"],
        "neck": [idx["Neck"]],
        "left_toe": idx["Toes_L"],
        "right_toe": idx["Toes_R"],
    }
    jm = tmp_path / "joints.json"
    jm.write_text(json.dumps(mapping))
    code, err = _exit_code(["style", "modify", bvh, "--recipe", "sad", "-o", tmp_path / "x.bvh"], capsys)
    assert code == 4 and len(err) == 1 and "--joint-map" in err[0]
    out = tmp_path / "sad.bvh"
    r = _run(["style", "modify", bvh, "--recipe", "sad", "--joint-map", jm, "-o", out])
    assert r.exit_code == 0, r.output
    same = tmp_path / "sad_named.bvh"
    assert _run(["style", "modify", walk_file, "--recipe", "sad", "-o", same]).exit_code == 0
    np.testing.assert_allclose(read_bvh(out).values, read_bvh(same).values, atol=1e-6)
