"""A library on disk: entry folders (the truth), a derived index, a lock.

Layout of a library folder::

    entries/<id>/entry.json   one folder per entry, with its assets
    styles/<name>.json        mocap style presets (written by the style tools)
    index.json                derived from entries/ (``videoloop library reindex``)
    .lock                     the file lock writers take (fcntl.flock)

Writers (add, remove, reindex) hold an exclusive :func:`fcntl.flock` on
``.lock`` only for their short final step: choosing a free id, renaming the
finished entry into place, rewriting the index. The slow part of an add
(find, exports) happens before, in a private staging folder
``entries/.staging-*`` that its process keeps locked while it lives, so
``reindex`` can tell a live add from one a killed process left behind, and
removes only the latter. Every folder whose name starts with ``.`` is ignored
by readers.

Nothing is followed out of the library: an entry folder that is a link is
reported as damaged, :meth:`Library.export` copies regular files and folders
only (links and special files are named and left out), and no output of
``export`` or the gallery may be the library, hold it, or lie inside its
entries or styles (:func:`check_outside_library`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import errno
import fcntl
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from .._version import __version__
from ..errors import InputUnreadable, OutputRefused, VideoloopError
from ..fsutil import atomic_dir, atomic_file, new_temporary
from ..locations import DEFAULT_LIBRARY, LIBRARY_ENV, resolve_library
from ..report import relative_source
from ..style.preset import load_preset, preset_holds
from .entry import (
    ENTRY_FILE,
    ENTRY_SCHEMA,
    ENTRY_VERSION,
    MAX_ID_LENGTH,
    Entry,
    EntryProblem,
    check_id,
    entry_from_dict,
    load_entry,
    slugify,
)
from .safeio import copy_tree, read_json
from .sources import entry_locations, locate

__all__ = [
    "DEFAULT_LIBRARY",
    "LIBRARY_ENV",
    "INDEX_FILE",
    "Library",
    "Scan",
    "PresetFile",
    "ReindexResult",
    "NoSuchEntry",
    "resolve_library",
    "publish_permissions",
    "check_outside_library",
]

INDEX_FILE = "index.json"
INDEX_SCHEMA = "videoloop.library.index"
_STAGING_PREFIX = ".staging-"
_OWNER = ".owner"
#: A staging folder without an owner file older than this is abandoned.
_ORPHAN_AGE_S = 300.0


class NoSuchEntry(InputUnreadable):
    """No entry with this id in the library (exit code 4)."""

    def __init__(self, library: Path, entry_id: str):
        self.entry_id = entry_id
        super().__init__(library, f"no entry {entry_id!r}; see `videoloop library list`")


@dataclasses.dataclass(frozen=True)
class Scan:
    """What reading the entry folders found.

    Attributes
    ----------
    entries : tuple of Entry
        Valid entries, sorted by id.
    problems : tuple of EntryProblem
        Entry folders that could not be read (skipped).
    """

    entries: tuple
    problems: tuple

    def filter(self, *, kind=None, subject=None, motion=None, tags=(), style=None) -> tuple:
        """Entries matching every given criterion (all ``tags`` must be present)."""
        out = []
        for e in self.entries:
            if kind and e.kind != kind or subject and e.subject != subject or motion and e.motion != motion:
                continue
            if style and e.data.get("style") != style:
                continue
            if any(t not in e.tags for t in tags):
                continue
            out.append(e)
        return tuple(out)


@dataclasses.dataclass(frozen=True)
class PresetFile:
    """A style preset file ``styles/<name>.json`` as the library lists it (the preset itself,
    :class:`videoloop.style.characteristics.StylePreset` or a proportional one, is in ``data``).

    Attributes
    ----------
    name : str
    path : Path
    data : dict or None
        The parsed preset, None when damaged.
    problem : str or None
    """

    name: str
    path: Path
    data: dict | None
    problem: str | None = None

    def describe(self) -> str:
        if self.data is None:
            return ""
        for key in ("description", "title", "notes"):
            if isinstance(self.data.get(key), str):
                return self.data[key]
        return ""

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "file": f"styles/{self.path.name}",
            "description": self.describe(),
            "problem": self.problem,
        }


@dataclasses.dataclass(frozen=True)
class ReindexResult:
    """What :meth:`Library.reindex` did."""

    scan: Scan
    removed: tuple  # hidden temporary folders cleaned up (names)
    index: Path


def publish_permissions(folder) -> None:
    """Give a finished folder the umask's usual modes (temporary folders are made private)."""
    mask = os.umask(0)
    os.umask(mask)
    folder = Path(folder)
    for p in [folder, *folder.rglob("*")]:
        if not p.is_symlink():
            os.chmod(p, (0o777 if p.is_dir() else 0o666) & ~mask)


