"""The walk cycle of a mocap take: heading drift, kicks, full-rate refinement, CMU 131_01."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from videoloop.loop import LoopCandidate
from videoloop.mocap.body import find_body
from videoloop.mocap.bvh import write_bvh
from videoloop.mocap.find import find_mocap_loop, iter_mocap_rgba, seam_shares
from videoloop.mocap.gait import analyse_gait, walk_cycle
from videoloop.mocap.pose import pose_features
from videoloop.mocap.synth import curving, synthetic_walk
from videoloop.mocap.walking import steady_walk

CMU_01 = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "cmu" / "131_01.bvh"


def _image_seam_ratio(path, loop) -> float:
    """The rendered loop's seam: alpha change from its last frame back to its first over a median step."""
    frames = range(loop.start, loop.stop + 2)
    a = {i: im[..., 3].astype(np.float32) / 255 for i, im in iter_mocap_rgba(path, frames)}
    steps = [np.abs(a[i + 1] - a[i]).mean() for i in range(loop.start, loop.stop)]
    return float(np.abs(a[loop.stop + 1] - a[loop.start]).mean() / np.median(steps))


def test_a_walker_on_a_curve_loops_on_screen_too(tmp_path):
    # 20 degrees a second: 24 degrees of heading drift over each cycle. The pose features
    # are heading-free, so the cycle's seam is perfect; the drawn loop must meet too
    # (the follow camera turns with the heading; it jumped 24 degrees at the seam before,
    # image seam ratio 4.7)
    m = curving(synthetic_walk(n_strides=6, stride_frames=36).motion, 20.0)
    path = write_bvh(m, tmp_path / "curve.bvh")
    r = find_mocap_loop(path)
    assert r.good and r.loop.length == 36
    assert _image_seam_ratio(path, r.loop) < 0.3


def test_a_kick_is_not_a_walking_step():
    # a walker lifting each swinging foot 57 % of a leg high is kicking, not walking
    normal = synthetic_walk(n_strides=4, lift=10.0).motion
    kicks = synthetic_walk(n_strides=4, lift=50.0).motion
    assert steady_walk(normal, analyse_gait(normal)) is not None
    assert steady_walk(kicks, analyse_gait(kicks)) is None


def test_a_120_fps_cycle_is_refined_to_the_file_frames():
    # stride 142 frames: at every 4th frame the cycle can only be 140 or 144 long
    m = synthetic_walk(n_strides=5, stride_frames=142.0, fps=120.0).motion
    sel = walk_cycle(m)
    assert sel.good and sel.best.length == 142
    assert sel.best.seam_ratio < 0.05  # 0.29 at 140 frames without the refinement


@pytest.mark.skipif(not CMU_01.exists(), reason="shared CMU mocap not present")
def test_cmu_131_01_the_steady_walk_and_its_honest_seam():
    """What the take holds (looked at: renders, the hips' path and heading, the feet).

    Stand (0-120), knee raise (130-228), a turn of about 100 degrees and back with a drop to one knee
    (250-500) with two steps, three straight walking steps (497-699) in which the
    walker speeds up (1.2 -> 1.8 leg lengths a second) and lowers his raised
    arms, a kick (700-789, the foot 0.59 leg lengths up), a closing step and a
    pose. So the steady walk is 1.5 strides long: its only cycle compares the
    first stride (arms coming down) with the second (arms down, faster). The
    legs alone repeat within 1.6; the whole body not within 2.6 at any start and
    length at the file's rate. The honest answer is 'not good'.
    """
    r = find_mocap_loop(CMU_01)
    # the true strides (strike to strike of one foot): right 497 -> 628 (131), left 553 -> 699 (146)
    assert 131 <= r.stride_frames <= 146
    assert 131 <= r.loop.length <= 146
    # the kick is not walking: the steady part ends at the left strike before it
    sel = r.selection
    assert steady_walk(r.motion, analyse_gait(r.motion)).stop == 699
    assert r.loop.start >= 497 and r.loop.stop + 1 <= 699
    assert not r.good and "over the threshold" in sel.verdict
    assert "the jump is in the arms" in sel.verdict  # the report says where: arms 60 %, legs 29 %
    assert 2.4 < r.loop.seam_ratio < 3.0


def test_seam_shares_name_the_part_that_jumps():
    m = synthetic_walk(n_strides=4, stride_frames=36).motion
    vals = m.values.copy()
    for j in ("UpperArm_L", "UpperArm_R"):  # the arms held 25 degrees further out from frame 60 on
        vals[60:, m.skeleton.column(m.skeleton.index(j), "Zrotation")] += 25.0
    m = m.replace(values=vals)
    body = find_body(m.skeleton)
    shares = seam_shares(pose_features(m, body=body), body, LoopCandidate(40, 75, 36, 0.0, 0.0))
    assert shares["arms"] > 0.9 and abs(sum(shares.values()) - 1) < 1e-9
    exact = seam_shares(
        pose_features(synthetic_walk(n_strides=4).motion), body, LoopCandidate(40, 75, 36, 0, 0)
    )
    assert exact["arms"] < 0.5
