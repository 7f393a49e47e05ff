"""A loop's aligned RGBA frames as exports need them: read back from the source, rotated, thinned."""

from __future__ import annotations

import dataclasses

from ..errors import BadOption
from ..reread import iter_loop_rgba
from .sequence import StartAt, contact_position, loop_order

__all__ = ["LoopFrames", "read_loop_frames", "select_frames"]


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
