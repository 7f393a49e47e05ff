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

import errno
import json
import os
import shutil
import stat
from collections.abc import Callable
from pathlib import Path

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

#: Largest ``entry.json`` / preset / report read, bytes.
MAX_JSON_BYTES = 64 << 20
#: Deepest nesting of arrays and objects accepted in those files.
MAX_JSON_DEPTH = 64


def special_kind(mode: int) -> str:
    """What a non-regular file is, in words (``'a FIFO'``, ``'a device'``, ...)."""
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a link"
    return "not a regular file"


def read_bytes(path, *, what: str, max_bytes: int = MAX_JSON_BYTES) -> bytes:
    """The bytes of a regular file that is not a link, at most ``max_bytes``.

    Raises
    ------
    FileNotFoundError
        Nothing is there.
    ValueError
        A link, a special file (refused without blocking), too large, or unreadable.
    """
    try:
        fd = open_regular(path, what=what)
    except FileNotFoundError:
        raise
    except OSError as err:
        raise ValueError(f"{what} cannot be read ({err.strerror or err})") from None
    try:
        st = os.fstat(fd)
        if st.st_size > max_bytes:
            raise ValueError(f"{what} is {st.st_size} bytes, over the {max_bytes} byte limit")
        chunks, total = [], 0
        while True:
            try:
                chunk = os.read(fd, 1 << 20)
            except OSError as err:
                raise ValueError(f"{what} cannot be read ({err.strerror or err})") from None
            if not chunk:
                break
            total += len(chunk)
            if total > max_bytes:
                raise ValueError(f"{what} is over the {max_bytes} byte limit")
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def json_depth(value) -> int:
    """How deeply arrays and objects nest in a parsed JSON value (0 for a scalar); no recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            items = v.values()
        elif isinstance(v, list):
            items = v
        else:
            continue
        deepest = max(deepest, d)
        if d > MAX_JSON_DEPTH:
            return d
        stack.extend((c, d + 1) for c in items if isinstance(c, (dict, list)))
    return deepest


def read_json(path, *, what: str, max_bytes: int = MAX_JSON_BYTES):
    """Parse a JSON file read with :func:`read_bytes`; nesting at most :data:`MAX_JSON_DEPTH`.

    Raises
    ------
    FileNotFoundError
        Nothing is there.
    ValueError
        Saying what is wrong, on one line (link, FIFO, size, encoding, syntax, nesting).
    """
    raw = read_bytes(path, what=what, max_bytes=max_bytes)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{what} is not UTF-8 text (byte {err.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"{what} is not valid JSON (line {err.lineno}: {err.msg})") from None
    except RecursionError:
        raise ValueError(
            f"{what} nests arrays or objects too deeply (over {MAX_JSON_DEPTH} levels)"
        ) from None
    if json_depth(data) > MAX_JSON_DEPTH:
        raise ValueError(f"{what} nests arrays or objects too deeply (over {MAX_JSON_DEPTH} levels)")
    return data


def open_regular(path, *, what: str) -> int:
    """A read-only descriptor of a regular file that is not a link (never blocks on a FIFO).

    Raises
    ------
    ValueError
        A link or a special file.
    OSError
        Cannot be opened (missing, no permission ...).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise ValueError(f"{what} is a link; links are not followed") from None
        raise
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise ValueError(f"{what} is {special_kind(st.st_mode)}, not a regular file; refused")
    return fd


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
