"""Options shared by several commands, as decorators."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import click

from ..errors import InputUnreadable

__all__ = [
    "force_option",
    "json_option",
    "quiet_option",
    "length_type",
    "LengthType",
    "Progress",
    "InputPath",
]

force_option = click.option(
    "--force", is_flag=True, help="Replace existing outputs (only once the new ones are complete)."
)
json_option = click.option("--json", "as_json", is_flag=True, help="Print the result as JSON on stdout.")
quiet_option = click.option(
    "-q", "--quiet", is_flag=True, help="Print nothing but errors (and --json output)."
)


class InputPath(click.ParamType):
    """An input that must exist; a missing one is "input unreadable" (exit 4), one line.

    Parameters
    ----------
    kind : {'any', 'file', 'folder'}
    """

    name = "PATH"

    def __init__(self, kind: str = "any"):
        self.kind = kind

    def convert(self, value, param, ctx):

        path = Path(value)
        if not path.exists():
            raise InputUnreadable(path, "no such file or folder")
        if self.kind == "file" and path.is_dir():
            raise InputUnreadable(path, "is a folder; a file is needed here")
        if self.kind == "folder" and not path.is_dir():
            raise InputUnreadable(path, "is not a folder; give the loop folder that `videoloop find` wrote")
        return path


class LengthType(click.ParamType):
    """A length in frames (``40``) or seconds (``1.5s``)."""

    name = "LENGTH"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        text = str(value).strip().lower()
        m = re.fullmatch(r"(\d+(?:\.\d+)?)\s*(s|sec|f)?", text)
        if not m:
            self.fail(f"{value!r} is not a length: use frames (40) or seconds (1.5s)", param, ctx)
        number, unit = float(m.group(1)), m.group(2)
        if unit in ("s", "sec"):
            if number <= 0:
                self.fail(f"{value!r} must be positive", param, ctx)
            return ("s", number)
        if number != int(number) or number < 2:
            self.fail(f"{value!r}: a length in frames must be a whole number >= 2", param, ctx)
        return ("f", int(number))


length_type = LengthType()


class Progress:
    """A one-line progress display on stderr (nothing when quiet or not a terminal)."""

    def __init__(self, *, quiet: bool):
        self.enabled = not quiet and sys.stderr.isatty()
        self._last = ""

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        line = f"\r{stage}: {done}/{total}"
        if line != self._last:
            sys.stderr.write(line)
            sys.stderr.flush()
            self._last = line

    def done(self) -> None:
        if self.enabled and self._last:
            sys.stderr.write("\r" + " " * len(self._last) + "\r")
            sys.stderr.flush()
            self._last = ""


def is_bvh(path) -> bool:
    """Whether a source names a BVH motion capture file (the mocap package, and scipy, are
    imported only then: half a second)."""
    return str(path).lower().endswith(".bvh")


def default_output(source: str, suffix: str) -> Path:
    """``clip.mp4`` -> ``./clip.loop`` (in the current folder: sources may be read-only)."""
    name = Path(source.rstrip("/")).name
    stem = re.sub(r"%0?\d*d", "", Path(name).stem).strip("._-") or "clip"
    return Path(stem + suffix)
