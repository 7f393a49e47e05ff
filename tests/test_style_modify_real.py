"""Procedural modifications on real mocap (Bandai Namco, CMU; skipped when ../shared/data is absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from videoloop.mocap import cut, find_body, forward_kinematics, measure, read_bvh
from videoloop.mocap.gait import foot_contacts
from videoloop.mocap.motion import translation_joint
from videoloop.mocap.pose import mean_posture, posture_gap
from videoloop.style.modify import (
    ModifyConfig,
    PathConfig,
    TimingConfig,
    foot_slide,
    modify,
    modify_paths,
    recipe_config,
    repair_feet,
    retime,
)

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap"


def shared(rel: str) -> Path:
    p = DATA / rel
    if not p.exists():
        pytest.skip(f"shared data not present: mocap/{rel}")
    return p


def _bones(m):
    P = forward_kinematics(m).positions
    sk = m.skeleton
    tj = translation_joint(m)
    ks = [j for j in range(sk.n_joints) if sk.parents[j] >= 0 and j != tj]
    return np.linalg.norm(P[:, ks] - P[:, [sk.parents[k] for k in ks]], axis=-1)


@pytest.fixture(scope="module")
def bandai():
    return read_bvh(shared("bandai-namco-1/dataset-1_walk_normal_001.bvh"))


@pytest.mark.parametrize("gain", [0.5, 1.5])
def test_bandai_feet_repaired_below_one_percent_of_the_leg(bandai, gain):
    leg = measure(bandai).leg_length
    contacts = foot_contacts(bandai)
    raw = modify_paths(bandai, config=PathConfig(gain=gain))
    fixed = repair_feet(raw, bandai)
    assert foot_slide(raw, contacts, reference=bandai).worst > 0.05 * leg
    assert foot_slide(fixed, contacts, reference=bandai).worst < 0.01 * leg
    np.testing.assert_allclose(_bones(fixed), _bones(bandai), atol=1e-9)


def test_bandai_recipes_keep_bones_and_duration(bandai):
    for name in ("weak", "strong", "angry"):
        out = modify(bandai, config=recipe_config(name))
        assert out.n_frames == bandai.n_frames and out.frame_time_s == bandai.frame_time_s
        np.testing.assert_allclose(_bones(out), _bones(bandai), atol=1e-9)
    pn = mean_posture(bandai)
    leg = measure(bandai).leg_length
    # postures move the figure measurably; timing alone hardly changes the mean posture
    assert posture_gap(mean_posture(modify(bandai, config=recipe_config("masculine"))), pn) > 0.03 * leg
    relaxed = modify(bandai, config=ModifyConfig(timing=TimingConfig(mode="constant")))
    assert posture_gap(mean_posture(relaxed), pn) < 0.02 * leg


def test_cmu_skeleton_is_modified_too():
    m = read_bvh(shared("cmu/131_01.bvh"))
    m = cut(m, 200, 560)  # a stretch of walking, 3 s at 120 fps
    body = find_body(m.skeleton)
    out = modify(m, config=recipe_config("tired"))
    np.testing.assert_allclose(_bones(out), _bones(m), atol=1e-9)
    leg = measure(m, body=body).leg_length
    contacts = foot_contacts(m, body=body)
    fixed = modify(m, config=ModifyConfig(paths=PathConfig(gain=1.5)))
    assert foot_slide(fixed, contacts, reference=m, body=body).worst < 0.01 * leg
    r = retime(m, config=TimingConfig(mode="accel"))
    assert r.n_frames == m.n_frames
