"""The L2 distance matrix D and its diagonal filter D' (Video Textures sec. 3).

Two layouts of the same numbers:

- dense ``(N, N)``: ``D[i, j]``;
- lag form ``(N, L + 1)``: ``B[i, l] = D[i, i + l]`` for lags ``0 .. L``,
  NaN where ``i + l >= N``. A loop of length ``l`` starting at ``i`` costs
  ``D'[i + l, i] = B'[i, l]``, so the lag form holds every loop a length
  limit allows, in memory that grows with N only linearly.

Distances involving an invalid frame (a garbage frame) are NaN, and so is
every filtered value whose window touches one or leaves the clip: invalid,
not zero.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "distance_matrix",
    "banded_distances",
    "dense_to_lags",
    "binomial_weights",
    "filter_diagonals",
    "filter_lags",
]

_BLOCK = 1024


def _as_features(features) -> np.ndarray:
    f = np.asarray(features)
    if f.ndim != 2:
        raise ValueError(f"features must be (N, d), got shape {f.shape!r}")
    return np.ascontiguousarray(f, dtype=np.float32)


def _norms(f: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", f, f, dtype=np.float32)


def distance_matrix(features, *, valid=None) -> np.ndarray:
    """Dense L2 distances by one matrix product, ``|a|^2 + |b|^2 - 2 a.b``.

    Parameters
    ----------
    features : (N, d) array_like of float32
    valid : (N,) array_like of bool, optional
        Rows and columns of invalid frames become NaN.

    Returns
    -------
    (N, N) ndarray of float32
        Symmetric, zero diagonal (for valid frames).

    Examples
    --------
    >>> distance_matrix([[0, 0], [3, 4]])
    array([[0., 5.],
           [5., 0.]], dtype=float32)
    """
    f = _as_features(features)
    sq = _norms(f)
    g = f @ f.T
    g *= -2.0
    g += sq[:, None]
    g += sq[None, :]
    np.maximum(g, 0.0, out=g)
    np.sqrt(g, out=g)
    np.fill_diagonal(g, 0.0)
    if valid is not None:
        bad = ~np.asarray(valid, bool)
        g[bad, :] = np.nan
        g[:, bad] = np.nan
    return g


def banded_distances(features, *, max_lag: int, valid=None) -> np.ndarray:
    """Distances for lags ``0 .. max_lag`` only, in lag form.

    Computed block by block with one matrix product per block, so memory is
    ``O(N * max_lag)``; equal to :func:`distance_matrix` on the band.

    Parameters
    ----------
    features : (N, d) array_like of float32
    max_lag : int
    valid : (N,) array_like of bool, optional

    Returns
    -------
    (N, max_lag + 1) ndarray of float32
        ``B[i, l] = D[i, i + l]``; NaN beyond the clip or for invalid frames.
    """
    f = np.asarray(features)
    if f.ndim != 2:
        raise ValueError(f"features must be (N, d), got shape {f.shape!r}")
    n = f.shape[0]
    if max_lag < 0:
        raise ValueError(f"max_lag must be >= 0, got {max_lag!r}")
    out = np.full((n, max_lag + 1), np.nan, np.float32)
    lags = np.arange(max_lag + 1)
    block = max(_BLOCK, max_lag)
    bad = None if valid is None else ~np.asarray(valid, bool)
    for i0 in range(0, n, block):
        i1 = min(n, i0 + block)
        j1 = min(n, i1 + max_lag)
        # float32 per block, so float16 features never need a float32 copy in full
        fb = np.ascontiguousarray(f[i0:j1], dtype=np.float32)
        sq = _norms(fb)
        g = fb[: i1 - i0] @ fb.T  # (b, b + L)
        rows = np.arange(i1 - i0)[:, None]
        cols = rows + lags[None, :]  # (b, L + 1), local column index
        inside = cols < (j1 - i0)
        cols_c = np.where(inside, cols, 0)
        d2 = sq[: i1 - i0, None] + sq[cols_c] - 2.0 * g[rows, cols_c]
        np.maximum(d2, 0.0, out=d2)
        d = np.sqrt(d2, dtype=np.float32)
        d[:, 0] = 0.0
        d[~inside] = np.nan
        if bad is not None:
            # pairs with an invalid frame on either side, block by block
            d[bad[i0:i1]] = np.nan
            d[inside & bad[i0 + cols_c]] = np.nan
        out[i0:i1] = d
    return out


def dense_to_lags(dense: np.ndarray, *, max_lag: int) -> np.ndarray:
    """Lag form ``(N, max_lag + 1)`` of a dense matrix (for tests and small clips)."""
    n = dense.shape[0]
    out = np.full((n, max_lag + 1), np.nan, dense.dtype)
    for lag in range(min(max_lag, n - 1) + 1):
        out[: n - lag, lag] = np.diagonal(dense, offset=lag)
    return out


def binomial_weights(m: int) -> np.ndarray:
    """Binomial weights over ``2m`` taps, k = -m .. m-1, summing to 1.

    >>> binomial_weights(2)
    array([0.125, 0.375, 0.375, 0.125])
    """
    if m < 0:
        raise ValueError(f"m must be >= 0, got {m!r}")
    if m == 0:
        return np.ones(1)
    w = np.array([1.0])
    for _ in range(2 * m - 1):
        w = np.convolve(w, [1.0, 1.0])
    return w / w.sum()


def filter_diagonals(dense: np.ndarray, *, m: int = 2) -> np.ndarray:
    """``D'[i, j] = sum_{k=-m}^{m-1} w[k] D[i+k, j+k]`` on a dense matrix.

    Pairs whose window leaves the clip or meets an invalid (NaN) frame are NaN.
    """
    if m == 0:
        return dense.copy()
    w = binomial_weights(m)
    n = dense.shape[0]
    padded = np.full((n + 2 * m, n + 2 * m), np.nan, np.float32)
    padded[m : m + n, m : m + n] = dense
    out = np.zeros((n, n), np.float32)
    for t, k in enumerate(range(-m, m)):
        out += np.float32(w[t]) * padded[m + k : m + k + n, m + k : m + k + n]
    return out


def filter_lags(lags: np.ndarray, *, m: int = 2) -> np.ndarray:
    """The diagonal filter in lag form: each lag column is filtered along i."""
    if m == 0:
        return lags.copy()
    w = binomial_weights(m)
    n = lags.shape[0]
    padded = np.full((n + 2 * m, lags.shape[1]), np.nan, np.float32)
    padded[m : m + n] = lags
    out = np.zeros_like(lags, dtype=np.float32)
    for t, k in enumerate(range(-m, m)):
        out += np.float32(w[t]) * padded[m + k : m + k + n]
    return out
