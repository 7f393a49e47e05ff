"""Matte quality against a known alpha: SAD and MSE (alphamatting.com)."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["MatteError", "matte_error"]


@dataclasses.dataclass(frozen=True)
class MatteError:
    """Errors of an estimated alpha against the truth.

    Attributes
    ----------
    sad : float
        Sum of absolute differences, alpha in [0, 1], divided by 1000.
    mse : float
        Mean squared difference, alpha in [0, 1].
    """

    sad: float
    mse: float


def matte_error(alpha, truth) -> MatteError:
    """SAD and MSE of `alpha` against `truth`, as alphamatting.com defines them.

    ``SAD = sum(|alpha - truth|) / 1000`` and ``MSE = mean((alpha - truth)**2)``
    with both mattes in [0, 1]. Unlike the benchmark, which scores only the
    unknown region of a trimap, both sums run over the whole image (there is
    no trimap here), so the numbers depend on the frame size and are not
    comparable with published benchmark tables. For a stack of frames the
    sums run over all of them (SAD adds up, MSE is the mean over every
    pixel).

    Parameters
    ----------
    alpha, truth : (..., H, W) array_like of float
        Same shape; uint8 mattes (0..255) are scaled to [0, 1].

    Returns
    -------
    MatteError

    Raises
    ------
    ValueError
        When the shapes differ.

    Examples
    --------
    >>> truth = np.zeros((10, 10), np.float32); truth[:5] = 1
    >>> est = truth.copy(); est[5] = 0.5            # one row half wrong
    >>> matte_error(est, truth)
    MatteError(sad=0.005, mse=0.025)
    """
    a, t = _unit(alpha, "alpha"), _unit(truth, "truth")
    if a.shape != t.shape:
        raise ValueError(f"truth: shape {t.shape} differs from alpha's {a.shape}")
    d = a - t
    return MatteError(sad=float(np.abs(d).sum() / 1000.0), mse=float(np.mean(d * d)))


def _unit(x, name: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.dtype == np.uint8:
        return arr.astype(np.float64) / 255.0
    if not np.issubdtype(arr.dtype, np.floating) and not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name}: expected a numeric array, got dtype {arr.dtype}")
    return arr.astype(np.float64)
