"""Reading and writing BVH files, on numpy only.

The reader takes any channel layout and rotation order per joint, position
channels on any joint (they replace the OFFSET, see
:mod:`~videoloop.mocap.conventions`), End Sites, braces on their own lines or
not, tabs or spaces, and keeps the exact frame time. A malformed file raises
:class:`~videoloop.errors.InputUnreadable` with the line number and the
reason. The writer keeps each joint's channel order, so
``read -> write -> read`` reproduces the motion to the written precision.

Examples
--------
>>> from videoloop.mocap.synth import turning_joint
>>> text = format_bvh(turning_joint(n_frames=3))
>>> m = parse_bvh(text)
>>> m.n_frames, m.skeleton.names
(3, ('Root', 'Joint1', 'Joint2', 'Joint3'))
"""

from __future__ import annotations

import math
import re
import stat
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputUnreadable
from ..fsutil import atomic_file
from .conventions import KNOWN_CHANNELS
from .motion import Motion, Skeleton

__all__ = [
    "read_bvh",
    "parse_bvh",
    "write_bvh",
    "format_bvh",
    "MAX_JOINTS",
    "MAX_FRAMES",
    "FRAME_TIME_RANGE",
    "MAX_ABS_VALUE",
]

#: Largest number of joints accepted (anything larger is not a skeleton).
MAX_JOINTS = 2048
#: Largest number of frames accepted (a day at 120 fps is ~10 M).
MAX_FRAMES = 20_000_000
#: Accepted ``Frame Time`` in seconds: 10000 fps .. one frame in 100 s (the
#: report's frame-rate range, 0.01 .. 10000 fps).
FRAME_TIME_RANGE = (1e-4, 100.0)
#: Largest magnitude of an OFFSET or a channel value (1e7: 100 km in cm, or
#: 27 000 turns): beyond it a skeleton's positions lose all precision.
MAX_ABS_VALUE = 1e7
_MAX_BYTES = 4 << 30

_CHANNEL_CASE = {c.lower(): c for c in KNOWN_CHANNELS}


class _Bad(Exception):
    def __init__(self, line: int, reason: str):
        self.line = line
        self.reason = reason


def _number(tok: str, line: int, what: str) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise _Bad(line, f"{what} {tok!r} is not a number") from None
    if not math.isfinite(v):
        raise _Bad(line, f"{what} is {tok!r}; values must be finite")
    if abs(v) > MAX_ABS_VALUE:
        raise _Bad(line, f"{what} {tok!r} is beyond +-{MAX_ABS_VALUE:g}; not a skeleton's size")
    return v


def _tokens(text: str, stop: int):
    """(token, line) pairs of the hierarchy part (up to offset ``stop``)."""
    out = []
    for i, line in enumerate(text[:stop].split("\n"), start=1):
        for tok in re.findall(r"[{}]|[^\s{}]+", line):
            out.append((tok, i))
    return out


