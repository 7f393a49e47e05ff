"""benchmarks.floor: the phases the command cannot skip, and what a target leaves beyond them."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from benchmarks import floor

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "walker_green.mp4"


def test_budget_of_a_short_clip():
    parts = {"libraries": 0.3, "pilots": 0.1, "pass decode": 1.0, "export decode": 0.2}
    b = floor.floor_budget(parts, ffmpeg_s=1.0, command_s=4.0, clip_s=10)
    assert b.floor_s == pytest.approx(1.6)
    assert b.floor_ratio == pytest.approx(1.6) and b.command_ratio == pytest.approx(4.0)
    assert b.target == floor.SHORT_TARGET
    assert b.rest_s == pytest.approx(2.4)  # what the command spends beyond the floor
    assert b.allowed_s == pytest.approx(0.4)  # 2.0 x 1.0 s, less the floor
    assert b.cut == pytest.approx(1 - 0.4 / 2.4)


def test_budget_of_a_long_clip_whose_floor_alone_misses_the_target():
    parts = {"libraries": 0.3, "pilots": 0.2, "pass decode": 6.0, "export decode": 0.5}
    b = floor.floor_budget(parts, ffmpeg_s=4.0, command_s=10.0, clip_s=60)
    assert b.target == floor.LONG_TARGET
    assert b.allowed_s == pytest.approx(6.0 - 7.0)
    assert b.cut > 1  # even with nothing but the floor the command would miss it


def test_budget_when_the_command_is_at_the_floor():
    parts = dict.fromkeys(floor.FLOOR_PARTS, 0.25)
    assert floor.floor_budget(parts, ffmpeg_s=1.0, command_s=1.0, clip_s=5).cut == 0.0
    assert math.isinf(floor.floor_budget(parts, ffmpeg_s=0.4, command_s=1.0, clip_s=5).cut)


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="needs the ffmpeg command line")
def test_measure_on_a_sample_times_every_phase():
    row = floor.measure(SAMPLE, repeats=1)
    s = {k: v["median"] for k, v in row["seconds"].items()}
    assert s["ffmpeg"] > 0 and s["libraries"] > 0 and s["pilots"] > 0 and s["export decode"] > 0
    assert row["frames"] > row["loop_frames"] > 0
    b = {k: v["median"] for k, v in row["budget"].items()}
    assert b["floor_s"] == pytest.approx(sum(s[k] for k in floor.FLOOR_PARTS))
    assert b["rest_s"] == pytest.approx(s["command"] - b["floor_s"])
    # the command does all the floor's work and more: matting, the GIF, the report
    assert s["command"] > s["libraries"] + s["export decode"]
