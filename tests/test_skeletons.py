"""Skeleton families by name and structure, joint maps, units, frame rates; every mocap command on each."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from videoloop.cli import cli
from videoloop.mocap import read_bvh, write_bvh
from videoloop.mocap.body import body_roles, find_body, measure
from videoloop.mocap.gait import analyse_gait, walk_cycle
from videoloop.mocap.motion import Skeleton, forward_kinematics
from videoloop.mocap.skeletons import SkeletonUnrecognised, load_joint_map, parse_joint_map
from videoloop.mocap.synth import FAMILIES, as_family, synthetic_walk

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap"
CMU = DATA / "cmu" / "131_01.bvh"
BANDAI = DATA / "bandai-namco-1" / "dataset-1_walk_normal_001.bvh"

#: What each family's roles must be called (left side; the right mirrors it).
EXPECTED = {
    "bandai": (
        "Hips",
        "UpperLeg_L",
        "LowerLeg_L",
        "Foot_L",
        "Toes_L",
        "Shoulder_L",
        "UpperArm_L",
        "Hand_L",
        "Head",
    ),
    "cmu": (
        "Hips",
        "LeftHip",
        "LeftKnee",
        "LeftAnkle",
        "LeftToe",
        "LeftCollar",
        "LeftShoulder",
        "LeftWrist",
        "Head",
    ),
    "cmu_upleg": (
        "Hips",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "LeftToeBase",
        "LeftShoulder",
        "LeftArm",
        "LeftHand",
        "Head",
    ),
    "mixamo": tuple(
        "mixamorig:" + n
        for n in (
            "Hips",
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftToeBase",
            "LeftShoulder",
            "LeftArm",
            "LeftHand",
            "Head",
        )
    ),
    "blender": (
        "hips",
        "thigh.L",
        "shin.L",
        "foot.L",
        "toe.L",
        "shoulder.L",
        "upper_arm.L",
        "hand.L",
        "head",
    ),
    "unreal": (
        "pelvis",
        "thigh_l",
        "calf_l",
        "foot_l",
        "ball_l",
        "clavicle_l",
        "upperarm_l",
        "hand_l",
        "head",
    ),
    "rigify": (
        "spine",
        "thigh.L",
        "shin.L",
        "foot.L",
        "toe.L",
        "shoulder.L",
        "upper_arm.L",
        "hand.L",
        "spine.006",
    ),
}
ROLES = (
    "hips",
    "left_upper_leg",
    "left_lower_leg",
    "left_foot",
    "left_toe",
    "left_clavicle",
    "left_upper_arm",
    "left_hand",
    "head",
)


def _named_roles(motion, **kw):
    sk = motion.skeleton
    return {role: sk.names[j] for j, role in body_roles(find_body(sk, **kw)).items()}


@pytest.fixture(scope="module")
def walk():
    return synthetic_walk(n_strides=4, stride_frames=36).motion


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_is_recognised(walk, family):
    m = as_family(walk, family)
    roles = _named_roles(m)
    assert tuple(roles[r] for r in ROLES) == EXPECTED[family]
    # the right side mirrors the left, and every joint the walk moves is in a body part
    assert roles["right_foot"] != roles["left_foot"] and roles["right_hand"] != roles["left_hand"]
    body = find_body(m.skeleton)
    parts = set().union(*body.parts.values())
    assert parts == set(m.skeleton.descendants(body.hips))
    # the same measurements as the original skeleton (zero-length joints change nothing)
    assert measure(m).leg_length == pytest.approx(measure(walk).leg_length)


@pytest.mark.parametrize(
    ("scale", "unit"), [(1.0, "cm"), (1 / 2.54, "in"), (0.01, "m"), (10.0, "mm"), (1 / 5.644, "cmu")]
)
def test_units_are_measured_not_assumed(walk, scale, unit):
    m = as_family(walk, "cmu_upleg", scale=scale)
    meas = measure(m)
    assert meas.units == unit
    assert meas.leg_length * meas.metres_per_unit == pytest.approx(0.82)


@pytest.mark.skipif(not (CMU.exists() and BANDAI.exists()), reason="shared mocap data absent")
def test_real_cmu_and_bandai_skeletons():
    cmu = read_bvh(CMU)
    roles = _named_roles(cmu)
    assert [roles[r] for r in ROLES] == [
        "Hips", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "LeftCollar", "LeftShoulder", "LeftWrist", "Head"
    ]  # fmt: skip
    assert [roles[f"spine.{k}"] for k in range(3)] == ["lowerback", "Chest", "Chest2"]
    assert "LHipJoint" not in roles.values()  # zero length: neither hip nor knee
    assert measure(cmu).units == "cmu" and cmu.fps == 120.0
    bandai = read_bvh(BANDAI)
    roles = _named_roles(bandai)
    assert [roles[r] for r in ROLES] == list(EXPECTED["bandai"])
    assert "joint_Root" not in roles.values()
    assert measure(bandai).units == "cm" and bandai.fps == 30.0


def test_rig_helpers_are_not_taken_for_limbs(walk):
    """An Unreal-style skeleton with IK targets hanging off the root (``ik_foot_l``, ``ik_hand_r``)."""
    m = as_family(walk, "unreal")
    sk = m.skeleton
    names, parents = list(sk.names), list(sk.parents)
    offsets, channels, ends = list(sk.offsets), list(sk.channels), list(sk.end_sites)
    for group, kids in (
        ("ik_foot_root", ("ik_foot_l", "ik_foot_r")),
        ("ik_hand_root", ("ik_hand_l", "ik_hand_r")),
    ):
        (
            names.append(group),
            parents.append(0),
            offsets.append(np.zeros(3)),
            channels.append(()),
            ends.append(None),
        )
        g = len(names) - 1
        for k, kid in enumerate(kids):
            names.append(kid), parents.append(g), channels.append(()), ends.append(None)
            offsets.append(np.array([10.0 - 20 * k, 5.0, 0.0]))
    rigged = m.replace(skeleton=Skeleton(names, parents, np.array(offsets), channels, ends))
    assert tuple(_named_roles(rigged)[r] for r in ROLES) == EXPECTED["unreal"]
    assert _named_roles(rigged)["right_hand"] == "hand_r"


def _odd(walk):
    """The walker with names no family uses."""
    sk = walk.skeleton
    names = tuple(f"jnt{j:02d}" for j in range(sk.n_joints))
    return walk.replace(skeleton=Skeleton(names, sk.parents, sk.offsets, sk.channels, sk.end_sites))


def test_unknown_names_give_one_short_line_naming_the_roles(walk):
    with pytest.raises(SkeletonUnrecognised) as err:
        find_body(_odd(walk).skeleton)
    msg = str(err.value)
    assert "\n" not in msg and len(msg) < 250, msg
    assert "left foot" in msg and "right hand" in msg and "--joint-map" in msg
    assert "jnt05" not in msg  # not a list of every joint
    assert set(err.value.missing) == {"left_foot", "right_foot", "left_hand", "right_hand", "head"}


def _main(args, capsys):
    from videoloop.cli import main

    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in args])
    return e.value.code, capsys.readouterr().err


def test_a_joint_map_names_the_ends_and_the_rest_follows(walk, tmp_path, capsys):
    odd = _odd(walk)
    sk = walk.skeleton
    mapping = {
        "left_foot": "jnt15",
        "right_foot": "jnt19",
        "left_hand": "jnt08",
        "right_hand": "jnt12",
        "head": "jnt04",
        "neck": ["jnt03"],
        "left_toe": "jnt16",
        "right_toe": "jnt20",
    }
    got = _named_roles(odd, joint_map=parse_joint_map(mapping))
    want = _named_roles(walk)
    assert {r: n[3:] for r, n in got.items()} == {r: f"{sk.names.index(n):02d}" for r, n in want.items()}
    # on the command line, and the errors of a bad map
    bvh = write_bvh(odd, tmp_path / "odd.bvh")
    jm = tmp_path / "joints.json"
    jm.write_text(json.dumps(mapping))
    r = CliRunner().invoke(cli, ["mocap", "info", str(bvh), "--joint-map", str(jm), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["roles"]["left_upper_leg"] == "jnt13"
    code, err = _main(["mocap", "gait", str(bvh), "--no-cycle"], capsys)
    assert code == 4 and "left foot" in err and len(err.strip().splitlines()) == 1, err
    for bad, words in (
        ({**mapping, "left_ankle": "jnt15"}, "unknown role"),
        ({**mapping, "head": "nose"}, "'nose', not a joint"),
    ):
        jm.write_text(json.dumps(bad))
        code, err = _main(["mocap", "gait", str(bvh), "--joint-map", str(jm)], capsys)
        assert code == 4 and words in err and len(err.strip().splitlines()) == 1, err
    jm.write_text("{not json")
    with pytest.raises(Exception, match="not JSON"):
        load_joint_map(jm)


@pytest.mark.parametrize("family", ["cmu", "mixamo"])
def test_every_mocap_command_on_other_families(walk, family, tmp_path):
    scale = 1 / 2.54 if family == "cmu" else 1.0
    m = as_family(walk, family, scale=scale)
    bvh = write_bvh(m, tmp_path / "walk.bvh")
    run = CliRunner().invoke
    r = run(cli, ["mocap", "info", str(bvh), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["units"] == ("in" if family == "cmu" else "cm")
    r = run(cli, ["mocap", "gait", str(bvh), "--json"])
    assert r.exit_code == 0, r.output
    g = json.loads(r.output)
    assert len(g["steps"]) >= 6 and g["stride_frames"] == pytest.approx(36, abs=1)
    assert g["cycle"]["good"] and abs(g["cycle"]["length"] - 36) <= 1
    r = run(cli, ["mocap", "render", str(bvh), "-o", str(tmp_path / "r.gif"), "--size", "64x64", "-q"])
    assert r.exit_code == 0, r.output
    r = run(cli, ["find", str(bvh), "-o", str(tmp_path / "walk.loop"), "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "walk.loop" / "report.json").read_text())
    assert abs(rep["loop"]["length"] - 36) <= 1, rep["loop"]
    # style learn / embed (keyframe method) on this family's skeleton
    lean = as_family(synthetic_walk(n_strides=4, stride_frames=40, lean_deg=20).motion, family, scale=scale)
    styled = write_bvh(lean, tmp_path / "lean.bvh")
    lib = tmp_path / "lib"
    r = run(cli, ["style", "learn", str(bvh), str(styled), "--name", "lean", "--library", str(lib)])
    assert r.exit_code == 0, r.output
    out = tmp_path / "out.bvh"
    r = run(cli, ["style", "embed", str(bvh), "--style", "lean", "--library", str(lib), "-o", str(out)])
    assert r.exit_code == 0, r.output
    got = read_bvh(out)
    assert got.skeleton.names == m.skeleton.names and got.n_frames > m.n_frames  # slower, as learned
    body = find_body(got.skeleton)
    head = forward_kinematics(got).positions[:, body.head] - forward_kinematics(got).positions[:, body.hips]
    head0 = forward_kinematics(m).positions[:, body.head] - forward_kinematics(m).positions[:, body.hips]
    assert head[:, 2].mean() - head0[:, 2].mean() > 0.1 * measure(m).leg_length  # leaning forward


def test_a_120_fps_walk_is_analysed_at_30_fps(walk):
    fast = synthetic_walk(n_strides=4, stride_frames=144, fps=120.0).motion
    sel = walk_cycle(fast)
    assert sel.good and abs(sel.best.length - 144) <= 4, sel.best
    slow = walk_cycle(walk)
    # the seam is judged against the motion over 1/30 s at both rates
    assert sel.best.seam_ratio == pytest.approx(slow.best.seam_ratio, abs=0.5)
    assert analyse_gait(fast).stride_frames == pytest.approx(144, abs=2)


def test_the_keyframe_preset_applies_across_families(walk):
    from videoloop.mocap.pose import mean_posture
    from videoloop.style.characteristics import embed, learn

    n = synthetic_walk(n_strides=5).motion
    old = synthetic_walk(n_strides=5, lean_deg=25).motion
    p = learn(n, old, name="lean")
    target = as_family(synthetic_walk(n_strides=5, step_length=26).motion, "cmu_upleg")
    out = embed(target, p, retime=False)
    assert out.skeleton.names == target.skeleton.names
    body = find_body(target.skeleton)
    head = target.skeleton.descendants(body.hips).index(body.head) - 1
    lean = mean_posture(out)[head] - mean_posture(target)[head]
    want = (
        mean_posture(old)[find_body(old.skeleton).head - 1] - mean_posture(n)[find_body(n.skeleton).head - 1]
    )
    assert lean[2] == pytest.approx(want[2], rel=0.3) and want[2] > 5  # the head comes forward as learned
    assert np.sign(lean[1]) == np.sign(want[1])