def _parse_hierarchy(toks):
    names, parents, offsets, channels, ends = [], [], [], [], []
    pos = 0

    def take(expect=None, *, what=None):
        nonlocal pos
        if pos >= len(toks):
            last = toks[-1][1] if toks else 1
            raise _Bad(last, f"HIERARCHY ends before MOTION where {what or repr(expect)} was expected")
        tok, line = toks[pos]
        if expect is not None and tok.upper() != expect.upper():
            raise _Bad(line, f"expected {expect!r}, found {tok!r}")
        pos += 1
        return tok, line

    if not toks or toks[0][0].upper() != "HIERARCHY":
        raise _Bad(toks[0][1] if toks else 1, "the file does not start with HIERARCHY; not a BVH file")
    take("HIERARCHY")
    stack: list[int] = []  # joint index per open brace; -2 marks an End Site
    seen_root = False
    while pos < len(toks):
        tok, line = take(what="a joint, OFFSET, CHANNELS or '}'")
        key = tok.upper()
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and stack:
                raise _Bad(line, "ROOT inside another joint")
            if key == "JOINT" and not stack:
                raise _Bad(line, "JOINT outside any ROOT")
            if stack and stack[-1] == -2:
                raise _Bad(line, "JOINT inside an End Site")
            name, nline = take(what="joint name")
            if name in ("{", "}"):
                raise _Bad(nline, f"{key} without a name")
            if name in names:
                raise _Bad(nline, f"duplicate joint name {name!r}")
            if len(names) >= MAX_JOINTS:
                raise _Bad(nline, f"more than {MAX_JOINTS} joints; not a skeleton")
            take("{")
            names.append(name)
            parents.append(stack[-1] if stack else -1)
            offsets.append(None)
            channels.append(())
            ends.append(None)
            stack.append(len(names) - 1)
            seen_root = True
        elif key == "END":
            _, sline = take("Site")
            if not stack or stack[-1] == -2:
                raise _Bad(sline, "End Site outside a joint")
            if ends[stack[-1]] is not None:
                raise _Bad(sline, f"joint {names[stack[-1]]!r} has two End Sites")
            take("{")
            take("OFFSET")
            vec = [_number(take(what="a number")[0], sline, "End Site OFFSET") for _ in range(3)]
            ends[stack[-1]] = vec
            _, cline = take("}")
        elif key == "OFFSET":
            if not stack:
                raise _Bad(line, "OFFSET outside a joint")
            j = stack[-1]
            if offsets[j] is not None:
                raise _Bad(line, f"joint {names[j]!r} has two OFFSETs")
            offsets[j] = [_number(take(what="a number")[0], line, "OFFSET") for _ in range(3)]
        elif key == "CHANNELS":
            if not stack:
                raise _Bad(line, "CHANNELS outside a joint")
            j = stack[-1]
            if channels[j]:
                raise _Bad(line, f"joint {names[j]!r} has two CHANNELS lines")
            ntok, _ = take(what="a channel count")
            try:
                n = int(ntok)
            except ValueError:
                raise _Bad(line, f"channel count {ntok!r} is not an integer") from None
            if not 0 <= n <= 6:
                raise _Bad(line, f"channel count {n} is not in 0..6")
            chans = []
            for _ in range(n):
                ctok, cl = take(what="a channel name")
                c = _CHANNEL_CASE.get(ctok.lower())
                if c is None:
                    raise _Bad(
                        cl,
                        f"unknown channel {ctok!r} (CHANNELS says {n}); "
                        f"expected one of {', '.join(KNOWN_CHANNELS)}",
                    )
                if c in chans:
                    raise _Bad(cl, f"channel {c} listed twice")
                chans.append(c)
            channels[j] = tuple(chans)
        elif key == "}":
            if not stack:
                raise _Bad(line, "unbalanced '}'")
            j = stack.pop()
            if offsets[j] is None:
                raise _Bad(line, f"joint {names[j]!r} has no OFFSET")
        elif key == "MOTION":
            raise _Bad(line, "MOTION inside HIERARCHY")
        else:
            raise _Bad(line, f"unexpected {tok!r} in HIERARCHY")
    if stack:
        raise _Bad(toks[-1][1], f"joint {names[stack[-1]]!r} is not closed before MOTION (missing '}}')")
    if not seen_root:
        raise _Bad(toks[-1][1], "no ROOT joint in HIERARCHY")
    return Skeleton(
        names=tuple(names),
        parents=tuple(parents),
        offsets=np.array(offsets, dtype=np.float64),
        channels=tuple(channels),
        end_sites=tuple(ends),
    )


def _header_value(line_text: str, label: str, line: int) -> str:
    m = re.match(rf"\s*{label}\s*:?\s*(\S+)\s*$", line_text, flags=re.IGNORECASE)
    if not m:
        raise _Bad(line, f"expected '{label}: <value>', found {line_text.strip()[:60]!r}")
    return m.group(1)


