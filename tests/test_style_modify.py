"""Procedural walk modifications (Lehtonen & Takala): paths, feet, timing, posture, recipes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from videoloop.mocap import find_body, forward_kinematics, local_rotations, measure
from videoloop.mocap.gait import foot_contacts
from videoloop.mocap.motion import translation_joint
from videoloop.mocap.pose import body_positions
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.modify import (
    MODIFICATIONS,
    PATH_GAINS,
    POSTURE_PRESETS,
    RECIPES,
    FadeConfig,
    ModifyConfig,
    PathConfig,
    TimingConfig,
    apply_posture,
    band_edges,
    band_gains,
    band_split,
    fade_weights,
    filter_signal,
    foot_slide,
    frame_durations,
    interpolate,
    limb_warps,
    mean_key_pose,
    modify,
    modify_paths,
    pose_at,
    posture_difference,
    posture_preset,
    preset_pose,
    recipe_config,
    repair_feet,
    retime,
    warp_positions,
)


@pytest.fixture(scope="module")
def walk():
    # pelvis yaw and arm swing make every joint move; 4 strides of 36 frames at 30 fps
    return synthetic_walk(n_strides=4, pelvis_yaw_deg=6.0, lean_deg=4.0).motion


@pytest.fixture(scope="module")
def body(walk):
    return find_body(walk.skeleton)


@pytest.fixture(scope="module")
def leg(walk):
    return measure(walk).leg_length


def _bones(m):
    """(T, J') length of every bone whose child is not the travel joint (the rest are channels)."""
    P = forward_kinematics(m).positions
    sk = m.skeleton
    tj = translation_joint(m)
    ks = [j for j in range(sk.n_joints) if sk.parents[j] >= 0 and j != tj]
    return np.linalg.norm(P[:, ks] - P[:, [sk.parents[k] for k in ks]], axis=-1)


def _same(a, b, tol=1e-6):
    return (
        float(np.abs(forward_kinematics(a).positions - forward_kinematics(b).positions).max()) < tol
        and float(np.abs(a.values - b.values).max()) < tol
    )


# ------------------------------------------------------------------ band split


def test_band_edges_follow_the_frame_rate():
    assert band_edges(30.0).tolist() == [15.0, 7.5, 3.75, 1.875, 0.9375, 0.46875]
    e100 = band_edges(100.0)
    g = band_gains(e100, (1.0, 12.5), 3.0)
    chosen = [(e100[k + 1], e100[k]) for k in np.flatnonzero(g == 3.0)]
    assert chosen[0][1] == 12.5 and chosen[-1][0] == pytest.approx(0.78125)  # the paper's middle bands


def test_band_split_sums_back_to_the_signal():
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(size=(150, 4)), axis=0) + np.linspace(0, 50, 150)[:, None]
    s = band_split(x, fps=30.0)
    assert s.bands.shape == (5, 150, 4)
    np.testing.assert_allclose(s.total(), x, atol=1e-9)
    assert np.abs(s.bands).max() > 0.1  # the bands do hold something


@settings(derandomize=True, max_examples=30, deadline=None)
@given(
    n=st.integers(min_value=1, max_value=240),
    fps=st.sampled_from([24.0, 29.97, 30.0, 60.0, 100.0, 120.0]),
    seed=st.integers(min_value=0, max_value=2**31),
    gain=st.floats(min_value=0.0, max_value=3.0),
)
def test_band_split_sums_back_for_any_length_rate_and_gain(n, fps, seed, gain):
    x = np.random.default_rng(seed).normal(size=(n, 2)) * 10
    s = band_split(x, fps=fps)
    np.testing.assert_allclose(s.total(), x, atol=1e-9)
    np.testing.assert_allclose(filter_signal(x, fps=fps, config=PathConfig(gain=1.0)), x, atol=1e-9)
    gains = band_gains(s.edges_hz, (1.0, 12.5), gain)
    np.testing.assert_allclose(s.total(gains), s.residual + (gains[:, None, None] * s.bands).sum(axis=0))


