"""The proportional model on the Bandai Namco and CMU walks (skipped when ../shared/data is absent).

- retargeting: on a Bandai walk whose skeleton is rescaled as in the paper's
  figure (hip joints three times further apart, legs 1.3x, arms 0.8x), the
  proportional offsets measured after embedding equal those measured on the
  unscaled body;
- bone lengths exact, planted feet kept, weight 0 the identity, on real data;
- a Bandai-learned preset applied to the CMU walk (another skeleton, inches,
  120 fps) changes its proportional posture as the preset says, and keeps
  the walk's own motion.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from videoloop.mocap import find_body, forward_kinematics, read_bvh
from videoloop.mocap.conventions import UP_AXIS
from videoloop.mocap.gait import analyse_gait
from videoloop.mocap.motion import Skeleton
from videoloop.mocap.pose import facing, to_body_frame
from videoloop.style.proportional import EmbedConfig, embed_proportional, learn_proportional, measure_walk

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap"
BANDAI = DATA / "bandai-namco-1"
CMU = DATA / "cmu" / "131_01.bvh"
pytestmark = pytest.mark.skipif(
    not (BANDAI / "dataset-1_walk_normal_001.bvh").exists(), reason="../shared/data/mocap not present"
)
FEET = ("left", "right")
HIPS, ANKLES, WRISTS = slice(0, 3), slice(3, 9), slice(9, 15)


def _walk(name):
    return read_bvh(BANDAI / f"dataset-1_walk_{name}.bvh")


def rescaled(motion, *, hips=3.0, legs=1.3, arms=0.8):
    """The same animation on a body with wider hips, longer legs, shorter arms.

    The hip joints move apart along the pelvis' left-right line; every bone
    below them scales by ``legs``, every bone below the shoulders by ``arms``;
    the hips' height above the floor and their travel scale with the legs.
    Position channels (which replace OFFSETs in the Bandai files) follow.
    """
    sk = motion.skeleton
    body = find_body(sk)
    f = np.ones((sk.n_joints, 3))
    for leg in (body.left_leg, body.right_leg):
        f[sk.descendants(leg.upper)[1:]] = legs
    for arm in (body.left_arm, body.right_arm):
        f[sk.descendants(arm.upper)[1:]] = arms
    offsets = sk.offsets * f
    lat = sk.offsets[body.left_leg.upper] - sk.offsets[body.right_leg.upper]
    lat /= np.linalg.norm(lat)
    for leg in (body.left_leg, body.right_leg):
        o = sk.offsets[leg.upper]
        offsets[leg.upper] = o + (hips - 1.0) * (o @ lat) * lat
    ends = tuple(None if e is None else e * f[j] for j, e in enumerate(sk.end_sites))
    new = Skeleton(sk.names, sk.parents, offsets, sk.channels, ends)
    vals = np.array(motion.values, copy=True)
    P = forward_kinematics(motion).positions
    floor = np.percentile(P[:, [body.left_leg.foot, body.right_leg.foot], UP_AXIS].min(axis=1), 2)
    for j in range(sk.n_joints):
        for a, ax in enumerate("XYZ"):
            col = sk.column(j, f"{ax}position")
            if col is None:
                continue
            if j == body.hips:
                vals[:, col] = floor + (vals[:, col] - floor) * legs if a == UP_AXIS else vals[:, col] * legs
            elif j in (body.left_leg.upper, body.right_leg.upper):
                vals[:, col] = offsets[j, a]
            else:
                vals[:, col] = vals[:, col] * f[j, a]
    return motion.replace(skeleton=new, values=vals)


@pytest.fixture(scope="module")
def neutral():
    return _walk("normal_001")


@pytest.fixture(scope="module")
def presets(neutral):
    return {s: learn_proportional(neutral, _walk(f"{s}_001"), name=s) for s in ("sad", "old", "proud")}


def _measured_offsets(motion, preset, **kw):
    out = embed_proportional(motion, preset, config=EmbedConfig(retime=False, **kw))
    base = measure_walk(motion)
    got = measure_walk(out, steps=list(base.steps))
    return np.stack([got.values[f] - base.values[f] for f in FEET]), out


def _rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(a))


def test_rescaled_body_gets_the_same_proportional_offsets(neutral, presets):
    big = rescaled(neutral)
    m0, m1 = measure_walk(neutral).measures, measure_walk(big).measures
    assert m1.hip_width / m0.hip_width == pytest.approx(3.0, rel=0.01)
    assert m1.leg_length / m0.leg_length == pytest.approx(1.3, rel=0.01)
    assert m1.arm_length / m0.arm_length == pytest.approx(0.8, rel=0.01)
    for name, p in presets.items():
        a, _ = _measured_offsets(neutral, p)
        b, _ = _measured_offsets(big, p)
        body = (
            np.concatenate([a[..., HIPS], a[..., ANKLES]], -1),
            np.concatenate([b[..., HIPS], b[..., ANKLES]], -1),
        )
        assert _rel(*body) < 0.05, name  # hips and ankles together (the ankles' larger offsets dominate)
        # each body with its own gait analysis, and the unreachable key poses counted in: the
        # per-part, reachable-only property on every style is tests/test_style_proportional_rescaled.py
        assert _rel(a[..., WRISTS], b[..., WRISTS]) < 0.10, name
        assert _rel(a, b) < 0.06, name


@settings(max_examples=5, deadline=None, derandomize=True)
@given(
    hips=st.floats(1.0, 1.5),
    legs=st.floats(0.8, 1.3),
    arms=st.floats(0.8, 1.3),
)
def test_any_moderate_rescale_gets_the_same_offsets(neutral, presets, hips, legs, arms):
    """Property: bodies of other proportions get the same proportional offsets (all 15 variables)."""
    a, _ = _measured_offsets(neutral, presets["sad"])
    b, _ = _measured_offsets(rescaled(neutral, hips=hips, legs=legs, arms=arms), presets["sad"])
    assert _rel(a, b) < 0.05


def test_wrists_retarget_within_5_percent_when_reachable(neutral, presets):
    body = rescaled(neutral, hips=3.0, legs=1.3, arms=1.3)
    for name, p in presets.items():
        a, _ = _measured_offsets(neutral, p)
        b, _ = _measured_offsets(body, p)
        assert _rel(a[..., WRISTS], b[..., WRISTS]) < 0.05, name


def test_bone_lengths_exact_and_feet_keep_their_contacts(neutral, presets):
    for motion in (neutral, rescaled(neutral)):
        out = embed_proportional(motion, presets["sad"], config=EmbedConfig(retime=False, stride=True))
        sk = motion.skeleton
        P0, P1 = forward_kinematics(motion).positions, forward_kinematics(out).positions
        body = find_body(sk)
        for j, p in enumerate(sk.parents):
            if p >= 0 and j != body.hips:  # the hips' position channels carry the travel, not a bone
                d0 = np.linalg.norm(P0[:, j] - P0[:, p], axis=1)
                assert np.abs(np.linalg.norm(P1[:, j] - P1[:, p], axis=1) - d0).max() < 1e-9 * (1 + d0.max())
        g = analyse_gait(motion, body=body)
        ll = measure_walk(motion).measures.leg_length
        horiz = [a for a in range(3) if a != UP_AXIS]
        for c, leg in ((g.contacts.left, body.left_leg), (g.contacts.right, body.right_leg)):
            extra = P1[:, leg.foot] - P0[:, leg.foot]  # what the edit added to the foot
            starts = np.flatnonzero(np.diff(np.concatenate([[0], c.astype(int)])) == 1)
            ends = np.flatnonzero(np.diff(np.concatenate([c.astype(int), [0]])) == -1)
            assert len(starts) >= 5
            for a, b in zip(starts, ends):
                slide = np.linalg.norm(extra[a : b + 1][:, horiz] - extra[a][horiz], axis=1).max()
                assert slide < 0.01 * ll
                assert np.abs(extra[a : b + 1, UP_AXIS]).max() < 0.01 * ll


def test_weight_zero_is_the_identity_on_real_walks(neutral, presets):
    for motion in (neutral, rescaled(neutral)):
        out = embed_proportional(motion, [(presets["sad"], 0.0), (presets["proud"], 0.0)])
        assert out.n_frames == motion.n_frames
        assert np.abs(out.values - motion.values).max() < 1e-6


def test_time_stretch_to_the_emotions_speed(neutral, presets):
    p = presets["sad"]
    out = embed_proportional(neutral, p)
    m0, m1 = measure_walk(neutral), measure_walk(out)
    assert m1.step_s / m0.step_s == pytest.approx(p.timing.ratio, rel=0.1)
    assert m1.speed / m0.speed == pytest.approx(p.timing.speed_ratio, rel=0.15)


def _cmu():
    if not CMU.exists():
        pytest.skip("CMU walk not present")
    m = read_bvh(CMU)
    try:
        find_body(m.skeleton)
    except ValueError as err:  # pragma: no cover - before the CMU joint names were supported
        pytest.skip(f"CMU skeleton not supported: {err}")
    return m


def _roles(body):
    return [
        body.head,
        body.spine[-1],
        body.left_arm.hand,
        body.right_arm.hand,
        body.left_leg.foot,
        body.right_leg.foot,
    ]


def test_bandai_preset_on_the_cmu_walk(presets):
    cmu = _cmu()
    base = measure_walk(cmu)
    assert len(base.steps) >= 4
    body = find_body(cmu.skeleton)
    P0 = forward_kinematics(cmu).positions
    ll = base.measures.leg_length
    fwd = facing(P0, body, fps=cmu.fps, smooth_s=0.5)
    roles = _roles(body)
    r0 = to_body_frame(P0[:, roles] - P0[:, body.hips : body.hips + 1], fwd) / ll
    for name, p in presets.items():
        out = embed_proportional(cmu, p, config=EmbedConfig(retime=False))
        got = measure_walk(out, steps=list(base.steps))
        change = np.stack([got.values[f] - base.values[f] for f in FEET]).ravel()
        own = np.stack([p.offsets(f) for f in FEET]).ravel()
        cos = change @ own / np.linalg.norm(change) / np.linalg.norm(own)
        assert cos > 0.9, name  # the preset's direction ...
        assert 0.8 < np.linalg.norm(change) / np.linalg.norm(own) < 1.25, name  # ... and size
        # its own motion stays: leg-length-normalised joint paths, minus the style's offset at each
        # phase of the step (the mean change over the steps, by foot and tenth of a step)
        P1 = forward_kinematics(out).positions
        r1 = to_body_frame(P1[:, roles] - P1[:, body.hips : body.hips + 1], fwd) / ll
        d = r1 - r0
        frames, bins = [], []
        for step, k in base.steps:
            t = np.arange(k[0], k[-1])
            frames.append(t)
            bins.append(
                FEET.index(step.foot) * 10 + np.minimum((10 * (t - k[0]) / (k[-1] - k[0])).astype(int), 9)
            )
        t, b = np.concatenate(frames), np.concatenate(bins)
        style = np.stack([d[t[b == i]].mean(axis=0) for i in range(20)])
        a, resid = r0[t], r1[t] - style[b]
        x, y = (a - a.mean(axis=0)).ravel(), (resid - resid.mean(axis=0)).ravel()
        corr = x @ y / np.linalg.norm(x) / np.linalg.norm(y)
        assert corr >= 0.9, name
