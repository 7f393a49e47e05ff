"""Embedding characteristics: transfer functions, learn, embed, mixes, parts, presets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from videoloop.errors import InputUnreadable
from videoloop.mocap import forward_kinematics, local_rotations
from videoloop.mocap.gait import analyse_gait
from videoloop.mocap.motion import turned
from videoloop.mocap.pose import body_positions
from videoloop.mocap.synth import synthetic_walk
from videoloop.style import (
    TransferFunction,
    embed,
    learn,
    list_presets,
    load_preset,
    mix_ratio,
    resolve_style,
    save_preset,
)

HEAD, HAND = 4, 8  # joint indices in the synthetic walker


def _walks(**styled):
    n = synthetic_walk(n_strides=6).motion
    kw = dict(n_strides=6, stride_frames=40, lean_deg=20, step_length=24, arm_swing_deg=8)
    kw.update(styled)
    return n, synthetic_walk(**kw).motion


def _posture(m):
    B = body_positions(m, forward="travel")
    T = len(B)
    return B[int(0.2 * T) : int(0.8 * T)].mean(axis=0)


@pytest.fixture(scope="module")
def elderly():
    n, old = _walks()
    return n, old, learn(n, old, name="elderly")


# ------------------------------------------------------------------ transfer functions


def test_transfer_function_sorts_drops_repeats_and_interpolates():
    f = TransferFunction.from_pairs([1.0, 1.0, 1.2, 0.7], [1.0, 1.0, 1.05, 0.9])
    assert f.x.tolist() == [0.7, 1.0, 1.2] and f.y.tolist() == [0.9, 1.0, 1.05]
    np.testing.assert_allclose(f([0.85, 1.1]), [0.95, 1.025])
    np.testing.assert_allclose(f([0.5, 2.0]), [0.7, 1.85])  # outside: the end's offset (slope 1)
    same_x = TransferFunction.from_pairs([0.0, 0.0, 1.0], [1.0, 3.0, 1.0])
    assert same_x.y.tolist() == [2.0, 1.0]  # a function: equal neutral values averaged


def test_mean_filter_from_none_to_complete_average():
    rng = np.random.default_rng(1)
    x = rng.uniform(-10, 10, 40)
    y = x + 3 + rng.normal(0, 1, 40)
    raw = TransferFunction.from_pairs(x, y, smoothing=0.0)
    mid = TransferFunction.from_pairs(x, y, smoothing=0.3)
    full = TransferFunction.from_pairs(x, y, smoothing=1.0)
    assert raw.x.size == 40 and 1 < mid.x.size < 40 and full.x.size == 1
    np.testing.assert_allclose(raw(x), y)  # no filter: through every point
    np.testing.assert_allclose(full([-50.0, 0.0, 50.0]) - [-50.0, 0.0, 50.0], np.mean(y - x))  # a pure shift
    rough = lambda f: np.abs(np.diff(f(np.linspace(-9, 9, 200)), 2)).sum()  # noqa: E731
    assert rough(mid) < 0.5 * rough(raw)
    with pytest.raises(ValueError, match="smoothing"):
        TransferFunction.from_pairs(x, y, smoothing=1.5)
    with pytest.raises(ValueError, match="finite"):
        TransferFunction.from_pairs([np.nan], [1.0])


# ------------------------------------------------------------------ learn and embed


def test_learn_records_timing_and_provenance(elderly):
    n, old, p = elderly
    assert p.timing_ratio == pytest.approx(40 / 36, rel=1e-3)
    assert p.source["pairs"] >= 6 and p.source["key_poses"] == ["contact", "down", "passing", "up"]
    assert len(p.channels) == 3 * len(p.reference) + 3
    # the spine's bend shows as a shift of its map (the walker leans 10 degrees at Spine and at Chest)
    lo, hi = p.channel("Spine", "x").function.offset_range()
    assert lo == pytest.approx(10.0, abs=0.5) and hi == pytest.approx(10.0, abs=0.5)


def test_embed_transfers_posture_timing_and_keeps_feet(elderly):
    n, old, p = elderly
    out = embed(n, p)
    assert out.n_frames == round((n.n_frames - 1) * p.timing_ratio) + 1
    pn, po, pe = _posture(n), _posture(old), _posture(out)
    assert np.linalg.norm(pe[HEAD] - po[HEAD]) < 0.5 < np.linalg.norm(pn[HEAD] - po[HEAD])
    g = analyse_gait(out)
    assert g.step_frames == pytest.approx(20, abs=1)
    # feet on the ground and planted: the lowest foot point rests where the neutral's does
    P = forward_kinematics(out).positions
    feet = P[:, [15, 16, 19, 20], 1]
    assert abs(np.percentile(feet.min(axis=1), 5) - 2.0) < 0.6
    # the walk covers about as much ground per step as the styled one
    travel = lambda m: np.ptp(forward_kinematics(m).positions[:, 0, 2]) / len(analyse_gait(m).steps)  # noqa: E731
    assert travel(out) == pytest.approx(travel(old), rel=0.15)


def test_embed_range_hands_over_smoothly(elderly):
    n, _, p = elderly
    start, end = 60, 150
    out = embed(n, p, start, end)
    extra = out.n_frames - n.n_frames
    assert extra == round((end - start - 1) * p.timing_ratio) - (end - start - 1)
    np.testing.assert_allclose(out.values[:start], n.values[:start], atol=1e-9)
    # after the range: the same frames, moved along the walk
    Pn, Po = forward_kinematics(n).positions, forward_kinematics(out).positions
    rel_n = Pn[end:] - Pn[end:, :1]
    rel_o = Po[end + extra :] - Po[end + extra :, :1]
    np.testing.assert_allclose(rel_o, rel_n, atol=1e-6)
    # no jump at the edges: frame-to-frame joint motion stays within the walk's own
    speed = np.linalg.norm(np.diff(Po - Po[:, :1], axis=0), axis=-1).max(axis=1)
    ref = np.linalg.norm(np.diff(Pn - Pn[:, :1], axis=0), axis=-1).max(axis=1).max()
    assert speed.max() < 1.3 * ref
    with pytest.raises(ValueError, match="start"):
        embed(n, p, 100, 100)


def test_strength_weights_mixes_and_parts(elderly):
    n, old, p = elderly
    lean = lambda m: _posture(m)[HEAD, 2]  # noqa: E731  (head forward of the hips)
    full, none_ = lean(embed(n, p, retime=False)), lean(n)
    half = lean(embed(n, p, strength=0.5, retime=False))
    assert half == pytest.approx(0.5 * (full + none_), abs=0.6)
    assert lean(embed(n, [(p, 0.5)], retime=False)) == pytest.approx(half, abs=1e-6)
    back = learn(n, synthetic_walk(n_strides=6, lean_deg=-10).motion, name="proud")
    mixed = lean(embed(n, [(p, 0.5), (back, 0.5)], retime=False))
    assert mixed == pytest.approx(
        none_ + 0.5 * (full - none_) + 0.5 * (lean(embed(n, back, retime=False)) - none_), abs=0.6
    )
    assert mix_ratio([(p, 0.5), (back, 0.5)]) == pytest.approx(np.sqrt(p.timing_ratio * back.timing_ratio))
    arms = embed(n, p, parts=["arms"], retime=False)
    changed = np.flatnonzero(np.abs(arms.values - n.values).max(axis=0) > 1e-6)
    names = {arms.skeleton.channel_names()[c].split(".")[0] for c in changed}
    assert names and names <= {
        "Shoulder_L",
        "UpperArm_L",
        "LowerArm_L",
        "Hand_L",
        "Shoulder_R",
        "UpperArm_R",
        "LowerArm_R",
        "Hand_R",
    }
    with pytest.raises(ValueError, match="parts"):
        embed(n, p, parts=["tail"])


def test_walks_heading_across_180_degrees_map_sanely():
    # walking toward -Z: the hips' yaw channel sits at +-180 and wraps every few frames
    n = turned(synthetic_walk(n_strides=6, pelvis_yaw_deg=5).motion, 180.0)
    old = turned(
        synthetic_walk(n_strides=6, stride_frames=40, lean_deg=20, step_length=24, pelvis_yaw_deg=5).motion,
        180.0,
    )
    for m in (n, old):
        yaw = (m.channel("Hips", "Yrotation") + 180.0) % 360.0 - 180.0  # as a file would write it
        assert yaw.max() > 170 and yaw.min() < -170  # it crosses +-180
    p = learn(n, old, name="elderly")
    for c in p.channels:
        if c.kind == "rotation":
            lo, hi = c.function.offset_range()
            assert -25 < lo <= hi < 25, c  # no 360-degree nonsense
    out = embed(n, p)
    np.testing.assert_allclose(_posture(out)[HEAD], _posture(old)[HEAD], atol=0.5)
    q = local_rotations(out)[:, 0]
    assert np.abs(np.sum(q[1:] * q[:-1], axis=-1)).min() > 0.99  # the hips never flip


# ------------------------------------------------------------------ presets


def test_preset_round_trip_and_library(tmp_path, elderly):
    n, _, p = elderly
    path = save_preset(p, tmp_path / "styles" / "elderly.json")
    back = load_preset(path)
    assert back.name == "elderly" and back.timing_ratio == pytest.approx(p.timing_ratio, abs=1e-6)
    a, b = embed(n, p), embed(n, back)
    assert np.abs(a.values - b.values).max() < 0.05
    assert resolve_style("elderly", tmp_path).name == "elderly"
    assert resolve_style(str(path)).name == "elderly"
    with pytest.raises(InputUnreadable, match="no style preset named 'sad'"):
        resolve_style("sad", tmp_path)
    infos = list_presets(tmp_path)
    assert [i.name for i in infos] == ["elderly"] and infos[0].error is None


@pytest.mark.parametrize(
    "damage, words",
    [
        (lambda t: t[: len(t) // 2], "not valid JSON"),
        (lambda t: t.replace('"videoloop-style-preset"', '"something-else"'), "not a style preset"),
        (lambda t: t.replace('"ratio": ', '"ratio": -'), "ratio"),
        (
            lambda t: json.dumps(
                {
                    **json.loads(t),
                    "channels": [{**json.loads(t)["channels"][0], "x": [2.0, 1.0], "y": [0.0, 0.0]}],
                }
            ),
            "strictly increasing",
        ),
        (
            lambda t: json.dumps(
                {**json.loads(t), "channels": [{**json.loads(t)["channels"][0], "x": ["a"]}]}
            ),
            "finite numbers",
        ),
        (lambda t: json.dumps({k: v for k, v in json.loads(t).items() if k != "reference"}), "reference"),
    ],
)
def test_damaged_presets_are_input_unreadable(tmp_path, elderly, damage, words):
    _, _, p = elderly
    path = save_preset(p, tmp_path / "styles" / "p.json")
    path.write_text(damage(path.read_text()))
    with pytest.raises(InputUnreadable, match=words):
        load_preset(path)
    assert list_presets(tmp_path)[0].error is not None


def test_a_preset_from_another_skeleton_warns(elderly):
    import dataclasses

    from videoloop.mocap.motion import Skeleton

    n, _, p = elderly
    sk = n.skeleton
    offsets = np.array(sk.offsets)
    offsets[1:4] = offsets[1:4][:, [1, 0, 2]]  # the spine's bones along X instead of Y
    other = n.replace(skeleton=Skeleton(sk.names, sk.parents, offsets, sk.channels, sk.end_sites))
    old = dataclasses.replace(p, roles={}, frames={}, measures={})  # a version 1 preset: no joint roles
    with pytest.warns(UserWarning, match="bones point elsewhere"):
        embed(other, old, retime=False, feet=False)
    embed(other, p, retime=False, feet=False)  # with roles it is applied by role: no warning
