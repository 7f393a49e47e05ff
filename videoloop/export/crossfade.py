"""Crossfading a loop's seam, keeping its length (moviepy's loop GIFs; Video Textures' transitions).

A loop ``f[0] .. f[L-1]`` jumps from ``f[L-1]`` back to ``f[0]``. The frames
that really followed ``f[L-1]`` in the footage, ``c[0] .. c[N-1]`` (source
frames ``stop + 1 .. stop + N``), continue it without a jump. The
crossfaded loop replaces its first N frames by a blend that starts as the
continuation and ends as the loop::

    g[k] = (1 - w[k]) c[k] + w[k] f[k],   w[k] = (k + 1) / (N + 1),  k < N

so ``f[L-1] -> g[0]`` is an ordinary step of the footage, and so is
``g[N-1] -> f[N]``: the seam's difference is spread over N frames and the loop
keeps its L frames and its duration. When the footage has no N frames after
the loop (it ends there, or the subject is lost), the frames just before it,
``b[0] .. b[N-1]`` (source frames ``start - N .. start - 1``), which lead into
``f[0]``, are blended into the loop's last N frames instead::

    g[L-N+k] = (1 - w[k]) f[L-N+k] + w[k] b[k]

Blends are of the aligned, matted crops, with premultiplied alpha (a pixel
half covered in both stays half covered; colour does not darken at edges).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from ..errors import BadOption
from ..reread import iter_loop_rgba

__all__ = ["blend_rgba", "crossfade_frames", "seam_neighbours", "crossfade_loop"]


def blend_rgba(a: np.ndarray, b: np.ndarray, weight_b: float) -> np.ndarray:
    """``(1 - weight_b) a + weight_b b`` of two straight-alpha RGBA frames, premultiplied.

    Parameters
    ----------
    a, b : (h, w, 4) ndarray of uint8
    weight_b : float in [0, 1]

    Returns
    -------
    (h, w, 4) ndarray of uint8

    Examples
    --------
    >>> red = np.array([[[255, 0, 0, 255]]], np.uint8); clear = np.zeros((1, 1, 4), np.uint8)
    >>> blend_rgba(red, clear, 0.5).tolist()  # half covered, still red
    [[[255, 0, 0, 128]]]
    """
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 4:
        raise ValueError(f"a, b: expected two (h, w, 4) frames of one size, got {a.shape!r} and {b.shape!r}")
    if not 0.0 <= weight_b <= 1.0:
        raise ValueError(f"weight_b: must be in [0, 1], got {weight_b!r}")
    fa, fb = a.astype(np.float32), b.astype(np.float32)
    alpha = (1.0 - weight_b) * fa[..., 3:] + weight_b * fb[..., 3:]
    colour = (1.0 - weight_b) * fa[..., :3] * fa[..., 3:] + weight_b * fb[..., :3] * fb[..., 3:]
    colour = np.where(alpha > 0, colour / np.maximum(alpha, 1e-6), 0.0)
    out = np.concatenate([colour, alpha], axis=2)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def crossfade_frames(
    frames: Sequence[np.ndarray], neighbours: Sequence[np.ndarray], *, side: str
) -> list[np.ndarray]:
    """The loop with its seam crossfaded over ``len(neighbours)`` frames (same length).

    Parameters
    ----------
    frames : sequence of (h, w, 4) ndarray of uint8
        The loop, in order (L frames).
    neighbours : sequence of (h, w, 4) ndarray of uint8
        N frames of the footage next to the loop: those right after it
        (``side='after'``) or right before it (``side='before'``); 1 <= N < L.
    side : {'after', 'before'}

    Returns
    -------
    list of (h, w, 4) ndarray of uint8
        A new list of L frames (the input is not modified).
    """
    n, length = len(neighbours), len(frames)
    if side not in ("after", "before"):
        raise ValueError(f"side: expected 'after' or 'before', got {side!r}")
    if not 1 <= n < length:
        raise ValueError(f"neighbours: need 1..{length - 1} frames for a loop of {length}, got {n}")
    out = list(frames)
    for k, extra in enumerate(neighbours):
        w = (k + 1) / (n + 1)
        if side == "after":
            out[k] = blend_rgba(extra, frames[k], w)
        else:
            pos = length - n + k
            out[pos] = blend_rgba(frames[pos], extra, w)
    return out


def seam_neighbours(report, loop_source_frames: Sequence[int], n: int) -> tuple[str, list[int]]:
    """Which footage frames to blend across the seam: (side, source frames).

    The N frames after the loop's last frame when they all hold the whole
    subject (usable in the report's track), else the N before its first.

    Raises
    ------
    BadOption (a ValueError)
        Neither side has N usable frames (say so: the loop spans the whole
        footage, as a GIF that already loops does).
    """
    if n < 1:
        raise ValueError(f"crossfade: must be >= 1 frame, got {n!r}")
    if n >= len(loop_source_frames):
        raise BadOption(
            f"--crossfade: {n} frames is not shorter than the loop ({len(loop_source_frames)} frames)"
        )
    boxes = report.boxes()
    usable = {int(f) for f, ok in report.usable().items() if ok and boxes.get(f) is not None}
    last, first = int(loop_source_frames[-1]), int(loop_source_frames[0])
    after = list(range(last + 1, last + 1 + n))
    before = list(range(first - n, first))
    if all(i in usable for i in after):
        return "after", after
    if all(i in usable for i in before):
        return "before", before
    raise BadOption(
        f"--crossfade: the footage has no {n} usable frames right after the loop (source frames "
        f"{after[0]}..{after[-1]}) or right before it ({before[0]}..{before[-1]}); try a smaller --crossfade"
    )


def crossfade_loop(report, loop, n: int, *, source=None, model=None, progress=None):
    """A :class:`~videoloop.export.loop_frames.LoopFrames` with its seam crossfaded over ``n`` frames.

    Reads the ``n`` footage frames next to the loop (:func:`seam_neighbours`)
    with the same matte and crop as the loop's, and blends them in
    (:func:`crossfade_frames`). The loop keeps its length; ``source_frames``
    still name the loop frame each image is mostly made of.

    Raises
    ------
    BadOption (a ValueError)
        ``n`` does not fit (see :func:`seam_neighbours`).
    InputUnreadable
        The source moved or changed.
    """

    side, wanted = seam_neighbours(report, loop.source_frames, n)
    extra = [
        rgba
        for _, rgba in iter_loop_rgba(report, frames=wanted, source=source, model=model, progress=progress)
    ]
    return dataclasses.replace(loop, frames=tuple(crossfade_frames(loop.frames, extra, side=side)))