def _parse_motion(lines: list[str], first_line: int, n_channels: int):
    """Frames and frame time from the lines after MOTION (``first_line`` = number of lines[0])."""
    idx = 0

    def next_line():
        nonlocal idx
        while idx < len(lines) and not lines[idx].strip():
            idx += 1
        if idx >= len(lines):
            raise _Bad(first_line + idx - 1, "file ends before the Frames / Frame Time lines")
        idx += 1
        return lines[idx - 1], first_line + idx - 1

    text, line = next_line()
    ftok = _header_value(text, "Frames", line)
    try:
        n_frames = int(ftok)
    except ValueError:
        raise _Bad(line, f"frame count {ftok!r} is not an integer") from None
    if not 0 <= n_frames <= MAX_FRAMES:
        raise _Bad(line, f"frame count {n_frames} is not in 0..{MAX_FRAMES}")
    text, line = next_line()
    m = re.match(r"\s*Frame\s+Time\s*:?\s*(\S+)\s*$", text, flags=re.IGNORECASE)
    if not m:
        raise _Bad(line, f"expected 'Frame Time: <seconds>', found {text.strip()[:60]!r}")
    frame_time = _number(m.group(1), line, "Frame Time")
    lo, hi = FRAME_TIME_RANGE
    if not lo <= frame_time <= hi:
        raise _Bad(line, f"Frame Time {m.group(1)} must be in {lo:g}..{hi:g} seconds (10000 .. 0.01 fps)")

    data = lines[idx:]
    start = first_line + idx
    if n_channels == 0:  # no channel anywhere: the frame lines are empty
        return np.zeros((n_frames, 0)), frame_time, 0
    rows = [(k, ln) for k, ln in enumerate(data) if ln.strip()]
    if len(rows) < n_frames:
        where = start + (rows[-1][0] if rows else 0)
        raise _Bad(where, f"Frames says {n_frames} but only {len(rows)} frame lines follow")
    extra = len(rows) - n_frames
    rows = rows[:n_frames]
    toks: list[str] = []
    for k, ln in rows:
        parts = ln.split()
        if len(parts) != n_channels:
            raise _Bad(
                start + k, f"frame has {len(parts)} values, the HIERARCHY declares {n_channels} channels"
            )
        toks.extend(parts)
    try:
        values = np.array(toks, dtype=np.float64).reshape(n_frames, n_channels)
    except ValueError:
        for k, ln in rows:
            for tok in ln.split():
                _number(tok, start + k, "value")
        raise  # pragma: no cover - the loop above always finds the culprit
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise _Bad(start + rows[r][0], f"value {toks[r * n_channels + c]!r} in column {c + 1} is not finite")
    huge = np.abs(values) > MAX_ABS_VALUE
    if huge.any():
        r, c = np.argwhere(huge)[0]
        raise _Bad(
            start + rows[r][0],
            f"value {toks[r * n_channels + c]!r} in column {c + 1} is beyond +-{MAX_ABS_VALUE:g}",
        )
    return values, frame_time, extra


def parse_bvh(text: str, *, path="<string>", name: str | None = None) -> Motion:
    """Parse the text of a BVH file.

    Parameters
    ----------
    text : str
    path : str or Path, optional
        Named in error messages.
    name : str, optional
        The motion's label (default: the file stem of ``path``).

    Returns
    -------
    Motion

    Raises
    ------
    InputUnreadable
        ``"<path>: line N: <reason>"`` for a malformed file.
    """
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text.startswith("\ufeff"):
        text = text[1:]
    m = re.search(r"^[ \t]*MOTION[ \t]*$", text, flags=re.MULTILINE)
    try:
        if m is None:
            last = text.count("\n") + 1
            if not text.lstrip().upper().startswith("HIERARCHY"):
                raise _Bad(1, "the file does not start with HIERARCHY; not a BVH file")
            raise _Bad(last, "no MOTION section")
        skeleton = _parse_hierarchy(_tokens(text, m.start()))
        motion_line = text.count("\n", 0, m.start()) + 1
        after = text[m.end() :].split("\n")[1:]
        values, frame_time, extra = _parse_motion(after, motion_line + 1, skeleton.n_channels)
    except _Bad as err:
        raise InputUnreadable(path, f"line {err.line}: {err.reason}") from None
    if extra:
        warnings.warn(
            f"{path}: {extra} frame line(s) after the {values.shape[0]} declared by 'Frames:' ignored",
            stacklevel=2,
        )
    label = name if name is not None else (Path(str(path)).stem if path != "<string>" else "")
    return Motion(skeleton=skeleton, values=values, frame_time_s=frame_time, name=label)


