"""On the shared walks: the CMU cycle, the key poses, the fixed camera, a Bandai preset on CMU."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from videoloop.mocap import read_bvh
from videoloop.mocap.body import body_roles, find_body, measure
from videoloop.mocap.conventions import UP_AXIS
from videoloop.mocap.gait import analyse_gait, foot_contacts
from videoloop.mocap.motion import forward_kinematics
from videoloop.mocap.pose import to_body_frame, travel_direction

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap"
CMU = DATA / "cmu" / "131_01.bvh"
BANDAI = DATA / "bandai-namco-1"
needs_cmu = pytest.mark.skipif(not CMU.exists(), reason="shared CMU data absent")
needs_bandai = pytest.mark.skipif(not BANDAI.is_dir(), reason="shared Bandai data absent")


def _true_stride(motion) -> float:
    """Median time between touch-downs of the same foot while the hips travel (the walking part)."""
    body = find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    c = foot_contacts(motion, body=body, positions=P)
    leg = measure(motion, body=body).leg_length
    hips = np.delete(P[:, body.hips], UP_AXIS, axis=1)
    out = []
    for side in ("left", "right"):
        s = c.strikes(side)
        for a, b in zip(s, s[1:]):
            # a stride of walking: the hips move on by at least half a leg, and it takes under 2 s
            if np.linalg.norm(hips[b] - hips[a]) > 0.5 * leg and b - a < 2 * motion.fps:
                out.append(b - a)
    return float(np.median(out))


@needs_cmu
def test_cmu_find_gives_a_whole_stride_in_the_walking_part():
    from videoloop.mocap.find import find_mocap_loop

    res = find_mocap_loop(CMU)
    stride = _true_stride(res.motion)
    assert 130 <= stride <= 150  # ~1.2 s at 120 fps
    assert res.loop.length == pytest.approx(stride, rel=0.05)
    assert res.stride_frames == pytest.approx(stride, rel=0.05)
    # within the walking part (the hips move on), not the start, the stop or the poses around them
    P = forward_kinematics(res.motion).positions[:, find_body(res.motion.skeleton).hips]
    speed = np.linalg.norm(np.gradient(np.delete(P, UP_AXIS, axis=1), axis=0), axis=1) * res.motion.fps
    assert speed[res.loop.start : res.loop.stop + 1].min() > 0.25 * measure(res.motion).leg_length
    # the seam: 11.65 before (whole clip, 120 fps steps, the stride out of range); the two strides
    # of this short walk differ in lean, so it stays above the 1.5 of a 'good' loop
    assert res.loop.seam_ratio < 3.2


def _walks():
    return sorted(BANDAI.glob("dataset-1_walk_*.bvh")) if BANDAI.is_dir() else []


@needs_bandai
def test_down_is_the_lowest_hips_point_after_contact_on_the_shared_walks():
    n_steps = n_dip = 0
    for path in _walks():
        m = read_bvh(path)
        body = find_body(m.skeleton)
        hy = forward_kinematics(m).positions[:, body.hips, UP_AXIS]
        g = analyse_gait(m, body=body)
        for s in g.steps:
            assert s.contact < s.down < s.passing < s.up < s.end, (path.name, s)
            after = hy[s.contact + 1 : s.passing]
            assert hy[s.down] == pytest.approx(after.min()), (path.name, s)
            n_steps += 1
            n_dip += hy[s.down] < hy[s.contact]  # the hips drop after the heel strikes
    assert n_steps > 300
    assert n_dip / n_steps > 0.9, (n_dip, n_steps)


@needs_bandai
def test_fixed_camera_frames_the_walk_with_a_large_figure():
    from videoloop.mocap.render import RenderConfig, fixed_frame_size, render_rgba

    m = read_bvh(BANDAI / "dataset-1_walk_normal_001.bvh")
    w, h = fixed_frame_size(m)
    assert h == 480 and w > 2 * h  # an 11 m walk: a wide frame
    cfg = RenderConfig(width=w, height=h, camera="fixed", supersample=1)
    frames = list(render_rgba(m.replace(values=m.values[::48]), config=cfg))  # 5 frames, first to last
    boxes = []
    for f in frames:
        rows = np.flatnonzero(f[..., 3].max(axis=1) > 0)
        cols = np.flatnonzero(f[..., 3].max(axis=0) > 0)
        assert rows[0] > 0 and rows[-1] < h - 1 and cols[0] > 0 and cols[-1] < w - 1  # whole, in view
        boxes.append((rows[-1] - rows[0]) / h)
        assert 0.3 * h < (rows[0] + rows[-1]) / 2 < 0.7 * h  # centred, not at the bottom of an empty frame
    assert min(boxes) > 0.6
    # at a size the walk does not fit, the walk's extent is still centred (not a figure at the bottom)
    small = next(render_rgba(m.replace(values=m.values[::24]), config=RenderConfig(width=640, height=480)))
    rows = np.flatnonzero(small[..., 3].max(axis=1) > 0)
    assert 0.4 * 480 < (rows[0] + rows[-1]) / 2 < 0.6 * 480
    first, last = frames[0][..., 3].max(axis=0), frames[-1][..., 3].max(axis=0)
    assert np.flatnonzero(first)[0] < 0.15 * w and np.flatnonzero(last)[-1] > 0.85 * w  # it crosses the frame


def _posture(motion, rows):
    """Mean body-frame position of each limb end and the head, in leg lengths, by role."""
    body = find_body(motion.skeleton)
    P = forward_kinematics(motion).positions[rows]
    leg = measure(motion, body=body).leg_length
    fwd = travel_direction(P, body)
    keep = ("head", "left_hand", "right_hand", "left_foot", "right_foot", "left_lower_arm", "right_lower_arm")
    roles = {r: j for j, r in body_roles(body).items()}
    rel = {r: to_body_frame(P[:, roles[r]] - P[:, body.hips], fwd) / leg for r in keep}
    return rel


def _track_correlation(a, b) -> dict:
    out = {}
    for r in a:
        x, y = a[r] - a[r].mean(axis=0), b[r] - b[r].mean(axis=0)
        out[r] = float((x * y).sum() / np.sqrt((x * x).sum() * (y * y).sum()))
    return out


@needs_bandai
@needs_cmu
@pytest.mark.parametrize("style", ["old", "tired"])
def test_a_bandai_keyframe_preset_applies_to_the_cmu_walk(style, tmp_path):
    from videoloop.style.characteristics import embed, learn
    from videoloop.style.preset import load_preset, save_preset

    neutral = read_bvh(BANDAI / "dataset-1_walk_normal_001.bvh")
    styled = read_bvh(BANDAI / f"dataset-1_walk_{style}_001.bvh")
    preset = load_preset(save_preset(learn(neutral, styled, name=style), tmp_path / "p.json"))
    assert preset.roles["UpperLeg_L"] == "left_upper_leg" and preset.measures["leg_length"] > 70
    cmu = read_bvh(CMU)
    a, b = 497, 792  # the walking part
    out = embed(cmu, preset, a, b, retime=False)
    assert out.skeleton.names == cmu.skeleton.names
    own = embed(neutral, preset, retime=False)
    rows_b, rows_c = slice(None), slice(a, b)
    pb, pb2 = _posture(neutral, rows_b), _posture(own, rows_b)
    pc, pc2 = _posture(cmu, rows_c), _posture(out, rows_c)
    want = np.concatenate([(pb2[r] - pb[r]).mean(axis=0) for r in pb])
    got = np.concatenate([(pc2[r] - pc[r]).mean(axis=0) for r in pc])
    cos = float(want @ got / (np.linalg.norm(want) * np.linalg.norm(got)))
    assert cos > 0.8, cos  # the same change of posture, in leg lengths ...
    assert 0.6 < np.linalg.norm(got) / np.linalg.norm(want) < 1.4  # ... of about the same size
    # the CMU walk's own motion is kept: each joint's track, less its mean shift, follows the original,
    # as closely as when the preset is applied to another Bandai take (the keyframe method remaps each
    # key pose, so it reshapes the tracks of small motions such as the head's on any skeleton)
    other = read_bvh(BANDAI / "dataset-1_walk_happy_001.bvh")
    po, po2 = _posture(other, rows_b), _posture(embed(other, preset, retime=False), rows_b)
    corr_c, corr_o = _track_correlation(pc, pc2), _track_correlation(po, po2)
    assert min(corr_c.values()) > 0.75, corr_c
    assert np.mean(list(corr_c.values())) >= np.mean(list(corr_o.values())) - 0.03, (corr_c, corr_o)
    x = np.concatenate([pc[r] - pc[r].mean(axis=0) for r in pc])
    y = np.concatenate([pc2[r] - pc2[r].mean(axis=0) for r in pc])
    assert float((x * y).sum() / np.sqrt((x * x).sum() * (y * y).sum())) > 0.9
    # frames outside the range are untouched
    assert np.allclose(out.values[: a - 40], cmu.values[: a - 40])


@needs_bandai
def test_the_seam_ratio_means_the_same_at_30_and_120_fps():
    from videoloop.mocap.gait import walk_cycle
    from videoloop.mocap.motion import resample_at

    m = read_bvh(BANDAI / "dataset-1_walk_normal_001.bvh")
    fast = resample_at(m, np.arange(4 * (m.n_frames - 1) + 1) / 4.0, frame_time_s=m.frame_time_s / 4)
    assert fast.fps == 120.0
    slow_sel, fast_sel = walk_cycle(m), walk_cycle(fast)
    assert fast_sel.good and slow_sel.good
    assert fast_sel.best.length == pytest.approx(4 * slow_sel.best.length, abs=4)
    # judged at ~30 fps: the same seam (a 120 fps frame-to-frame step is 4x smaller)
    assert fast_sel.best.seam_ratio == pytest.approx(slow_sel.best.seam_ratio, abs=0.25)
