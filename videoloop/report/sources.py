"""Recognising a report's source again: fingerprints, relative paths, moved and changed clips."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from ..errors import InputUnreadable

__all__ = ["source_fingerprint", "relative_source", "check_source", "is_pattern"]

_CHUNK = 1 << 20


def is_pattern(path: str) -> bool:
    """An image-sequence pattern (``frames/%04d.png``, ``shots/*.png``) rather than one file.

    An existing file is a file, whatever its name (``100%walk.mp4``).
    """
    return ("%" in path or "*" in path) and not Path(path).is_file()


def source_fingerprint(path) -> dict:
    """Size, and a hash of the first and last MiB (or of a folder's listing).

    Returns
    -------
    dict
        ``{'size_bytes': int, 'sha256_head_tail': str}``
    """
    p = Path(path)
    h = hashlib.sha256()
    if p.is_dir() or not p.exists():
        folder = p if p.is_dir() else p.parent
        names = sorted(os.listdir(folder)) if folder.is_dir() else []
        size = 0
        for name in names:
            try:
                st = (folder / name).stat()
            except OSError:
                continue
            size += st.st_size
            h.update(f"{name}:{st.st_size}\n".encode())
        return {"size_bytes": size, "sha256_head_tail": h.hexdigest()}
    st = p.stat()
    with open(p, "rb") as fh:
        h.update(fh.read(_CHUNK))
        if st.st_size > 2 * _CHUNK:
            fh.seek(-_CHUNK, os.SEEK_END)
            h.update(fh.read(_CHUNK))
    return {"size_bytes": st.st_size, "sha256_head_tail": h.hexdigest()}


def relative_source(path: str, folder) -> str | None:
    """The source's path from beside the loop `folder` (its parent), if it lies there or below.

    Written to the report as ``source.relative_path``, so that a loop folder
    moved together with its clip still finds it. None for image patterns and
    for sources elsewhere.
    """
    if is_pattern(path):
        return None
    rel = os.path.relpath(Path(path).resolve(), Path(folder).resolve().parent)
    return None if rel == os.pardir or rel.startswith(os.pardir + os.sep) else Path(rel).as_posix()


def check_source(report, source=None) -> str:
    """The path to read frames from, after checking it is the report's source.

    Without `source`, a clip no longer at the report's path is looked for
    where it would be had it moved together with the loop folder
    (``source.relative_path``) and beside the folder under its own name; it
    is taken only if its size and fingerprint match.

    Parameters
    ----------
    report : LoopReport
    source : str or Path, optional
        Read from here instead (a moved clip); its fingerprint must match.

    Raises
    ------
    InputUnreadable
        Moved (not found: give ``--source``) or changed (size or content).
    """
    src = report.source
    path = str(source) if source is not None else src.path
    pattern = is_pattern(path)
    target = Path(path)
    if not pattern and not target.exists():
        found = _moved_with_the_folder(report) if source is None else None
        if found is not None:
            return found  # its fingerprint was checked there
        raise InputUnreadable(
            path, "the report's source clip is not there (moved?); give its new place with --source"
        )
    probe = target.parent if pattern else target
    if src.sha256_head_tail:
        got = source_fingerprint(probe)
        if got["sha256_head_tail"] != src.sha256_head_tail or got["size_bytes"] != src.size_bytes:
            raise InputUnreadable(path, "has changed since the report was made; run `videoloop find` again")
    return path


def _moved_with_the_folder(report) -> str | None:
    src = report.source
    beside = report.folder.parent
    if src.sha256_head_tail is None:
        return None  # nothing to recognise the clip by
    want = (src.size_bytes, src.sha256_head_tail)
    for name in (src.relative_path, src.name):
        if not name:
            continue
        candidate = beside / name
        if candidate.exists():
            got = source_fingerprint(candidate)
            if (got["size_bytes"], got["sha256_head_tail"]) == want:
                return str(candidate)
    return None