def test_a_straight_line_has_no_band_content():
    ramp = np.linspace(-20.0, 80.0, 120)[:, None]
    s = band_split(ramp, fps=30.0)
    assert np.abs(s.bands).max() < 1e-9
    np.testing.assert_allclose(filter_signal(ramp, fps=30.0, config=PathConfig(gain=3.0)), ramp, atol=1e-9)


def test_the_gain_multiplies_the_middle_bands_only():
    t = np.arange(300) / 30.0
    fast = np.sin(2 * np.pi * 3.0 * t)[:, None]  # 3 Hz: inside 1-12.5 Hz
    slow = np.sin(2 * np.pi * 0.1 * t)[:, None]  # 0.1 Hz: below every band
    mid = slice(60, 240)
    out = filter_signal(fast, fps=30.0, config=PathConfig(gain=2.0))
    np.testing.assert_allclose(out[mid], 2.0 * fast[mid], atol=0.02)
    out = filter_signal(slow, fps=30.0, config=PathConfig(gain=2.0))
    np.testing.assert_allclose(out[mid], slow[mid], atol=0.01)


# ------------------------------------------------------------------ identities


def test_gain_one_scale_zero_and_no_retime_are_identities(walk):
    assert _same(modify_paths(walk, config=PathConfig(gain=1.0)), walk)
    n = mean_key_pose(walk)
    assert _same(apply_posture(walk, [(posture_preset("hands_close", n), 0.0)]), walk)
    assert _same(retime(walk, config=TimingConfig(mode="constant", amount=0.0)), walk)
    assert _same(retime(walk, config=TimingConfig(mode="accel", amount=0.0)), walk)
    assert _same(modify(walk, config=ModifyConfig()), walk)


def test_interpolation_gives_its_ends(walk):
    long = modify_paths(walk, config=PathConfig(gain=1.5))
    assert _same(interpolate(walk, long, 0.0), walk)
    assert _same(interpolate(walk, long, 1.0), long)
    half = interpolate(walk, long, 0.5)
    np.testing.assert_allclose(_bones(half), _bones(walk), atol=1e-9)


# ------------------------------------------------------------------ bone lengths


@pytest.mark.parametrize(
    "config",
    [
        ModifyConfig(paths=PathConfig(gain=0.3), feet=False),
        ModifyConfig(paths=PathConfig(gain=1.8), feet=False),
        ModifyConfig(paths=PathConfig(gain=1.8)),
        ModifyConfig(timing=TimingConfig(mode="constant")),
        ModifyConfig(timing=TimingConfig(mode="accel", amount=2.0)),
        *[ModifyConfig(postures=((p, 1.5),)) for p in POSTURE_PRESETS],
        *[recipe_config(r) for r in RECIPES],
    ],
    ids=lambda c: repr((c.paths.gain, c.feet, c.timing.mode, [p for p, _ in c.postures])),
)
def test_bone_lengths_are_exact_under_every_modification(walk, config):
    out = modify(walk, config=config)
    assert out.n_frames == walk.n_frames and out.skeleton is walk.skeleton
    np.testing.assert_allclose(_bones(out), _bones(walk), atol=1e-9)
    assert np.abs(out.values - walk.values).max() > 1e-3  # it did change something


# ------------------------------------------------------------------ paths and feet


def test_long_and_short_paths_change_the_swing(walk, body):
    hand = body.left_arm.hand

    def swing(m):
        return float(np.ptp(body_positions(m, body=body)[:, hand, 2]))

    s0 = swing(walk)
    assert swing(modify_paths(walk, config=PathConfig(gain=1.5))) > 1.15 * s0
    assert swing(modify_paths(walk, config=PathConfig(gain=0.5))) < 0.92 * s0  # its 0.83 Hz stride sits low


