"""What an export writes and how (:class:`ExportConfig`), and the names of its outputs."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from ..errors import BadOption
from .plate import PlateConfig
from .sequence import StartAt

__all__ = ["ExportConfig", "DEFAULT_BACKGROUND", "OUTPUTS", "CROSSFADED", "movie_suffix"]

#: Background of GIFs and movies when none is given.
DEFAULT_BACKGROUND = "#ffffff"
OUTPUTS = ("plate", "gif", "movie", "frames", "rotoscope")
#: Outputs that get the crossfaded seam; plates and kits show the loop's own frames
#: (a blend is a double exposure: nothing to measure or trace).
CROSSFADED = ("gif", "movie", "frames")


@dataclasses.dataclass(frozen=True)
class ExportConfig:
    """What to export and how.

    Attributes
    ----------
    outputs : tuple of {'plate', 'gif', 'movie', 'frames', 'rotoscope'}
    every : int
        Keep every K-th loop frame (played at fps / K).
    start_at : {'first', 'contact'} or int
        Where the exported cycle begins: the loop's first frame, the contact
        frame (feet spread widest), or a position in the loop.
    background : str or None
        ``'transparent'``, ``'#rrggbb'`` or an image path for the plate, GIF
        and movie; None: the plate's style, white GIF/movie. Frames and
        rotoscope kits always keep their alpha.
    plate : PlateConfig
    max_size : int or None
        Longer side cap (px) of the GIF and movie.
    repeat : int or None
        Movie: times the loop plays (default 1).
    duration_s : float or None
        Movie: seconds to fill instead.
    movie_format : {'auto', 'mp4', 'webm', 'mov'}
        ``auto``: MP4, or WebM (VP9 with alpha) when the background is transparent.
    crossfade : int
        Frames over which the seam of the GIF, movie and frames is crossfaded
        (0: none; :mod:`videoloop.export.crossfade`); the loop keeps its length.
        Plates and rotoscope kits show the loop's own frames.
    flip : bool
        Mirror every output left to right, pivot too (a right-to-left walk faces the other way).
    """

    outputs: tuple = ()
    every: int = 1
    start_at: StartAt = "first"
    background: str | None = None
    plate: PlateConfig = PlateConfig()
    max_size: int | None = None
    repeat: int | None = None
    duration_s: float | None = None
    movie_format: str = "auto"
    crossfade: int = 0
    flip: bool = False

    #: Caps checked before any work starts (a movie of 1e8 repeats would never end):
    #: ``repeat`` at most 1000 plays, ``duration_s`` at most an hour, a loop (or
    #: compound loop) of at most 20 000 frames, all held in memory while exporting.
    MAX_REPEAT: ClassVar[int] = 1000
    MAX_DURATION_S: ClassVar[float] = 3600.0
    MAX_LOOP_FRAMES: ClassVar[int] = 20_000
    #: ``every`` at most 100 (a GIF frame shown K times as long overflowed the format's 655 s delay).
    MAX_EVERY: ClassVar[int] = 100

    def __post_init__(self):

        if self.repeat is not None and not 1 <= self.repeat <= self.MAX_REPEAT:
            raise BadOption(f"--repeat must be in 1..{self.MAX_REPEAT}, got {self.repeat!r}")
        if self.duration_s is not None and not 0 < self.duration_s <= self.MAX_DURATION_S:
            raise BadOption(
                f"--duration must be in (0, {self.MAX_DURATION_S:g}] seconds, got {self.duration_s!r}"
            )
        bad = [o for o in self.outputs if o not in OUTPUTS]
        if bad:
            raise ValueError(f"outputs: unknown {bad!r}; choose from {list(OUTPUTS)}")
        if self.every < 1:
            raise ValueError(f"every: must be >= 1, got {self.every!r}")
        if self.every > self.MAX_EVERY:
            raise BadOption(f"--every must be in 1..{self.MAX_EVERY}, got {self.every!r}")
        if not (
            self.start_at in ("first", "contact") or (isinstance(self.start_at, int) and self.start_at >= 0)
        ):
            raise ValueError(
                f"start_at: expected 'first', 'contact' or a position >= 0, got {self.start_at!r}"
            )
        if self.movie_format not in ("auto", "mp4", "webm", "mov"):
            raise ValueError(f"movie_format: expected auto, mp4, webm or mov, got {self.movie_format!r}")
        if self.repeat is not None and self.duration_s is not None:
            raise ValueError("repeat/duration_s: give one, not both")
        if not (
            isinstance(self.crossfade, int) and not isinstance(self.crossfade, bool) and self.crossfade >= 0
        ):
            raise ValueError(f"crossfade: expected a whole number of frames >= 0, got {self.crossfade!r}")
        if not isinstance(self.flip, bool):
            raise ValueError(f"flip: expected a bool, got {self.flip!r}")

    @property
    def crossfaded(self) -> tuple:
        """The outputs that get the crossfaded seam (what plays: GIF, movie, frames)."""
        return tuple(o for o in self.outputs if o in CROSSFADED) if self.crossfade else ()


def movie_suffix(config: ExportConfig, transparent: bool) -> str:
    """``.mp4``, ``.webm`` or ``.mov``: the movie's name ending for `config` and its background."""
    if config.movie_format != "auto":
        return "." + config.movie_format
    return ".webm" if transparent else ".mp4"
