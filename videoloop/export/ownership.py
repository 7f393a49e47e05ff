"""Which outputs in a folder videoloop made itself, so that an export may replace them without ``--force``.

``videoloop find`` writes ``loop.gif`` and ``frames/`` into the loop folder,
and ``videoloop export walk.loop --gif`` writes ``loop.gif`` there again: the
second must replace the first without asking, and refuse only a file the
user made or changed. An output is *ours* when

- ``find`` made it: the report's ``files`` lists it, and nothing in it is
  newer than ``report.json`` (written last); or
- an earlier export made it: ``exports.json`` in its folder records its
  fingerprint (size and modification time of each file) and it still has it.

Anything else that exists is the user's, replaced only with ``--force``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from ..fsutil import atomic_file

__all__ = ["MANIFEST", "fingerprint", "made_by_videoloop", "record_exports"]

MANIFEST = "exports.json"


def _files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file())
    return [path]


def fingerprint(path) -> list:
    """``[[relative name, size, mtime_ns], ...]`` of a file, or of every file in a folder."""
    path = Path(path)
    out = []
    for p in _files(path):
        st = p.stat()
        out.append([p.relative_to(path).as_posix() if p != path else "", st.st_size, st.st_mtime_ns])
    return out


def _manifest(folder: Path) -> dict:
    try:
        data = json.loads((folder / MANIFEST).read_text())
        return data["files"] if isinstance(data.get("files"), dict) else {}
    except (OSError, ValueError, KeyError, AttributeError):
        return {}


def made_by_videoloop(report, path) -> bool:
    """Whether ``path`` is absent or an output videoloop made and nobody changed since.

    Parameters
    ----------
    report : LoopReport
        The loop the export is made from (its folder and ``files``).
    path : str or Path
    """
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return True
    if path.is_symlink():
        return False
    recorded = _manifest(path.parent).get(path.name)
    if recorded is not None and recorded == fingerprint(path):
        return True
    try:
        same_folder = path.parent.resolve() == report.folder.resolve()
        listed = {str(v).rstrip("/") for v in dict(report.report.files).values()}
        report_time = report.path.stat().st_mtime_ns
    except (OSError, AttributeError):
        return False
    if not (same_folder and path.name in listed and path.name not in ("report.json", MANIFEST)):
        return False
    return all(p.stat().st_mtime_ns <= report_time for p in _files(path))


def record_exports(folder, paths: Iterable) -> None:
    """Note the fingerprints of outputs just written in ``folder/exports.json`` (kept for the others)."""

    folder = Path(folder)
    files = _manifest(folder)
    for p in paths:
        p = Path(p)
        if p.exists() and p.parent == folder:
            files[p.name] = fingerprint(p)
    try:
        with atomic_file(folder / MANIFEST, force=True) as tmp:
            tmp.write_text(json.dumps({"version": 1, "files": files}, indent=1) + "\n")
    except OSError:  # pragma: no cover - a read-only folder: the outputs are written, the note is not
        pass