@pytest.mark.parametrize("gain", [0.4, 1.6])
def test_feet_stay_put_after_repair_and_slide_without(walk, leg, gain):
    contacts = foot_contacts(walk)
    raw = modify_paths(walk, config=PathConfig(gain=gain))
    fixed = repair_feet(raw, walk)
    assert foot_slide(raw, contacts, reference=walk).worst > 0.03 * leg  # demonstrably sliding
    assert foot_slide(fixed, contacts, reference=walk).worst < 0.01 * leg
    assert foot_slide(fixed, contacts).worst < 0.01 * leg + foot_slide(walk, contacts).worst
    # the hips travel farther with longer paths, less with shorter ones
    tj = translation_joint(walk)

    def travel(m):
        P = forward_kinematics(m).positions[:, tj]
        return float(P[-1, 2] - P[0, 2])

    assert (travel(fixed) - travel(walk)) * (gain - 1) > 0.05 * travel(walk)


def test_repair_of_an_unchanged_motion_changes_nothing(walk):
    assert _same(repair_feet(walk, walk), walk)


# ------------------------------------------------------------------ timing


def test_frame_durations_known_answers():
    d = frame_durations(np.array([1.0, 3.0, 0.0, 4.0]), fps=30, config=TimingConfig(mode="constant"))
    # proportional to the displacement, the pause held at 0.2 x the median (2.0), total 4 frames
    expected = np.array([1.0, 3.0, 0.4, 4.0]) * 4 / 8.4
    np.testing.assert_allclose(d, expected)
    v = np.array([3, 3, 2, 1, 0.2, 1, 2, 3, 3, 3.0])
    a = frame_durations(v, fps=30, config=TimingConfig(mode="accel", amount=1.0))
    assert a.sum() == pytest.approx(len(v))
    assert np.argmax(a) in (3, 4)  # the intervals beside the velocity minimum (frame 4) last longest
    assert a[0] < 1.0 and a[-1] < 1.0  # the rest goes faster


@pytest.mark.parametrize("mode", ["constant", "accel"])
def test_retiming_keeps_the_total_duration(walk, mode):
    out = retime(walk, config=TimingConfig(mode=mode))
    assert out.n_frames == walk.n_frames and out.frame_time_s == walk.frame_time_s
    np.testing.assert_allclose(out.values[[0, -1]], walk.values[[0, -1]], atol=1e-9)
    for u in limb_warps(walk, config=TimingConfig(mode=mode)).values():
        assert u[0] == 0.0 and u[-1] == walk.n_frames - 1 and np.all(np.diff(u) > 0)


def test_warp_positions_place_frames_at_their_new_times():
    np.testing.assert_allclose(warp_positions(np.array([0.5, 1.5, 1.0])), [0.0, 4 / 3, 2.0, 3.0])


def test_constant_speed_evens_the_hand_and_acceleration_sharpens_it(walk, body):
    hand = body.right_arm.hand

    def cv(m):
        s = np.linalg.norm(np.diff(body_positions(m, body=body)[:, hand], axis=0), axis=-1)
        return s.std() / s.mean()

    c0 = cv(walk)
    assert cv(retime(walk, config=TimingConfig(mode="constant"))) < 0.7 * c0
    assert cv(retime(walk, config=TimingConfig(mode="accel"))) > 1.1 * c0


# ------------------------------------------------------------------ posture


def test_pose_difference_is_added_to_every_frame_and_scaled(walk):
    neutral = pose_at(walk, 0)
    arm = walk.skeleton.index("UpperArm_L")  # it swings about X; the change turns about Z
    q = local_rotations(neutral)
    q[0, arm] = (Rotation.from_euler("Z", 20, degrees=True) * Rotation.from_quat(q[0, arm])).as_quat()
    from videoloop.mocap.motion import with_local_rotations

    expressive = with_local_rotations(neutral, q)
    change = posture_difference(neutral, expressive, name="raise")
    assert np.rad2deg(np.linalg.norm(change.rotvecs[arm])) == pytest.approx(20.0)
    assert np.linalg.norm(np.delete(change.rotvecs, arm, axis=0)) < 1e-9
    for scale in (0.5, 1.0, -1.0):
        out = apply_posture(walk, [(change, scale)], fade=None)
        rel = (
            Rotation.from_quat(local_rotations(out)[:, arm])
            * Rotation.from_quat(local_rotations(walk)[:, arm]).inv()
        )
        np.testing.assert_allclose(np.rad2deg(rel.magnitude()), abs(20 * scale), atol=1e-6)
        # added in the parent's frame: R'(t) = D^s R(t), the same turn in every frame
        np.testing.assert_allclose(
            rel.as_rotvec(), np.tile(scale * change.rotvecs[arm], (walk.n_frames, 1)), atol=1e-8
        )


