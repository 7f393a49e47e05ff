"""The typed report: round trips, version 1 still read, every damaged field named, compact tracks."""

from __future__ import annotations

import copy
import dataclasses
import json
import os

import pytest

from tests.conftest import SAMPLES
from videoloop.errors import InputUnreadable
from videoloop.pipeline import find_loop
from videoloop.report import REPORT_VERSION, Report, ReportDamaged, TrackColumns, load_report, write_report
from videoloop.track import Box


@pytest.fixture(scope="module")
def found():
    result = find_loop(SAMPLES / "walker_green.mp4")
    return result, result.to_report(files={"report": "report.json"})


def test_the_report_round_trips_through_json(found):
    _, report = found
    data = report.to_json()
    assert data["version"] == REPORT_VERSION == 2
    again = Report.from_json(json.loads(json.dumps(data)))
    assert again == report
    assert again.to_json() == data


def test_the_report_says_what_find_found(found):
    result, report = found
    assert report.loop.start == result.loop.start and report.loop.length == 24 and report.loop.good
    assert report.loop_frames() == result.loop_frames()
    assert report.period.frames == 24 and report.period.step_frames == 12
    assert report.track.frames == tuple(int(f) for f in result.track.frames)
    assert report.track.box_of()[report.loop.start] == result.track.boxes[report.loop.start]
    assert report.crop == result.crop and report.good
    assert report.summary.startswith("Total frames: 100, best frames:")


def _as_version_1(data: dict) -> dict:
    """The same report as version 1 wrote it: the track as one object per frame."""
    old = copy.deepcopy(data)
    t = old["track"]
    old["track"] = [
        {"frame": f, "box": b, "usable": u, "reason": r, "ground_speed_px": s}
        for f, b, u, r, s in zip(t["frame"], t["box"], t["usable"], t["reason"], t["ground_speed_px"])
    ]
    old["version"] = 1
    return old


def test_version_1_reports_are_still_read(found, tmp_path):
    _, report = found
    old = _as_version_1(report.to_json())
    (tmp_path / "report.json").write_text(json.dumps(old))
    loaded = load_report(tmp_path)
    assert loaded.report.version == 1
    for column in ("frames", "boxes", "usable", "reasons", "ground_speed_px"):
        assert getattr(loaded.report.track, column) == getattr(report.track, column), column
    for part in ("source", "loop", "alternatives", "period", "crop", "matte", "params", "usable"):
        assert getattr(loaded.report, part) == getattr(report, part), part
    # and it is written back as version 2
    write_report(loaded.report, tmp_path / "again.json")
    assert json.loads((tmp_path / "again.json").read_text())["version"] == 2


def _set(data: dict, dotted: str, value):
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif value is _DELETE:
        del node[last]
    else:
        node[last] = value


_DELETE = object()


@pytest.mark.parametrize(
    "field, value, named",
    [
        ("source.path", 5, "source.path"),
        ("source.path", "", "source.path"),
        ("source.fps", "abc", "source.fps"),
        ("source.fps", 1e308, "source.fps"),
        ("source.fps", 0, "source.fps"),
        ("source.width", 100000, "source.width"),
        ("source.total_frames", -1, "source.total_frames"),
        ("crop.width", 100000, "crop.width"),
        ("crop.height", "tall", "crop.height"),
        ("crop.ground_line", 0, "crop"),
        ("loop.start", 99999, "loop"),
        ("loop.stop", "x", "loop.stop"),
        ("loop.seam_ratio", None, "loop.seam_ratio"),
        ("track.box", [], "track.box"),
        ("track.frame.0", -3, "track.frame[]"),
        ("track.usable.0", "yes", "track.usable[]"),
        ("matte.pilot_frames", [100000], "matte.pilot_frames[]"),
        ("usable", [[1]], "usable[]"),
        ("alternatives", "none", "alternatives"),
        ("params", [], "params"),
        ("version", 7, "version"),
        ("source", _DELETE, "source"),
        ("track", _DELETE, "track"),
    ],
)
def test_a_damaged_field_is_named_in_one_line(found, tmp_path, field, value, named):
    _, report = found
    data = report.to_json()
    _set(data, field, value)
    with pytest.raises(ReportDamaged) as err:
        Report.from_json(data)
    assert named in str(err.value)
    (tmp_path / "report.json").write_text(json.dumps(data))
    with pytest.raises(InputUnreadable) as err:
        load_report(tmp_path)
    message = str(err.value)
    assert "\n" not in message and "is damaged" in message and named in message


def test_json_nested_too_deep_is_a_damaged_report(tmp_path):
    (tmp_path / "report.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputUnreadable, match="nested too deep|not a JSON object"):
        load_report(tmp_path)


def test_a_fifo_where_the_report_should_be_is_refused_not_read(tmp_path):
    os.mkfifo(tmp_path / "report.json")  # reading it would block for ever
    with pytest.raises(InputUnreadable, match="not a regular file"):
        load_report(tmp_path)


def test_a_long_track_stays_compact():
    n = 10_000
    boxes = tuple(Box(100 + k % 7, 200 + k % 300, 400 + k % 5, 260 + k % 300) for k in range(n))
    track = TrackColumns(
        frames=tuple(range(n)),
        boxes=boxes,
        usable=(True,) * n,
        reasons=("",) * n,
        ground_speed_px=tuple(round(1.234 + k * 1e-3, 3) for k in range(n)),
    )
    text = json.dumps(track.to_json(), indent=1)
    assert TrackColumns.from_json(json.loads(text), version=2, total_frames=n) == track


def test_a_10000_frame_report_is_written_under_1_mb(found, tmp_path):
    _, report = found
    n = 10_000
    boxes = tuple(Box(100 + k % 7, 200 + k % 300, 400 + k % 5, 260 + k % 300) for k in range(n))
    track = TrackColumns(
        frames=tuple(range(n)),
        boxes=boxes,
        usable=(True,) * n,
        reasons=("",) * n,
        ground_speed_px=tuple(round(1.234 + k * 1e-3, 3) for k in range(n)),
    )
    source = dataclasses.replace(report.source, total_frames=n, decoded_frames=n)
    long = report.replace(source=source, track=track)
    write_report(long, tmp_path / "report.json")
    size = (tmp_path / "report.json").stat().st_size
    assert size < 1_000_000, size  # indent=1 on every element made it 1.4 MB
    assert load_report(tmp_path).report == long
