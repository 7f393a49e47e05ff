"""``report.json`` on disk: :func:`load_report` (checked, typed) and :func:`write_report`."""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

from ..errors import InputUnreadable
from ..track import Box, CropPlan
from .schema import Candidate, Report, ReportDamaged, SourceFacts

__all__ = ["LoopReport", "load_report", "write_report", "MAX_REPORT_BYTES"]

#: Largest report.json read (a 10 000-frame report is about 0.5 MB).
MAX_REPORT_BYTES = 256 * 1024 * 1024


@dataclasses.dataclass(frozen=True)
class LoopReport:
    """A loaded report and the ``report.json`` it was read from (its folder is the loop folder).

    Attributes
    ----------
    path : Path
        The ``report.json`` file.
    report : Report
        The typed report.
    """

    path: Path
    report: Report

    @property
    def folder(self) -> Path:
        return self.path.parent

    @property
    def source(self) -> SourceFacts:
        return self.report.source

    @property
    def loop(self) -> Candidate | None:
        return self.report.loop

    @property
    def fps(self) -> float:
        return self.report.fps

    @functools.cached_property
    def data(self) -> dict:
        """The report as JSON (for code that still reads it as a dict; prefer the typed fields)."""
        return self.report.to_json()

    def loop_frames(self) -> list[int]:
        """Source frames of the loop in play order (a compound loop's when there is one).

        Raises
        ------
        InputUnreadable
            The report has no loop.
        """
        frames = self.report.loop_frames()
        if not frames:
            raise InputUnreadable(self.path, "the report has no loop to export")
        return frames

    def crop_plan(self) -> CropPlan:
        return self.report.crop

    def boxes(self) -> dict[int, Box | None]:
        return self.report.track.box_of()

    def ground_speed(self) -> dict[int, float | None]:
        return self.report.track.speed_of()

    def pivots(self) -> dict[int, float | None]:
        """The x each frame's crop is centred on (empty or None: the box centre)."""
        return self.report.track.pivot_of()

    def usable(self) -> dict[int, bool]:
        return dict(zip(self.report.track.frames, self.report.track.usable))


def load_report(location) -> LoopReport:
    """Load and check a report from a loop folder or a ``report.json`` path.

    Raises
    ------
    InputUnreadable
        Missing, not a regular file, not JSON, another version, or a field
        missing / of the wrong type / out of range.
    """
    p = Path(location)
    path = p / "report.json" if p.is_dir() else p
    if not path.exists():
        raise InputUnreadable(path, "no report.json here; run `videoloop find` first")
    if not path.is_file():
        raise InputUnreadable(path, "is not a regular file")
    if path.stat().st_size > MAX_REPORT_BYTES:
        raise InputUnreadable(path, f"is larger than {MAX_REPORT_BYTES >> 20} MiB; not a report")
    try:
        data = json.loads(path.read_text())
    except UnicodeDecodeError as err:
        raise InputUnreadable(path, "is not a text file") from err
    except json.JSONDecodeError as err:
        raise InputUnreadable(path, f"is damaged: not JSON (line {err.lineno}: {err.msg})") from err
    except RecursionError as err:
        raise InputUnreadable(path, "is damaged: JSON nested too deep") from err
    if not isinstance(data, dict):
        raise InputUnreadable(path, "is damaged: not a JSON object")
    try:
        report = Report.from_json(data)
    except ReportDamaged as err:
        raise InputUnreadable(path, f"is damaged: {err}") from err
    return LoopReport(path=path, report=report)


def write_report(report: Report, path) -> None:
    """Write a report as indented JSON, the track's columns one line each (the caller makes it atomic).

    Indenting every element of a 100 000-frame track put each on a line of
    its own: 10 MB. One line per column keeps the file readable and a
    10 000-frame report near 0.5 MB.
    """
    data = report.to_json() if isinstance(report, Report) else report
    track = data.get("track")
    if not isinstance(track, dict):
        Path(path).write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
        return
    marker = "\u0000videoloop-track\u0000"
    text = json.dumps({**data, "track": marker}, indent=1, allow_nan=False)
    columns = ",\n  ".join(
        f"{json.dumps(k)}: {json.dumps(v, separators=(',', ':'), allow_nan=False)}" for k, v in track.items()
    )
    text = text.replace(json.dumps(marker), "{\n  " + columns + "\n }", 1)
    Path(path).write_text(text + "\n")
