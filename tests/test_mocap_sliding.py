"""A sliding, tiptoe walk: contacts as the time between swings (synthetic glide, CMU 131_02)."""

from pathlib import Path

import numpy as np
import pytest

from videoloop.mocap.bvh import read_bvh
from videoloop.mocap.find import find_mocap_loop
from videoloop.mocap.gait import GaitConfig, analyse_gait, foot_contacts, swing_contacts, walk_cycle
from videoloop.mocap.synth import sliding_walk, synthetic_walk
from videoloop.mocap.walking import steady_walk

CMU_02 = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "cmu" / "131_02.bvh"


@pytest.fixture(scope="module")
def sliding():
    return sliding_walk(n_strides=4)


def _agreement(c, w) -> float:
    return float(np.mean(np.r_[c.left == w.left_contact, c.right == w.right_contact]))


def test_the_still_detector_misses_a_sliding_walk(sliding):
    # the planted feet glide backwards at 0.9 leg lengths a second: never still
    c = foot_contacts(sliding.motion)
    assert _agreement(c, sliding) < 0.6
    assert not analyse_gait(sliding.motion, config=GaitConfig(detector="still")).steps


def test_the_swing_detector_finds_its_contacts_and_steps(sliding):
    c = swing_contacts(sliding.motion)
    assert _agreement(c, sliding) > 0.9
    g = analyse_gait(sliding.motion)  # auto: the still detector finds no steady walk
    assert g.detector == "swing"
    truth = [s for s in sliding.steps if s.contact > 0]
    for t in truth:  # every designed heel strike is found, on the right foot, within 2 frames
        assert any(s.foot == t.foot and abs(s.contact - t.contact) <= 2 for s in g.steps), t
    assert g.stride_frames == pytest.approx(sliding.stride_frames, abs=1)
    sel = walk_cycle(sliding.motion, gait=g)
    assert sel.good and abs(sel.best.length - sliding.stride_frames) <= 1


def test_auto_keeps_the_still_detector_for_an_ordinary_walk():
    w = synthetic_walk(n_strides=4)
    g = analyse_gait(w.motion)
    assert g.detector == "still"
    assert [s.contact for s in g.steps] == [
        s.contact for s in analyse_gait(w.motion, config=GaitConfig(detector="still")).steps
    ]


def test_bad_detector_name_is_refused():
    with pytest.raises(ValueError, match="detector"):
        GaitConfig(detector="magic")


@pytest.mark.skipif(not CMU_02.exists(), reason="CMU 131_02 not present in ../shared/data")
def test_cmu_131_02_thirteen_gliding_steps_and_a_good_cycle():
    # Looked at (render, plots of feet speed/height): stands, raises the right knee (90-160), glides
    # 13 steps with the heel up (swings at about 262, 337, 408, 480, 518, 555, 630, 695, 764, 808,
    # 844, 912, 978: slow, slow, slow, quick, quick ...), stops, kicks (1040-1110), stands.
    m = read_bvh(CMU_02)
    g = analyse_gait(m)
    assert g.detector == "swing"
    w = steady_walk(m, g)
    assert w is not None
    walking = [s for s in g.steps if w.walk_start <= s.contact and s.end <= w.walk_stop]
    assert len(walking) == 12  # 13 strikes 278..987: 12 strike-to-strike steps
    assert [s.foot for s in walking] == ["left", "right"] * 6
    assert 260 <= w.walk_start <= 290 and 975 <= w.walk_stop <= 1000
    # the swing foot passes the planted one inside the swing, before the strike (along the body's
    # facing: a gliding step's hips sway more than they travel; the first step's sway once put it at end - 2)
    assert all(s.end - s.passing >= 5 for s in walking)
    # strides (one foot's strike to its next) in the walk run from 77 (quick pair) to 146 frames
    assert 100 <= w.walk_stride_frames <= 146
    r = find_mocap_loop(CMU_02)
    assert r.good and r.loop.seam_ratio < 1.0
    assert 100 <= r.loop.length <= 146
    assert w.walk_start <= r.loop.start and r.loop.stop <= w.walk_stop
    # one stride: each foot strikes once inside the loop
    inside = [s.foot for s in g.steps if r.loop.start <= s.contact <= r.loop.stop]
    assert sorted(inside) == ["left", "right"]
