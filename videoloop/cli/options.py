"""Options shared by several commands, as decorators."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import click

from ..errors import InputUnreadable
from ..inputs import check_input, is_bvh

__all__ = [
    "force_option",
    "json_option",
    "quiet_option",
    "length_type",
    "LengthType",
    "Progress",
    "InputPath",
    "SourcePath",
    "BackgroundSpec",
    "is_bvh",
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

    A FIFO, a device or a socket is refused at once (reading one would hang
    or never end), and so is a folder where a file is needed.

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
        if self.kind == "folder" and not path.is_dir():
            raise InputUnreadable(path, "is not a folder; give the loop folder that `videoloop find` wrote")
        return check_input(path, kind=self.kind)


class SourcePath(click.ParamType):
    """A footage source: a file, a folder of images or a pattern (``frames/%04d.png``, which names no file).

    What is there is not checked beyond this: a FIFO, a device or a socket
    is refused at once (exit 4, one line).
    """

    name = "SOURCE"

    def __init__(self, path_type=Path):
        self.path_type = path_type

    def convert(self, value, param, ctx):
        check_input(value)
        return self.path_type(value)


class BackgroundSpec(click.ParamType):
    """``transparent``, ``#RRGGBB`` or an image file; a special file given as the image is refused."""

    name = "transparent|#RRGGBB|IMAGE"

    def get_metavar(self, param, ctx=None):
        return self.name

    def convert(self, value, param, ctx):
        text = str(value)
        if text.strip().lower() != "transparent" and not text.strip().startswith("#"):
            check_input(text, kind="file")
        return value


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


def default_output(source: str, suffix: str) -> Path:
    """``clip.mp4`` -> ``./clip.loop`` (in the current folder: sources may be read-only)."""
    name = Path(source.rstrip("/")).name
    stem = re.sub(r"%0?\d*d", "", Path(name).stem).strip("._-") or "clip"
    return Path(stem + suffix)
