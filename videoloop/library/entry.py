"""A library entry: its ``entry.json`` schema, safe ids, and validation.

An entry is a folder ``entries/<id>/`` holding ``entry.json`` and the
entry's assets. ``entry.json`` (schema version :data:`ENTRY_VERSION`) holds:

==========  ================================================================
key         meaning
==========  ================================================================
schema      always ``"videoloop.library.entry"``
version     the schema version (an int; newer versions are refused)
id          the folder's name: ``[a-z0-9]`` words joined by ``-``
kind        ``"loop"`` (a video loop) or ``"mocap"`` (a BVH clip)
title       free text
subject     subject class: ``male``, ``female``, ``child``, ``animal``, ... (a slug)
motion      ``walk``, ``run``, ``hop``, ``jump``, ``carry``, ... (a slug)
style       mocap style preset name (``neutral``, ...) or null
actor       performer, free text or null
tags        list of slugs
notes       free text
created     UTC time, ISO 8601
tool        the videoloop version that made the entry
source      facts about the clip: name, kind, fps, total_frames, size, ...
loop        the loop's facts (start, stop, length, seconds, seam_ratio,
            summary, ...) or null (mocap)
report      the loop report's digest (period, usable runs, crop, matte);
            the whole report is the file ``files["report"]``
files       role -> path inside the entry folder (folders end in ``/``):
            ``report``, ``gif``, ``plate``, ``movie``, ``frames``,
            ``similarity``, ``bvh``, ``preview``, ...
==========  ================================================================
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import stat
import unicodedata
from pathlib import Path

from .safeio import read_json, special_kind

__all__ = [
    "ENTRY_SCHEMA",
    "ENTRY_VERSION",
    "ENTRY_FILE",
    "KINDS",
    "SUBJECTS",
    "MOTIONS",
    "MAX_ID_LENGTH",
    "Entry",
    "EntryProblem",
    "slugify",
    "check_id",
    "check_slug",
    "check_file_name",
    "entry_from_dict",
    "load_entry",
]

ENTRY_SCHEMA = "videoloop.library.entry"
ENTRY_VERSION = 1
ENTRY_FILE = "entry.json"
KINDS = ("loop", "mocap")
#: Subject classes of the thesis' library (any other slug is accepted too).
SUBJECTS = ("male", "female", "child", "animal", "other")
#: Motions of the thesis' library (any other slug is accepted too).
MOTIONS = ("walk", "run", "hop", "jump", "carry")
MAX_ID_LENGTH = 48

_ID_RE = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*")
_SLUG_RE = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*")
#: One component of an asset's path: a plain file name (no ':', so never a URL scheme).
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._+-]{0,127}")
_ROLE_RE = re.compile(r"[a-z][a-z0-9_]{0,31}")


def slugify(text: str, *, max_length: int = MAX_ID_LENGTH) -> str:
    """A safe folder name from free text: lower-case ASCII words joined by ``-``.

    Accents are dropped, everything but letters and digits becomes a
    separator, so no result can contain ``/``, ``..`` or start with ``.``.
    Returns ``""`` when nothing is left.

    Examples
    --------
    >>> slugify("Female Walk (take 2)")
    'female-walk-take-2'
    >>> slugify("../../etc/passwd")
    'etc-passwd'
    >>> slugify("Çà et là")
    'ca-et-la'
    """
    if not isinstance(text, str):
        raise TypeError(f"text: expected str, got {type(text).__name__}")
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    words = re.findall(r"[a-z0-9]+", ascii_text.lower())
    slug = "-".join(words)[:max_length].strip("-")
    return slug


def check_id(entry_id: str) -> str:
    """Return ``entry_id`` if it is a valid entry id, else raise ValueError.

    Examples
    --------
    >>> check_id("female-walk-2")
    'female-walk-2'
    """
    if not isinstance(entry_id, str) or len(entry_id) > MAX_ID_LENGTH or not _ID_RE.fullmatch(entry_id):
        raise ValueError(
            f"entry_id: must be lower-case letters and digits joined by '-' "
            f"(at most {MAX_ID_LENGTH} characters), got {entry_id!r}"
        )
    return entry_id


def check_slug(value: str, *, name: str) -> str:
    """Normalise a subject / motion / tag / style to a slug; ValueError naming ``name`` if empty."""
    slug = slugify(str(value), max_length=40)
    if not slug:
        raise ValueError(f"{name}: must contain letters or digits, got {value!r}")
    return slug


@dataclasses.dataclass(frozen=True)
class EntryProblem:
    """An entry folder that could not be read (reported, skipped).

    Attributes
    ----------
    folder : Path
    reason : str
    """

    folder: Path
    reason: str

    def as_dict(self) -> dict:
        return {"folder": str(self.folder), "id": self.folder.name, "reason": self.reason}


@dataclasses.dataclass(frozen=True)
class Entry:
    """A loaded, validated entry.

    Attributes
    ----------
    folder : Path
        The entry's folder ``entries/<id>``.
    data : dict
        The parsed ``entry.json``.
    """

    folder: Path
    data: dict

    @property
    def id(self) -> str:
        return self.data["id"]

    @property
    def kind(self) -> str:
        return self.data["kind"]

    @property
    def title(self) -> str:
        return self.data["title"]

    @property
    def subject(self) -> str:
        return self.data["subject"]

    @property
    def motion(self) -> str:
        return self.data["motion"]

    @property
    def tags(self) -> list[str]:
        return list(self.data["tags"])

    @property
    def files(self) -> dict[str, str]:
        return dict(self.data["files"])

    def file(self, role: str) -> Path | None:
        """The path of the asset ``role`` (``gif``, ``plate``, ...), or None."""
        rel = self.data["files"].get(role)
        return None if rel is None else self.folder / rel

    def summary(self) -> dict:
        """The fields ``list`` shows and the index keeps."""
        d = self.data
        loop = d.get("loop") or (d.get("mocap") or {}).get("cycle") or {}
        src = d.get("source") or {}
        return {
            "id": d["id"],
            "kind": d["kind"],
            "title": d["title"],
            "subject": d["subject"],
            "motion": d["motion"],
            "style": d.get("style"),
            "actor": d.get("actor"),
            "tags": list(d["tags"]),
            "created": d["created"],
            "fps": src.get("fps"),
            "total_frames": src.get("total_frames"),
            "loop_frames": loop.get("length"),
            "seconds": loop.get("seconds", src.get("duration_s")),
            "seam_ratio": loop.get("seam_ratio"),
            "files": dict(d["files"]),
        }


_FIELDS = {
    "schema": str,
    "version": int,
    "id": str,
    "kind": str,
    "title": str,
    "subject": str,
    "motion": str,
    "tags": list,
    "notes": str,
    "created": str,
    "source": dict,
    "files": dict,
}


def check_file_name(rel) -> str:
    """Return ``rel`` if it is a safe asset path inside an entry, else raise ValueError.

    Each ``/``-separated part is a plain file name: letters, digits and
    ``._+-``, not starting with ``.`` or ``-``; a folder ends in ``/``. So a
    name can be neither absolute, nor ``..``, nor a URL (``javascript:...``).

    Examples
    --------
    >>> check_file_name("rotoscope/import_loop.py")
    'rotoscope/import_loop.py'
    >>> check_file_name("javascript:alert(1)")
    Traceback (most recent call last):
    ...
    ValueError: 'javascript:alert(1)' is not a plain file name inside the entry
    """
    if not isinstance(rel, str) or len(rel) > 512:
        raise ValueError(f"{rel!r} is not a plain file name inside the entry")
    parts = rel[:-1].split("/") if rel.endswith("/") else rel.split("/")
    if not all(_NAME_RE.fullmatch(p) for p in parts):
        raise ValueError(f"{rel!r} is not a plain file name inside the entry")
    return rel


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_value(where: str, value, kind: str) -> None:
    """``kind``: 'num', 'int', 'text', 'bool', 'slug', 'slugs', 'texts'; None is always allowed."""
    if value is None:
        return
    if kind == "num":
        ok = _is_number(value)
    elif kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**53
    elif kind == "text":
        ok = isinstance(value, str)
    elif kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "slug":
        ok = isinstance(value, str) and len(value) <= 40 and bool(_SLUG_RE.fullmatch(value))
    elif kind == "texts":
        ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
    else:  # pragma: no cover - a typo in the table below
        raise AssertionError(kind)
    if not ok:
        want = {
            "num": "a finite number",
            "int": "an integer",
            "text": "text",
            "bool": "true or false",
            "slug": "a slug (lower-case letters and digits joined by '-')",
            "texts": "a list of text",
        }[kind]
        shown = repr(value)
        shown = shown if len(shown) <= 40 else shown[:37] + "..."
        raise ValueError(f"entry.json {where!r} should be {want}, got {shown}")


#: The fields the catalogue shows or uses, and their types (None is allowed for each).
_TYPED = {
    "": {"style": "slug", "actor": "text", "tool": "text", "subject": "slug", "motion": "slug"},
    "source": {
        "name": "text",
        "kind": "text",
        "path": "text",
        "library_path": "text",
        "fps": "num",
        "fps_assumed": "bool",
        "total_frames": "int",
        "decoded_frames": "int",
        "width": "int",
        "height": "int",
        "duration_s": "num",
        "frame_time_s": "num",
        "joints": "int",
        "channels": "int",
        "joint_names": "texts",
        "size_bytes": "int",
        "sha256_head_tail": "text",
        "sha256": "text",
    },
    "loop": {
        "start": "int",
        "stop": "int",
        "length": "int",
        "seconds": "num",
        "seam_ratio": "num",
        "cost": "num",
        "good": "bool",
        "cycles": "int",
        "kind": "text",
        "best_frames": "text",
        "range": "int",
        "summary": "text",
    },
    "background": {
        "name": "text",
        "path": "text",
        "library_path": "text",
        "size_bytes": "int",
        "sha256_head_tail": "text",
    },
    "mocap": {"style_preset": "text"},
    "mocap.cycle": {
        "start": "int",
        "stop": "int",
        "length": "int",
        "seconds": "num",
        "seam_ratio": "num",
        "good": "bool",
        "best_frames": "text",
        "range": "int",
        "method": "text",
    },
    "mocap.preview": {"n_frames": "int", "fps": "num", "width": "int", "height": "int"},
}
#: Fields that must be there (not null) when their object is.
_REQUIRED = {"loop": ("start", "stop", "length"), "mocap.cycle": ("start", "stop", "length")}


def _check_types(data: dict) -> None:
    for section, fields in _TYPED.items():
        obj = data
        for key in section.split(".") if section else ():
            obj = obj.get(key) if isinstance(obj, dict) else None
            if obj is None:
                break
            if not isinstance(obj, dict):
                raise ValueError(f"entry.json {section!r} should be an object, got {type(obj).__name__}")
        if not isinstance(obj, dict):
            continue
        for key, kind in fields.items():
            _check_value(f"{section}.{key}" if section else key, obj.get(key), kind)
        for key in _REQUIRED.get(section, ()):
            if obj.get(key) is None:
                raise ValueError(f"entry.json {section!r} has no {key!r}")
    for t in data["tags"]:
        _check_value("tags", t, "slug")


def _check_file(folder: Path, role: str, rel: str) -> None:
    """The listed file is there, of the listed type, and no part of its path is a link."""
    if not _ROLE_RE.fullmatch(role):
        raise ValueError(f"entry.json file role {role[:40]!r} is not a plain name")
    try:
        check_file_name(rel)
    except ValueError:
        raise ValueError(f"entry.json file {role!r} has an unsafe path {rel[:80]!r}") from None
    path = folder
    parts = rel.rstrip("/").split("/")
    for k, part in enumerate(parts):
        path = path / part
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            raise ValueError(f"entry.json lists {role!r} = {rel!r}, which is missing") from None
        except OSError as err:
            raise ValueError(f"entry.json lists {role!r} = {rel!r}, which cannot be read ({err})") from None
        if stat.S_ISLNK(st.st_mode):
            raise ValueError(f"entry.json file {role!r} = {rel!r} is a link, which leads outside the entry")
        last = k == len(parts) - 1
        want_dir = not last or rel.endswith("/")
        if want_dir and not stat.S_ISDIR(st.st_mode):
            raise ValueError(f"entry.json file {role!r} = {rel!r}: {part} is not a folder")
        if not want_dir and not stat.S_ISREG(st.st_mode):
            raise ValueError(
                f"entry.json file {role!r} = {rel!r} is {special_kind(st.st_mode)}, not a regular file"
            )


def entry_from_dict(data, folder: Path, *, expected_id: str | None = None) -> Entry:
    """Validate a parsed ``entry.json`` against its folder.

    ``expected_id`` is the id the folder's name must give (default: the
    folder's name; given when validating a temporary folder before it is
    renamed into place).

    Raises
    ------
    ValueError
        Saying what is wrong (a missing or mistyped field, an id that is not
        the folder's name, an unsafe or missing file, a newer schema).
    """
    if not isinstance(data, dict):
        raise ValueError(f"entry.json holds {type(data).__name__}, not an object")
    for key, typ in _FIELDS.items():
        if key not in data:
            raise ValueError(f"entry.json has no {key!r}")
        if not isinstance(data[key], typ) or (typ is int and isinstance(data[key], bool)):
            raise ValueError(f"entry.json {key!r} should be {typ.__name__}, got {type(data[key]).__name__}")
    if data["schema"] != ENTRY_SCHEMA:
        raise ValueError(f"entry.json schema is {data['schema']!r}, not {ENTRY_SCHEMA!r}")
    if data["version"] > ENTRY_VERSION:
        raise ValueError(
            f"entry.json version {data['version']} is newer than this videoloop "
            f"reads ({ENTRY_VERSION}); upgrade videoloop"
        )
    name = folder.name if expected_id is None else expected_id
    if data["id"] != name:
        raise ValueError(f"entry.json id {data['id']!r} is not its folder's name {name!r}")
    try:
        check_id(data["id"])
    except ValueError as err:
        raise ValueError(f"entry.json id is unsafe: {err}") from None
    if data["kind"] not in KINDS:
        raise ValueError(f"entry.json kind {data['kind']!r} is not one of {KINDS}")
    if not all(isinstance(t, str) for t in data["tags"]):
        raise ValueError("entry.json tags must be strings")
    if data["kind"] == "loop" and not isinstance(data.get("loop"), dict):
        raise ValueError("entry.json of a loop has no 'loop' object")
    _check_types(data)
    for role, rel in data["files"].items():
        if not isinstance(rel, str):
            raise ValueError(f"entry.json file {str(role)[:40]!r} should be text, got {type(rel).__name__}")
        _check_file(folder, role, rel)
    return Entry(folder=folder, data=data)


def load_entry(folder) -> Entry:
    """Read and validate ``folder/entry.json``.

    Raises
    ------
    ValueError
        When the file is missing, a link or a special file, not JSON (or
        nested too deeply), or fails :func:`entry_from_dict`.
    """
    folder = Path(folder)
    if folder.is_symlink():
        raise ValueError("the entry folder is a link; links are not followed")
    try:
        data = read_json(folder / ENTRY_FILE, what=ENTRY_FILE)
    except FileNotFoundError:
        raise ValueError("no entry.json") from None
    return entry_from_dict(data, folder)