def read_bvh(path) -> Motion:
    """Read a BVH file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Motion
        Named after the file's stem.

    Raises
    ------
    InputUnreadable
        The file is missing, not a regular file (a FIFO or device would
        block), not text, too large, has no frames, or is malformed (with
        line number and reason).
    """
    p = Path(path)
    try:
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError
        if not stat.S_ISREG(st.st_mode):
            raise InputUnreadable(p, "is not a regular file (a FIFO or device); give a BVH file")
        size = st.st_size
        if size > _MAX_BYTES:
            raise InputUnreadable(p, f"{size} bytes is too large for a BVH file")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputUnreadable(p, "no such file") from None
    except IsADirectoryError:
        raise InputUnreadable(p, "is a folder, not a BVH file") from None
    except OSError as err:
        raise InputUnreadable(p, f"cannot read ({err.strerror or err})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        try:
            text = raw.decode("latin-1")
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes anything
            raise InputUnreadable(p, "not a text file") from None
    if "\x00" in text:
        raise InputUnreadable(p, "line 1: contains NUL bytes; not a BVH text file")
    motion = parse_bvh(text, path=p)
    if motion.n_frames == 0:
        raise InputUnreadable(p, "'Frames: 0': a skeleton without motion; nothing to analyse or draw")
    return motion


def _fmt(v: float, precision: int) -> str:
    s = f"{v:.{precision}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def format_bvh(motion: Motion, *, precision: int = 6) -> str:
    """The BVH text of a motion.

    Channel values are written with ``precision`` decimals (trailing zeros
    dropped); OFFSETs with ``precision`` decimals too; the frame time with
    the shortest text that reads back as the same float.

    Parameters
    ----------
    motion : Motion
    precision : int
        Decimals for values and offsets (0..15).
    """
    if not 0 <= precision <= 15:
        raise ValueError(f"precision must be in 0..15, got {precision!r}")
    sk = motion.skeleton
    out = ["HIERARCHY"]
    depth_of: list[int] = []

    def close_to(depth):
        while len(open_) > depth:
            d = len(open_) - 1
            out.append("\t" * d + "}")
            open_.pop()

    open_: list[int] = []
    for j in range(sk.n_joints):
        depth = 0 if sk.parents[j] < 0 else depth_of[sk.parents[j]] + 1
        depth_of.append(depth)
        close_to(depth)
        ind = "\t" * depth
        out.append(f"{ind}{'ROOT' if sk.parents[j] < 0 else 'JOINT'} {sk.names[j]}")
        out.append(f"{ind}{{")
        out.append(f"{ind}\tOFFSET " + " ".join(_fmt(v, precision) for v in sk.offsets[j]))
        if sk.channels[j] or sk.parents[j] < 0:
            out.append(f"{ind}\tCHANNELS {len(sk.channels[j])}" + "".join(f" {c}" for c in sk.channels[j]))
        if sk.end_sites[j] is not None:
            out.append(f"{ind}\tEnd Site")
            out.append(f"{ind}\t{{")
            out.append(f"{ind}\t\tOFFSET " + " ".join(_fmt(v, precision) for v in sk.end_sites[j]))
            out.append(f"{ind}\t}}")
        open_.append(j)
    close_to(0)
    out.append("MOTION")
    out.append(f"Frames: {motion.n_frames}")
    out.append(f"Frame Time: {motion.frame_time_s!r}")
    vals = np.round(motion.values, precision)
    vals[vals == 0] = 0.0  # no "-0"
    fmt = f"%.{precision}f"
    for row in vals:
        out.append(" ".join(fmt % v for v in row) if len(row) else "")
    return "\n".join(out) + "\n"


def write_bvh(motion: Motion, path, *, precision: int = 6, force: bool = False) -> Path:
    """Write a motion as a BVH file, atomically.

    Parameters
    ----------
    motion : Motion
    path : str or Path
    precision : int
        Decimals for values and offsets.
    force : bool
        Replace an existing file.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputRefused
        The file exists without ``force``, or cannot be written.
    """
    text = format_bvh(motion, precision=precision)
    with atomic_file(path, force=force) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    return Path(path)
