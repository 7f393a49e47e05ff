"""Synthetic drawn animation with known answers: held drawings, mixed timing, frame-rate conversions.

A drawn character is a sequence of *drawings*, each shown for a few frames
(a hold: "on twos" shows each drawing for two frames at 24 fps). Footage of
it has often been converted to another frame rate afterwards, either by
showing some frames once more (a 3:2-like cadence: holds of 2 and 3 frames
alternate) or by blending the two nearest frames (blended in-betweens).

Each class here draws the articulated walker of :mod:`samples.synthetic`,
running or walking in place on green with no noise (flat colours), at the
phases of a timing chart on a 24 fps timeline, then converts it:

- ``twos_56``: on twos at 24 fps, a run whose stride is 11.2 frames; the
  drawings repeat only after 28 of them, so the raw frames repeat exactly
  every 56 frames (five strides);
- ``threes``: on threes at 24 fps, a walk of 8 drawings a stride (24 frames);
- ``mixed_30``: mixed holds of 2 and 3 frames (12 drawings over 28 frames
  at 24 fps), converted to 30 fps with blended in-betweens: the raw frames
  repeat every 35 frames;
- ``pulldown``: on twos at 24 fps, 9 drawings a stride, converted to 30 fps
  by repeating frames (holds of 2 and 3 frames): one stride is 22.5 frames,
  the raw frames repeat every 45 frames (two strides).

:func:`make_drawn` returns a :class:`DrawnClip` with the frames, the true
alpha, and the answers: where each drawing starts, the cycle in drawings and
the lag at which the raw frames repeat exactly (computed from the frames).

Examples
--------
>>> clip = make_drawn("threes", n_frames=40)
>>> clip.frames.shape[0], clip.cycle_drawings, clip.repeat_frames, clip.drawing_starts[:4].tolist()
(40, 8, 24, [0, 3, 6, 9])
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .synthetic import WalkerSpec, render_walker

__all__ = ["DrawnClip", "make_drawn", "DRAWN_CLASSES"]


@dataclasses.dataclass(frozen=True)
class DrawnClip:
    """A synthetic drawn clip and its known answers.

    Attributes
    ----------
    name : str
    frames : (T, H, W, 3) ndarray of uint8
    alpha : (T, H, W) ndarray of float32
    fps : float
    drawing : (T,) ndarray of int
        The drawing each frame shows (the later one of a blend's two).
    blended : (T,) ndarray of bool
        Frames that mix two drawings.
    drawing_starts : (D,) ndarray of int
        The first frame showing each drawing unblended.
    cycle_drawings : int
        Drawings per cycle (they repeat exactly after this many).
    stride_frames : float
        The motion's cycle in frames of this clip (a biped's stride).
    cycle_frames : float
        One cycle of drawings in frames of this clip (the mean: 22.5 for 9
        drawings at 2.5 frames a drawing).
    repeat_frames : int
        The smallest lag at which the raw frames repeat exactly.
    drawn_on : int
        Frames per drawing at 24 fps (2: on twos, 3: on threes; 0: mixed).
    what : str
    """

    name: str
    frames: np.ndarray
    alpha: np.ndarray
    fps: float
    drawing: np.ndarray
    blended: np.ndarray
    drawing_starts: np.ndarray
    cycle_drawings: int
    stride_frames: float
    cycle_frames: float
    repeat_frames: int
    drawn_on: int
    what: str = ""


#: name -> (what it shows, default frame count)
DRAWN_CLASSES = {
    "twos_56": ("a run on twos at 24 fps, stride 11.2 frames: the raw frames repeat every 56", 150),
    "threes": ("a walk on threes at 24 fps, 8 drawings a stride", 90),
    "mixed_30": ("mixed holds of 2 and 3 (12 drawings in 28 frames at 24), blended to 30 fps", 110),
    "pulldown": ("a walk on twos at 24 fps, 9 drawings a stride, 3:2-like holds at 30 fps", 130),
}

#: name -> (hold chart at 24 fps (repeated), stride in 24-fps frames, conversion, fps)
_CHARTS = {
    "twos_56": ((2,), 11.2, None, 24.0),
    "threes": ((3,), 24.0, None, 24.0),
    "mixed_30": ((3, 2, 2, 2, 3, 2, 3, 2, 2, 2, 3, 2), 28.0, "blend", 30.0),
    "pulldown": ((2,), 18.0, "repeat", 30.0),
}


def _timeline(chart: tuple[int, ...], n24: int) -> np.ndarray:
    """``(n24,)`` int: the 24-fps frame at which the drawing shown at each 24-fps frame was drawn."""
    holds = np.resize(np.asarray(chart), n24)  # more holds than frames: enough
    starts = np.concatenate([[0], np.cumsum(holds)[:-1]])
    idx = np.searchsorted(starts, np.arange(n24), side="right") - 1
    return starts[idx]


def _smallest_repeat(frames: np.ndarray, limit: int) -> int:
    """The smallest lag ``L <= limit`` with ``frames[k + L] == frames[k]`` for every ``k`` (0: none)."""
    f = frames.reshape(len(frames), -1).astype(np.int16)
    for lag in range(1, min(limit, len(f) - 1) + 1):
        if np.abs(f[lag:] - f[:-lag]).max() <= 1:
            return lag
    return 0


def make_drawn(name: str, *, n_frames: int | None = None) -> DrawnClip:
    """Render one synthetic drawn class.

    Parameters
    ----------
    name : str
        A key of :data:`DRAWN_CLASSES`.
    n_frames : int, optional
        Frames of the converted clip (default: the class's, a few cycles).

    Returns
    -------
    DrawnClip

    Raises
    ------
    ValueError
        For an unknown class name.
    """
    if name not in DRAWN_CLASSES:
        raise ValueError(f"drawn class: expected one of {sorted(DRAWN_CLASSES)}, got {name!r}")
    what, default_n = DRAWN_CLASSES[name]
    n = default_n if n_frames is None else int(n_frames)
    chart, stride24, conversion, fps = _CHARTS[name]
    n24 = int(math.ceil(n * 24.0 / fps)) + 2
    # the continuous motion, sampled at every 24-fps frame: a drawing is one of these
    clip = render_walker(
        WalkerSpec(
            n_frames=n24,
            period_frames=stride24,
            mode="in_place",
            background="green",
            noise_sigma=0.0,
            flicker=0.0,
            shadow=False,
            clothes="light",
            seed=7,
        )
    )
    drawn_at = _timeline(chart, n24)
    f24 = clip.frames[drawn_at].astype(np.float32)
    a24 = clip.alpha[drawn_at]
    if conversion is None:
        src, w = np.arange(n), np.zeros(n, np.float32)
    else:
        t = np.arange(n) * 24.0 / fps
        src = np.floor(t + 1e-9).astype(int)
        w = (t - src).astype(np.float32) if conversion == "blend" else np.zeros(n, np.float32)
    nxt = src + 1
    frames = f24[src] * (1 - w[:, None, None, None]) + f24[nxt] * w[:, None, None, None]
    alpha = a24[src] * (1 - w[:, None, None]) + a24[nxt] * w[:, None, None]
    frames = np.clip(np.rint(frames), 0, 255).astype(np.uint8)
    blended = (w > 0) & (drawn_at[src] != drawn_at[nxt])
    drawing_id = np.unique(drawn_at, return_inverse=True)[1]
    drawing = np.where(blended, drawing_id[nxt], drawing_id[src])
    pure = ~blended
    first = pure & np.concatenate([[True], (drawing[1:] != drawing[:-1]) | ~pure[:-1]])
    # a drawing that follows its own blend starts at its first unblended frame
    starts = np.flatnonzero(first)
    starts = starts[np.concatenate([[True], drawing[starts[1:]] != drawing[starts[:-1]]])]
    per_cycle = _cycle_drawings(chart, stride24)
    return DrawnClip(
        name=name,
        frames=frames,
        alpha=alpha.astype(np.float32),
        fps=fps,
        drawing=drawing,
        blended=blended,
        drawing_starts=starts,
        cycle_drawings=per_cycle,
        stride_frames=stride24 * fps / 24.0,
        cycle_frames=per_cycle * float(np.mean(chart)) * fps / 24.0,
        repeat_frames=_smallest_repeat(frames, n - 8),
        drawn_on=chart[0] if len(set(chart)) == 1 else 0,
        what=what,
    )


def _cycle_drawings(chart: tuple[int, ...], stride24: float) -> int:
    """Drawings until the poses repeat: the first whole number of charts and strides that coincide."""
    holds = np.resize(np.asarray(chart), 4096)
    starts = np.concatenate([[0], np.cumsum(holds)[:-1]])
    for k in range(1, len(starts)):
        # drawing k is drawn at the same phase as drawing 0, and the timing chart restarts there
        if k % len(chart) == 0 and abs(starts[k] / stride24 - round(starts[k] / stride24)) < 1e-6:
            return k
    raise ValueError("the chart and the stride never coincide")