def test_presets_are_built_on_the_bodys_proportions(walk, body):
    n = mean_key_pose(walk)
    hw = measure(n).hip_width

    def ankles_apart(p):
        B = body_positions(p, body=body)[0]
        return float(B[body.left_leg.foot, 0] - B[body.right_leg.foot, 0])

    sep = ankles_apart(n)
    assert hw / 2 < sep < 1.5 * hw
    assert ankles_apart(preset_pose(n, "feet_apart")) == pytest.approx(max(sep + hw, 2.0 * hw), abs=1e-6)
    assert ankles_apart(preset_pose(n, "feet_close")) == pytest.approx(0.2 * hw, abs=1e-6)
    wide = preset_pose(n, "feet_apart")
    assert ankles_apart(preset_pose(wide, "feet_apart")) == pytest.approx(ankles_apart(wide) + hw, abs=1e-6)
    from videoloop.mocap.synth import as_family

    small = mean_key_pose(as_family(walk, "cmu", scale=0.4))  # a small figure on another skeleton
    sb = find_body(small.skeleton)
    B = body_positions(preset_pose(small, "feet_apart"), body=sb)[0]
    B0 = body_positions(small, body=sb)[0]
    sep0 = B0[sb.left_leg.foot, 0] - B0[sb.right_leg.foot, 0]
    assert B[sb.left_leg.foot, 0] - B[sb.right_leg.foot, 0] == pytest.approx(sep0 + 0.4 * hw, abs=1e-6)
    B0 = body_positions(n, body=body)[0]
    down = body_positions(preset_pose(n, "head_down"), body=body)[0]
    assert down[body.head, 2] > B0[body.head, 2] + 2.0  # the head goes forward and down
    close = body_positions(preset_pose(n, "hands_close"), body=body)[0]
    assert abs(close[body.left_arm.hand, 0]) < 0.5 * abs(B0[body.left_arm.hand, 0])
    out = body_positions(preset_pose(n, "elbows_out"), body=body)[0]
    assert out[body.left_arm.lower, 0] > B0[body.left_arm.lower, 0] + 5.0


def test_fade_out_reaches_zero_when_a_limb_is_far_from_its_neutral_place(walk, body):
    n = mean_key_pose(walk)
    sk = walk.skeleton
    arm = sk.index("UpperArm_L")
    vals = np.array(walk.values, copy=True)
    reach = slice(30, 40)
    vals[reach, sk.column(arm, "Zrotation")] = 90.0  # the left arm straight out to the side
    reaching = walk.replace(values=vals)
    w = fade_weights(reaching, n, config=FadeConfig())
    left = list(sk.descendants(sk.index("Shoulder_L")))
    assert np.all(w[reach][:, left] == 0.0)
    assert np.all(w[:20][:, left] == 1.0)
    change = posture_preset("hands_close", n)
    out = apply_posture(reaching, [(change, 1.0)])
    np.testing.assert_allclose(
        local_rotations(out)[reach][:, left], local_rotations(reaching)[reach][:, left], atol=1e-9
    )
    assert np.abs(local_rotations(out)[:20][:, left] - local_rotations(reaching)[:20][:, left]).max() > 0.05
    no_fade = apply_posture(reaching, [(change, 1.0)], fade=None)
    assert (
        np.abs(local_rotations(no_fade)[reach][:, left] - local_rotations(reaching)[reach][:, left]).max()
        > 0.05
    )


