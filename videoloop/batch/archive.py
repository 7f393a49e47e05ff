"""Walking a footage archive: one :class:`Clip` per video, image-sequence folder or BVH file.

The walk is a generator (one folder's listing in memory at a time), in a
stable order (names sorted in each folder), so that an archive of millions of
clips is never listed at once.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterator
from pathlib import Path

from ..source import IMAGE_SUFFIXES

__all__ = ["Clip", "VIDEO_SUFFIXES", "walk_archive", "count_clips", "glob_regex"]

#: File suffixes taken as videos (anything else but images and BVH is ignored).
VIDEO_SUFFIXES = (
    ".mp4",
    ".m4v",
    ".mov",
    ".avi",
    ".mkv",
    ".webm",
    ".ogg",
    ".ogv",
    ".gif",
    ".mpg",
    ".mpeg",
    ".wmv",
    ".flv",
    ".mts",
    ".m2ts",
    ".mxf",
    ".dv",
    ".3gp",
)
_BVH = ".bvh"
#: A folder holding at least this many images (directly) is one image-sequence clip.
MIN_SEQUENCE_IMAGES = 2
#: Folders holding one of these files are outputs of videoloop (a find folder,
#: a library entry), never footage: they and everything below are skipped.
_OUTPUT_MARKERS = ("report.json", "entry.json")


@dataclasses.dataclass(frozen=True)
class Clip:
    """One clip of the archive.

    Attributes
    ----------
    path : str
        Absolute path of the file or image-sequence folder.
    rel : str
        Its path relative to the archive root, with ``/`` separators.
    kind : {'video', 'images', 'bvh'}
    """

    path: str
    rel: str
    kind: str


def glob_regex(pattern: str) -> re.Pattern:
    """A ``--glob`` pattern as a regular expression over ``/``-separated relative paths.

    ``*`` and ``?`` stay inside one path segment, ``**/`` matches any number of
    folders (none too), ``[abc]`` a character class. A pattern without ``/``
    matches the name alone, in any folder.

    Examples
    --------
    >>> bool(glob_regex("**/*-nm-*.avi").fullmatch("001/nm/001-nm-01-090.avi"))
    True
    >>> bool(glob_regex("**/*-nm-*.avi").fullmatch("001-nm-01-090.avi"))
    True
    >>> bool(glob_regex("*.avi").fullmatch("deep/down/a.avi")), bool(glob_regex("a/*.avi").fullmatch("a/b/c.avi"))
    (True, False)
    """
    if not isinstance(pattern, str) or not pattern.strip():
        raise ValueError(f"glob: expected a non-empty pattern, got {pattern!r}")
    pat = pattern.strip().lstrip("/")
    if "/" not in pat:
        pat = "**/" + pat
    out, i = [], 0
    while i < len(pat):
        if pat.startswith("**/", i):
            out.append("(?:[^/]*/)*")
            i += 3
        elif pat.startswith("**", i):
            out.append(".*")
            i += 2
        elif pat[i] == "*":
            out.append("[^/]*")
            i += 1
        elif pat[i] == "?":
            out.append("[^/]")
            i += 1
        elif pat[i] == "[":
            j = pat.find("]", i + 2)
            if j < 0:
                raise ValueError(f"glob: unclosed '[' in {pattern!r}")
            body = pat[i + 1 : j]
            if body.startswith("!"):
                body = "^" + body[1:]
            out.append(f"[{body.replace(chr(92), chr(92) * 2)}]")
            i = j + 1
        else:
            out.append(re.escape(pat[i]))
            i += 1
    return re.compile("".join(out))


def _is_image(name: str) -> bool:

    return os.path.splitext(name)[1].lower() in IMAGE_SUFFIXES


def walk_archive(root, *, glob: str | None = None, exclude=()) -> Iterator[Clip]:
    """The clips under ``root``, lazily, in sorted order.

    Parameters
    ----------
    root : str or Path
        The archive folder.
    glob : str, optional
        Keep only clips whose relative path matches (:func:`glob_regex`).
    exclude : iterable of path
        Folders never entered (the library, when it lies inside the archive).

    Yields
    ------
    Clip
        Videos (:data:`VIDEO_SUFFIXES`), BVH files, and folders holding at
        least two images (one image-sequence clip each). Hidden names, symbolic
        links to folders, and videoloop's own outputs (folders with a
        ``report.json`` or ``entry.json``, and a library's ``entries/``) are
        skipped.
    """
    root = Path(root).resolve()
    match = glob_regex(glob).fullmatch if glob else None
    skip = {str(Path(p).resolve()) for p in exclude}
    stack = [root]
    while stack:
        folder = stack.pop()
        try:
            with os.scandir(folder) as it:
                items = sorted(it, key=lambda e: e.name)
        except OSError:
            continue  # unreadable folder: nothing to take from it
        names = {e.name for e in items}
        if folder != root and any(m in names for m in _OUTPUT_MARKERS):
            continue
        if "entries" in names and "index.json" in names:
            continue  # a library
        subdirs, images = [], 0
        clips = []
        for e in items:
            if e.name.startswith("."):
                continue
            try:
                if e.is_dir(follow_symlinks=False):
                    if e.path not in skip:
                        subdirs.append(Path(e.path))
                    continue
                if not e.is_file():
                    continue
            except OSError:
                continue
            suffix = os.path.splitext(e.name)[1].lower()
            if _is_image(e.name):
                images += 1
            elif suffix in VIDEO_SUFFIXES:
                clips.append((e.path, "video"))
            elif suffix == _BVH:
                clips.append((e.path, "bvh"))
        if images >= MIN_SEQUENCE_IMAGES and folder != root:
            clips.insert(0, (str(folder), "images"))
        for path, kind in clips:
            rel = Path(path).relative_to(root).as_posix()
            if match is None or match(rel):
                yield Clip(path=path, rel=rel, kind=kind)
        stack.extend(reversed(subdirs))


def count_clips(root, *, glob: str | None = None, exclude=()) -> int:
    """How many clips :func:`walk_archive` yields (a walk that keeps nothing)."""
    return sum(1 for _ in walk_archive(root, glob=glob, exclude=exclude))
