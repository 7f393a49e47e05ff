"""The errors videoloop raises for a user's input, and their exit codes.

Every domain failure derives from :class:`VideoloopError`. Each subclass
carries the fields a caller needs and a message that says what to do next.
The CLI catches :class:`VideoloopError` once, prints ``str(err)`` on one line
and exits with ``err.exit_code``:

====  =====================================================================
code  meaning
====  =====================================================================
0     success (a good loop was found)
2     bad usage (unknown option, bad value)
3     no good loop: the report is still written, the best candidate marked
      not good
4     input unreadable: not a video, corrupt, no frames, damaged report/BVH
5     no subject found in the footage
6     output refused: exists without ``--force``, not writable, disk full
130   interrupted (Ctrl-C); temporary files removed, earlier outputs intact
143   terminated (SIGTERM); likewise
====  =====================================================================
"""

from __future__ import annotations

__all__ = [
    "EXIT_OK",
    "EXIT_BUG",
    "EXIT_USAGE",
    "EXIT_NO_LOOP",
    "EXIT_INPUT",
    "EXIT_NO_SUBJECT",
    "EXIT_OUTPUT",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "VideoloopError",
    "InputUnreadable",
    "NoSubjectFound",
    "NoLoopFound",
    "OutputRefused",
    "BadOption",
    "Interrupted",
    "one_line",
    "MAX_PATH_SHOWN",
    "MAX_MESSAGE_SHOWN",
]

EXIT_OK = 0
#: An internal error: a bug in videoloop (``--debug`` shows the traceback).
EXIT_BUG = 1
EXIT_USAGE = 2
EXIT_NO_LOOP = 3
EXIT_INPUT = 4
EXIT_NO_SUBJECT = 5
EXIT_OUTPUT = 6
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

#: A word (a path, a name) longer than this many characters is shown with its middle elided.
MAX_PATH_SHOWN = 200
#: A message longer than this is shown with its middle elided (a 1000-joint skeleton listed in full
#: once made a multi-KB line).
MAX_MESSAGE_SHOWN = 600


def _elide(text: str, limit: int) -> str:
    if len(text) <= limit:
        return text
    head = (limit - 3) * 2 // 3
    return text[:head] + "..." + text[len(text) - (limit - 3 - head) :]


def one_line(message: str) -> str:
    """A message as one readable line: control characters and line breaks become spaces, a word
    (a path) over :data:`MAX_PATH_SHOWN` characters and a message over :data:`MAX_MESSAGE_SHOWN`
    keep their start and end with ``...`` between.

    Examples
    --------
    >>> one_line("bad\\nvalue")
    'bad value'
    >>> len(one_line("/" + "a" * 4000 + "/clip.mp4: no such file or folder")) < 250
    True
    """
    text = "".join(" " if (ord(c) < 32 or 127 <= ord(c) < 160) else c for c in str(message))
    words = [_elide(w, MAX_PATH_SHOWN) for w in text.split(" ")]
    return _elide(" ".join(words).strip(), MAX_MESSAGE_SHOWN)


class VideoloopError(Exception):
    """Base of every failure caused by the user's input or environment."""

    exit_code: int = 1


class InputUnreadable(VideoloopError):
    """An input (video, image sequence, report, BVH, preset) cannot be read.

    Parameters
    ----------
    path : str
        The input that failed.
    reason : str
        What is wrong with it, and what to do.
    """

    exit_code = EXIT_INPUT

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class NoSubjectFound(VideoloopError):
    """No usable subject in the footage (nothing keyed, or always cut off)."""

    exit_code = EXIT_NO_SUBJECT

    def __init__(self, frames_checked: int, reason: str = ""):
        self.frames_checked = frames_checked
        detail = reason or "no subject found"
        super().__init__(
            f"{detail} in {frames_checked} frames; check the matte method "
            f"(--matte, --key, --background) or trim with --start/--end"
        )


class NoLoopFound(VideoloopError):
    """The best candidate loop is not good enough (seam ratio over threshold)."""

    exit_code = EXIT_NO_LOOP

    def __init__(self, best_seam_ratio: float | None, threshold: float, detail: str = ""):
        self.best_seam_ratio = best_seam_ratio
        self.threshold = threshold
        if detail:
            reason = detail
        elif best_seam_ratio is None:
            reason = "no candidate loop fits the length limits"
        else:
            reason = f"best seam ratio {best_seam_ratio:.2f} is over the threshold {threshold:.2f}"
        super().__init__(f"no good loop: {reason}; try --min-length/--max-length or a higher --max-seam")


class BadOption(VideoloopError, ValueError):
    """An option's value does not fit the input (``--start`` past the clip's end, say)."""

    exit_code = EXIT_USAGE


class OutputRefused(VideoloopError):
    """An output cannot be written: it exists (no ``--force``), or the place is not writable."""

    exit_code = EXIT_OUTPUT

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class Interrupted(VideoloopError):
    """The run was interrupted by a signal; temporary outputs were removed."""

    def __init__(self, signal_name: str, exit_code: int):
        self.signal_name = signal_name
        self.exit_code = exit_code
        super().__init__(f"interrupted by {signal_name}; temporary files removed, earlier outputs untouched")
