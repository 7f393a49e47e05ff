"""Choosing which loop frames to export, and in what order.

A loop of L frames is a cycle; exports may

- *rotate* it to start at a chosen frame (``start_at``): ``'first'`` (the
  loop's own start), a position ``N`` in the loop, or ``'contact'``: the frame
  where the front foot lands, which is where plates of a walk traditionally
  start. Contact is found from the aligned alpha: it is the frame whose feet
  (the bottom band of the silhouette, just above the ground line) spread
  widest, i.e. the legs are furthest apart;
- *thin* it to every K-th frame (``every``), for a stylised cycle (the
  thesis' 40 frames shown as 14), keeping the chosen start frame.

The functions here work on positions ``0..L-1`` in the loop, so the caller can
choose first and read only the frames it needs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["StartAt", "parse_start_at", "feet_spread", "contact_position", "loop_order"]

StartAt = str | int

#: Fraction of the subject's height (above the ground line) taken as the feet band.
FEET_BAND = 0.12


def parse_start_at(text: str) -> StartAt:
    """Parse a ``--start-at`` value: ``'contact'``, ``'first'`` or a loop position ``N``.

    Examples
    --------
    >>> parse_start_at('contact'), parse_start_at('3')
    ('contact', 3)
    """
    value = str(text).strip().lower()
    if value in ("contact", "first"):
        return value
    try:
        number = int(value)
    except ValueError:
        raise ValueError(f"start_at: expected 'contact', 'first' or a number, got {text!r}") from None
    if number < 0:
        raise ValueError(f"start_at: a loop position must be >= 0, got {text!r}")
    return number


def feet_spread(alpha: np.ndarray, *, ground_line: int, band: float = FEET_BAND) -> float:
    """Horizontal extent (pixels) of the silhouette's feet band in one aligned frame.

    Parameters
    ----------
    alpha : (h, w) ndarray of float32 in [0, 1] or of uint8
    ground_line : int
        Row the feet stand on (the crop's ground line).
    band : float
        Height of the feet band as a fraction of the silhouette's height.

    Returns
    -------
    float
        Width from the leftmost to the rightmost opaque column of the band,
        ignoring the outer 2% of columns on each side (specks); 0 when empty.

    Examples
    --------
    >>> a = np.zeros((20, 30), np.float32); a[2:20, 10:12] = 1; a[17:20, 3:27] = 1
    >>> feet_spread(a, ground_line=20)
    24.0
    """
    a = np.asarray(alpha)
    opaque = a >= (128 if a.dtype == np.uint8 else 0.5)
    rows = np.flatnonzero(opaque.any(axis=1))
    if len(rows) == 0:
        return 0.0
    bottom = min(int(ground_line), a.shape[0])
    top_row = int(rows[0])
    height = max(1, bottom - top_row)
    band_top = max(top_row, bottom - max(2, int(round(height * band))))
    cols = np.flatnonzero(opaque[band_top:bottom].any(axis=0))
    if len(cols) == 0:
        return 0.0
    trim = int(0.02 * len(cols))
    return float(cols[len(cols) - 1 - trim] - cols[trim] + 1)


def contact_position(alphas: Sequence[np.ndarray], *, ground_line: int) -> int:
    """Position in the loop of the contact frame (feet spread widest).

    Parameters
    ----------
    alphas : sequence of (h, w) ndarray
        The aligned alpha of each loop frame, in loop order.
    ground_line : int

    Returns
    -------
    int
        0-based position in ``alphas``.

    Raises
    ------
    ValueError
        When ``alphas`` is empty.
    """
    if len(alphas) == 0:
        raise ValueError("alphas: no frames given")
    spreads = np.array([feet_spread(a, ground_line=ground_line) for a in alphas])
    return int(np.argmax(spreads))


def loop_order(length: int, *, start: int = 0, every: int = 1) -> list[int]:
    """Loop positions to export: rotated to ``start``, then every ``every``-th.

    Parameters
    ----------
    length : int
        Frames in the loop.
    start : int
        Position to begin at (0..length-1).
    every : int
        Keep every ``every``-th frame (1 keeps all).

    Returns
    -------
    list of int

    Examples
    --------
    >>> loop_order(6, start=4)
    [4, 5, 0, 1, 2, 3]
    >>> loop_order(40, every=3)[:4], len(loop_order(40, every=3))
    ([0, 3, 6, 9], 14)
    """
    if length < 1:
        raise ValueError(f"length: must be >= 1, got {length!r}")
    if not 0 <= start < length:
        raise ValueError(f"start: must be in 0..{length - 1}, got {start!r}")
    if every < 1:
        raise ValueError(f"every: must be >= 1, got {every!r}")
    return [(start + k) % length for k in range(0, length, every)]
