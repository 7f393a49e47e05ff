"""Exporting a found loop again from its report: plate, GIF, movie, frames, rotoscope kit.

:func:`export_loop` re-reads only the loop's frames from the source (through
:func:`videoloop.reread.iter_loop_rgba`, which says clearly when the source
moved or changed), chooses which frames to show and in what order
(``start_at``, ``every``; see :mod:`videoloop.export.sequence`), and writes
each requested output through :mod:`videoloop.fsutil`.

The loop's frames are held in memory once (aligned crops, a few dozen of
them) so that every output is made from one reading of the source.

Thinning keeps the cycle's duration: every K-th frame plays at ``fps / K``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import ClassVar

from ..errors import BadOption, InputUnreadable, OutputRefused
from ..fsutil import check_writable_target
from ..reread import iter_loop_rgba
from .background import resolve_background
from .frames import write_frames
from .gif import write_gif
from .movie import write_movie
from .ownership import made_by_videoloop, record_exports
from .plate import PlateConfig, plate_caption, write_plate
from .rotoscope import write_rotoscope
from .sequence import StartAt, contact_position, loop_order

__all__ = [
    "ExportConfig",
    "ExportResult",
    "LoopFrames",
    "read_loop_frames",
    "select_frames",
    "export_loop",
    "DEFAULT_BACKGROUND",
    "OUTPUTS",
]

#: Background of GIFs and movies when none is given.
DEFAULT_BACKGROUND = "#ffffff"
OUTPUTS = ("plate", "gif", "movie", "frames", "rotoscope")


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

    #: Caps checked before any work starts (a movie of 1e8 repeats would never end):
    #: ``repeat`` at most 1000 plays, ``duration_s`` at most an hour, a loop (or
    #: compound loop) of at most 20 000 frames, all held in memory while exporting.
    MAX_REPEAT: ClassVar[int] = 1000
    MAX_DURATION_S: ClassVar[float] = 3600.0
    MAX_LOOP_FRAMES: ClassVar[int] = 20_000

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


@dataclasses.dataclass(frozen=True)
class LoopFrames:
    """A loop's aligned RGBA frames in play order, as exports need them.

    Attributes
    ----------
    frames : tuple of (h, w, 4) ndarray of uint8
    source_frames : tuple of int
    fps : float
        Playback rate of these frames.
    ground_line, pivot_x : int
    start_position : int
        Position in the original loop of the first frame.
    every : int
    """

    frames: tuple
    source_frames: tuple
    fps: float
    ground_line: int
    pivot_x: int
    start_position: int = 0
    every: int = 1


@dataclasses.dataclass(frozen=True)
class ExportResult:
    """What :func:`export_loop` wrote: one JSON-able dict per output, and the frames chosen."""

    outputs: dict
    source_frames: tuple
    start_position: int
    every: int
    fps: float

    def as_dict(self) -> dict:
        return {
            "outputs": self.outputs,
            "source_frames": list(self.source_frames),
            "start_position": self.start_position,
            "every": self.every,
            "fps": self.fps,
        }


def read_loop_frames(report, *, source=None, model=None, progress=None) -> LoopFrames:
    """Read a report's loop as aligned RGBA crops (in loop order).

    Raises
    ------
    InputUnreadable
        The report has no loop, or its source moved or changed.
    """
    indices, frames = [], []
    for index, rgba in iter_loop_rgba(report, source=source, model=model, progress=progress):
        indices.append(int(index))
        frames.append(rgba)
    plan = report.crop_plan()
    return LoopFrames(tuple(frames), tuple(indices), report.fps, plan.ground_line, plan.width // 2)


def select_frames(loop: LoopFrames, *, start_at: StartAt = "first", every: int = 1) -> LoopFrames:
    """Rotate a loop to ``start_at`` and keep every ``every``-th frame (a new LoopFrames).

    Raises
    ------
    ValueError
        A position past the loop's end.
    """
    n = len(loop.frames)
    if start_at == "first":
        start = 0
    elif start_at == "contact":
        start = contact_position([f[..., 3] for f in loop.frames], ground_line=loop.ground_line)
    else:
        start = int(start_at)
        if not 0 <= start < n:
            raise BadOption(f"--start-at: the loop has {n} frames (positions 0..{n - 1}), got {start}")
    order = loop_order(n, start=start, every=every)
    return dataclasses.replace(
        loop,
        frames=tuple(loop.frames[i] for i in order),
        source_frames=tuple(loop.source_frames[i] for i in order),
        fps=loop.fps / every,
        start_position=start,
        every=every,
    )


def _movie_suffix(config: ExportConfig, transparent: bool) -> str:
    if config.movie_format != "auto":
        return "." + config.movie_format
    return ".webm" if transparent else ".mp4"


def export_loop(
    report,
    dest_dir,
    *,
    config: ExportConfig,
    source=None,
    model=None,
    force: bool = False,
    progress=None,
    loop: LoopFrames | None = None,
) -> ExportResult:
    """Write the outputs ``config`` asks for into ``dest_dir``.

    Parameters
    ----------
    report : LoopReport
    dest_dir : str or Path
        Folder for ``plate.png``/``plate.pdf``, ``loop.gif``, ``loop.mp4`` (or
        ``.webm``/``.mov``), ``frames/``, ``rotoscope/``.
    config : ExportConfig
    source : str or Path, optional
        Where the source clip is now, if it moved.
    model : MatteModel, optional
        The fitted matte (``find`` passes its own; otherwise it is refitted).
    force : bool
        Replace existing outputs. Without it, outputs videoloop made itself
        (``find``'s, earlier exports'; :mod:`videoloop.export.ownership`) are
        replaced and any other existing file is refused.
    progress : callable(stage, done, total), optional
    loop : LoopFrames, optional
        Frames already read (skips reading the source).

    Returns
    -------
    ExportResult

    Raises
    ------
    InputUnreadable
        No loop in the report, or its source moved or changed.
    OutputRefused
        An output exists without ``force``.
    """

    n_loop = len(report.loop_frames())
    if n_loop > config.MAX_LOOP_FRAMES:
        raise InputUnreadable(
            report.path,
            f"its loop plays {n_loop} frames, more than the {config.MAX_LOOP_FRAMES} an export takes",
        )
    dest_dir = Path(dest_dir)
    bg = None if config.background is None else resolve_background(config.background)
    transparent = isinstance(bg, str)
    movie_name = "loop" + _movie_suffix(config, transparent)
    targets = {
        "plate": ["plate.png", "plate.pdf"],
        "gif": ["loop.gif"],
        "movie": [movie_name],
        "frames": ["frames"],
        "rotoscope": ["rotoscope"],
    }
    # outputs videoloop made itself (find's loop.gif and frames/, earlier exports) are replaced
    # without --force; a file the user made or changed is refused (see export.ownership)
    ours = {n: force or made_by_videoloop(report, dest_dir / n) for o in config.outputs for n in targets[o]}
    for output in config.outputs:
        for name in targets[output]:
            if not ours[name]:
                raise OutputRefused(
                    dest_dir / name, "already exists and is not one videoloop made; use --force to replace it"
                )
            check_writable_target(dest_dir / name, force=True)  # fail before reading anything
    may = {o: all(ours[n] for n in targets[o]) for o in config.outputs}
    if loop is None:
        loop = read_loop_frames(report, source=source, model=model, progress=progress)
    chosen = select_frames(loop, start_at=config.start_at, every=config.every)
    src = report.source
    name = Path(src.name or src.path).stem
    outputs: dict = {}
    frames = list(chosen.frames)
    sources = list(chosen.source_frames)

    if "plate" in config.outputs:
        caption = plate_caption(
            name,
            total_frames=src.total_frames,
            start=report.loop.start,
            length=report.loop.length,
            fps=loop.fps,
            shown=len(frames),
            every=chosen.every,
        )
        info = write_plate(
            frames,
            dest_dir / "plate.png",
            dest_dir / "plate.pdf",
            source_frames=sources,
            caption=caption,
            ground_line=chosen.ground_line,
            pivot_x=chosen.pivot_x,
            background=bg,
            config=config.plate,
            force=may["plate"],
        )
        outputs["plate"] = {
            "png": str(info.png),
            "pdf": str(info.pdf),
            "width": info.width,
            "height": info.height,
            "cols": info.cols,
            "rows": info.rows,
            "cells": info.n_cells,
        }
    if "gif" in config.outputs:
        gif_bg = DEFAULT_BACKGROUND if bg is None else bg
        g = write_gif(
            frames,
            dest_dir / "loop.gif",
            fps=chosen.fps,
            background=gif_bg,
            max_size=config.max_size,
            force=may["gif"],
        )
        outputs["gif"] = {
            "path": str(g.path),
            "frames": g.n_frames,
            "size_bytes": g.size_bytes,
            "width": g.width,
            "height": g.height,
            "duration_s": round(g.duration_s, 4),
        }
    if "movie" in config.outputs:
        movie_bg = DEFAULT_BACKGROUND if bg is None else bg
        m = write_movie(
            frames,
            dest_dir / movie_name,
            fps=chosen.fps,
            background=movie_bg,
            repeat=config.repeat,
            duration_s=config.duration_s,
            max_size=config.max_size,
            force=may["movie"],
        )
        outputs["movie"] = {
            "path": str(m.path),
            "codec": m.codec,
            "pix_fmt": m.pix_fmt,
            "frames": m.n_frames,
            "width": m.width,
            "height": m.height,
            "fps": m.fps,
            "alpha": m.has_alpha,
            "size_bytes": m.size_bytes,
        }
    if "frames" in config.outputs:
        path = write_frames(
            frames,
            dest_dir / "frames",
            fps=chosen.fps,
            ground_line=chosen.ground_line,
            pivot_x=chosen.pivot_x,
            source_frames=sources,
            force=may["frames"],
            extra={"clip": name, "every": chosen.every},
        )
        outputs["frames"] = {"path": str(path), "frames": len(frames)}
    if "rotoscope" in config.outputs:
        r = write_rotoscope(
            frames,
            dest_dir / "rotoscope",
            fps=chosen.fps,
            ground_line=chosen.ground_line,
            pivot_x=chosen.pivot_x,
            source_frames=sources,
            clip=name,
            force=may["rotoscope"],
        )
        outputs["rotoscope"] = {
            "path": str(r.folder),
            "frames": r.n_frames,
            "blender": str(r.blender_script),
            "maya": str(r.maya_script),
        }
    record_exports(dest_dir, [dest_dir / n for o in config.outputs for n in targets[o]])
    return ExportResult(outputs, tuple(sources), chosen.start_position, chosen.every, chosen.fps)
