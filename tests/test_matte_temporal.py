"""Temporal consistency (issue 12, item 7): a part that blinks out of the matte for a frame is
filled from its neighbours, without smearing a moving subject."""

import numpy as np
import pytest

from samples.footage import make_footage
from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import write_sequence
from videoloop import FindConfig, find_loop
from videoloop.matte import MatteConfig, fit_matte
from videoloop.matte.temporal import BlinkFilter, fill_blinks, fill_rgba, with_context
from videoloop.track import crop_rgba, crop_window


def _filled(frames, alphas, gap=1, colour=24.0):
    bf = BlinkFilter(gap, colour)
    out = []
    for f, a in zip(frames, alphas):
        out += bf.push(f, a)
    out += bf.flush()
    return np.stack([a for _, _, a in out])


def _missed(alphas, truth):
    t = truth > 0.5
    return (t & (alphas <= 0.5)).sum(axis=(1, 2)) / np.maximum(1, t.sum(axis=(1, 2)))


def _extra(alphas, truth):
    t = truth > 0.5
    return (~t & (alphas > 0.5)).sum(axis=(1, 2)) / np.maximum(1, t.sum(axis=(1, 2)))


@pytest.fixture(scope="module")
def blink():
    clip = make_footage("blink", n_frames=48)
    model = fit_matte(clip.frames[::2], MatteConfig())
    return clip, model, model.alpha_batch(clip.frames)


def test_a_limb_that_blinks_out_for_a_frame_is_restored(blink):
    clip, model, raw = blink
    filled = _filled(clip.frames, raw)
    made = list(clip.blinks)
    before, after = _missed(raw, clip.alpha)[made], _missed(filled, clip.alpha)[made]
    # the frames made to blink lose much of the limb without it, and get most of it back
    assert (before > 0.04).sum() >= len(made) // 2
    assert after.sum() < 0.6 * before.sum()
    assert (after > 0.04).sum() <= 0.6 * (before > 0.04).sum()
    # and hardly anything that is not the subject is added
    assert _extra(filled, clip.alpha).mean() - _extra(raw, clip.alpha).mean() < 0.01


def test_a_moving_subject_is_not_smeared():
    # a walker crossing a clean screen, nothing lost: what the fill adds is all wrong
    clip = render_walker(WalkerSpec(n_frames=30, period_frames=24, seed=2, stride_frac=1.0))
    model = fit_matte(clip.frames[::2], MatteConfig())
    raw = model.alpha_batch(clip.frames)
    filled = _filled(clip.frames, raw)
    added = ((filled > 0.5) & (raw <= 0.5) & (clip.alpha <= 0.5)).sum(axis=(1, 2))
    assert added.max() <= 0.002 * (clip.alpha > 0.5).sum(axis=(1, 2)).min()


def test_where_the_background_shows_the_part_stays_out():
    # a square that really loses a corner in the middle frame: the frame shows the wall there
    f = np.full((3, 60, 80, 3), 200, np.uint8)
    a = np.zeros((3, 60, 80), np.float32)
    f[:, 10:50, 10:40], a[:, 10:50, 10:40] = 60, 1
    f[1, 10:30, 25:40], a[1, 10:30, 25:40] = 200, 0
    assert fill_blinks(f, a, 1)[10:30, 25:40].max() == 0.0
    f[1, 10:30, 25:40] = 66  # the body's colour there: it is the matte that lost it
    assert fill_blinks(f, a, 1)[12:28, 27:38].min() == 1.0


def test_a_part_seen_on_one_side_only_is_not_restored():
    # a hand that moved away: in the frame before, not in the frame after
    f = np.full((3, 60, 80, 3), 60, np.uint8)
    a = np.zeros((3, 60, 80), np.float32)
    a[:, 10:50, 10:30] = 1
    a[0, 20:30, 30:45] = 1
    assert fill_blinks(f, a, 1)[20:30, 31:45].max() == 0.0


