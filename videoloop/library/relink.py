"""``videoloop library relink``: find moved source clips by fingerprint and update the entries.

For every loop entry whose source clip (or clean plate) is not where the
entry says, or has changed there, the search folders are walked once (links
are not followed), files of the recorded size are fingerprinted
(:func:`videoloop.report.source_fingerprint`: size and a hash of the first
and last MiB; an image folder by its listing), and the first match, one of
the same name preferred, becomes the entry's new location. The entries are
then rewritten under the library's lock, each file atomically
(``report.json``, then ``entry.json``), and the index is rebuilt.
"""

from __future__ import annotations

import dataclasses
import json
import os
import stat
from pathlib import Path

from ..errors import InputUnreadable
from ..fsutil import atomic_file
from .entry import ENTRY_FILE, entry_from_dict, load_entry
from .safeio import read_json
from .sources import entry_locations, fingerprint, locate, record_location, recorded_location, report_paths
from .store import Library

__all__ = ["Relinked", "RelinkResult", "relink", "MAX_SEARCH_FILES"]

#: At most this many files are looked at in the search folders (a stated cap, checked as we walk).
MAX_SEARCH_FILES = 2_000_000


@dataclasses.dataclass(frozen=True)
class Relinked:
    """One location found again.

    Attributes
    ----------
    entry_id : str
    role : {'source', 'background'}
    old : str or None
        What the entry recorded.
    new : str
        What it records now (``library_path`` or absolute ``path``).
    path : Path
        The file found.
    """

    entry_id: str
    role: str
    old: str | None
    new: str
    path: Path

    def as_dict(self) -> dict:
        return {
            "id": self.entry_id,
            "role": self.role,
            "old": self.old,
            "new": self.new,
            "path": str(self.path),
        }


@dataclasses.dataclass(frozen=True)
class RelinkResult:
    """What :func:`relink` did.

    Attributes
    ----------
    relinked : tuple of Relinked
    missing : tuple of (entry_id, role, recorded)
        Still not found.
    ok : int
        Locations that were already right.
    files_checked : int
        Files and folders looked at in the search folders.
    dry_run : bool
    problems : tuple of (entry_id, reason)
        Entries found but not rewritten (changed meanwhile, or a damaged report.json).
    """

    relinked: tuple
    missing: tuple
    ok: int
    files_checked: int
    dry_run: bool = False
    problems: tuple = ()

    def as_dict(self) -> dict:
        return {
            "relinked": [r.as_dict() for r in self.relinked],
            "missing": [{"id": i, "role": r, "recorded": rec} for i, r, rec in self.missing],
            "ok": self.ok,
            "files_checked": self.files_checked,
            "dry_run": self.dry_run,
            "problems": [{"id": i, "reason": r} for i, r in self.problems],
        }


class _Finder:
    """The search folders, walked once: regular files by size, folders by listing fingerprint."""

    def __init__(self, folders):
        self.by_size: dict[int, list[Path]] = {}
        self.folders: list[Path] = []
        self.checked = 0
        self._prints: dict[Path, dict] = {}
        for top in folders:
            top = Path(top)
            if not top.is_dir():
                raise InputUnreadable(top, "is not a folder to search")
            self.folders.append(top)
            for root, dirs, names in os.walk(top):  # does not follow links to folders
                dirs.sort()
                for name in [*dirs, *sorted(names)]:
                    path = Path(root) / name
                    self.checked += 1
                    if self.checked > MAX_SEARCH_FILES:
                        raise InputUnreadable(
                            top, f"holds over {MAX_SEARCH_FILES} files; search a smaller folder"
                        )
                    try:
                        st = os.lstat(path)
                    except OSError:
                        continue
                    if stat.S_ISREG(st.st_mode):
                        self.by_size.setdefault(st.st_size, []).append(path)
                    elif stat.S_ISDIR(st.st_mode):
                        self.folders.append(path)

    def _print(self, path: Path) -> dict:
        if path not in self._prints:
            try:
                self._prints[path] = fingerprint(path)
            except OSError:
                self._prints[path] = {}
        return self._prints[path]

    def find(self, section: dict) -> Path | None:
        want = (section.get("size_bytes"), section.get("sha256_head_tail"))
        if want[1] is None:
            return None  # nothing to recognise it by
        recorded = recorded_location(section) or ""
        pattern = "%" in recorded or "*" in recorded
        name = Path(recorded).parent.name if pattern else (section.get("name") or Path(recorded).name)
        files = [] if pattern else sorted(self.by_size.get(want[0], []), key=lambda p: p.name != name)
        folders = sorted(self.folders, key=lambda p: p.name != name)  # the same name first
        for path in [*files, *folders]:  # a folder (an image sequence) only when no file matches
            got = self._print(path)
            if (got.get("size_bytes"), got.get("sha256_head_tail")) == want:
                return path / Path(recorded).name if pattern else path
        return None


