"""What a library's batches have done, failed and left: ``videoloop batch --status LIB``."""

from __future__ import annotations

import collections
import dataclasses
import json
import os
from pathlib import Path

from ..errors import InputUnreadable
from .archive import walk_archive
from .state import STATE_DIR, STATE_FILE, is_final, read_records
from .summary import RUNS_DIR

__all__ = ["BatchStatus", "batch_status", "last_run"]

#: Failures listed one by one (the rest are counted).
MAX_LISTED = 20


@dataclasses.dataclass(frozen=True)
class BatchStatus:
    """The state of a library's batches.

    Attributes
    ----------
    library : Path
    clips : int
        Clips with a record (the last record of each source and options counts).
    added, in_library, no_loop : int
        Filed by a batch; found already filed; answered "no good loop".
    failed : int
        Failed or errored (see ``by_exit_code``).
    by_exit_code : dict
        Exit code -> clips, over the failed ones.
    failures : tuple of dict
        The first failures: ``rel``, ``exit_code``, ``reason``.
    pending : int or None
        Clips of the last run's archive that a rerun would work on (None
        when no run is recorded or its archive is gone).
    last_run : dict or None
        The last run's ``run.json``.
    """

    library: Path
    clips: int
    added: int
    in_library: int
    no_loop: int
    failed: int
    by_exit_code: dict
    failures: tuple
    pending: int | None
    last_run: dict | None

    @property
    def done(self) -> int:
        return self.added + self.in_library

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["library"] = str(self.library)
        d["done"] = self.done
        d["by_exit_code"] = {str(k): v for k, v in self.by_exit_code.items()}
        return d


def last_run(library) -> dict | None:
    """The newest ``LIBRARY/batch/runs/*/run.json``, or None."""
    runs = Path(library) / STATE_DIR / RUNS_DIR
    try:
        names = sorted(p.name for p in runs.iterdir() if (p / "run.json").is_file())
    except OSError:
        return None
    for name in reversed(names):
        try:
            data = json.loads((runs / name / "run.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(data, dict):
            return {**data, "folder": str(runs / name)}
    return None


def batch_status(library) -> BatchStatus:
    """Read a library's batch state (and walk the last run's archive for what is pending).

    Raises
    ------
    InputUnreadable
        The library has no batch state.
    """
    library = Path(library)
    path = library / STATE_DIR / STATE_FILE
    if not path.is_file():
        raise InputUnreadable(path, "no batch has run on this library (no batch state)")
    last: dict = {}
    for rec in read_records(path):
        last[rec["key"]] = (rec.get("status"), rec.get("exit_code"), rec.get("rel") or rec.get("source"), rec)
    counts = collections.Counter(status for status, *_ in last.values())
    by_exit = collections.Counter()
    failures = []
    final_by_stat = set()
    for status, code, rel, rec in last.values():
        if status not in ("added", "in-library", "no-loop"):
            by_exit[code] += 1
            if len(failures) < MAX_LISTED:
                failures.append({"rel": rel, "exit_code": code, "reason": rec.get("reason", "")})
        if is_final(rec) and rec.get("size") is not None:
            final_by_stat.add((rec.get("source"), rec.get("size"), rec.get("mtime_ns"), rec.get("options")))
    run = last_run(library)
    return BatchStatus(
        library=library,
        clips=len(last),
        added=counts["added"],
        in_library=counts["in-library"],
        no_loop=counts["no-loop"],
        failed=sum(by_exit.values()),
        by_exit_code=dict(sorted(by_exit.items(), key=lambda kv: str(kv[0]))),
        failures=tuple(failures),
        pending=_pending(run, library, final_by_stat),
        last_run=run,
    )


def _pending(run, library, final_by_stat) -> int | None:
    if not run or not run.get("archive") or not Path(run["archive"]).is_dir():
        return None
    n = 0
    for clip in walk_archive(run["archive"], glob=run.get("glob"), exclude=[library]):
        try:
            st = os.stat(clip.path)
        except OSError:
            n += 1
            continue
        if (clip.path, st.st_size, st.st_mtime_ns, run.get("options")) not in final_by_stat:
            n += 1
    return n
