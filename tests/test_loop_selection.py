"""Loop selection's rules at their edges: the seam threshold, the alternatives offered.

Written for the mutants that survived the rest of the suite (``python -m
benchmarks.mutants``): the threshold moved inward and the half cycle never
offered both passed every test before these.
"""

from __future__ import annotations

import dataclasses

import pytest

from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import write_sequence
from videoloop.loop import LoopConfig, select_loop
from videoloop.pipeline import FindConfig, find_loop


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    # a period that is not a whole number of frames, so that even the best seam is not a perfect 0
    spec = WalkerSpec(period_frames=24.4, n_frames=100, mode="cross", clothes="light")
    clip = render_walker(spec)
    folder = write_sequence(tmp_path_factory.mktemp("walk"), clip.frames)
    return find_loop(folder, FindConfig(fps=25))


def test_a_loop_is_good_up_to_the_threshold_and_not_beyond(walk):
    ratio = walk.loop.seam_ratio
    assert walk.good and 0 < ratio
    for factor, good in ((1.001, True), (0.999, False)):
        config = dataclasses.replace(walk.config.loop, max_seam=ratio * factor)
        sel = select_loop(walk.dp_lags, fps=25, config=config)
        assert sel.best.seam_ratio == pytest.approx(ratio)
        assert sel.good is good, factor
        if not good:
            assert "over the threshold" in sel.verdict


def test_the_half_cycle_is_offered_as_an_alternative_and_never_chosen(walk):
    halves = [a for a in walk.selection.alternatives if a.kind.startswith("half cycle")]
    assert halves and walk.loop.kind == "cycle"
    assert abs(halves[0].length - walk.period.step_frames) <= 1


def test_two_cycles_are_offered_beside_one(walk):
    kinds = {a.kind for a in walk.selection.alternatives}
    assert "2 cycles" in kinds
    two = next(a for a in walk.selection.alternatives if a.kind == "2 cycles")
    assert abs(two.length - 2 * walk.loop.length) <= 1


def test_a_loop_config_states_its_bounds():
    with pytest.raises(ValueError, match="max_seam"):
        LoopConfig(max_seam=0)
    with pytest.raises(ValueError, match="min_length"):
        LoopConfig(min_length=1)
