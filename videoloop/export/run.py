"""Exporting a found loop again from its report: plate, GIF, movie, frames, rotoscope kit.

:func:`export_loop` re-reads only the loop's frames from the source (through
:func:`videoloop.reread.iter_loop_rgba`, which says clearly when the source
moved or changed; a splice's from its own ``frames/``), crossfades the seam
of what plays (GIF, movie, frames) and mirrors everything when asked
(``crossfade``, ``flip``: :mod:`videoloop.export.crossfade`,
:mod:`videoloop.export.mirror`), chooses which frames to show and in what
order (``start_at``, ``every``; see :mod:`videoloop.export.sequence`), and
writes each requested output through :mod:`videoloop.fsutil`. Every target
is checked before anything is read or written.

The loop's frames are held in memory once (aligned crops, a few dozen of
them) so that every output is made from one reading of the source.

Thinning keeps the cycle's duration: every K-th frame plays at ``fps / K``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from ..errors import InputUnreadable, OutputRefused
from ..fsutil import check_writable_target
from ..report import check_source
from ..reread import refit_matte
from .background import resolve_background
from .config import CROSSFADED, DEFAULT_BACKGROUND, OUTPUTS, ExportConfig, movie_suffix
from .crossfade import crossfade_loop, seam_neighbours
from .frames import write_frames
from .gif import write_gif
from .loop_frames import LoopFrames, read_loop_frames, select_frames
from .mirror import flip_loop
from .movie import write_movie
from .ownership import made_by_videoloop, record_exports
from .plate import plate_caption, write_plate
from .rotoscope import write_rotoscope
from .splice import read_frames_of

__all__ = [
    "ExportConfig",
    "ExportResult",
    "LoopFrames",
    "read_loop_frames",
    "select_frames",
    "export_loop",
    "output_names",
    "DEFAULT_BACKGROUND",
    "OUTPUTS",
    "CROSSFADED",
]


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


def output_names(config: ExportConfig) -> dict:
    """The file or folder names each of ``config.outputs`` writes, ``{output: [name, ...]}``."""
    bg = None if config.background is None else resolve_background(config.background)
    names = {
        "plate": ["plate.png", "plate.pdf"],
        "gif": ["loop.gif"],
        "movie": ["loop" + movie_suffix(config, isinstance(bg, str))],
        "frames": ["frames"],
        "rotoscope": ["rotoscope"],
    }
    return {o: names[o] for o in config.outputs}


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
        Frames already read (skips reading the loop from the source; a
        crossfade still reads the footage frames beside it).

    Returns
    -------
    ExportResult
        With ``outputs['variant']`` (crossfade frames, side, source frames
        blended in; flip) when ``config`` crossfades or flips.

    Raises
    ------
    InputUnreadable
        No loop in the report, or its source moved or changed.
    OutputRefused
        An output exists without ``force``.
    BadOption (a ValueError)
        The crossfade does not fit the loop or the footage around it.
    """

    n_loop = len(report.loop_frames())
    if n_loop > config.MAX_LOOP_FRAMES:
        raise InputUnreadable(
            report.path,
            f"its loop plays {n_loop} frames, more than the {config.MAX_LOOP_FRAMES} an export takes",
        )
    dest_dir = Path(dest_dir)
    bg = None if config.background is None else resolve_background(config.background)
    targets = output_names(config)
    (movie_name,) = targets.get("movie", [None])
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
    # a splice's plate names its takes' frames: checked before anything is read or written
    splice_line = (
        _splice_line(report) if report.source.kind == "splice" and "plate" in config.outputs else None
    )
    fades = config.crossfaded
    if fades and model is None and report.source.kind not in ("bvh", "splice"):
        model = refit_matte(report, check_source(report, source))  # once: the loop and the frames beside it
    if loop is None:
        loop = read_frames_of(report, source=source, model=model, progress=progress)
    side, blended = seam_neighbours(report, loop.source_frames, config.crossfade) if fades else (None, [])
    faded = crossfade_loop(report, loop, config.crossfade, source=source, model=model) if fades else loop
    if config.flip:
        loop, faded = flip_loop(loop), flip_loop(faded)
    chosen = select_frames(loop, start_at=config.start_at, every=config.every)
    # what plays (GIF, movie, frames) has the crossfaded seam; plates and kits the loop's own frames
    playing = select_frames(faded, start_at=config.start_at, every=config.every) if fades else chosen
    src = report.source
    name = Path(src.name or src.path).stem
    outputs: dict = {}
    frames = list(chosen.frames)
    played = list(playing.frames)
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
        if splice_line is not None:
            caption[0], caption[1] = src.name, splice_line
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
            played,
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
            played,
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
            played,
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
    if config.crossfade or config.flip:
        outputs["variant"] = {
            "crossfade": config.crossfade if fades else 0,
            "crossfaded": list(fades),
            "side": side,
            "blended_source_frames": blended,
            "flip": config.flip,
        }
    record_exports(dest_dir, [dest_dir / n for o in config.outputs for n in targets[o]])
    return ExportResult(outputs, tuple(sources), chosen.start_position, chosen.every, chosen.fps)


def _splice_line(report) -> str:
    """The plate's frame line for a splice: which frames of each take, and the two seams.

    (A splice's "best frames" would count its own frames 0..n-1, which says nothing.)

    Raises
    ------
    InputUnreadable
        ``params.splice`` is not what ``splice`` writes (a crafted or damaged report).
    """
    facts = report.report.params.get("splice", {})
    damaged = "its params.splice is damaged"
    if not isinstance(facts, dict):
        raise InputUnreadable(report.path, damaged)
    parts = []
    for take in ("a", "b"):
        frames = facts.get(f"{take}_frames") or []
        if not isinstance(frames, list) or not all(type(f) is int for f in frames):
            raise InputUnreadable(report.path, f"{damaged} ({take}_frames)")
        # in play order, cyclic within the take's loop: where the run starts says it plainly
        span = f" from source frame {frames[0]}" if frames else ""
        parts.append(f"{len(frames)} of {take.upper()}{span}")
    seams = facts.get("seams") or []
    ratios = (
        [s.get("seam_ratio") for s in seams if isinstance(s, dict)] if isinstance(seams, list) else [None]
    )
    if not all(isinstance(r, int | float) and not isinstance(r, bool) and math.isfinite(r) for r in ratios):
        raise InputUnreadable(report.path, f"{damaged} (seams)")
    joined = " and ".join(f"{r:.2f}" for r in ratios)
    return "Spliced: " + " + ".join(parts) + (f", seam ratios {joined}" if joined else "")
