"""The paper's retargeting claim on every Bandai style: a rescaled body gets the same proportional offsets.

The body of the paper's figure 4 (hip joints three times further apart, legs
1.3x, arms 0.8x) and the unscaled one are given the same animation timing
(the unscaled walk's steps and contacts), so that only the proportions
differ. At every key pose of every step, for each of hips, left/right
ankle, left/right wrist, the offsets measured after embedding agree within
5 % wherever the body could reach its proportional target. Where it could
not, :class:`~videoloop.style.proportional.EmbeddedWalk` says how far:

- wrists: ``wrist.z`` is divided by the leg length, so a 1.3x-leg 0.8x-arm
  body is asked to swing its hands 1.6x further for its arm; happy, sad,
  childish, proud, angry and tired have key poses the arm cannot reach (by
  up to 13.5 % of the arm);
- hips: ``ankle.x`` is divided by the hip width, so three-times-wider hips
  put the feet three times further out, beyond a 1.3x leg at the hips' own
  height: the hips come down (up to 0.11 leg lengths, childish); the hips'
  target (the offset plus that drop) agrees;
- ankles: a foot is never put below the floor; a few key poses stop short
  by at most 2 % of a leg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.test_style_proportional_real import rescaled
from videoloop.mocap import find_body, forward_kinematics, read_bvh
from videoloop.mocap.body import measure
from videoloop.mocap.gait import analyse_gait
from videoloop.style.proportional import EmbedConfig, embed_with_facts, learn_proportional
from videoloop.style.proportional.measure import walk_steps
from videoloop.style.proportional.variables import position_variables, walk_frame

BANDAI = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"
pytestmark = pytest.mark.skipif(
    not (BANDAI / "dataset-1_walk_normal_001.bvh").exists(), reason="../shared/data/mocap not present"
)
STYLES = (
    "active angry childish chimpira feminine giant happy masculinity musical not-confident old proud sad tired"
).split()
PARTS = {"hip": slice(0, 3), "ankle_l": slice(3, 6), "ankle_r": slice(6, 9)}
PARTS |= {"wrist_l": slice(9, 12), "wrist_r": slice(12, 15)}
#: Below this (arm or leg lengths) a limb reached its target.
REACHED = 1e-3


def _walk(name):
    return read_bvh(BANDAI / f"dataset-1_walk_{name}.bvh")


@pytest.fixture(scope="module")
def setting():
    neutral = _walk("normal_001")
    body = find_body(neutral.skeleton)
    gait = analyse_gait(neutral, body=body)
    steps = walk_steps(neutral, body, forward_kinematics(neutral).positions)
    return neutral, rescaled(neutral), body, gait, steps


def _offsets(motion, preset, body, gait, steps):
    """Key-pose offsets (n_keys, 15), reached mask (n_keys, 15), the embedding's facts."""
    r = embed_with_facts(motion, preset, config=EmbedConfig(retime=False), gait=gait)
    step_frames = float(np.median([s.frames for s, _ in steps]))
    m = measure(motion, body=body)
    V = []
    for walk in (motion, r.motion):
        P = forward_kinematics(walk).positions
        V.append(position_variables(P, body, walk_frame(P, body, fps=walk.fps, step_frames=step_frames), m))
    keys = np.array([k for _, k in steps]).ravel()
    d = (V[1] - V[0])[keys]
    d[:, 1] += r.hips_drop[keys]  # the hips' proportional target: the offset plus the drop
    ok = np.ones(d.shape, bool)
    for part, short in (
        ("ankle_l", r.ankle_short["left"]),
        ("ankle_r", r.ankle_short["right"]),
        ("wrist_l", r.wrist_short["left"]),
        ("wrist_r", r.wrist_short["right"]),
    ):
        ok[:, PARTS[part]] &= (short[keys] < REACHED)[:, None]
    return d, ok, r, keys


@pytest.fixture(scope="module")
def measured(setting):
    neutral, big, body, gait, steps = setting
    out = {}
    for style in STYLES:
        p = learn_proportional(neutral, _walk(f"{style}_001"), name=style)
        a, ok_a, _, _ = _offsets(neutral, p, body, gait, steps)
        b, ok_b, facts, keys = _offsets(big, p, body, gait, steps)
        out[style] = (a, b, ok_a & ok_b, facts, keys)
    return out


def test_every_style_and_part_within_5_percent_where_reached(measured):
    worst = {}
    for style, (a, b, ok, _, _) in measured.items():
        for part, sl in PARTS.items():
            o = ok[:, sl]
            assert o[:, 0].sum() >= 0.25 * len(o), (style, part)  # most key poses are compared
            rel = np.linalg.norm(np.where(o, a[:, sl] - b[:, sl], 0)) / np.linalg.norm(
                np.where(o, a[:, sl], 0)
            )
            worst[(style, part)] = rel
            assert rel < 0.05, (style, part, rel)
    assert max(worst.values()) < 0.045  # measured: 4.0 % (happy's right wrist), the rest under 2.3 %


def test_the_unreached_key_poses_are_reported_and_explain_the_rest(measured):
    short_wrists = {
        s: max(float(f.wrist_short[k][keys].max()) for k in ("left", "right"))
        for s, (_, _, _, f, keys) in measured.items()
    }
    # the hands the 0.8x arm cannot bring as far as the paper's leg-length wrist.z asks
    assert {s for s, v in short_wrists.items() if v > 0.05} == {
        "angry",
        "childish",
        "happy",
        "proud",
        "sad",
        "tired",
    }
    assert max(short_wrists.values()) < 0.15
    drops = {s: float(f.hips_drop[keys].max()) for s, (_, _, _, f, keys) in measured.items()}
    assert 0.09 < max(drops.values()) < 0.12 and max(drops, key=drops.get) == "childish"
    feet = max(
        float(f.ankle_short[k][keys].max()) for (_, _, _, f, keys) in measured.values() for k in f.ankle_short
    )
    assert feet < 0.02
    # counting the unreached wrists in too, happy's wrists miss by more than 5 % (the old figure)
    a, b, _, _, _ = measured["happy"]
    sl = slice(9, 15)
    assert np.linalg.norm(a[:, sl] - b[:, sl]) / np.linalg.norm(a[:, sl]) > 0.05
