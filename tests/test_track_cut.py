"""Where the cut changes (issue 12, item 4): a subject entering or leaving through a side that cuts it
in nearly every frame is not usable there; a subject steadily cut by it is."""

import numpy as np

from samples.footage import make_footage
from tests.conftest import write_sequence
from videoloop import FindConfig, find_loop
from videoloop.track import Box, TrackConfig, make_track

W, H = 320, 240


def _track(boxes, **kw):
    areas = [b.width * b.height // 2 if b is not None else 0 for b in boxes]
    return make_track(range(len(boxes)), boxes, areas, frame_size=(W, H), **kw)


def test_rising_into_view_and_sinking_out_through_a_cut_side_is_not_usable():
    # feet below the bottom edge throughout; the walker rises into view over frames 0-9 and
    # sinks out of it over frames 50-59: there the cut changes
    tops = (
        [200 - 14 * k for k in range(10)]
        + [60 + (k % 4) for k in range(40)]
        + [60 + 16 * k for k in range(10)]
    )
    boxes = [Box(t, 100 + (k % 5), H, 150 + (k % 5)) for k, t in enumerate(tops)]
    t = _track(boxes)
    assert t.cut_sides == ("bottom",)
    # depth below 80 % of the usual (about 178 px): the few with hardly anything in view are 'small'
    usual = np.median([H - top for top in tops])
    gone = [k for k, r in enumerate(t.reasons) if r in ("cut", "small")]
    assert gone == [k for k, top in enumerate(tops) if H - top < 0.8 * usual]
    assert "cut" in t.reasons[:10] and "cut" in t.reasons[50:]
    assert t.usable[10:50].all()
    # the steady head bob (a few px) never counts as a change of the cut
    assert not any(r == "cut" for r in t.reasons[10:50])


def test_leaving_through_a_cut_side_and_through_another_side():
    # arms cut by the left side in place, then the subject walks out through the left side
    # (shrinking depth from it: 'cut') -- the right side is not a cut: touching it is an exit ('edge')
    boxes = [Box(40, 0, 200, 150) for _ in range(30)]
    boxes += [Box(40, 0, 200, 150 - 12 * k) for k in range(1, 11)]
    boxes += [Box(40, 200, 200, W) for _ in range(2)]
    t = _track(boxes, config=TrackConfig(outlier_ratio=10.0))
    assert t.cut_sides == ("left",)
    assert t.reasons[-1] == "edge" and t.reasons[-2] == "edge"
    assert t.usable[:30].all()
    leaving = [k for k, r in enumerate(t.reasons) if r == "cut"]
    assert leaving and leaving[0] >= 30 and all(150 - 12 * (k - 29) < 0.8 * 150 for k in leaving)


def test_find_starts_the_loop_after_the_subject_has_risen_into_view(tmp_path):
    clip = make_footage("cut_rise")
    folder = write_sequence(tmp_path / "rise", clip.frames)
    res = find_loop(folder, FindConfig(fps=25))
    assert res.track.cut_sides == ("bottom",) and res.good
    assert res.loop.length == clip.period_frames
    reasons = list(res.track.reasons)
    assert reasons[:10] == ["cut"] * 10 and "cut" not in reasons[30:]
    # the loop never uses a frame where the subject is still rising into view
    assert all(reasons[k] == "" for k in res.loop_frames())
    # the report says why those frames were left out
    assert res.to_report().to_json()["track"]["reason"][:10] == ["cut"] * 10
    # the true rise: 80 px over 30 frames; the usual depth is the walker's visible height
    hidden = np.array([(clip.alpha[k] > 0.5).any(axis=1).sum() for k in range(40)])
    assert hidden[0] < 0.8 * np.median(hidden[30:])
