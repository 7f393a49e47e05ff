"""``--gait auto`` decides step or stride from the motion (issue 12, item 9): synthetic walkers and
one-repeat cycles with known answers (:mod:`samples.cycles`), end to end; ``biped`` and ``any`` still
do what they say; a stride that does not fit never ends in "no loop fits"."""

import numpy as np
import pytest

from samples.cycles import make_cycle
from tests.conftest import write_sequence
from videoloop import FindConfig, find_loop
from videoloop.loop import LoopConfig, best_loop_from_features


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    clips, found = {}, {}

    def get(name, gait="auto"):
        if name not in clips:
            clip = make_cycle(name)
            clips[name] = (clip, write_sequence(tmp_path_factory.mktemp(name), clip.frames))
        clip, folder = clips[name]
        if (name, gait) not in found:
            found[name, gait] = find_loop(folder, FindConfig(fps=clip.fps, loop=LoopConfig(gait=gait)))
        return clip, found[name, gait]

    return get


@pytest.mark.parametrize("name", ["tired_walk", "brisk_walk", "dark_walk"])
def test_auto_takes_a_walkers_whole_stride(run, name):
    clip, res = run(name)
    assert res.good, res.selection.verdict
    assert res.period.choice.startswith("auto: biped")
    # the tired walk's first minimum (33) is already the stride (33.25), not a step of a 66 stride
    assert abs(res.period.period_frames - clip.period_frames) <= 1, res.period.choice
    cycles = res.loop.length / clip.period_frames
    assert abs(cycles - round(cycles)) * clip.period_frames <= 1 and round(cycles) in (1, 2)


@pytest.mark.parametrize("name", ["pendulum", "gallop", "jumping_jack"])
def test_auto_takes_one_repeat_cycles_as_they_are(run, name):
    clip, res = run(name)
    assert res.good, res.selection.verdict
    assert res.period.choice.startswith("auto: one repeat per cycle"), res.period.choice
    assert res.period.period_frames == clip.period_frames and res.loop.length == clip.period_frames


@pytest.mark.parametrize("name", ["pendulum", "gallop"])
def test_biped_still_makes_the_cycle_two_repeats(run, name):
    clip, res = run(name, "biped")
    assert res.period.period_frames == 2 * clip.period_frames
    assert res.period.step_frames == clip.period_frames


def test_any_still_takes_the_first_minimum(run):
    clip, res = run("dark_walk", "any")
    # the dark walker's first minimum is its step: 'any' takes it as the cycle, as it says
    assert res.period.period_frames == clip.period_frames / 2
    assert "the first, 13, is the cycle" in res.period.choice


def _cycle_features(n=90, period=24, drift=0.0, seed=0):
    t = np.arange(n)
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * t / period
    f = np.stack([np.cos(w), np.sin(w), np.cos(2 * w), drift * t], 1)
    return (f * 10 + rng.normal(0, 0.05, f.shape)).astype(np.float32)


def test_a_stride_cut_short_by_the_maximum_length_falls_back_to_the_first_minimum():
    # biped reading: stride 48 (two of the first minimum, 24); the maximum, 45, leaves only
    # lengths 42-45 of its window, none a cycle: the cycle of 24 is the loop, and good
    sel = best_loop_from_features(_cycle_features(), fps=25, max_length=45, config=LoopConfig(gait="biped"))
    assert sel.period.period_frames > 45 and sel.period.step_frames == 24
    assert sel.good and sel.best.length == 24, (sel.best, sel.verdict)
    assert "a cycle of the first minimum's length (24) does" in sel.period.choice


def test_a_stride_that_does_not_fit_never_ends_in_no_loop_fits():
    # the motion drifts, so even the first minimum's cycle has a poor seam: that is the verdict,
    # not "no loop near the motion's cycle fits" with a loop of some other length
    sel = best_loop_from_features(
        _cycle_features(drift=0.08), fps=25, max_length=40, config=LoopConfig(gait="biped")
    )
    step = sel.period.step_frames
    assert step in (23, 24) and sel.period.period_frames > 40
    assert sel.best.length == step and sel.best.kind == "cycle"
    assert "no loop" not in sel.verdict and "seam ratio" in sel.verdict, sel.verdict
