"""Exports of a loop with its seam crossfaded and/or mirrored (``--crossfade N``, ``--flip``).

:func:`export_variant` reads the loop once (and, to crossfade, the few
footage frames next to it, :mod:`videoloop.export.crossfade`), mirrors it when
asked (:mod:`videoloop.export.mirror`), and hands the frames to
:func:`videoloop.export.run.export_loop`. The crossfade goes into what plays
(GIF, movie, frames); plates and rotoscope kits show the loop's own frames
(a blend is a double exposure: nothing to measure or trace), mirrored too.
Every target is checked before anything is read or written.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..fsutil import check_writable_target
from ..report import check_source
from ..reread import refit_matte
from .background import resolve_background
from .crossfade import crossfade_loop, seam_neighbours
from .mirror import flip_loop
from .ownership import made_by_videoloop
from .run import ExportResult, _movie_suffix, export_loop
from .splice import read_frames_of

__all__ = ["CROSSFADED", "VariantConfig", "export_variant"]

#: Outputs that get the crossfaded seam.
CROSSFADED = ("gif", "movie", "frames")


@dataclasses.dataclass(frozen=True)
class VariantConfig:
    """How the exported loop differs from the found one.

    Attributes
    ----------
    crossfade : int
        Frames over which the seam is crossfaded (0: none); the loop keeps its length.
    flip : bool
        Mirror left to right (pivot too).
    """

    crossfade: int = 0
    flip: bool = False

    def __post_init__(self):
        if not (isinstance(self.crossfade, int) and self.crossfade >= 0):
            raise ValueError(f"crossfade: expected a whole number of frames >= 0, got {self.crossfade!r}")


def _targets(dest: Path, config) -> list[Path]:

    bg = None if config.background is None else resolve_background(config.background)
    names = {
        "plate": ["plate.png", "plate.pdf"],
        "gif": ["loop.gif"],
        "movie": ["loop" + _movie_suffix(config, isinstance(bg, str))],
        "frames": ["frames"],
        "rotoscope": ["rotoscope"],
    }
    return [dest / n for o in config.outputs for n in names[o]]


def export_variant(
    report, dest_dir, *, config, variant: VariantConfig, source=None, force=False, progress=None
):
    """:func:`~videoloop.export.run.export_loop` of the loop crossfaded and/or mirrored.

    Parameters
    ----------
    report : LoopReport
    dest_dir : str or Path
    config : ExportConfig
    variant : VariantConfig
    source, force, progress
        As for :func:`~videoloop.export.run.export_loop`.

    Returns
    -------
    ExportResult
        With ``variant`` (crossfade frames, side, source frames blended in; flip) under
        ``outputs['variant']``.

    Raises
    ------
    ValueError
        The crossfade does not fit the loop or the footage around it.
    OutputRefused, InputUnreadable
        As for ``export_loop``.
    """

    dest_dir = Path(dest_dir)
    for target in _targets(dest_dir, config):
        check_writable_target(target, force=force or made_by_videoloop(report, target))
    model = None
    if report.source.kind not in ("bvh", "splice"):
        model = refit_matte(report, check_source(report, source))
    loop = read_frames_of(report, source=source, model=model, progress=progress)
    fades = [o for o in config.outputs if o in CROSSFADED] if variant.crossfade else []
    side, blended = seam_neighbours(report, loop.source_frames, variant.crossfade) if fades else (None, [])
    faded = crossfade_loop(report, loop, variant.crossfade, source=source, model=model) if fades else loop
    if variant.flip:
        loop, faded = flip_loop(loop), flip_loop(faded)
    results = []
    for outputs, frames in (([o for o in config.outputs if o not in fades], loop), (fades, faded)):
        if outputs:
            results.append(
                export_loop(
                    report,
                    dest_dir,
                    config=dataclasses.replace(config, outputs=tuple(outputs)),
                    force=force,
                    progress=progress,
                    loop=frames,
                )
            )
    merged = {k: v for r in results for k, v in r.outputs.items()}
    merged["variant"] = {
        "crossfade": variant.crossfade if fades else 0,
        "crossfaded": fades,
        "side": side,
        "blended_source_frames": blended,
        "flip": variant.flip,
    }
    first = results[0]
    return ExportResult(merged, first.source_frames, first.start_position, first.every, first.fps)
