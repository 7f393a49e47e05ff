"""A run's own files: ``LIBRARY/batch/runs/<stamp>/`` with ``run.json``, ``summary.csv``, ``summary.jsonl``.

One line per clip of the run (in the CSV, ``source`` is the clip's path in
the archive; the JSON lines have the absolute one too), written (and flushed) as each clip ends, so an
interrupted run still has the lines of what it did. ``run.json`` says what
the run was asked (archive, glob, options) and, once it ends, its counts.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import os
from pathlib import Path

from ..fsutil import atomic_file

__all__ = ["RunFiles", "SUMMARY_COLUMNS", "RUNS_DIR"]

RUNS_DIR = "runs"
SUMMARY_COLUMNS = (
    "source",
    "status",
    "entry",
    "loop_length",
    "seam_ratio",
    "matte",
    "seconds",
    "reason",
    "exit_code",
)


def utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


class RunFiles:
    """The files of one run (a context manager).

    Parameters
    ----------
    state_dir : Path
        ``LIBRARY/batch``.
    header : dict
        What the run was asked (written to ``run.json``).
    """

    def __init__(self, state_dir, header: dict):
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S.%fZ")  # sorts by time
        self.folder = Path(state_dir) / RUNS_DIR / f"{stamp}-{os.getpid()}"
        self.header = dict(header)
        self.csv_path = self.folder / "summary.csv"
        self.jsonl_path = self.folder / "summary.jsonl"
        self.run_path = self.folder / "run.json"
        self._csv = self._jsonl = self._writer = None

    def __enter__(self) -> RunFiles:
        self.folder.mkdir(parents=True, exist_ok=False)
        self.header["started"] = utc_now()
        self._write_run({**self.header, "ended": None})
        self._csv = open(self.csv_path, "w", newline="", encoding="utf-8")
        self._jsonl = open(self.jsonl_path, "w", encoding="utf-8")
        self._writer = csv.writer(self._csv)
        self._writer.writerow(SUMMARY_COLUMNS)
        self._csv.flush()
        return self

    def _write_run(self, data: dict) -> None:
        with atomic_file(self.run_path, force=True) as tmp:
            tmp.write_text(json.dumps(data, indent=1, default=str) + "\n", encoding="utf-8")

    def write(self, record: dict) -> None:
        """One clip's line in both summaries."""
        row = {**record, "source": record.get("rel", record.get("source"))}
        self._writer.writerow(["" if row.get(c) is None else row.get(c) for c in SUMMARY_COLUMNS])
        self._csv.flush()
        self._jsonl.write(json.dumps(record, default=str) + "\n")
        self._jsonl.flush()

    def finish(self, counts: dict, *, interrupted: bool) -> None:
        """Record the run's end and counts in ``run.json``."""
        self._write_run({**self.header, "ended": utc_now(), "interrupted": interrupted, "counts": counts})

    def __exit__(self, *exc) -> None:
        for fh in (self._csv, self._jsonl):
            if fh is not None:
                fh.close()