def check_outside_library(library, dest, *, allow: tuple = ()) -> None:
    """Refuse an output ``dest`` that is the library, holds it, or lies inside it.

    ``allow`` names top-level folders of the library that outputs may go
    into (the gallery's default ``site``). Paths are compared resolved, so
    ``LIB/..`` or a link to the library is recognised too.

    Raises
    ------
    OutputRefused
    """
    root = Path(os.path.realpath(library.root))
    target = Path(os.path.realpath(dest))
    if target == root:
        raise OutputRefused(dest, "is the library itself; choose another output folder")
    if root.is_relative_to(target):
        raise OutputRefused(dest, f"holds the library {library.root}; choose another output folder")
    if target.is_relative_to(root):
        first = target.relative_to(root).parts[0]
        if first not in allow:
            raise OutputRefused(dest, f"lies inside the library {library.root}; choose a folder outside it")


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


class Library:
    """A library folder (it need not exist until something is added).

    Parameters
    ----------
    root : str or Path

    Examples
    --------
    >>> import tempfile
    >>> lib = Library(tempfile.mkdtemp())
    >>> lib.scan().entries
    ()
    """

    def __init__(self, root):
        self.root = Path(root)

    def __repr__(self) -> str:
        return f"Library({str(self.root)!r})"

    @property
    def entries_dir(self) -> Path:
        return self.root / "entries"

    @property
    def styles_dir(self) -> Path:
        return self.root / "styles"

    @property
    def index_path(self) -> Path:
        return self.root / INDEX_FILE

    # ------------------------------------------------------------ locking

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the library's exclusive write lock (blocks until free)."""
        try:
            self.entries_dir.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise OutputRefused(self.root, f"cannot create the library here ({err.strerror or err})") from err
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    @contextlib.contextmanager
    def staging(self) -> Iterator[Path]:
        """A private folder on the library's disk to build an entry in; removed afterwards.

        Its name is recorded before it is made, so that an interrupt (Ctrl-C
        of a batch client) at any point leaves nothing behind.
        """
        made: list[Path] = []
        try:
            try:
                self.entries_dir.mkdir(parents=True, exist_ok=True)
                folder = new_temporary(self.entries_dir, _STAGING_PREFIX, "", made, folder=True, mode=0o700)
            except OSError as err:
                raise OutputRefused(self.entries_dir, f"cannot write ({err.strerror or err})") from err
            fd = os.open(folder / _OWNER, os.O_RDWR | os.O_CREAT, 0o600)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                yield folder
            finally:
                os.close(fd)
        finally:
            for path in made:
                shutil.rmtree(path, ignore_errors=True)

    # ------------------------------------------------------------ reading

    def scan(self) -> Scan:
        """Read every entry folder; damaged ones become problems, never errors."""
        entries, problems = [], []
        try:
            children = sorted(self.entries_dir.iterdir())
        except FileNotFoundError:
            return Scan((), ())
        except OSError as err:
            raise InputUnreadable(
                self.entries_dir, f"cannot read the library ({err.strerror or err})"
            ) from err
        for child in children:
            if child.name.startswith(".") or not child.is_dir():
                continue
            try:
                entries.append(load_entry(child))
            except ValueError as err:
                problems.append(EntryProblem(child, str(err)))
        return Scan(tuple(entries), tuple(problems))

    def get(self, entry_id: str) -> Entry:
        """The entry ``entry_id``.

        Raises
        ------
        NoSuchEntry
            No such entry (or an id that cannot be one).
        InputUnreadable
            The entry exists but its ``entry.json`` is damaged.
        """
        try:
            check_id(entry_id)
        except ValueError:
            raise NoSuchEntry(self.root, entry_id) from None
        folder = self.entries_dir / entry_id
        if not folder.is_dir():
            raise NoSuchEntry(self.root, entry_id)
        try:
            return load_entry(folder)
        except ValueError as err:
            raise InputUnreadable(folder / ENTRY_FILE, f"damaged entry: {err}") from None

    def styles(self) -> tuple:
        """The style presets in ``styles/*.json`` (damaged ones carry a problem).

        Each file is first read as :mod:`~videoloop.library.safeio` reads an
        entry (a link, a FIFO or another special file is refused without
        blocking; size and nesting are bounded), then validated by the style
        tools (:func:`videoloop.style.load_preset`); a preset is described by
        what it was learned from.
        """

        folder = self.styles_dir
        try:
            paths = sorted(folder.glob("*.json")) if folder.is_dir() and not folder.is_symlink() else []
        except OSError:
            paths = []
        out = []
        for path in paths:
            try:
                data = read_json(path, what=path.name)
                if not isinstance(data, dict):
                    raise ValueError(f"{path.name} holds {type(data).__name__}, not an object")
            except (OSError, ValueError) as err:
                out.append(PresetFile(path.stem, path, None, f"damaged preset ({err})"))
                continue
            try:
                pr = load_preset(path)
            except (VideoloopError, ValueError, OSError) as err:
                out.append(PresetFile(path.stem, path, None, str(getattr(err, "reason", err))))
                continue
            src = pr.source
            method, holds = preset_holds(pr)
            bits = [f"{method}: {holds}"]
            if pr.timing_ratio is not None:
                bits.append(f"timing x{pr.timing_ratio:.3g}")
            learned = " -> ".join(str((src.get(k) or {}).get("name") or "?") for k in ("neutral", "styled"))
            bits.append(f"learned from {learned}")
            if src.get("licence"):
                bits.append(f"licence: {src.get('licence')}")
            out.append(PresetFile(pr.name, path, {"description": ", ".join(bits)}))
        return tuple(out)

    def source_status(self, entry: Entry, *, verify: bool = False) -> tuple:
        """Where the entry's source clip (and clean plate) are now: a tuple of
        :class:`~videoloop.library.sources.SourceStatus` (empty for mocap entries)."""

        return tuple(
            locate(section, self.root, role=role, verify=verify)
            for role, section in entry_locations(entry).items()
        )

    # ------------------------------------------------------------ writing

    def _free_id(self, wanted: str) -> str:
        base = slugify(wanted) or "entry"
        base = base[: MAX_ID_LENGTH - 8].strip("-") or "entry"
        taken = {p.name for p in self.entries_dir.iterdir()} if self.entries_dir.is_dir() else set()
        candidate, k = base, 1
        while candidate in taken:
            k += 1
            candidate = f"{base}-{k}"
        return check_id(candidate)

    def commit(self, staged, meta: dict, *, wanted_id: str) -> Entry:
        """File a finished staged folder as a new entry (under the lock).

        Parameters
        ----------
        staged : Path
            A folder holding the entry's assets (its contents are moved).
        meta : dict
            The ``entry.json`` fields except ``schema``, ``version``, ``id``,
            ``created`` and ``tool`` (filled in here).
        wanted_id : str
            Text to derive the id from (slugified; ``-2``, ``-3`` ... added
            when taken).

        Returns
        -------
        Entry
        """

        staged = Path(staged)
        with self.lock():
            entry_id = self._free_id(wanted_id)
            data = {
                "schema": ENTRY_SCHEMA,
                "version": ENTRY_VERSION,
                "id": entry_id,
                "created": _now(),
                "tool": f"videoloop {__version__}",
                **meta,
            }
            dest = self.entries_dir / entry_id
            with atomic_dir(dest) as tmp:
                for child in staged.iterdir():
                    if child.name != _OWNER:
                        os.replace(child, tmp / child.name)
                (tmp / ENTRY_FILE).write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
                publish_permissions(tmp)
                try:
                    entry_from_dict(data, tmp, expected_id=entry_id)
                except ValueError as err:
                    raise ValueError(f"meta: the new entry would be invalid: {err}") from None
            self._write_index(self.scan())
        return load_entry(dest)

    def remove(self, entry_id: str) -> Path:
        """Delete an entry (damaged ones too). Returns the removed folder's path."""
        try:
            check_id(entry_id)
        except ValueError:
            raise NoSuchEntry(self.root, entry_id) from None
        if not (self.entries_dir / entry_id).is_dir():  # before locking: never create a library here
            raise NoSuchEntry(self.root, entry_id)
        with self.lock():
            folder = self.entries_dir / entry_id
            if not folder.is_dir():
                raise NoSuchEntry(self.root, entry_id)
            trash = Path(tempfile.mkdtemp(prefix=f".{entry_id}.removed-", dir=self.entries_dir))
            os.replace(folder, trash / entry_id)
            shutil.rmtree(trash, ignore_errors=True)
            self._write_index(self.scan())
        return folder

    def export(self, entry_id: str, dest, *, force: bool = False, warn=None) -> Path:
        """Copy an entry's folder (entry.json and every asset) to ``dest`` (created atomically).

        The copy is a loop folder ``videoloop export`` reads: its
        ``report.json`` (and ``entry.json``) name the source clip and clean
        plate where they are now, found through the library (a path from the
        library's root) and checked by size; ``source.relative_path`` is
        set when the clip lies beside ``dest``. Links and special files in
        the entry are left out and named through ``warn``.

        Raises
        ------
        NoSuchEntry, InputUnreadable
        OutputRefused
            ``dest`` exists (without ``force``), is or holds the library or
            lies inside it, or cannot be written.
        """
        entry = self.get(entry_id)
        dest = Path(dest)
        check_outside_library(self, dest)
        statuses = {st.role: st for st in self.source_status(entry)}
        with atomic_dir(dest, force=force) as tmp:
            copy_tree(entry.folder, tmp, warn=warn)
            _repoint_copy(entry, self.root, tmp, dest, statuses, warn)
        return dest

    def reindex(self) -> ReindexResult:
        """Remove abandoned temporary folders and rebuild ``index.json`` from the entries."""
        with self.lock():
            removed = self._clean_temporaries()
            scan = self.scan()
            self._write_index(scan)
        return ReindexResult(scan=scan, removed=tuple(removed), index=self.index_path)

    def remove_abandoned_staging(self) -> list[str]:
        """Remove the staging folders whose process is gone; their names.

        An interrupt during a staging folder's own cleanup leaves it behind;
        a batch client calls this as it stops on Ctrl-C. Live ones (locked by
        their process) are kept.
        """
        removed = []
        if not self.entries_dir.is_dir():
            return removed
        for child in sorted(self.entries_dir.iterdir()):
            if child.name.startswith(_STAGING_PREFIX) and child.is_dir() and not _staging_alive(child):
                shutil.rmtree(child, ignore_errors=True)
                removed.append(child.name)
        return removed

    def _clean_temporaries(self) -> list[str]:
        """Hidden folders in entries/: fsutil temporaries (only ever made under the lock,
        which we hold) and staging folders whose process is gone."""
        removed = []
        if not self.entries_dir.is_dir():
            return removed
        for child in sorted(self.entries_dir.iterdir()):
            if not child.name.startswith(".") or child.name == ".lock":
                continue
            if child.name.startswith(_STAGING_PREFIX) and child.is_dir() and _staging_alive(child):
                continue
            if child.is_dir():
                shutil.rmtree(child, ignore_errors=True)
            else:
                child.unlink(missing_ok=True)
            removed.append(child.name)
        return removed

    def _write_index(self, scan: Scan) -> None:
        index = {
            "schema": INDEX_SCHEMA,
            "version": 1,
            "generated": _now(),
            "entries": [e.summary() for e in scan.entries],
            "problems": [p.as_dict() for p in scan.problems],
            "styles": [s.as_dict() for s in self.styles()],
        }
        with atomic_file(self.index_path, force=True) as tmp:
            tmp.write_text(json.dumps(index, indent=1, allow_nan=False) + "\n")


