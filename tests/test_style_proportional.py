"""The proportional walk model on synthetic walks: IK, variables, presets, blending, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.spatial.transform import Rotation

from videoloop.cli import cli
from videoloop.errors import InputUnreadable, OutputRefused
from videoloop.mocap import find_body, forward_kinematics, write_bvh
from videoloop.mocap.ik import swing, two_bone_ik
from videoloop.mocap.synth import synthetic_walk
from videoloop.style import load_preset
from videoloop.style.proportional import (
    EmbedConfig,
    ProportionalPreset,
    blend_presets,
    classify_walk,
    embed_proportional,
    learn_proportional,
    measure_walk,
    proportional_from_dict,
    proportional_to_dict,
    save_proportional,
)


@pytest.fixture(scope="module")
def walk():
    return synthetic_walk(n_strides=5, stride_frames=36).motion


@pytest.fixture(scope="module")
def preset(walk):
    """A preset with known offsets: the walk against itself, offsets then set by hand."""
    p = learn_proportional(walk, walk, name="made")
    styled = {f: p.neutral[f].copy() for f in p.neutral}
    for f in styled:
        styled[f][:, 1] -= 0.03  # hips 3 % of the leg lower
        styled[f][:, 10] -= 0.05  # left wrist lower by 5 % of the arm
        styled[f][:, 13] -= 0.05
        styled[f][:, 5] += [0.06, 0.02, -0.04, 0.0, 0.05]  # the left ankle's lead changes over the step
        styled[f][:, 6] += 0.04  # the right foot further out
    rot = {f: np.zeros_like(r) for f, r in p.rotations.items()}
    for f in rot:
        rot[f][:, 1] = [12.0, 0, 0]  # the spine bends 12 degrees about the left axis (forward)
    return ProportionalPreset(
        name="made",
        neutral=p.neutral,
        styled=styled,
        rotations=rot,
        phases=p.phases,
        timing=p.timing,
        source=p.source,
        conceptual=p.conceptual,
    )


# ------------------------------------------------------------------------ IK


def test_swing_turns_u_onto_v():
    rng = np.random.default_rng(0)
    u, v = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    R = swing(u, v)
    got = np.einsum("tab,tb->ta", R, u / np.linalg.norm(u, axis=1, keepdims=True))
    assert np.allclose(got, v / np.linalg.norm(v, axis=1, keepdims=True), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(swing(u, -u) @ u[..., None], -u[..., None], atol=1e-9)  # opposite vectors


def test_two_bone_ik_reaches_and_keeps_lengths():
    rng = np.random.default_rng(1)
    T = 200
    root = rng.normal(size=(T, 3))
    mid = root + np.array([0.0, -1.0, 0.1]) + 0.05 * rng.normal(size=(T, 3))
    end = mid + np.array([0.0, -1.0, -0.1]) + 0.05 * rng.normal(size=(T, 3))
    l1, l2 = np.linalg.norm(mid - root, axis=1), np.linalg.norm(end - mid, axis=1)
    direction = rng.normal(size=(T, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    target = root + direction * (rng.uniform(0.3, 1.3, size=(T, 1)) * (l1 + l2)[:, None])
    R = Rotation.random(T, random_state=2).as_matrix()
    s = two_bone_ik(root, mid, end, target, upper=R, lower=R)
    assert np.allclose(np.linalg.norm(s.mid - root, axis=1), l1, atol=1e-12)
    assert np.allclose(np.linalg.norm(s.end - s.mid, axis=1), l2, atol=1e-12)
    ok = s.reached
    assert 0 < ok.sum() < T  # some targets were out of reach
    assert np.allclose(s.end[ok], target[ok], atol=1e-9)
    # the rotations carry the bones: the upper rotation turns the old upper bone onto the new one
    bone_local = np.einsum("tba,tb->ta", R, mid - root)
    assert np.allclose(np.einsum("tab,tb->ta", s.upper, bone_local), s.mid - root, atol=1e-9)
    # out of reach: the end lies on the line to the target
    far = ~ok & (np.linalg.norm(target - root, axis=1) > l1 + l2)
    u = (target - root)[far] / np.linalg.norm((target - root)[far], axis=1, keepdims=True)
    w = (s.end - root)[far] / np.linalg.norm((s.end - root)[far], axis=1, keepdims=True)
    assert np.allclose(u, w, atol=1e-9)


# ----------------------------------------------------------------- the model


def test_learning_a_walk_against_itself_is_zero(walk):
    p = learn_proportional(walk, walk, name="same")
    for f in ("left", "right"):
        assert np.abs(p.offsets(f)).max() < 1e-12
        assert np.abs(p.rotations[f]).max() < 1e-6
    assert p.timing.ratio == pytest.approx(1.0) and p.timing.stride_scale == pytest.approx(1.0)


def test_weight_zero_is_the_identity(walk, preset):
    for styles, strength in (
        ([(preset, 0.0)], 1.0),
        ([(preset, 1.0)], 0.0),
        ([(preset, 0.0), (preset, 0.0)], 1.0),
    ):
        out = embed_proportional(walk, styles, config=EmbedConfig(strength=strength))
        assert out.n_frames == walk.n_frames
        assert np.abs(out.values - walk.values).max() < 1e-6


def test_offsets_land_as_asked(walk, preset):
    out = embed_proportional(walk, preset, config=EmbedConfig(retime=False))
    mw = measure_walk(walk)
    me = measure_walk(out, steps=list(mw.steps))
    for f in ("left", "right"):
        got = me.values[f] - mw.values[f]
        assert got[:, 1] == pytest.approx(-0.03, abs=0.004)  # hips lower
        assert got[:, 10] == pytest.approx(-0.05, abs=0.006)  # wrists lower
        assert got[:, 13] == pytest.approx(-0.05, abs=0.006)
    # the spine bent forward: the head moved ahead of the hips
    P0, P1 = forward_kinematics(walk).positions, forward_kinematics(out).positions
    head = find_body(walk.skeleton).head
    assert (P1[:, head, 2] - P1[:, 0, 2]).mean() > (P0[:, head, 2] - P0[:, 0, 2]).mean() + 3.0


def test_bone_lengths_exact_and_feet_planted(walk, preset):
    out = embed_proportional(walk, preset, config=EmbedConfig(retime=False, stride=True))
    sk = walk.skeleton
    P0, P1 = forward_kinematics(walk).positions, forward_kinematics(out).positions
    for j, p in enumerate(sk.parents):
        if p >= 0:
            assert np.allclose(
                np.linalg.norm(P1[:, j] - P1[:, p], axis=1), np.linalg.norm(sk.offsets[j]), atol=1e-9
            )
    from videoloop.mocap.gait import analyse_gait

    g = analyse_gait(walk)
    ll = 88.0
    body = find_body(sk)
    for c, foot in ((g.contacts.left, body.left_leg.foot), (g.contacts.right, body.right_leg.foot)):
        d = P1[:, foot] - P0[:, foot]
        starts = np.flatnonzero(np.diff(np.concatenate([[0], c.astype(int)])) == 1)
        ends = np.flatnonzero(np.diff(np.concatenate([c.astype(int), [0]])) == -1)
        for a, b in zip(starts, ends):
            assert np.ptp(d[a : b + 1, [0, 2]], axis=0).max() < 0.01 * ll  # no extra sliding
            assert np.abs(d[a : b + 1, 1]).max() < 0.01 * ll  # on the floor as before


def test_blend_is_linear_in_the_weights(walk, preset):
    other = learn_proportional(walk, walk, name="zero")
    b = blend_presets([(preset, 0.3), (other, 0.5)], strength=2.0)
    assert np.allclose(b.positions["left"], 0.6 * preset.offsets("left"))
    assert np.allclose(b.rotations["right"], 0.6 * preset.rotations["right"])
    assert b.weight == pytest.approx(1.6)
    with pytest.raises(ValueError, match="proportional"):
        blend_presets([(object(), 1.0)])


def test_a_little_bit_is_a_little(walk, preset):
    mw = measure_walk(walk)
    got = {}
    for w in (0.25, 1.0):
        out = embed_proportional(walk, [(preset, w)], config=EmbedConfig(retime=False))
        got[w] = measure_walk(out, steps=list(mw.steps)).values["left"] - mw.values["left"]
    assert got[0.25][:, 1] == pytest.approx(0.25 * got[1.0][:, 1], abs=0.002)


def test_time_stretch_follows_cadence_and_step_length(walk):
    p = learn_proportional(walk, walk, name="t")
    slow = ProportionalPreset(
        name="slow",
        neutral=p.neutral,
        styled=p.styled,
        rotations=p.rotations,
        phases=p.phases,
        timing=type(p.timing)(0.6, 0.75, 0.8, 0.72),
    )
    out = embed_proportional(walk, slow)
    assert walk.n_frames * 1.15 < out.n_frames <= walk.n_frames * 1.25 + 1  # the ends fade back to 1x
    mw, mo = measure_walk(walk), measure_walk(out)
    assert mo.step_s / mw.step_s == pytest.approx(1.25, rel=0.08)
    assert mo.step_length / mw.step_length == pytest.approx(0.9, rel=0.08)
    assert mo.speed / mw.speed == pytest.approx(0.9 / 1.25, rel=0.1)


def test_preset_round_trip_and_damage(tmp_path, preset):
    path = save_proportional(preset, tmp_path / "made.json")
    back = load_preset(path)
    assert isinstance(back, ProportionalPreset)
    for f in ("left", "right"):
        assert np.allclose(back.offsets(f), preset.offsets(f), atol=1e-5)
        assert np.allclose(back.rotations[f], preset.rotations[f], atol=1e-3)
    assert back.timing.ratio == pytest.approx(preset.timing.ratio, rel=1e-4)
    d = proportional_to_dict(preset)
    assert d["version"] == 1 and d["method"] == "proportional" and len(d["neutral"]["left"]) == 5
    bad = dict(d, styled={"left": d["styled"]["left"][:3], "right": d["styled"]["right"]})
    with pytest.raises(ValueError, match="styled.left"):
        proportional_from_dict(bad)
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(InputUnreadable, match="damaged style preset"):
        load_preset(tmp_path / "bad.json")
    with pytest.raises(OutputRefused):
        save_proportional(preset, path)  # exists, no force


def test_conceptual_pose_of_a_bent_walk(walk, preset):
    upright = classify_walk(walk)
    bent = classify_walk(embed_proportional(walk, [(preset, 2.0)], config=EmbedConfig(retime=False)))
    assert bent.lean > upright.lean + 0.05
    assert bent.pose == "A"
    assert set(bent.to_dict()) >= {"pose", "centre_of_gravity", "spine", "lean", "curve"}


def test_no_steps_is_a_clear_error(walk, preset):
    still = walk.replace(values=np.repeat(walk.values[:1], 60, axis=0))
    with pytest.raises(ValueError, match="no walking steps"):
        embed_proportional(still, preset)


# ----------------------------------------------------------------------- CLI


def test_cli_learn_and_embed(tmp_path, walk, preset):
    w = write_bvh(walk, tmp_path / "walk.bvh")
    lib = tmp_path / "lib"
    r = CliRunner().invoke(
        cli,
        [
            "style",
            "learn",
            str(w),
            str(w),
            "--name",
            "same",
            "--method",
            "proportional",
            "--library",
            str(lib),
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads((lib / "styles" / "same.json").read_text())
    assert d["method"] == "proportional" and d["source"]["neutral"]["measures"]["leg_length"] == 88.0
    save_proportional(preset, lib / "styles" / "made.json")
    out = tmp_path / "out.bvh"
    r = CliRunner().invoke(
        cli,
        [
            "style",
            "embed",
            str(w),
            "--style",
            "made=0.5",
            "--style",
            "same",
            "-o",
            str(out),
            "--library",
            str(lib),
            "--json",
        ],
    )
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert info["method"] == "proportional" and out.exists()
    r = CliRunner().invoke(
        cli, ["style", "embed", str(w), "--style", "made", "-o", str(out), "--library", str(lib)]
    )
    assert isinstance(r.exception, OutputRefused)  # exists without --force (exit 6 from main)
    r = CliRunner().invoke(
        cli,
        [
            "style",
            "embed",
            str(w),
            "--style",
            "made",
            "--parts",
            "arms",
            "-o",
            str(tmp_path / "x.bvh"),
            "--library",
            str(lib),
        ],
    )
    assert r.exit_code == 2 and "keyframe presets only" in r.output
    r = CliRunner().invoke(
        cli,
        ["style", "embed", str(w), "--style", "made", "--values", "emotion", "-o", str(tmp_path / "e.bvh")]
        + ["--library", str(lib), "--no-retime"],
    )
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(cli, ["style", "learn", "--help"])
    assert "keyframe (the default)" in r.output
    r = CliRunner().invoke(cli, ["style", "list", "--library", str(lib)])
    assert "made" in r.output and "DAMAGED" not in r.output


def test_mocap_info_reports_the_conceptual_pose(tmp_path, walk):
    w = write_bvh(walk, tmp_path / "walk.bvh")
    r = CliRunner().invoke(cli, ["mocap", "info", str(w)])
    assert r.exit_code == 0, r.output
    assert f"conceptual pose {classify_walk(walk).pose}" in r.output
    r = CliRunner().invoke(cli, ["mocap", "info", str(w), "--json"])
    c = json.loads(r.output)["conceptual"]
    assert c["pose"] in "ABCD" and {"centre_of_gravity", "spine", "lean", "curve"} <= set(c)


def test_library_entries_carry_the_conceptual_pose(tmp_path, walk):
    from videoloop.library import EntryMeta, Library, add_bvh
    from videoloop.mocap.synth import turning_joint

    lib = Library(tmp_path / "lib")
    entry = add_bvh(
        lib, write_bvh(walk, tmp_path / "walk.bvh"), EntryMeta(subject="person", motion="walk"), preview=False
    )
    c = entry.data["mocap"]["conceptual"]
    assert c["pose"] == classify_walk(walk).pose and c["centre_of_gravity"]
    arm = add_bvh(
        lib,
        write_bvh(turning_joint(n_frames=20), tmp_path / "arm.bvh"),
        EntryMeta(subject="other", motion="wave"),
        preview=False,
    )
    assert arm.data["mocap"]["conceptual"] is None  # not a biped


def test_offset_or_emotion_values_on_a_walk_of_its_own():
    a = synthetic_walk(n_strides=5, pelvis_height=88.0).motion
    low = synthetic_walk(n_strides=5, pelvis_height=82.0).motion  # the "emotion": a lower walk
    b = synthetic_walk(
        n_strides=5, pelvis_height=85.0, stride_frames=32
    ).motion  # a target with its own height
    p = learn_proportional(a, low, name="low")
    mb = measure_walk(b)
    got = {}
    for values in ("offset", "emotion"):
        out = embed_proportional(b, p, config=EmbedConfig(retime=False, values=values))
        got[values] = measure_walk(out, steps=list(mb.steps)).values["left"][:, 1].mean()
    asked = p.offsets("left")[:, 1].mean()
    assert got["offset"] - mb.values["left"][:, 1].mean() == pytest.approx(
        asked, abs=0.01
    )  # b moved by the change
    assert got["emotion"] == pytest.approx(
        p.styled["left"][:, 1].mean(), abs=0.01
    )  # b at the emotion's height
    assert abs(got["offset"] - got["emotion"]) > 0.02


def test_not_a_biped_is_input_unreadable(tmp_path, capsys):
    from videoloop.cli import main
    from videoloop.mocap.synth import turning_joint

    arm = write_bvh(turning_joint(n_frames=20), tmp_path / "arm.bvh")
    for argv in (
        [
            "style",
            "learn",
            str(arm),
            str(arm),
            "--name",
            "x",
            "--method",
            "proportional",
            "--library",
            str(tmp_path),
        ],
        [
            "style",
            "embed",
            str(arm),
            "--style",
            "x",
            "-o",
            str(tmp_path / "o.bvh"),
            "--library",
            str(tmp_path),
        ],
        ["style", "editor", str(arm), "-o", str(tmp_path / "o.bvh"), "--no-open"],
    ):
        if argv[1] == "embed":
            save_proportional(
                learn_proportional(*(2 * [synthetic_walk(n_strides=3).motion]), name="x"),
                tmp_path / "styles" / "x.json",
            )
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 4
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not a biped skeleton" in err
