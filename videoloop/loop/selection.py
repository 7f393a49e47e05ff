"""Candidate loops, the best seam under the length limits, the alternatives (thesis III.5)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..similarity import banded_distances, filter_lags
from .config import LoopCandidate, LoopConfig, Selection
from .period import _MIN_MOTION, _REPEAT_BELOW, estimate_period

#: Consecutive frames whose filtered distance is at most this are the same picture.
_STILL = 1e-6


def _window_candidates(dp_lags: np.ndarray, lag1: np.ndarray, lags: range, kind: str) -> list[LoopCandidate]:
    """The best valid loops (up to 50 per length) with a length in ``lags``, best seam ratio first."""
    from numpy.lib.stride_tricks import sliding_window_view

    out: list[LoopCandidate] = []
    n = dp_lags.shape[0]
    for lag in lags:
        if lag < 2 or lag >= dp_lags.shape[1] or lag > n - 1:
            continue
        cost = dp_lags[: n - lag, lag]
        # steps of the loop start..start+lag-1: lag1[start .. start+lag-2]
        win = sliding_window_view(lag1, lag - 1)[: n - lag]
        with np.errstate(invalid="ignore"):
            step = np.median(win, axis=1)
            ratio = cost / np.where(step > 0, step, np.nan)
        ok = np.isfinite(ratio)
        if not ok.any():
            continue
        starts = np.flatnonzero(ok)
        for s in starts[np.argsort(ratio[ok])][:50]:
            out.append(
                LoopCandidate(int(s), int(s + lag - 1), int(lag), float(cost[s]), float(ratio[s]), kind)
            )
    out.sort(key=lambda c: (c.seam_ratio, c.cost))
    return out


def _room(lag1: np.ndarray) -> str:
    """How long a loop the usable frames can hold: the longest run of valid steps."""
    ok = np.concatenate([[False], np.isfinite(lag1), [False]])
    edges = np.flatnonzero(np.diff(ok.astype(np.int8)))
    longest = int((edges[1::2] - edges[::2]).max()) if edges.size else 0
    if longest < 2:
        return "no stretch of usable frames is long enough for any loop"
    return f"the longest stretch of usable frames holds loops of at most {longest} frames"


def _window(target: float, tol: float, lo: int, hi: int) -> range:
    a = max(lo, int(math.floor(target - max(2.0, tol * target))))
    b = min(hi, int(math.ceil(target + max(2.0, tol * target))))
    return range(a, b + 1)


def select_loop(
    dp_lags: np.ndarray,
    *,
    fps: float,
    config: LoopConfig | None = None,
    shape_lags: np.ndarray | None = None,
    crossing: bool | None = None,
) -> Selection:
    """Pick the best loop from filtered distances in lag form.

    Parameters
    ----------
    dp_lags : (N, L + 1) ndarray of float32
        ``D'`` in lag form; NaN where invalid (garbage frames, clip ends), so
        every candidate lies in one run of usable frames.
    fps : float
    config : LoopConfig
    shape_lags, crossing : optional
        The legs' silhouette distances in lag form and whether the subject
        crosses the frame, for the step-or-stride decision (see
        :func:`~videoloop.loop.period.estimate_period`).

    Returns
    -------
    Selection
        ``best`` is None only when no candidate fits the limits.
    """
    config = LoopConfig() if config is None else config
    n = dp_lags.shape[0]
    lo, hi = config.length_limits(fps, n)
    hi = min(hi, dp_lags.shape[1] - 1)
    lag1 = dp_lags[:, 1] if dp_lags.shape[1] > 1 else np.full(n, np.nan, np.float32)
    period = (
        estimate_period(
            dp_lags,
            min_length=lo,
            max_length=hi,
            gait=config.gait,
            tolerance=config.period_tolerance,
            shape_lags=shape_lags,
            crossing=crossing,
        )
        if hi >= lo
        else None
    )
    if period is None:
        return Selection(
            None,
            False,
            (),
            None,
            (lo, hi),
            config.max_seam,
            f"no loop of {lo}-{hi} frames fits the usable frames: {_room(lag1)}",
        )
    tol = config.period_tolerance
    p = period.period_frames
    k = config.cycles
    name = "cycle" if k == 1 else f"{k} cycles"
    main = _window_candidates(dp_lags, lag1, _window(k * p, tol, lo, hi), name)
    pool: dict[str, list[LoopCandidate]] = {name: main}
    if k == 1:
        pool["2 cycles"] = _window_candidates(dp_lags, lag1, _window(2 * p, tol, lo, hi), "2 cycles")
    if period.step_frames:
        pool["half cycle (legs swapped)"] = _window_candidates(
            dp_lags, lag1, _window(period.step_frames, tol, lo, hi), "half cycle (legs swapped)"
        )
    best = main[0] if main else None
    note = ""
    if (best is None or p > hi) and period.step_frames and k == 1:
        # the stride does not fit (too long for the usable frames or the
        # limits; a window cut short by the maximum holds no stride) but a
        # cycle of the first minimum's length does: take it rather than
        # nothing, and say so
        step = _window_candidates(dp_lags, lag1, _window(period.step_frames, tol, lo, hi), "cycle")
        if step and (best is None or step[0].seam_ratio < best.seam_ratio):
            # even when its seam is over the threshold: that is then the verdict, never
            # "no loop fits" while a cycle of the first minimum's length does
            best = step[0]
            note = (
                f"no stride of {p} frames fits the usable frames; a cycle of the first minimum's "
                f"length ({period.step_frames}) does"
            )
    if k == 1 and pool["2 cycles"]:
        two = pool["2 cycles"][0]
        if best is None or two.seam_ratio < config.two_cycle_gain * best.seam_ratio:
            best, note = two, "two cycles are clearly better than one"
    if best is None:
        # nothing near the cycle fits: fall back to the best of any length in range
        anyc = _window_candidates(dp_lags, lag1, range(lo, hi + 1), "best of any length")
        best = anyc[0] if anyc else None
        pool["best of any length"] = anyc[1:]
    if best is None:
        steps = lag1[np.isfinite(lag1)]
        # every frame alike (a rigid shape sliding by, a still): no seam ratio
        # can be formed, but the reason is stillness, not the length limits
        why = (
            "the subject hardly changes from frame to frame"
            if steps.size and float(np.max(np.abs(steps))) <= _STILL
            else f"no loop of {lo}-{hi} frames fits the usable frames: {_room(lag1)}"
        )
        return Selection(None, False, (), period, (lo, hi), config.max_seam, why)
    if note:
        period = dataclasses.replace(period, choice=period.choice + "; " + note)
    alts: list[LoopCandidate] = []
    for cands in pool.values():
        for c in cands:
            if len(alts) >= config.alternatives:
                break
            clash = any(
                abs(c.start - o.start) < max(3, o.length // 3) and abs(c.length - o.length) <= 2
                for o in [best, *alts]
            )
            if not clash:
                alts.append(c)
                break  # the best of each kind first
    for c in main[1:]:
        if len(alts) >= config.alternatives:
            break
        if not any(
            abs(c.start - o.start) < max(3, o.length // 3) and abs(c.length - o.length) <= 2
            for o in [best, *alts]
        ):
            alts.append(c)
    # a loop made up of the shortest lag of footage with no repeat in it is not a
    # loop, nor the best of any length when nothing near the motion's cycle fits,
    # nor any loop of a subject that hardly changes (every lag as near as a step)
    finite = np.isfinite(period.profile).any()
    moves = bool(np.nanmax(period.profile) >= _MIN_MOTION) if finite else False
    if finite and not moves and period.minima:
        # limbs sweeping the frame make every step large: a cycle far nearer than a step, or
        # than the farthest poses within it, is still a repeat of a moving subject (compression
        # noise, the same in every distance, lifts the cycle's minimum toward the steps)
        within = period.profile[1 : min(period.minima) + 1]
        reach = max(1.0, float(np.nanmax(within))) if np.isfinite(within).any() else 1.0
        moves = bool(np.nanmin(period.profile[list(period.minima)]) <= _REPEAT_BELOW * reach)
    if not moves:
        period = dataclasses.replace(
            period,
            choice=period.choice + "; but the subject hardly changes: no lag differs from an "
            "ordinary step by more than " + f"{_MIN_MOTION:g}x",
        )
    if best.seam_ratio > config.max_seam:
        verdict = f"best seam ratio {best.seam_ratio:.2f} is over the threshold {config.max_seam:.2f}"
    elif not period.minima:
        verdict = "nothing repeats: the lag profile has no minimum"
    elif best.kind == "best of any length":
        verdict = "no loop near the motion's cycle fits the length limits and the usable frames"
    elif not moves:
        verdict = "the subject hardly changes from frame to frame"
    else:
        verdict = ""
    good = not verdict
    return Selection(best, good, tuple(alts), period, (lo, hi), config.max_seam, verdict)


def primitive_loops(
    dp_lags: np.ndarray, *, min_length: int, max_length: int, per_length: int = 3
) -> list[LoopCandidate]:
    """The best few primitive loops of each length in the limits (for compound loops)."""
    n = dp_lags.shape[0]
    lag1 = dp_lags[:, 1] if dp_lags.shape[1] > 1 else np.full(n, np.nan, np.float32)
    out = []
    for lag in range(max(2, min_length), min(max_length, dp_lags.shape[1] - 1) + 1):
        cands = _window_candidates(dp_lags, lag1, range(lag, lag + 1), "primitive")
        picked: list[LoopCandidate] = []
        for c in cands:
            if all(abs(c.start - o.start) > 2 for o in picked):
                picked.append(c)
            if len(picked) >= per_length:
                break
        out.extend(picked)
    return out


def best_loop_from_features(
    features,
    *,
    fps: float,
    min_length: int | None = None,
    max_length: int | None = None,
    usable=None,
    m: int = 2,
    config: LoopConfig | None = None,
) -> Selection:
    """The whole selection on arbitrary per-frame feature vectors.

    Parameters
    ----------
    features : (T, d) array_like of float32
        One vector per frame (pixels of aligned crops, or mocap poses).
    fps : float
    min_length, max_length : int, optional
        Override ``config``'s limits, in frames.
    usable : (T,) array_like of bool, optional
    m : int
        Half-width of the diagonal filter.

    Returns
    -------
    Selection
    """
    config = config or LoopConfig()
    if min_length is not None or max_length is not None:
        config = dataclasses.replace(config, min_length=min_length, max_length=max_length)
    f = np.asarray(features, np.float32)
    _, hi = config.length_limits(fps, f.shape[0])
    band = banded_distances(f, max_lag=max(2, hi + 1), valid=usable)
    return select_loop(filter_lags(band, m=m), fps=fps, config=config)
