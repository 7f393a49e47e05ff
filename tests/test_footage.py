"""``find`` end to end on the footage people have (issue 12): synthetic classes with known answers,
and the real clips of ../shared/data where present."""

import json

import numpy as np
import pytest

from samples.footage import make_footage
from tests.conftest import shared, write_sequence
from videoloop import FindConfig, find_loop


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    made = {}

    def get(name, n_frames=None):
        if name not in made:
            clip = make_footage(name, n_frames=n_frames)
            made[name] = (write_sequence(tmp_path_factory.mktemp(name), clip.frames), clip)
        return made[name]

    return get


def test_the_start_offset_moves_the_loop_to_source_frames(clips):
    folder, clip = clips("feet_cut", 90)
    whole = find_loop(folder, FindConfig(fps=25))
    late = find_loop(folder, FindConfig(fps=25, start=30))
    assert late.frames[0] == 30 and late.track.frames[0] == 30
    assert late.loop.start >= 30 and late.loop.stop <= 89
    # the loop found from frame 30 is a true cycle of the source frames it names
    a, b = clip.alpha[late.loop.start], clip.alpha[late.loop.stop + 1]
    quarter = clip.alpha[late.loop.start + 6]
    assert np.abs(a - b).mean() < 0.2 * np.abs(a - quarter).mean()
    assert whole.loop.length == late.loop.length == 24


def test_feet_cut_by_the_bottom_edge_are_framing(clips):
    folder, clip = clips("feet_cut", 90)
    res = find_loop(folder, FindConfig(fps=25))
    assert res.track.cut_sides == ("bottom",) and res.track.usable.all()
    assert res.loop.length == clip.period_frames and res.good
    assert res.crop.ground_line == res.crop.height  # the cut sits on the crop's bottom edge
    report = res.to_report().to_json()
    assert list(report["crop"]["cut_sides"]) == ["bottom"] and list(report["track"]["cut_sides"]) == [
        "bottom"
    ]


def test_a_jumping_jack_on_black_is_one_repeat_per_cycle(clips):
    folder, clip = clips("jumping_jack", 80)
    res = find_loop(folder, FindConfig(fps=25))
    assert res.matte.method == "backdrop"
    assert set(res.track.cut_sides) == {"left", "right"}
    assert res.good and res.loop.length == 20
    assert res.period.choice.startswith("auto: one repeat per cycle")
    # the limbs sweep the frame: never refused as "hardly changes"
    assert "hardly changes" not in res.period.choice


def test_drawn_on_twos_with_blends_is_reported(clips):
    folder, clip = clips("drawn_twos", 100)
    res = find_loop(folder, FindConfig(fps=30))
    assert res.good and res.loop.length == 30
    assert res.cadence.drawn_on == 2 and "drawn on twos" in res.period.choice
    assert res.to_report().to_json()["track"]["cadence"]["drawn_on"] == 2


def test_a_small_walker_outdoors_with_flicker_is_found(clips):
    folder, clip = clips("outdoor_small", 100)
    res = find_loop(folder, FindConfig(fps=25))
    assert res.matte.method != "none" and res.good
    assert res.loop.length == 24
    cands = res.matte.describe()["candidates"]
    assert any(c["method"] == res.matte.method and c["score"] > 0.2 for c in cands)


# ------------------------------------------------------------------ real clips


def test_frostofree_frames_hold_the_head_as_still_as_the_source(tmp_path):
    from evaluation.footage_table import head_sway
    from videoloop.cli import main

    clip = shared("video/greenscreen/frostofree_greenscreen.mp4")
    with pytest.raises(SystemExit) as exc:
        main(["find", str(clip), "-o", str(tmp_path / "f.loop"), "-q"])
    assert exc.value.code == 0
    source, frames = head_sway(tmp_path / "f.loop")
    # 44 px across frames/ with the crop on the box centre; 6 px in the source
    assert frames <= 1.5 * source, (source, frames)
    report = json.loads((tmp_path / "f.loop" / "report.json").read_text())
    assert report["track"]["sway_px"] is not None and len(report["track"]["pivot_x"]) == 354


def test_casia_with_its_plate_has_no_holes(tmp_path):
    from PIL import Image

    from videoloop.cli import main

    clip = shared("video/casia_b/001-nm-01-090.avi")
    plate = shared("video/casia_b/001-bkgrd-090.avi")
    with pytest.raises(SystemExit) as exc:
        main(
            ["find", str(clip), "--background", str(plate), "-o", str(tmp_path / "c.loop"), "--frames", "-q"]
        )
    assert exc.value.code == 0
    import cv2

    worst = 0
    for png in sorted((tmp_path / "c.loop" / "frames").glob("*.png")):
        a = (np.asarray(Image.open(png))[..., 3] > 127).astype(np.uint8)
        pad = cv2.copyMakeBorder(1 - a, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(pad, connectivity=4)
        holes = [stats[i, cv2.CC_STAT_AREA] for i in range(1, n) if i != lab[0, 0]]
        worst = max(worst, max(holes, default=0) / a.sum())
    # before: square holes of several percent of the body where the suit crosses the posts
    assert worst < 0.01, worst


def test_muybridge_gif_is_its_own_eleven_frame_stride():
    res = find_loop(shared("video/classic/The_Horse_in_Motion-anim.gif"))
    assert res.matte.method == "none" and "no matte is plausible" in res.matte.picked
    assert res.good and res.loop.length == 11


def test_a_stride_that_does_not_fit_falls_back_to_the_first_minimum_cycle():
    from videoloop.loop import LoopConfig, best_loop_from_features

    # the tired walk render: the first minimum (24) is the whole cycle, nothing dips at 12, and
    # the biped reading's stride (48) is longer than the loop may be
    t = np.arange(90)
    rng = np.random.default_rng(0)
    f = np.stack([np.cos(2 * np.pi * t / 24), np.sin(2 * np.pi * t / 24), np.cos(4 * np.pi * t / 24)], 1)
    f = (f * 10 + rng.normal(0, 0.05, f.shape)).astype(np.float32)
    sel = best_loop_from_features(f, fps=25, max_length=40, config=LoopConfig(gait="biped"))
    assert sel.period.period_frames == 48 and sel.period.step_frames == 24
    assert sel.good and sel.best.length == 24
    assert "a cycle of the first minimum's length (24) does" in sel.period.choice
