"""Loop selection on synthetic walkers whose period is known exactly."""

import dataclasses

import numpy as np
import pytest

from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import write_sequence
from videoloop.loop import LoopConfig, best_loop_from_features, estimate_period
from videoloop.pipeline import FindConfig, find_loop
from videoloop.similarity import SimilarityConfig


def _clip(tmp_path, name, **spec):
    clip = render_walker(WalkerSpec(**spec))
    return write_sequence(tmp_path / name, clip.frames), clip


@pytest.mark.parametrize(
    "spec",
    [
        dict(period_frames=24, n_frames=100, mode="cross", clothes="light"),
        dict(period_frames=20, n_frames=90, mode="cross", clothes="dark", direction=1),
        dict(period_frames=30, n_frames=96, mode="in_place", clothes="light"),
        dict(period_frames=26, n_frames=96, mode="in_place", clothes="dark", background="blue"),
    ],
    ids=["cross-light", "cross-dark", "inplace-light", "inplace-dark-blue"],
)
def test_loop_is_one_whole_stride(tmp_path, spec):
    folder, clip = _clip(tmp_path, "walk", **spec)
    result = find_loop(folder, FindConfig(fps=25))
    assert result.good
    assert result.loop.length == spec["period_frames"]
    assert result.loop.seam_ratio <= 1.2
    assert result.period.step_frames == spec["period_frames"] // 2
    # the half cycle (legs swapped) is considered and reported, never chosen
    assert result.loop.kind == "cycle"
    assert all(
        a.length != spec["period_frames"] // 2 or a.kind.startswith("half")
        for a in result.selection.alternatives
    )


def test_banded_and_dense_give_the_same_loop(tmp_path):
    folder, _ = _clip(tmp_path, "walk", period_frames=24, n_frames=100)
    dense = find_loop(folder, FindConfig(fps=25))
    banded = find_loop(folder, FindConfig(fps=25, similarity=SimilarityConfig(dense_limit=0)))
    assert dense.dp is not None and banded.dp is None
    assert (banded.loop.start, banded.loop.stop) == (dense.loop.start, dense.loop.stop)
    assert banded.loop.cost == pytest.approx(dense.loop.cost, rel=1e-4)
    np.testing.assert_allclose(banded.dp_lags, dense.dp_lags, rtol=1e-3, atol=1e-3, equal_nan=True)


def test_two_cycles_on_request_and_garbage_frames_excluded(tmp_path):
    folder, clip = _clip(tmp_path, "walk", period_frames=20, n_frames=110)
    result = find_loop(folder, FindConfig(fps=25, loop=LoopConfig(cycles=2)))
    assert result.loop.length == 40
    usable = dict(zip(result.track.frames, result.track.usable))
    # the walker enters and leaves cut off by the frame edge: those frames are
    # not usable and the loop (with its seam frame) lies among usable ones
    assert not usable[0] and not usable[109]
    assert all(usable[i] for i in range(result.loop.start, result.loop.stop + 2))


def test_difference_matte_with_plate_and_median(tmp_path):
    folder, clip = _clip(tmp_path, "walk", period_frames=24, n_frames=100, background="textured")
    from videoloop.matte import MatteConfig

    for cfg in (
        MatteConfig(method="difference"),
        MatteConfig(method="difference", background=clip.background_plate),
    ):
        result = find_loop(folder, FindConfig(fps=25, matte=cfg))
        assert result.matte.method == "difference"
        assert result.loop.length == 24 and result.loop.seam_ratio <= 1.2


def test_gait_any_takes_the_first_repeat():
    # a swinging pendulum (no left/right legs): the cycle is the first repeat
    t = np.arange(200)
    f = np.stack([np.cos(2 * np.pi * t / 16), np.sin(2 * np.pi * t / 16)], 1).astype(np.float32)
    sel = best_loop_from_features(f, fps=25, config=LoopConfig(gait="any"))
    assert sel.best.length == 16 and sel.good
    sel = best_loop_from_features(f, fps=25, config=LoopConfig(gait="biped"))
    assert sel.period.period_frames in (16, 32)


