"""Reading and copying a library's files without following links or blocking on special files.

A library is often a shared folder that other people (or programs) write
into. Whatever is found where an entry, a preset or an asset is expected is
read only when it is a regular file that is not a link; a FIFO, a device or
a socket is refused at once (opened non-blocking, checked with ``fstat``),
a link is never followed out of the folder being read, and JSON is parsed
with its size and nesting bounded, so a crafted file gives a one-line reason
(a :class:`ValueError`) instead of a hang or a traceback.
"""

from __future__ import annotations

import os
import shutil
import stat
from collections.abc import Callable
from pathlib import Path

# the readers live in the base layer (every input option reads through them); named here as before
from ..inputs import (
    MAX_JSON_BYTES,
    MAX_JSON_DEPTH,
    json_depth,
    open_regular,
    read_bytes,
    read_json,
    special_kind,
)

__all__ = [
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "read_json",
    "read_bytes",
    "special_kind",
    "open_regular",
    "copy_file",
    "copy_tree",
    "json_depth",
]


def copy_file(src, dst) -> None:
    """Copy a regular file that is not a link (never blocks on a FIFO: ValueError instead).

    Raises
    ------
    ValueError
        ``src`` is a link or a special file.
    OSError
        Reading or writing failed (``dst``'s disk full, ...).
    """
    fd = open_regular(src, what=str(src))
    with os.fdopen(fd, "rb") as fin, open(dst, "wb") as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)


def copy_tree(
    src, dst, *, skip: Callable[[str], bool] | None = None, warn: Callable[[str], None] | None = None
) -> list[str]:
    """Copy a folder's regular files and sub-folders; links and special files are left out.

    Nothing is followed: a link (to a file or a folder, inside or outside)
    and a FIFO, device or socket are skipped and named through ``warn``.

    Parameters
    ----------
    src, dst : str or Path
        ``dst`` is created (it may exist, empty).
    skip : callable(relative POSIX path) -> bool, optional
        Leave these out silently.
    warn : callable(str), optional
        Told, in one line, about each link or special file left out.

    Returns
    -------
    list of str
        The relative paths left out for being links or special files.

    Raises
    ------
    OSError
        Reading or writing failed (a full disk, ...).
    """
    src, dst = Path(src), Path(dst)
    left_out: list[str] = []
    dst.mkdir(parents=True, exist_ok=True)
    stack = [(src, dst, "")]
    while stack:
        folder, out, prefix = stack.pop()
        with os.scandir(folder) as it:
            children = sorted(it, key=lambda d: d.name)
        for child in children:
            rel = f"{prefix}{child.name}"
            if skip is not None and skip(rel):
                continue
            st = child.stat(follow_symlinks=False)
            if stat.S_ISDIR(st.st_mode):
                (out / child.name).mkdir(exist_ok=True)
                stack.append((Path(child.path), out / child.name, rel + "/"))
            elif stat.S_ISREG(st.st_mode):
                try:
                    copy_file(child.path, out / child.name)
                except ValueError:  # swapped for a link or a FIFO since the listing
                    st = child.stat(follow_symlinks=False)
                    left_out.append(rel)
                    if warn is not None:
                        warn(f"{src / rel}: {special_kind(st.st_mode)}; not copied (links are not followed)")
            else:
                left_out.append(rel)
                if warn is not None:
                    warn(f"{src / rel}: {special_kind(st.st_mode)}; not copied (links are not followed)")
    return left_out
