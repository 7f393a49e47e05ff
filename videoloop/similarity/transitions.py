"""Transition probabilities, future cost and pruning (Video Textures sec. 3.1-3.3)."""

from __future__ import annotations

import numpy as np

__all__ = ["default_sigma", "transition_probabilities", "future_cost", "prune_transitions"]


def default_sigma(dp: np.ndarray, *, scale: float = 0.05) -> float:
    """A small multiple of the mean non-zero finite distance (the paper's choice)."""
    v = dp[np.isfinite(dp) & (dp > 0)]
    if v.size == 0:
        return 1.0
    return float(scale * v.mean())


def transition_probabilities(dp: np.ndarray, *, sigma: float | None = None) -> np.ndarray:
    """``P[i, j]`` proportional to ``exp(-D'[i+1, j] / sigma)``, rows summing to 1.

    Parameters
    ----------
    dp : (N, N) ndarray of float32
        Filtered distances; NaN marks invalid pairs (probability 0).
    sigma : float, optional
        Defaults to :func:`default_sigma`.

    Returns
    -------
    (N, N) ndarray of float32
        Rows with no valid transition are all zero. The last row (no frame
        i+1) is zero.
    """
    if sigma is None:
        sigma = default_sigma(dp)
    if not sigma > 0:
        raise ValueError(f"sigma must be positive, got {sigma!r}")
    n = dp.shape[0]
    nxt = np.full_like(dp, np.nan)
    nxt[:-1] = dp[1:]
    # subtract each row's minimum before exp for numerical range
    rmin = np.nanmin(np.where(np.isfinite(nxt), nxt, np.inf), axis=1, keepdims=True)
    rmin[~np.isfinite(rmin)] = 0.0
    p = np.exp(-(nxt - rmin) / np.float32(sigma))
    p[~np.isfinite(p)] = 0.0
    s = p.sum(axis=1, keepdims=True)
    np.divide(p, s, out=p, where=s > 0)
    del n
    return p.astype(np.float32)


def future_cost(dp: np.ndarray, *, p: float = 2.0, alpha: float = 0.995, sigma: float | None = None,
                tol: float = 1e-6, max_iter: int = 10_000) -> tuple[np.ndarray, int]:
    """Anticipated future cost ``D''`` by value iteration (Video Textures eq. 5-6).

    ``D''[i, j] = D'[i, j]^p + alpha * sum_k P''[j, k] D''[j, k]`` where
    ``P''`` comes from ``D''`` as ``P`` from ``D'``. Iterated until the
    largest relative change is below ``tol``; raises if it does not converge.

    Returns
    -------
    dpp : (N, N) ndarray of float64
    iterations : int
    """
    if not 1.0 <= p <= 2.0:
        raise ValueError(f"p must be in [1, 2], got {p!r}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    base = np.where(np.isfinite(dp), dp.astype(np.float64), np.inf) ** p
    if sigma is None:
        sigma = default_sigma(np.where(np.isfinite(base), base, np.nan).astype(np.float32))
    valid = np.isfinite(base)
    dpp = np.where(valid, base, 0.0)
    n = dp.shape[0]
    # a frame with no way on (the clip's end, garbage) costs the worst step forever
    dead_end = float(base[valid].max()) / (1.0 - alpha) if valid.any() else 0.0
    for it in range(1, max_iter + 1):
        # P''[j, k] from D''[j + 1, k]; the last frame is a dead end (no j + 1)
        nxt = np.full_like(dpp, np.inf)
        nxt[:-1] = np.where(valid[1:], dpp[1:], np.inf)
        rmin = nxt.min(axis=1, keepdims=True)
        ok_row = np.isfinite(rmin[:, 0])
        w = np.exp(-(nxt - np.where(np.isfinite(rmin), rmin, 0.0)) / sigma)
        w[~np.isfinite(nxt)] = 0.0
        s = w.sum(axis=1)
        vals = np.where(valid, dpp, 0.0)
        expect = np.full(n, dead_end)
        expect[ok_row] = (w[ok_row] * vals[ok_row]).sum(axis=1) / s[ok_row]
        new = np.where(valid, base + alpha * expect[None, :], 0.0)
        fin = valid & np.isfinite(new)
        change = np.max(np.abs(new[fin] - dpp[fin]) / np.maximum(np.abs(new[fin]), 1e-12)) if fin.any() else 0.0
        dpp = new
        if change < tol:
            return np.where(valid, dpp, np.inf), it
    raise RuntimeError(f"future cost did not converge in {max_iter} iterations")


def prune_transitions(dp: np.ndarray, *, threshold: float) -> np.ndarray:
    """Keep transitions that are local minima of ``D'`` along their row and below ``threshold``.

    Returns
    -------
    (N, N) ndarray of bool
    """
    d = np.where(np.isfinite(dp), dp, np.inf)
    left = np.full_like(d, np.inf)
    right = np.full_like(d, np.inf)
    left[:, 1:] = d[:, :-1]
    right[:, :-1] = d[:, 1:]
    return (d <= left) & (d <= right) & (d < threshold)