def test_nothing_periodic_is_not_good():
    f = np.random.default_rng(3).normal(size=(150, 40)).astype(np.float32)
    sel = best_loop_from_features(np.cumsum(f, axis=0), fps=25)
    assert sel.best is not None and not sel.good


def test_config_validation():
    with pytest.raises(ValueError, match="gait"):
        LoopConfig(gait="quadruped")
    with pytest.raises(ValueError, match="min_length"):
        LoopConfig(min_length=1)
    with pytest.raises(ValueError, match="analysis_size"):
        dataclasses.replace(FindConfig(), analysis_size=10)


def test_estimate_period_none_when_clip_too_short():
    lags = np.full((10, 4), np.nan, np.float32)
    assert estimate_period(lags, min_length=5, max_length=3) is None


def _c(start, stop, cost=1.0):
    from videoloop.loop import LoopCandidate

    return LoopCandidate(start, stop, stop - start + 1, cost, cost)


def test_schedule_overlapping_loops_plays_as_one_cycle():
    from videoloop.loop import schedule_transitions

    order, frames = schedule_transitions([_c(10, 30), _c(20, 40)])
    assert [(t.start, t.stop) for t in order] == [(10, 30), (20, 40)]
    assert frames == tuple(range(20, 31)) + tuple(range(10, 41))
    assert len(frames) == 21 + 21
    # each jump in the sequence is one of the loops' stop -> start
    jumps = [(a, b) for a, b in zip(frames, frames[1:] + frames[:1]) if b != a + 1]
    assert sorted(jumps) == [(30, 10), (40, 20)]
    assert schedule_transitions([_c(10, 20), _c(30, 40)]) is None  # disjoint: cannot


def test_compound_loop_dynamic_programming():
    from videoloop.loop import compound_loop

    prims = [_c(10, 29, 1.0), _c(15, 44, 1.5), _c(40, 49, 0.9)]  # lengths 20, 30, 10
    best = compound_loop(prims, length=50)
    assert best.length == 50 and best.cost == pytest.approx(2.5)  # 20 + 30 overlapping
    assert compound_loop(prims, length=40).cost == pytest.approx(2.0)  # 20 twice
    # 20 + 10 (1.9) would be cheaper, but 10..29 and 40..49 are disjoint: not schedulable
    best = compound_loop(prims, length=30)
    assert best.cost == pytest.approx(1.5) and len(best.transitions) == 1
    assert compound_loop([_c(10, 19), _c(30, 39)], length=20).transitions[0].length == 10


def test_compound_loop_from_find(tmp_path):
    folder, _ = _clip(tmp_path, "walk", period_frames=20, n_frames=100, mode="in_place")
    result = find_loop(folder, FindConfig(fps=25, compound_length=60))
    assert result.compound is not None and result.compound.length == 60
    assert len(result.compound.frames) == 60
    assert result.compound.worst_seam_ratio <= 1.2


def test_lengths_the_usable_frames_cannot_hold_are_explained():
    from videoloop.loop import select_loop

    # 200 frames, a clean 20-frame cycle, but only frames 50..129 usable:
    # loops of 90-100 frames cannot fit, and the verdict says how long one can be
    n, lags = 200, 101
    i = np.arange(n)[:, None]
    lag = np.arange(lags)[None, :]
    dp = (1.0 + 4.0 * np.abs(np.sin(np.pi * lag / 20.0))).astype(np.float32) * np.ones((n, 1), np.float32)
    dp[:, 0] = 0
    dp[(i < 50) | (i + lag > 129)] = np.nan
    sel = select_loop(dp, fps=25, config=LoopConfig(min_length=90, max_length=100, gait="any"))
    assert sel.best is None and not sel.good
    assert sel.verdict == (
        "no loop of 90-100 frames fits the usable frames: the longest stretch of "
        "usable frames holds loops of at most 79 frames"
    )
    # with room for it, the same lengths are found
    ok = select_loop(
        np.where(
            np.isnan(dp) & (i >= 20) & (i + lag <= 180), 1.0 + 4.0 * np.abs(np.sin(np.pi * lag / 20.0)), dp
        ).astype(np.float32),
        fps=25,
        config=LoopConfig(min_length=90, max_length=100, gait="any"),
    )
    assert ok.best is not None and ok.best.length == 100
