"""Mirroring a loop left to right, so that a right-to-left walk faces the other way.

Every frame is flipped about its vertical centre and the pivot (the
subject's centre line, a column edge) moves with it: ``pivot_x -> width -
pivot_x``. The ground line does not move. Plates, GIFs, movies, frames
(and their sidecar's pivot) and rotoscope kits made from the mirrored loop
all face the other way.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["flip_frames", "flip_loop"]


def flip_frames(frames) -> tuple:
    """Each (h, w, C) frame mirrored left to right (new contiguous arrays).

    Examples
    --------
    >>> flip_frames([np.arange(3).reshape(1, 3, 1)])[0][0, :, 0].tolist()
    [2, 1, 0]
    """
    return tuple(np.ascontiguousarray(f[:, ::-1]) for f in frames)


def flip_loop(loop):
    """A :class:`~videoloop.export.loop_frames.LoopFrames` mirrored left to right, pivot and all."""
    if not loop.frames:
        return loop
    width = loop.frames[0].shape[1]
    return dataclasses.replace(loop, frames=flip_frames(loop.frames), pivot_x=width - loop.pivot_x)
