"""Track on the footage people have: cut sides, outlier boxes, the torso pivot, drawn cadence (issue 12)."""

import numpy as np
import pytest

from videoloop.track import (
    Box,
    CropPlan,
    TrackConfig,
    crop_window,
    drawn_cadence,
    head_x,
    make_track,
    pivot_path,
    plan_crop,
    sway_px,
    torso_x,
)

W, H = 320, 240


def _track(boxes, **kw):
    areas = [b.width * b.height // 2 if b is not None else 0 for b in boxes]
    return make_track(range(len(boxes)), boxes, areas, frame_size=(W, H), **kw)


def test_a_side_cut_in_every_frame_is_framing_not_an_exit():
    # feet below the bottom edge in every frame of a walker crossing the frame
    boxes = [Box(60, 20 + 6 * k, H, 70 + 6 * k) for k in range(40)]
    t = _track(boxes)
    assert t.cut_sides == ("bottom",)
    assert t.usable.all()
    plan = plan_crop(t)
    # no margin below the cut: the feet's cut sits on the crop's bottom edge
    assert plan.ground_line == plan.height and plan.cut_sides == ("bottom",)
    # a walker entering from the left touches that side in a few frames only: an exit
    enter = [Box(60, max(0, -30 + 8 * k), 200, 20 + 8 * k) for k in range(30)]
    t = _track(enter)
    assert t.cut_sides == ()
    assert t.reasons[0] == "edge" and t.reasons[-1] == ""


def test_arms_out_to_both_sides_of_an_in_place_subject_are_cut_sides():
    # a jumping jack: the hands reach both sides in a third of every cycle
    boxes = [Box(40, 0, 200, W) if k % 3 == 0 else Box(40, 120, 200, 200) for k in range(30)]
    t = _track(boxes, config=TrackConfig(outlier_ratio=5.0))
    assert set(t.cut_sides) == {"left", "right"} and t.usable.all()
    assert plan_crop(t).width <= W
    # a matte of everything touches all four sides: no framing, every frame on the edge
    t = _track([Box(0, 0, H, W)] * 10)
    assert t.cut_sides == () and not t.usable.any()


def test_hands_up_and_out_of_a_jumping_jack_cut_three_sides():
    # compressed frames blur the raised hands onto the top edge as well: three sides, yet the
    # body covers a fifth of the frame, so it is a framing, not a matte of everything
    boxes = [Box(0, 0, 200, W) if k % 3 == 0 else Box(40, 120, 200, 200) for k in range(30)]
    areas = [W * H // 5 if k % 3 == 0 else W * H // 8 for k in range(30)]
    t = make_track(range(30), boxes, areas, frame_size=(W, H), config=TrackConfig(outlier_ratio=5.0))
    assert set(t.cut_sides) == {"top", "left", "right"} and t.usable.all()
    # the same boxes filled: three sides and most of the frame covered is a matte of everything
    full = [W * H * 3 // 4] * 30
    t = make_track(range(30), boxes, full, frame_size=(W, H), config=TrackConfig(outlier_ratio=5.0))
    assert t.cut_sides == () and not t.usable[::3].any()
    with pytest.raises(ValueError, match="fills_frame_frac"):
        TrackConfig(fills_frame_frac=0.0)


def _jack(k: int, top_frames) -> Box:
    """An in-place jumping jack's box: hands out to both sides in a third of each 20-frame cycle,
    and up to the top edge in `top_frames` (a 2-px halo of compressed hands, say)."""
    top = 0 if k in top_frames else 3
    return Box(top, 0, 200, W) if k % 20 < 7 else Box(top, 120, 200, 200)


def test_a_side_an_in_place_subject_reaches_once_a_cycle_is_a_cut_however_briefly():
    n = 80
    # the top in 3 frames of every cycle: 15% of the frames, under cut_frac_in_place, in 4 runs
    once_a_cycle = {k for k in range(n) if k % 20 in (0, 1, 2)}
    boxes = [_jack(k, once_a_cycle) for k in range(n)]
    areas = [W * H // 6] * n
    cfg = TrackConfig(outlier_ratio=5.0)
    t = make_track(range(n), boxes, areas, frame_size=(W, H), config=cfg)
    assert set(t.cut_sides) == {"top", "left", "right"} and t.usable.all()
    # the same 12 frames in one run (the subject dropping in from above): leaving or entering
    t = make_track(
        range(n), [_jack(k, set(range(12))) for k in range(n)], areas, frame_size=(W, H), config=cfg
    )
    assert "top" not in t.cut_sides and [t.reasons[k] for k in range(12)] == ["edge"] * 12
    # three stray frames (a speck of matte noise at the edge) are too few to frame the clip
    t = make_track(range(n), [_jack(k, {5, 35, 65}) for k in range(n)], areas, frame_size=(W, H), config=cfg)
    assert "top" not in t.cut_sides and t.reasons[35] == "edge"
    with pytest.raises(ValueError, match="cut_runs_in_place"):
        TrackConfig(cut_runs_in_place=1)
    with pytest.raises(ValueError, match="cut_recurring_frac"):
        TrackConfig(cut_recurring_frac=0.0)


def test_an_outlier_box_is_unusable_and_never_sizes_the_crop():
    boxes = [Box(60, 100 + 2 * k, 180, 140 + 2 * k) for k in range(30)]
    boxes[12] = Box(60, 5, 180, 315)  # one bad matte frame, 310 px wide
    t = _track(boxes)
    assert t.reasons[12] == "outlier" and t.usable.sum() == 29
    assert plan_crop(t).width < 80
    # a narrow box (legs together) is never an outlier
    boxes[12] = Box(60, 120, 180, 135)
    assert _track(boxes).reasons[12] == ""


def test_torso_is_the_column_mass_median_of_the_hip_to_shoulder_band():
    a = np.zeros((100, 120), np.float32)
    a[10:90, 50:60] = 1  # the body
    a[30:33, 60:110] = 1  # an arm stretched to the right, inside the band
    a[70:90, 0:50] = 1  # a leg far to the left, below the band
    box = Box(10, 0, 90, 110)
    x = torso_x(a, box)
    assert 55 <= x <= 60 and x - box.center_x > 2
    assert 50 <= head_x(a, box) <= 60


def test_pivot_is_a_straight_line_for_a_steady_walker_and_smooths_a_stop():
    t = np.arange(60, dtype=float)
    sway = 3 * np.sin(2 * np.pi * t / 12)
    torso = 300 - 4 * t + sway
    usable = np.ones(60, bool)
    heights = np.full(60, 100.0)
    pivot = pivot_path(torso, usable, heights)
    assert np.allclose(pivot, 300 - 4 * t, atol=0.8)  # constant ground speed
    assert sway_px(torso - pivot, detrend=False) == pytest.approx(6.0, abs=0.6)
    # a walker who stops: not a line, a smooth path that follows it
    stop = np.where(t < 30, 300 - 4 * t, 180.0) + sway
    p = pivot_path(stop, usable, heights)
    assert abs(p[10] - (300 - 40)) < 6 and abs(p[55] - 180) < 6


def test_crop_windows_follow_the_pivot_not_the_box_centre():
    boxes = [Box(40, 100, 200, 150 + (30 if k % 2 else 0)) for k in range(20)]  # a leg swings out
    torso = [120.0] * 20
    t = _track(boxes, torso=torso)
    plan = plan_crop(t)
    lefts = {crop_window(b, plan, t.pivot_at(k)).left for k, b in enumerate(boxes)}
    assert len(lefts) == 1  # the crop stays put while the box centre swings 15 px
    assert plan.width >= 2 * (180 - 120)
    assert t.sway_px() == pytest.approx(0.0)
    assert (
        crop_window(boxes[1], CropPlan(80, 200, 180, 10)).left
        != crop_window(boxes[0], CropPlan(80, 200, 180, 10)).left
    )


def test_drawn_on_twos_with_blends_is_detected_and_live_footage_is_not():
    from samples.footage import make_footage

    clip = make_footage("drawn_twos", n_frames=60)
    tiny = clip.frames[:, ::5, ::5].reshape(60, -1).astype(np.float32)
    cad = drawn_cadence(tiny, 30.0)
    assert cad.drawn_on == 2 and "drawn on twos" in cad.label and cad.blended > 10 and cad.held > 5
    live = make_footage("feet_cut", n_frames=60)
    cad = drawn_cadence(live.frames[:, ::5, ::5].reshape(60, -1).astype(np.float32), 25.0)
    assert cad.drawn_on is None and cad.label == "" and cad.held == 0
