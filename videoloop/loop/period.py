"""The motion's period from the lag profile: one step or one stride, chosen explicitly (see :mod:`videoloop.loop`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .config import PeriodEstimate

_MIN_MOTION = 1.3
#: A minimum counts when it lies within this fraction of the way from the
#: deepest minimum up to the profile's median.
_SIGNIFICANT = 0.5
_SIGNIFICANT_SHAPE = 0.75
#: ... and the subject moves when some lag differs from a step by
#: ``_MIN_MOTION`` or the cycle's minimum is below this many steps, or this
#: fraction of the profile's highest value up to the cycle when that is over a
#: step (limbs sweeping the frame make even one step large).
_REPEAT_BELOW = 0.5


def _step_scale(dp_lags: np.ndarray) -> float:
    lag1 = dp_lags[:, 1] if dp_lags.shape[1] > 1 else np.array([np.nan])
    v = lag1[np.isfinite(lag1)]
    med = float(np.median(v)) if v.size else float("nan")
    return med if med > 0 else 1.0


def lag_profile(dp_lags: np.ndarray, *, quantile: float = 20.0) -> np.ndarray:
    """A low quantile of ``D'`` at each lag, in units of the median step.

    Returns
    -------
    (L + 1,) ndarray of float32
        NaN for lags with no valid pair.
    """
    scale = _step_scale(dp_lags)
    prof = np.full(dp_lags.shape[1], np.nan, np.float32)
    for lag in range(dp_lags.shape[1]):
        col = dp_lags[:, lag]
        v = col[np.isfinite(col)]
        if v.size:
            prof[lag] = np.percentile(v, quantile) / scale
    return prof


def _prominent_minima(values: np.ndarray, min_prominence: float) -> list[int]:
    """Indices of local minima whose prominence (depth below the lower of the
    highest points on either side before a lower value) reaches ``min_prominence``.

    >>> _prominent_minima(np.array([5., 1, 4, 2, 3, 0.5, 6]), 1.5)
    [1, 5]
    """
    out = []
    n = values.size
    for p in range(1, n - 1):
        v = values[p]
        if not (v < values[p - 1] and v <= values[p + 1]):
            continue
        k, left = p - 1, values[p - 1]
        while k >= 0 and values[k] >= v:
            left = max(left, values[k])
            k -= 1
        k, right = p + 1, values[p + 1]
        while k < n and values[k] >= v:
            right = max(right, values[k])
            k += 1
        if min(left, right) - v >= min_prominence:
            out.append(p)
    return out


def _minima(prof: np.ndarray, lo: int, hi: int) -> list[int]:
    seg = prof[lo : hi + 1].astype(np.float64)
    if seg.size < 3 or not np.isfinite(seg).any():
        return []
    fill = np.nanmax(seg)
    seg = np.where(np.isfinite(seg), seg, fill)
    span = float(seg.max() - seg.min())
    if span <= 0:
        return []
    # a minimum needs a rise before it (short lags always look alike, so the
    # window's left edge never counts); the right edge may cut a dip short
    padded = np.concatenate([seg, [fill]])
    found = [int(p) for p in _prominent_minima(padded, 0.08 * span) if p < seg.size]
    if not found:
        return []
    # a minimum far shallower than the deepest is not a repeat (a jumping
    # jack's arms pass the same place going up and coming down: shallow dips
    # at every other lag before the cycle)
    deepest = float(min(seg[p] for p in found))
    level = float(np.median(seg))
    keep = deepest + _SIGNIFICANT * max(0.0, level - deepest)
    return [p + lo for p in found if seg[p] <= keep]


def _dip_near_half(prof: np.ndarray, lag: int, *, depth: float = _SIGNIFICANT) -> int | None:
    """A real dip of the profile near ``lag / 2``: interior, with a rise on both sides, and deep
    (within `depth` of the way from the profile's lowest value up to its median; the legs'
    silhouettes use ``_SIGNIFICANT_SHAPE``: a small walker's step dip there is shallower)."""
    q = max(1, lag // 4)
    lo, hi = max(2, int(round(lag * 0.4))), int(round(lag * 0.6))
    finite = prof[np.isfinite(prof)]
    if finite.size == 0 or hi - lo < 0:
        return None
    span = float(finite.max() - finite.min())
    deepest, level = float(finite.min()), float(np.median(finite))
    keep = deepest + depth * max(0.0, level - deepest)
    best = None
    for h in range(lo, hi + 1):
        if h - q < 0 or h + q >= prof.size or not np.isfinite(prof[h - q : h + q + 1]).all():
            continue
        left, right = prof[h - q : h].max(), prof[h + 1 : h + q + 1].max()
        if (
            prof[h] <= prof[h - 1]
            and prof[h] <= prof[h + 1]
            and min(left, right) - prof[h] > 0.08 * span
            and prof[h] <= keep
        ):
            if best is None or prof[h] < prof[best]:
                best = h
    return best


#: The legs' silhouettes at half the first minimum ``m`` are this much nearer
#: than at a quarter and three quarters of it: ``m`` is a whole stride (the
#: legs swapped look alike; a step's half is the legs passing against spread).
_HALF_RATIO = 0.8


#: ... and the colours' profile there is at least this much higher (relative
#: to its own quarters) than the silhouettes'.
_SWAP_CONTRAST = 0.2


def _half_ratio(sprof: np.ndarray, lag: int) -> float:
    """The legs' silhouette profile at ``lag / 2`` over the nearer of ``lag / 4`` and ``3 lag / 4``.

    Read between whole lags by linear interpolation (a cycle of 33.25 frames
    has its half at 16.6). Small (well below 1) when ``lag`` is a whole
    stride even where an uneven gait (a limp, a tired walk, a render seen a
    little from the front) leaves no clear dip at the half; about 1 or more
    when ``lag`` is a step or a one-repeat cycle. NaN when it cannot be read.

    A stride of 20 frames: the legs' silhouettes repeat every step of 10.

    >>> legs = 2 - 1.8 * np.cos(2 * np.pi * np.arange(40.0) / 10)
    >>> bool(_half_ratio(legs, 20) < _HALF_RATIO), bool(_half_ratio(legs, 10) < _HALF_RATIO)
    (True, False)
    """
    x = np.arange(sprof.size, dtype=np.float64)
    ok = np.isfinite(sprof)
    if ok.sum() < 4 or 3 * lag / 4 > x[ok].max():
        return float("nan")
    at = np.interp([lag / 4, lag / 2, 3 * lag / 4], x[ok], sprof[ok].astype(np.float64))
    quarter = float(min(at[0], at[2]))
    return float(at[1] / quarter) if quarter > 0 else float("nan")


def _near(minima: list[int], target: float, tol: float) -> int | None:
    best = None
    for m in minima:
        if abs(m - target) <= max(2.0, tol * target) and (
            best is None or abs(m - target) < abs(best - target)
        ):
            best = m
    return best


#: ``gait='auto'``: the first minimum is a biped's step when the profile
#: there is this many times the profile at twice the lag (plus a little):
#: the legs swapped are seen.
_STEP_CONTRAST = 1.5

#: ... or when, over at least two odd and two even multiples of it, every odd
#: multiple's minimum lies above every even one's, their means this many
#: standard errors apart (:func:`_alternates`).
_ALTERNATION_SE = 3.0


def _alternates(prof: np.ndarray, minima: list[int], first: int, tol: float) -> bool:
    """Whether the minima at odd multiples of `first` lie clearly above those at even multiples.

    Compression noise, the same in every distance, lifts every minimum
    alike: the profile at a step stays above that at a stride by about the
    same amount, but no longer by ``_STEP_CONTRAST`` times. Taken over
    every multiple in the profile, a real alternation (legs swapped, then
    not) shows where one pair of minima would be luck.

    >>> prof = np.ones(80)
    >>> for j, v in zip(range(1, 7), [0.55, 0.47, 0.51, 0.49, 0.58, 0.45]):
    ...     prof[13 * j] = v
    >>> _alternates(prof, [13, 26, 39, 52, 65, 78], 13, 0.12)
    True
    >>> prof[52] = 0.6  # an even multiple as far as the odd ones: no alternation
    >>> _alternates(prof, [13, 26, 39, 52, 65, 78], 13, 0.12)
    False
    """
    odd, even = [], []
    for j in range(1, max(minima) // first + 2):
        m = _near(minima, j * first, tol)
        if m is not None and np.isfinite(prof[m]):
            (odd if j % 2 else even).append(float(prof[m]))
    if len(odd) < 2 or len(even) < 2 or min(odd) <= max(even):
        return False
    o, e = np.array(odd), np.array(even)
    se = float(np.sqrt(o.var(ddof=1) / o.size + e.var(ddof=1) / e.size))
    return bool(o.mean() - e.mean() > _ALTERNATION_SE * se)


def estimate_period(
    dp_lags: np.ndarray,
    *,
    min_length: int,
    max_length: int,
    gait: str = "biped",
    tolerance: float = 0.12,
    shape_lags: np.ndarray | None = None,
    crossing: bool | None = None,
) -> PeriodEstimate | None:
    """Find the motion's cycle length from the lag profile (see module docs).

    Parameters
    ----------
    dp_lags : (N, L + 1) ndarray
        ``D'`` in lag form.
    gait : {'auto', 'biped', 'any'}
        ``'biped'``: the cycle is a whole stride; ``'any'``: the first
        minimum is the cycle; ``'auto'``: decided from the motion (below).
    shape_lags : (N, L + 1) ndarray, optional
        Distances of the legs' silhouettes alone, in lag form. A dip at half
        the first minimum there means the first minimum is already a whole
        stride (the legs swapped match in shape even when their colours
        differ), for ``'biped'`` and ``'auto'``.
    crossing : bool, optional
        Whether the subject crosses the frame (walkers do; a jumping jack,
        a pendulum or a gallop filmed tracking the horse do not).

    With ``gait='auto'``, the first minimum ``m`` is a whole stride when
    there is a dip at ``m / 2`` (colours or leg silhouettes); else it is a
    biped's step when the subject crosses the frame, or when the profile at
    ``m`` is clearly above that at ``2 m``, or at every odd multiple of ``m``
    above every even one (legs swapped tell apart, :func:`_alternates`);
    otherwise the motion repeats once a cycle and ``m`` is the cycle.

    Returns None when no lag in the limits has a valid pair.
    """
    prof = lag_profile(dp_lags)
    hi = min(max_length + 1, prof.size - 1)
    lo = max(2, min_length)
    if hi < lo or not np.isfinite(prof[lo : hi + 1]).any():
        return None
    # also look below min_length: a step may be shorter than the shortest loop
    search_lo = max(2, lo // 2)
    minima = _minima(prof, search_lo, hi)
    shown = np.full_like(prof, np.nan)
    shown[search_lo : hi + 1] = prof[search_lo : hi + 1]
    if not minima:
        lag = int(lo + np.nanargmin(prof[lo : hi + 1]))
        return PeriodEstimate(
            lag, None, (), shown, f"the lag profile has no clear minimum; the lowest lag in range is {lag}"
        )
    first = minima[0]
    shape_half = None
    ratio = float("nan")
    if shape_lags is not None and gait != "any":
        sprof = lag_profile(shape_lags)
        shape_half = _dip_near_half(sprof, first, depth=_SIGNIFICANT_SHAPE)
        ratio = _half_ratio(sprof, first)
        colour_ratio = _half_ratio(prof, first)
        if (
            (shape_half is None or shape_half < 2)
            and ratio < _HALF_RATIO
            and colour_ratio >= ratio + _SWAP_CONTRAST
            and first >= 4
        ):
            # no clear dip, but at half the lag the legs' silhouettes are far nearer than at its
            # quarters while the colours are not: the legs swapped (near and far sides differ in
            # colour), so the first minimum is a whole stride. A motion that passes the same pose
            # going and coming back (a jumping jack) is near there in colour as much as in shape.
            shape_half = int(round(first / 2))
    if gait == "auto":
        half = _dip_near_half(prof, first)
        twice = _near(minima, 2 * first, tolerance)
        at_twice = prof[twice] if twice is not None else np.nan
        contrast = bool(np.isfinite(at_twice) and prof[first] > _STEP_CONTRAST * at_twice + 0.05)
        alternates = not contrast and _alternates(prof, minima, first, tolerance)
        if (half is not None and half >= 2) or (shape_half is not None and shape_half >= 2):
            gait_note = "auto: biped (a dip at half the first minimum)"
            if half is None and _dip_near_half(sprof, first, depth=_SIGNIFICANT_SHAPE) is None:
                gait_note = (
                    f"auto: biped (the legs' silhouettes at half the first minimum are {ratio:.2f} of "
                    "those at its quarters: the legs swapped)"
                )
            gait = "biped"
        elif crossing or contrast or alternates:
            if crossing:
                why = "the subject crosses the frame"
            elif contrast:
                why = (
                    f"the profile at {first} ({prof[first]:.2f}) is well above that at {twice} ({at_twice:.2f}): "
                    "the legs swapped are seen"
                )
            else:
                why = (
                    f"the profile at every odd multiple of {first} is above that at every even one: "
                    "the legs swapped are seen"
                )
            gait_note = f"auto: biped ({why})"
            gait = "biped"
        else:
            gait_note = (
                "auto: one repeat per cycle (no dip at half the first minimum, the subject stays in "
                "place, and the first minimum matches as well as twice it)"
            )
            gait = "any"
        est = estimate_period(
            dp_lags,
            min_length=min_length,
            max_length=max_length,
            gait=gait,
            tolerance=tolerance,
            shape_lags=shape_lags,
        )
        return None if est is None else dataclasses.replace(est, choice=f"{gait_note}; {est.choice}")
    if gait == "any":
        period = first
        twice = _near(minima, 2 * first, tolerance)
        choice = f"lag profile minima at {minima}; the first, {first}, is the cycle"
        if first < lo and twice is not None:
            period = twice
            choice += f" (shorter than the minimum length {lo}, so two: {twice})"
        return PeriodEstimate(period, None, tuple(minima), shown, choice)
    # biped: is the first minimum a step or already a stride?
    half = _dip_near_half(prof, first)
    if (half is None or half < 2) and shape_half is not None and shape_half >= 2:
        half = shape_half
        step, stride = half, first
        seen = (
            f"dip at {half}"
            if _dip_near_half(sprof, first, depth=_SIGNIFICANT_SHAPE) == half
            else f"at {first / 2:g} are {ratio:.2f} of those at its quarters"
        )
        choice = (
            f"lag profile minima at {minima}; the legs' silhouettes {seen}: steps of {half} "
            f"frames (the legs swapped differ in colour, not in shape), so the stride is {first}"
        )
    elif half is not None and half >= 2:
        step, stride = half, first
        choice = (
            f"lag profile minima at {minima} and a dip at {half}: steps of {half} frames, "
            f"so the stride (left and right) is {first}"
        )
    else:
        step = first
        stride = _near(minima, 2 * first, tolerance) or 2 * first
        choice = (
            f"lag profile minima at {minima}: one step is {step} frames; a biped's cycle is a "
            f"whole stride (two steps), {stride} frames, not the half cycle {step} (legs swapped)"
        )
    if stride > hi:
        choice += f"; the stride does not fit the maximum length {max_length}"
    return PeriodEstimate(int(stride), int(step), tuple(minima), shown, choice)