def _apply(library: Library, entry_id: str, changes: dict) -> None:
    """Rewrite one entry's report.json and entry.json (called under the lock)."""
    entry = load_entry(library.entries_dir / entry_id)
    data = json.loads(json.dumps(entry.data))
    for role, path in changes.items():
        section = data[role]
        section.pop("library_path", None)
        section.pop("path", None)
        section.update(record_location(path, library.root))
    entry_from_dict(data, entry.folder)  # still valid
    report_rel = entry.files.get("report")
    if report_rel:
        report_file = entry.folder / report_rel
        try:
            report = read_json(report_file, what="report.json")
            if not isinstance(report, dict):
                raise ValueError(f"report.json holds {type(report).__name__}, not an object")
            if "source" in changes and isinstance(report.get("source"), dict):
                report["source"]["path"], report["source"]["relative_path"] = report_paths(data["source"])
            if "background" in changes and isinstance(report.get("params"), dict):
                report["params"]["background_path"] = report_paths(data["background"])[0]
            text = json.dumps(report, indent=1, allow_nan=False) + "\n"
        except ValueError as err:
            raise InputUnreadable(report_file, f"damaged, not relinked: {err}") from None
        with atomic_file(report_file, force=True) as tmp:
            tmp.write_text(text, encoding="utf-8")
    with atomic_file(entry.folder / ENTRY_FILE, force=True) as tmp:
        tmp.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")


def relink(library: Library, search, *, dry_run: bool = False) -> RelinkResult:
    """Find the library's moved sources in the ``search`` folders and record where they are.

    Parameters
    ----------
    library : Library
    search : sequence of str or Path
        Folders to look in (walked recursively, links not followed).
    dry_run : bool
        Only say what would change.

    Returns
    -------
    RelinkResult

    Raises
    ------
    InputUnreadable
        A search folder is not a folder (or holds too many files).
    OutputRefused
        An entry cannot be rewritten.
    """
    scan = library.scan()
    need, ok = [], 0
    for entry in scan.entries:
        for role, section in entry_locations(entry).items():
            if locate(section, library.root, role=role, verify=True).ok:
                ok += 1
            else:
                need.append((entry.id, role, section))
    finder = _Finder(search) if need else None
    found: dict[str, dict] = {}
    relinked, missing = [], []
    for entry_id, role, section in need:
        path = finder.find(section)
        if path is None:
            missing.append((entry_id, role, recorded_location(section)))
            continue
        new = record_location(path, library.root)
        found.setdefault(entry_id, {})[role] = path
        relinked.append(Relinked(entry_id, role, recorded_location(section), next(iter(new.values())), path))
    problems = []
    if found and not dry_run:
        with library.lock():
            for entry_id, changes in found.items():
                try:
                    _apply(library, entry_id, changes)
                except (InputUnreadable, ValueError) as err:  # changed since the scan, or its report damaged
                    problems.append((entry_id, str(err)))
                    relinked = [r for r in relinked if r.entry_id != entry_id]
            library._write_index(library.scan())
    return RelinkResult(
        relinked=tuple(relinked),
        missing=tuple(missing),
        ok=ok,
        files_checked=finder.checked if finder else 0,
        dry_run=dry_run,
        problems=tuple(problems),
    )
