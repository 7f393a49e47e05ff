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
import json
import re
import unicodedata
from pathlib import Path, PurePosixPath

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


def _safe_rel(rel) -> bool:
    if not isinstance(rel, str) or not rel or "\\" in rel or "\x00" in rel:
        return False
    p = PurePosixPath(rel)
    return not p.is_absolute() and ".." not in p.parts and not rel.startswith(".")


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
    inside = folder.resolve()
    for role, rel in data["files"].items():
        if not _safe_rel(rel):
            raise ValueError(f"entry.json file {role!r} has an unsafe path {rel!r}")
        if not (folder / rel).exists():
            raise ValueError(f"entry.json lists {role!r} = {rel!r}, which is missing")
        if not (folder / rel).resolve().is_relative_to(inside):
            raise ValueError(f"entry.json file {role!r} = {rel!r} leads outside the entry (a link)")
    return Entry(folder=folder, data=data)


def load_entry(folder) -> Entry:
    """Read and validate ``folder/entry.json``.

    Raises
    ------
    ValueError
        When the file is missing, not JSON, or fails :func:`entry_from_dict`.
    """
    folder = Path(folder)
    path = folder / ENTRY_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError("no entry.json") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"entry.json cannot be read ({err})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"entry.json is not valid JSON (line {err.lineno}: {err.msg})") from None
    return entry_from_dict(data, folder)