def test_posture_on_a_foreign_skeleton_is_refused(walk):
    from videoloop.mocap.synth import turning_joint

    other = turning_joint(n_frames=3)
    with pytest.raises(ValueError):
        posture_difference(pose_at(walk, 0), other)


# ------------------------------------------------------------------ recipes


def test_the_papers_recipes_letter_for_letter():
    table = {
        "afraid": "BFG",
        "angry": "CD",
        "energetic_sadness": "CH",
        "excited": "CD",
        "feminine": "FG",
        "masculine": "IJ",
        "relaxed": "E",
        "sad": "BH",
        "strong": "CJ",
        "tired": "AH",
        "weak": "AFG",
    }
    assert {k: r.letters for k, r in RECIPES.items()} == table
    sad = recipe_config("sad")
    assert sad.paths.gain == PATH_GAINS["short"] and [p for p, _ in sad.postures] == ["head_down"]
    assert recipe_config("energetic-sadness").paths.gain == PATH_GAINS["long"]
    assert (
        recipe_config("relaxed").timing.mode == "constant" and recipe_config("angry").timing.mode == "accel"
    )
    assert set(MODIFICATIONS) == set("ABCDEFGHIJ")
    with pytest.raises(ValueError, match="unknown recipe"):
        recipe_config("happy")  # the paper made none


def test_variants_blend_at_run_time(walk):
    from videoloop.style.modify import blend_variants, precompute_variants

    v = precompute_variants(walk)
    assert len(v.motions) == 9
    assert _same(blend_variants(v), walk)
    assert _same(blend_variants(v, paths=-1.0), v.motions[("short", "original")])
    assert _same(blend_variants(v, paths=1.0, timing=1.0), v.motions[("long", "accel")])
    assert _same(blend_variants(v, timing=-1.0), v.motions[("original", "constant")])
    mid = blend_variants(v, paths=0.4, timing=-0.7, postures=(("head_down", 0.5),))
    np.testing.assert_allclose(_bones(mid), _bones(walk), atol=1e-9)
    # half way to the long version swings about as the gain half way
    hand = find_body(walk.skeleton).left_arm.hand

    def swing(m):
        return float(np.ptp(body_positions(m)[:, hand, 2]))

    half = swing(blend_variants(v, paths=0.5))
    assert swing(walk) < half < swing(v.motions[("long", "original")])
    with pytest.raises(ValueError):
        blend_variants(v, paths=1.5)


@pytest.mark.parametrize("family", ["bandai", "cmu", "cmu_upleg", "blender", "rigify", "mixamo"])
def test_every_skeleton_family(family):
    from videoloop.mocap.synth import as_family

    m = as_family(synthetic_walk(n_strides=2.5, pelvis_yaw_deg=6.0).motion, family)
    leg = measure(m).leg_length
    contacts = foot_contacts(m)
    long = modify(m, config=ModifyConfig(paths=PathConfig(gain=1.5)))
    assert foot_slide(long, contacts, reference=m).worst < 0.01 * leg
    assert foot_slide(modify_paths(m, config=PathConfig(gain=1.5)), contacts, reference=m).worst > 0.03 * leg
    weak = modify(m, config=recipe_config("weak"))
    np.testing.assert_allclose(_bones(weak), _bones(m), atol=1e-9)


def test_a_leg_posture_keeps_planted_feet_still(walk, body, leg):
    contacts = foot_contacts(walk)
    apart = modify(walk, config=ModifyConfig(postures=(("feet_apart", 1.0),)))
    loose = modify(walk, config=ModifyConfig(postures=(("feet_apart", 1.0),), feet=False))
    assert foot_slide(apart, contacts, reference=walk).worst < 0.001 * leg
    # without the repair the pelvis' turn carries the planted foot along
    assert foot_slide(loose, contacts, reference=walk).worst > 0.008 * leg

    def spread(m):
        B = body_positions(m, body=body)
        return float(np.mean(B[:, body.left_leg.foot, 0] - B[:, body.right_leg.foot, 0]))

    assert spread(apart) > spread(walk) + 0.8 * measure(walk).hip_width  # still apart
