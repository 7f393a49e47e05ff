"""What videoloop reads from outside, and how it reads it without hanging.

The lowest layer's facts about inputs, stated once for every layer above:
which sources are motion capture (:func:`is_bvh`), the frame rates accepted
anywhere (:data:`FPS_RANGE`), and how a file given by the user is opened.

An input is read only when it is a regular file: a FIFO would block the
read for ever, a device such as ``/dev/zero`` never ends, and a socket
cannot be read at all, so each is refused at once in one line
(:func:`check_input`, :func:`open_regular`, opened non-blocking and checked
with ``fstat``); a file is read with its size bounded (:func:`read_bytes`)
and JSON with its nesting bounded (:func:`read_json`).
"""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

from .errors import InputUnreadable

__all__ = [
    "FPS_RANGE",
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "is_bvh",
    "special_kind",
    "check_input",
    "open_regular",
    "read_bytes",
    "read_json",
    "json_depth",
]

#: Frame rates accepted from ``--fps`` and carried by a report: 0.01 .. 10 000 fps.
FPS_RANGE = (0.01, 10000.0)
#: Largest JSON input read (an entry, a preset, a joint map), bytes.
MAX_JSON_BYTES = 64 << 20
#: Deepest nesting of arrays and objects accepted in JSON inputs.
MAX_JSON_DEPTH = 64


def is_bvh(path) -> bool:
    """Whether a source names a BVH motion capture file (by its suffix).

    Examples
    --------
    >>> is_bvh("walk.BVH"), is_bvh("walk.mp4")
    (True, False)
    """
    return str(path).lower().endswith(".bvh")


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


def check_input(path, *, kind: str = "any") -> Path:
    """Refuse a special file (FIFO, device, socket) given as an input, without opening it.

    A link is followed (a link to a FIFO is refused as a FIFO); a path that
    does not exist is left to the reader (an image pattern names no file).

    Parameters
    ----------
    path : str or Path
    kind : {'any', 'file', 'folder'}
        ``'file'`` also refuses a folder, ``'folder'`` anything but a folder.

    Returns
    -------
    Path

    Raises
    ------
    InputUnreadable
        In one line, saying what the path is.

    Examples
    --------
    >>> check_input("/dev/null")
    Traceback (most recent call last):
    ...
    videoloop.errors.InputUnreadable: /dev/null: is a device, not a regular file; refused
    """
    if kind not in ("any", "file", "folder"):
        raise ValueError(f"kind must be 'any', 'file' or 'folder', got {kind!r}")
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return p
    if stat.S_ISDIR(mode):
        if kind == "file":
            raise InputUnreadable(p, "is a folder; a file is needed here")
        return p
    if kind == "folder":
        raise InputUnreadable(p, "is not a folder")
    if not stat.S_ISREG(mode):
        raise InputUnreadable(p, f"is {special_kind(mode)}, not a regular file; refused")
    return p


def open_regular(path, *, what: str, follow: bool = False) -> int:
    """A read-only descriptor of a regular file (never blocks on a FIFO).

    A link is refused unless ``follow`` (a library never follows one out of
    its folder; a file the user names may be a link to one).

    Raises
    ------
    ValueError
        A link or a special file.
    OSError
        Cannot be opened (missing, no permission ...).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(path, flags)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise ValueError(f"{what} is a link; links are not followed") from None
        if err.errno == errno.ENXIO:  # a socket
            raise ValueError(f"{what} is a socket, not a regular file; refused") from None
        raise
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise ValueError(f"{what} is {special_kind(st.st_mode)}, not a regular file; refused")
    return fd


def read_bytes(path, *, what: str, max_bytes: int = MAX_JSON_BYTES, follow: bool = False) -> bytes:
    """The bytes of a regular file (not a link unless ``follow``), at most ``max_bytes``.

    Raises
    ------
    FileNotFoundError
        Nothing is there.
    ValueError
        A link, a special file (refused without blocking), too large, or unreadable.
    """
    try:
        fd = open_regular(path, what=what, follow=follow)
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


def read_json(path, *, what: str, max_bytes: int = MAX_JSON_BYTES, follow: bool = False):
    """Parse a JSON file read with :func:`read_bytes`; nesting at most :data:`MAX_JSON_DEPTH`.

    Raises
    ------
    FileNotFoundError
        Nothing is there.
    ValueError
        Saying what is wrong, on one line (link, FIFO, size, encoding, syntax, nesting).
    """
    raw = read_bytes(path, what=what, max_bytes=max_bytes, follow=follow)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{what} is not UTF-8 text (byte {err.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"{what} is not JSON (line {err.lineno}: {err.msg})") from None
    except RecursionError:
        raise ValueError(
            f"{what} nests arrays or objects too deeply (over {MAX_JSON_DEPTH} levels)"
        ) from None
    if json_depth(data) > MAX_JSON_DEPTH:
        raise ValueError(f"{what} nests arrays or objects too deeply (over {MAX_JSON_DEPTH} levels)")
    return data
