"""Gait analysis on a synthetic walker whose contacts and key poses are designed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from videoloop.mocap import local_rotations, local_translations, with_local_rotations, with_root_positions
from videoloop.mocap.gait import analyse_gait, foot_contacts
from videoloop.mocap.pose import pose_features
from videoloop.mocap.synth import synthetic_walk


@pytest.mark.parametrize("stride", [36.0, 40.0, 31.0])
def test_contacts_and_key_poses_match_the_design(stride):
    w = synthetic_walk(n_strides=4, stride_frames=stride)
    g = analyse_gait(w.motion)
    for detected, truth in ((g.contacts.left, w.left_contact), (g.contacts.right, w.right_contact)):
        wrong = np.flatnonzero(detected != truth)
        # only frames next to a designed touch-down / lift-off may differ
        edges = np.flatnonzero(np.diff(truth.astype(int))) + 0.5
        assert all(np.min(np.abs(edges - f)) <= 1.5 for f in wrong)
    truth_steps = [s for s in w.steps if s.contact > 0]  # the clip starts on a strike: no step begins at 0
    assert len(g.steps) == len(truth_steps) >= 6
    for s, t in zip(g.steps, truth_steps):
        assert s.foot == t.foot
        for key in ("contact", "down", "passing", "up", "end"):
            assert abs(getattr(s, key) - getattr(t, key)) <= 1.0, (key, s, t)
    assert g.stride_frames == pytest.approx(stride, abs=1.0)


def test_slower_walk_has_longer_steps_and_a_planted_walker_none():
    fast = analyse_gait(synthetic_walk(stride_frames=30).motion)
    slow = analyse_gait(synthetic_walk(stride_frames=44).motion)
    assert slow.step_frames - fast.step_frames == pytest.approx(7, abs=1)
    still = synthetic_walk(lift=0.0, step_length=0.0).motion  # feet never leave the ground
    g = analyse_gait(still)
    assert g.steps == () and np.isnan(g.step_frames)
    assert foot_contacts(still).left.all()


def _turn_and_move(motion, degrees, shift):
    q = local_rotations(motion)
    R = Rotation.from_euler("Y", degrees, degrees=True)
    q[:, 0] = (R * Rotation.from_quat(q[:, 0])).as_quat()
    out = with_local_rotations(motion, q)
    return with_root_positions(out, R.apply(local_translations(motion)[:, 0]) + shift, joint=0)


def test_pose_features_ignore_heading_and_place_but_not_phase():
    w = synthetic_walk(n_strides=3, stride_frames=30).motion
    f = pose_features(w)
    g = pose_features(_turn_and_move(w, 90.0, np.array([100.0, 0.0, -50.0])))
    np.testing.assert_allclose(f, g, atol=1e-4)
    assert np.linalg.norm(f[10] - f[40]) < 1e-3  # one stride apart: the same pose
    assert np.linalg.norm(f[10] - f[25]) > 0.5  # one step apart: legs swapped


def test_walk_cycle_is_one_stride():
    from videoloop.mocap.gait import walk_cycle

    sel = walk_cycle(synthetic_walk(n_strides=4, stride_frames=36).motion)
    assert sel.good and abs(sel.best.length - 36) <= 1