def _absolute(section: dict, root: Path, status) -> str | None:
    if status is not None and status.path is not None:
        return os.path.realpath(status.path)
    if isinstance(section.get("library_path"), str):
        return os.path.abspath(root / section["library_path"])
    return section.get("path")


def _repoint_copy(entry: Entry, root: Path, tmp: Path, dest: Path, statuses: dict, warn=None) -> None:
    """Name the source (and plate) of an exported copy where they are now, absolutely."""

    sections = entry_locations(entry)
    if not sections:
        return
    places = {role: _absolute(sec, Path(root), statuses.get(role)) for role, sec in sections.items()}
    report_file = tmp / "report.json"
    if "report" in entry.files and report_file.is_file() and not report_file.is_symlink():
        try:
            report = read_json(report_file, what="report.json")
            if not isinstance(report, dict):
                raise ValueError(f"report.json holds {type(report).__name__}, not an object")
            src = report.get("source") if isinstance(report.get("source"), dict) else None
            if src is not None and places.get("source"):
                src["path"] = places["source"]
                src["relative_path"] = relative_source(places["source"], dest)
            params = report.get("params") if isinstance(report.get("params"), dict) else None
            if params is not None and places.get("background"):
                params["background_path"] = places["background"]
            text = json.dumps(report, indent=1, allow_nan=False) + "\n"
        except ValueError as err:  # damaged: copied as it is
            if warn is not None:
                warn(f"{entry.folder / 'report.json'}: {err}; copied as it is (its source not re-pointed)")
        else:
            report_file.write_text(text, encoding="utf-8")
    data = json.loads((tmp / ENTRY_FILE).read_text(encoding="utf-8"))
    for role, place in places.items():
        section = data.get(role)
        if isinstance(section, dict) and place:
            section.pop("library_path", None)
            section["path"] = place
    (tmp / ENTRY_FILE).write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")


def _staging_alive(folder: Path) -> bool:
    owner = folder / _OWNER
    try:
        fd = os.open(owner, os.O_RDWR)
    except FileNotFoundError:
        try:
            return time.time() - folder.stat().st_mtime < _ORPHAN_AGE_S
        except OSError:
            return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        if err.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
            return True
        raise
    finally:
        os.close(fd)
    return False
