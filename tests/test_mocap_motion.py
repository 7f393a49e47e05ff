"""The motion model: rotations, Euler unwrapping, FK, measurements, resampling, cut and join."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from videoloop.mocap import (
    Motion,
    Skeleton,
    cut,
    forward_kinematics,
    join,
    local_rotations,
    local_translations,
    resample,
    unwrap_euler,
    with_local_rotations,
)
from videoloop.mocap.body import find_body, measure, side_of
from videoloop.mocap.motion import euler_nearest, from_rotvecs, quat_slerp, resample_at, to_rotvecs
from videoloop.mocap.synth import synthetic_walk, turning_joint

ZXY = ("Zrotation", "Xrotation", "Yrotation")


def _random_motion(T=20, seed=0):
    rng = np.random.default_rng(seed)
    sk = Skeleton(
        names=("a", "b", "c"),
        parents=(-1, 0, 1),
        offsets=np.array([[0, 0, 0], [0, 5, 0], [3, 0, 1]], dtype=float),
        channels=(
            ("Xposition", "Yposition", "Zposition") + ZXY,
            ("Yrotation", "Xrotation", "Zrotation"),
            ("Xrotation", "Zrotation", "Yrotation"),
        ),
        end_sites=(None, None, np.array([0.0, 1.0, 0.0])),
    )
    vals = rng.uniform(-170, 170, size=(T, sk.n_channels))
    return Motion(sk, vals, 1 / 30)


def test_rotations_round_trip_through_channels():
    m = _random_motion()
    q = local_rotations(m)
    back = with_local_rotations(m, q)
    # the Euler angles nearest the originals are the originals
    np.testing.assert_allclose(back.values, m.values, atol=1e-7)
    # from other rotations, the channels encode exactly those rotations
    q2 = Rotation.random(q.shape[0] * q.shape[1], random_state=3).as_quat().reshape(q.shape)
    m2 = with_local_rotations(m, q2)
    d = np.abs(np.sum(local_rotations(m2) * q2, axis=-1))
    np.testing.assert_allclose(d, 1.0, atol=1e-9)


def test_rotvec_round_trip():
    q = Rotation.random(50, random_state=1).as_quat()
    back = from_rotvecs(to_rotvecs(q))
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=-1)), 1.0, atol=1e-12)


def test_euler_unwrap_across_180_and_gimbal_flip():
    z = np.array([170.0, 178.0, -175.0, -168.0, -160.0])
    out = unwrap_euler(np.stack([z, np.zeros(5), np.zeros(5)], axis=1), "ZXY")
    np.testing.assert_allclose(out[:, 0], [170, 178, 185, 192, 200])
    # the second equivalent triple of a Tait-Bryan rotation: (a+180, 180-b, c+180)
    a = np.array([30.0, 80.0, 10.0])
    alt = np.array([210.0, 100.0, 190.0])
    r1 = Rotation.from_euler("ZXY", a, degrees=True)
    r2 = Rotation.from_euler("ZXY", alt, degrees=True)
    assert abs(np.dot(r1.as_quat(), r2.as_quat())) == pytest.approx(1.0)
    np.testing.assert_allclose(euler_nearest(alt, a + 1.0, "ZXY"), a, atol=1e-9)
    # a broken unwrap (plain wrapping) would keep the jump
    assert np.abs(np.diff(out[:, 0])).max() < 10


def test_fk_vectorised_matches_per_frame_chain():
    m = _random_motion(T=5)
    fk = forward_kinematics(m)
    for t in range(5):
        q = local_rotations(m)[t]
        tr = local_translations(m)[t]
        R0 = Rotation.from_quat(q[0])
        p1 = tr[0] + R0.apply(tr[1])
        R1 = R0 * Rotation.from_quat(q[1])
        p2 = p1 + R1.apply(tr[2])
        np.testing.assert_allclose(fk.positions[t, 1], p1, atol=1e-9)
        np.testing.assert_allclose(fk.positions[t, 2], p2, atol=1e-9)
        np.testing.assert_allclose(
            fk.end_sites[t, 2], p2 + (R1 * Rotation.from_quat(q[2])).apply([0, 1, 0]), atol=1e-9
        )


def test_slerp_matches_scipy():
    r = Rotation.random(2, random_state=5)
    u = np.linspace(0, 1, 7)
    ours = quat_slerp(np.repeat(r.as_quat()[:1], 7, 0), np.repeat(r.as_quat()[1:], 7, 0), u)
    ref = Slerp([0, 1], r)(u).as_quat()
    np.testing.assert_allclose(np.abs(np.sum(ours * ref, axis=-1)), 1.0, atol=1e-12)


def test_resample_retimes_with_slerp():
    m = turning_joint(n_frames=45)
    r = resample(m, 89)
    assert r.n_frames == 89 and r.frame_time_s == m.frame_time_s
    np.testing.assert_allclose(r.channel("Joint1", "Zrotation"), np.linspace(0, 44, 89), atol=1e-9)
    d = resample(m, 23, keep_duration=True)
    assert d.frame_time_s == pytest.approx(m.frame_time_s * 2)
    # a joint turning about two axes: resampled rotations lie on the slerp between frames
    rm = _random_motion(T=2)
    mid = resample_at(rm, np.array([0.5]))
    q = local_rotations(rm)
    expect = quat_slerp(q[0], q[1], np.full(3, 0.5))
    np.testing.assert_allclose(np.abs(np.sum(local_rotations(mid)[0] * expect, axis=-1)), 1, atol=1e-9)
    with pytest.raises(ValueError, match="n_frames"):
        resample(m, 0)


def test_edits_return_new_objects_and_arrays_are_read_only():
    m = turning_joint(n_frames=10)
    before = m.values.copy()
    r = resample(m, 20)
    c = cut(m, 2, 5)
    assert r is not m and c.n_frames == 3
    np.testing.assert_array_equal(m.values, before)
    with pytest.raises(ValueError):
        m.values[0, 0] = 1.0
    with pytest.raises(ValueError, match="start"):
        cut(m, 5, 5)


def test_join_continues_travel_and_blends():
    w = synthetic_walk(n_strides=2).motion
    a, b = cut(w, 0, 36), cut(w, 36, 72)
    j = join(a, b)
    assert j.n_frames == 72
    hips_z = j.channel("Hips", "Zposition")
    np.testing.assert_allclose(np.diff(hips_z), np.diff(w.channel("Hips", "Zposition")), atol=1e-9)
    jb = join(a, b, blend_frames=6)
    assert jb.n_frames == 66
    assert np.abs(np.diff(jb.channel("Hips", "Zposition"))).max() < 2.5
    with pytest.raises(ValueError, match="skeleton"):
        join(a, turning_joint(n_frames=3))


def test_bone_lengths_constant_and_measurements():
    w = synthetic_walk(n_strides=2).motion
    P = forward_kinematics(w).positions
    par = np.array(w.skeleton.parents[1:])
    L = np.linalg.norm(P[:, 1:] - P[:, par], axis=-1)
    assert np.ptp(L, axis=0).max() < 1e-9
    m = measure(w)
    assert (m.leg_length, m.hip_width, m.shoulder_width) == pytest.approx((88.0, 18.0, 34.0))


def test_body_map_cmu_style_names():
    names = (
        "Hips",
        "LHipJoint",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "LeftToeBase",
        "RHipJoint",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "RightToeBase",
        "LowerBack",
        "Spine",
        "Spine1",
        "Neck",
        "Neck1",
        "Head",
        "LeftShoulder",
        "LeftArm",
        "LeftForeArm",
        "LeftHand",
        "RightShoulder",
        "RightArm",
        "RightForeArm",
        "RightHand",
    )
    parents = (-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 9, 0, 11, 12, 13, 14, 15, 13, 17, 18, 19, 13, 21, 22, 23)
    sk = Skeleton(
        names=names, parents=parents, offsets=np.ones((25, 3)), channels=(ZXY,) * 25, end_sites=(None,) * 25
    )
    b = find_body(sk)
    nm = lambda js: [names[j] for j in js]  # noqa: E731
    assert names[b.left_leg.upper] == "LeftUpLeg" and names[b.right_arm.clavicle] == "RightShoulder"
    assert nm(b.spine) == ["LowerBack", "Spine", "Spine1"] and nm(b.neck) == ["Neck", "Neck1"]
    assert "LHipJoint" in nm(b.parts["legs"]) and nm(b.parts["head_neck"]) == ["Neck", "Neck1", "Head"]
    assert side_of("mixamorig:LeftFoot") == "left"
    with pytest.raises(ValueError, match="foot"):
        find_body(turning_joint(n_frames=1).skeleton)