def test_export_crops_are_filled_with_their_source_neighbours():
    plan = with_context([3, 4, 10, 11], available={2, 3, 4, 5, 9, 10, 11}, gap=1)
    assert plan == [(2, False), (3, True), (4, True), (5, False), (9, False), (10, True), (11, True)]
    rgba = np.zeros((5, 60, 80, 4), np.uint8)
    rgba[..., :3] = 200
    rgba[:, 10:50, 10:40] = (60, 60, 60, 255)
    rgba[2, 10:50, 30:40, 3] = 0  # frame 12 blinks
    items = [(i, rgba[k]) for k, i in enumerate([10, 11, 12, 13, 14])]
    out = list(fill_rgba(items, [(10, False), (11, True), (12, True), (13, True), (14, False)], gap=1))
    assert [i for i, _ in out] == [11, 12, 13]
    assert out[1][1][10:50, 30:40, 3].min() == 255


def test_find_tracks_the_filled_silhouettes(tmp_path):
    # the leading foot or hand blinks out: without the fill the box loses it in those frames
    clip = make_footage("blink", n_frames=48)
    folder = write_sequence(tmp_path / "blink", clip.frames)
    on = find_loop(folder, FindConfig(fps=25))
    off = find_loop(folder, FindConfig(fps=25, matte=MatteConfig(temporal_gap=0)))
    made = [k for k in clip.blinks if on.track.boxes[k] is not None]

    def width_error(res):
        errs = []
        for k in made:
            cols = np.flatnonzero((clip.alpha[k] > 0.3).any(axis=0))
            box = res.track.boxes[k]
            errs.append(abs(box.left - cols[0]) + abs(box.right - cols[-1] - 1))
        return np.asarray(errs, float)

    assert width_error(on).sum() < 0.7 * width_error(off).sum()
    assert on.to_report().to_json()["params"]["matte"]["temporal_gap"] == 1


def test_exports_fill_the_blinked_frames_too(tmp_path):
    from videoloop.report import LoopReport
    from videoloop.reread import iter_loop_rgba

    clip = make_footage("blink", n_frames=60)
    folder = write_sequence(tmp_path / "blink", clip.frames)
    res = find_loop(folder, FindConfig(fps=25))
    report = LoopReport(path=tmp_path / "report.json", report=res.to_report())
    loop = set(res.loop_frames())
    made = [k for k in clip.blinks if k in loop]
    assert made
    on = dict(iter_loop_rgba(report, frames=made))
    pilots = np.asarray(res.to_report().to_json()["matte"]["pilot_frames"], int)
    off_model = fit_matte(clip.frames[pilots], MatteConfig(temporal_gap=0))
    off = dict(iter_loop_rgba(report, frames=made, model=off_model))
    # the subject's true pixels that each export's crop misses
    missed = {}
    for name, crops in (("on", on), ("off", off)):
        missed[name] = 0
        for k in made:
            window = crop_window(res.track.boxes[k], res.crop, res.track.pivot_at(k))
            truth = crop_rgba(clip.frames[k], clip.alpha[k], window)[..., 3] > 127
            missed[name] += int((truth & (crops[k][..., 3] <= 127)).sum())
    assert missed["on"] < 0.7 * missed["off"]


def test_a_report_from_before_temporal_consistency_is_exported_without_it(tmp_path):
    """Its params.matte has no temporal_gap: its find never filled blinks, so its export does not either."""
    from videoloop.report import LoopReport, Report
    from videoloop.reread import refit_matte

    clip = make_footage("blink", n_frames=48)
    folder = write_sequence(tmp_path / "blink", clip.frames)
    res = find_loop(folder, FindConfig(fps=25))
    doc = res.to_report().to_json()
    assert (
        refit_matte(LoopReport(tmp_path / "r.json", Report.from_json(doc)), folder).config.temporal_gap == 1
    )
    del doc["params"]["matte"]["temporal_gap"]
    old = LoopReport(tmp_path / "r.json", Report.from_json(doc))
    assert refit_matte(old, folder).config.temporal_gap == 0
