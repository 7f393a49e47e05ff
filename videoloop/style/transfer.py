"""The transformation function of one channel (Angare & De Martino, section 4).

Key-frame pairs ``(neutral value, styled value)`` are sorted by the neutral
value, repeated points are dropped (pairs with the same neutral value are
averaged, so the result is a function), clusters are smoothed by a mean
filter whose width the user sets (``smoothing`` 0: no filter, 1: complete
average), and the remaining points are joined by linear interpolation.
Outside the learned range the function keeps the offset of its nearest end
(slope 1), so values a neutral walk never took at a key pose are shifted,
not clamped. With the complete average, the function is a pure shift by
the mean difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TransferFunction"]


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """A piecewise-linear map from neutral to styled values of one channel.

    Parameters
    ----------
    x : (K,) ndarray of float64
        Knots in the neutral values, strictly increasing, K >= 1.
    y : (K,) ndarray of float64
        The styled value at each knot.

    Examples
    --------
    The paper's bouncing ball: rubber scaleX 1.0, 1.0, 1.2, 0.7 map to ping pong
    1.0, 1.0, 1.05, 0.9.

    >>> f = TransferFunction.from_pairs([1.0, 1.0, 1.2, 0.7], [1.0, 1.0, 1.05, 0.9])
    >>> f.x.tolist(), f.y.tolist()
    ([0.7, 1.0, 1.2], [0.9, 1.0, 1.05])
    >>> f([0.7, 0.85, 1.1, 1.3]).round(3).tolist()
    [0.9, 0.95, 1.025, 1.15]
    >>> g = TransferFunction.from_pairs([1.0, 1.0, 1.2, 0.7], [1.0, 1.0, 1.05, 0.9], smoothing=1.0)
    >>> g.x.round(4).tolist(), g([0.0, 1.0]).round(4).tolist()  # complete average: a shift
    ([0.9667], [0.0167, 1.0167])
    """

    x: np.ndarray
    y: np.ndarray

    def __post_init__(self):
        x = np.array(self.x, dtype=np.float64, copy=True).reshape(-1)
        y = np.array(self.y, dtype=np.float64, copy=True).reshape(-1)
        if x.size < 1 or x.shape != y.shape:
            raise ValueError(f"x and y must be non-empty and of one length, got {x.size} and {y.size}")
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ValueError("x and y must be finite")
        if np.any(np.diff(x) <= 0):
            raise ValueError("x must be strictly increasing")
        x.flags.writeable = False
        y.flags.writeable = False
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)

    @classmethod
    def from_pairs(cls, neutral, styled, *, smoothing: float = 0.0) -> TransferFunction:
        """Build the function from key-frame pairs.

        Parameters
        ----------
        neutral, styled : (N,) array_like of float
            The channel's value at the same key poses in the neutral and the
            styled walk. Non-finite pairs are ignored.
        smoothing : float
            Mean-filter amount in [0, 1]: the window is
            ``1 + round(smoothing * (M - 1))`` of the M distinct points
            (0: none, 1: complete average).

        Raises
        ------
        ValueError
            No finite pair, or ``smoothing`` outside [0, 1].
        """
        if not 0.0 <= smoothing <= 1.0:
            raise ValueError(f"smoothing must be in [0, 1], got {smoothing!r}")
        x = np.asarray(neutral, dtype=np.float64).reshape(-1)
        y = np.asarray(styled, dtype=np.float64).reshape(-1)
        if x.shape != y.shape:
            raise ValueError(f"neutral and styled must have one length, got {x.size} and {y.size}")
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = x[ok], y[ok]
        if x.size == 0:
            raise ValueError("no finite key-frame pair")
        # sort by the neutral value; equal neutral values (repeated points) become one point
        ux, inv = np.unique(np.round(x, 9), return_inverse=True)
        uy = np.bincount(inv, weights=y) / np.bincount(inv)
        ux = np.bincount(inv, weights=x) / np.bincount(inv)
        k = 1 + int(round(smoothing * (ux.size - 1)))
        if k > 1:
            kern = np.ones(k) / k
            ux = np.convolve(ux, kern, mode="valid")
            uy = np.convolve(uy, kern, mode="valid")
            keep = np.concatenate([[True], np.diff(ux) > 1e-12])
            ux, uy = ux[keep], uy[keep]
        return cls(ux, uy)

    def __call__(self, values) -> np.ndarray:
        """Map neutral values to styled ones (shape kept, float64)."""
        v = np.asarray(values, dtype=np.float64)
        out = np.interp(v, self.x, self.y)
        out = np.where(v < self.x[0], v + (self.y[0] - self.x[0]), out)
        return np.where(v > self.x[-1], v + (self.y[-1] - self.x[-1]), out)

    def offset_range(self) -> tuple[float, float]:
        """Smallest and largest ``y - x`` over the knots (how far the style moves this channel)."""
        d = self.y - self.x
        return float(d.min()), float(d.max())
