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


def future_cost(
    dp: np.ndarray, *, p: float = 2.0, alpha: float = 0.995, tol: float = 1e-6, max_iter: int = 10_000
) -> tuple[np.ndarray, int]:
    """Anticipated future cost of each transition, by value iteration (Video Textures 3.2).

    With ``C[i, j] = D'[i + 1, j] ** p`` the cost of jumping from i to j
    (playing on, j = i + 1, costs nothing), the future cost solves
    ``F[i, j] = C[i, j] + alpha * sum_k P''[j, k] F[j, k]`` where
    ``P''[j, k]`` is proportional to ``exp(-F[j, k] / sigma)``: a transition
    into a stretch of the clip with no cheap way out (a dead end, such as the
    clip's last frames) costs more than its ``D'`` alone says. A frame with no
    way on at all (the last one, or one next to garbage) costs the worst step
    for ever. Iterated until the largest relative change is below ``tol``.

    Returns
    -------
    future : (N, N) ndarray of float64
        ``F``; inf where the transition itself is invalid.
    iterations : int
    """
    if not 1.0 <= p <= 2.0:
        raise ValueError(f"p must be in [1, 2], got {p!r}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    n = dp.shape[0]
    cost = np.full((n, n), np.inf)
    cost[:-1] = np.where(np.isfinite(dp[1:]), dp[1:].astype(np.float64), np.inf) ** p
    valid = np.isfinite(cost)
    if not valid.any():
        raise ValueError("dp has no valid transition")
    dead_end = float(cost[valid].max()) / (1.0 - alpha)
    has_way = valid.any(axis=1)
    f = np.where(valid, cost, 0.0)
    for it in range(1, max_iter + 1):
        best_next = np.where(has_way, np.where(valid, f, np.inf).min(axis=1), dead_end)
        new = np.where(valid, cost + alpha * best_next[None, :], 0.0)
        change = np.max(np.abs(new - f)[valid]) / max(float(np.max(np.abs(new[valid]))), 1e-12)
        f = new
        if change < tol:
            return np.where(valid, f, np.inf), it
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
