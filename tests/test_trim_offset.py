"""``--start`` / ``--end``: the loop is reported in the source's frame numbers, not the trimmed range's.

Before this test, dropping the offset (the loop then reported at 10..29
instead of 30..49) passed the whole suite.
"""

from __future__ import annotations

import pytest

from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import write_sequence
from videoloop.pipeline import FindConfig, find_loop


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    frames = render_walker(WalkerSpec(period_frames=20, n_frames=110, mode="in_place")).frames
    root = tmp_path_factory.mktemp("trim")
    whole = write_sequence(root / "whole", frames)
    tail = write_sequence(root / "tail", frames[30:])  # the same footage, starting at frame 30
    return whole, tail


def test_a_trimmed_run_reports_source_frames(clips):
    whole, tail = clips
    trimmed = find_loop(whole, FindConfig(fps=25, start=30, end=109))
    alone = find_loop(tail, FindConfig(fps=25))
    assert trimmed.good and alone.good and trimmed.loop.length == alone.loop.length == 20
    assert (trimmed.loop.start, trimmed.loop.stop) == (alone.loop.start + 30, alone.loop.stop + 30)
    assert trimmed.loop.start >= 30 and trimmed.loop_frames()[0] == trimmed.loop.start
    assert all(a.start >= 30 for a in trimmed.selection.alternatives)
    assert int(trimmed.frames[0]) == 30 and int(trimmed.frames[-1]) == 109
    report = trimmed.to_report()
    assert (report.source.trim_start, report.source.trim_end) == (30, 109)
    assert report.track.frames[0] == 30
