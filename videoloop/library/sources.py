"""Where an entry's source clip (and clean plate) is: recorded portably, found again, relinked.

An entry records its loop's source clip as ``source.library_path`` (POSIX,
from the library's root folder) when the clip lies inside the library or
beside it (within the folder that holds the library: the repository's
``samples/`` beside its ``library/``), and as an absolute ``source.path``
only for a clip elsewhere. The clip's fingerprint (``size_bytes``,
``sha256_head_tail``: :func:`videoloop.report.source_fingerprint`) is always
kept, and is how :func:`relink` recognises a moved clip. A difference
matte's clean plate is recorded the same way in the entry's
``background``.

A relative location is joined to the library's root as given (never
normalised), so a library reached through a link or another mount point
finds the same files as the kernel does.

The entry's own ``report.json`` says the same (its ``source.path`` and
``source.relative_path`` from beside the entry folder, its
``params.background_path``), so ``videoloop export LIBRARY/entries/ID``
finds a clip that moved together with the library.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from ..report import source_fingerprint

__all__ = [
    "SourceStatus",
    "LOCATED",
    "record_location",
    "recorded_location",
    "locate",
    "entry_locations",
    "report_paths",
    "fingerprint",
]

#: Entry sections that name a file outside the entry (role -> key of entry.json).
LOCATED = {"source": "source", "background": "background"}
_MAX_UP = 1  # ``..`` steps a library_path may take (beside the library, not further)


def fingerprint(path) -> dict:
    """``size_bytes`` and ``sha256_head_tail`` of a file (or an image folder's listing)."""

    return source_fingerprint(path)


def _is_pattern(path: str) -> bool:
    return "%" in path or "*" in path


def record_location(path, root) -> dict:
    """The location keys to record for ``path`` in a library at ``root``.

    Returns ``{"library_path": rel}`` when ``path`` lies inside the library
    or beside it (``rel`` POSIX, with at most one ``..``), else
    ``{"path": absolute}``. An image pattern (``%04d.png``) is placed by its
    folder and keeps its last part.

    Examples
    --------
    >>> record_location("/data/repo/samples/walk.mp4", "/data/repo/library")
    {'library_path': '../samples/walk.mp4'}
    >>> record_location("/elsewhere/walk.mp4", "/data/repo/library")
    {'path': '/elsewhere/walk.mp4'}
    """
    path = str(path)
    tail = None
    if _is_pattern(path):
        tail = Path(path).name
        path = str(Path(path).parent)
    real = Path(os.path.realpath(path))
    base = Path(os.path.realpath(root))
    rel = os.path.relpath(real, base)
    parts = Path(rel).parts
    ups = sum(1 for p in parts if p == os.pardir)
    inside_ok = ups <= _MAX_UP and all(p == os.pardir for p in parts[:ups]) and rel != os.pardir
    if real.anchor != base.anchor or not inside_ok or (ups == _MAX_UP and len(parts) == 1):
        out = str(real if tail is None else real / tail)
        return {"path": out}
    rel_posix = Path(rel).as_posix()
    return {"library_path": rel_posix if tail is None else f"{rel_posix}/{tail}"}


def recorded_location(section: dict) -> str | None:
    """What an entry records for a source: its ``library_path`` or ``path``, as text."""
    if not isinstance(section, dict):
        return None
    for key in ("library_path", "path"):
        if isinstance(section.get(key), str) and section[key]:
            return section[key]
    return None


def _candidate(section: dict, root: Path) -> Path | None:
    rel = section.get("library_path")
    if isinstance(rel, str) and rel:
        if Path(rel).is_absolute():
            return None
        return Path(root) / rel
    path = section.get("path")
    if isinstance(path, str) and path and Path(path).is_absolute():
        return Path(path)
    return None


@dataclasses.dataclass(frozen=True)
class SourceStatus:
    """Where one of an entry's outside files is now.

    Attributes
    ----------
    role : {'source', 'background'}
    recorded : str or None
        What the entry records (``library_path`` or ``path``).
    path : Path or None
        Where it is (the recorded place), when there.
    state : {'found', 'missing', 'changed'}
        ``changed``: a file is there but its size (or, checked, its
        fingerprint) is not the recorded one.
    """

    role: str
    recorded: str | None
    path: Path | None
    state: str

    @property
    def ok(self) -> bool:
        return self.state == "found"

    def as_dict(self) -> dict:
        return {
            "role": self.role,
            "recorded": self.recorded,
            "path": None if self.path is None else str(self.path),
            "state": self.state,
        }


def _probe(path: Path) -> Path:
    return path.parent if _is_pattern(str(path)) else path


def _matches(section: dict, path: Path, *, verify: bool) -> bool:
    want_size = section.get("size_bytes")
    want_hash = section.get("sha256_head_tail")
    probe = _probe(path)
    if want_hash is None:
        return True
    if not verify:
        if probe.is_file():
            try:
                return want_size is None or probe.stat().st_size == want_size
            except OSError:
                return False
        verify = True  # a folder's fingerprint is its listing: cheap
    got = fingerprint(probe)
    return got["sha256_head_tail"] == want_hash and (want_size is None or got["size_bytes"] == want_size)


def locate(section: dict, root, *, role: str = "source", verify: bool = False) -> SourceStatus:
    """Where a recorded source is now.

    Parameters
    ----------
    section : dict
        ``entry.json``'s ``source`` (or ``background``).
    root : str or Path
        The library's root folder.
    verify : bool
        Check the fingerprint (reads up to 2 MiB); otherwise only the size.
    """
    recorded = recorded_location(section)
    path = _candidate(section, Path(root))
    if path is None or not (_probe(path).exists()):
        return SourceStatus(role, recorded, None, "missing")
    if not _matches(section, path, verify=verify):
        return SourceStatus(role, recorded, path, "changed")
    return SourceStatus(role, recorded, path, "found")


def entry_locations(entry) -> dict:
    """role -> the entry's section for each outside file it records (a loop's clip, its plate)."""
    out = {}
    for role, key in LOCATED.items():
        section = entry.data.get(key)
        if isinstance(section, dict) and recorded_location(section) and entry.kind == "loop":
            out[role] = section
    return out


def report_paths(entry_section: dict) -> tuple[str, str | None]:
    """(``path``, ``relative_path``) for the entry's own ``report.json``: from beside the entry folder.

    The entry folder is ``entries/<id>``, so a ``library_path`` ``rel`` is
    ``../rel`` from beside it; an absolute path stays absolute.
    """
    rel = entry_section.get("library_path")
    if isinstance(rel, str) and rel:
        beside = f"../{rel}"
        return beside, beside
    return entry_section.get("path"), None
