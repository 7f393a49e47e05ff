"""Loop selection's rules at their edges: the seam threshold, the alternatives offered.

Written for the mutants that survived the rest of the suite (``python -m
benchmarks.mutants``): the threshold moved inward and the half cycle never
offered both passed every test before these.
"""

from __future__ import annotations

import dataclasses

import numpy as np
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


def test_a_subject_that_hardly_changes_is_no_loop(tmp_path):
    """A rigid block sliding across a green screen repeats nothing: every lag looks like a step."""
    frames = []
    for t in range(60):
        f = np.zeros((120, 200, 3), np.uint8)
        f[..., 1], f[..., 0] = 200, 40
        f[40:90, 10 + 2 * t : 40 + 2 * t] = (200, 80, 60)
        frames.append(f)
    result = find_loop(write_sequence(tmp_path / "block", frames), FindConfig(fps=25))
    assert not result.good
    assert "hardly changes" in result.selection.verdict


def test_a_subject_that_only_flickers_is_no_loop(tmp_path):
    """A block sliding by with fresh noise on it: every lag is as far as a step, nothing repeats."""
    rng = np.random.default_rng(3)
    frames = []
    for t in range(60):
        f = np.zeros((120, 200, 3), np.uint8)
        f[..., 1], f[..., 0] = 200, 40
        f[40:90, 10 + 2 * t : 40 + 2 * t] = rng.integers(150, 230, (50, 30, 3), dtype=np.uint8)
        frames.append(f)
    result = find_loop(write_sequence(tmp_path / "flicker", frames), FindConfig(fps=25))
    assert not result.good
    assert result.loop is not None  # there are candidates; none is a loop of anything
    # its seams are as smooth as its steps (ratio about 1), so only the stillness rule refuses it
    assert result.loop.seam_ratio <= result.selection.max_seam
    assert result.selection.verdict == "the subject hardly changes from frame to frame"
    assert "hardly changes" in result.period.choice
