"""Choosing the loop: candidate cycles, the period, the best seam (thesis III.5).

A loop ``start..stop`` plays frames start .. stop and jumps back to start;
its cost is ``D'[stop + 1, start]``, which in lag form (see
:mod:`videoloop.similarity.distance`) is ``B'[start, length]``. Its seam
ratio is that cost over the median filtered distance between consecutive
frames of the loop: 1.0 means the jump is as smooth as an ordinary step.

The period is chosen by structure, explicitly. The *lag profile* (a low
quantile of ``D'`` at each lag, in units of an ordinary step) has minima at
multiples of the motion's repeat. A biped's gait repeats, in silhouette,
every step, but its cycle is a whole stride (two steps: left and right); a
loop of one step swaps the legs at the seam. With ``gait='biped'`` the
first minimum is taken as a step and the cycle as twice it, unless the
profile also dips at half that lag (then the first minimum already is a
stride). With ``gait='any'`` the first minimum is the cycle. Either way two
cycles win over one only when their seam is clearly better.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .similarity import banded_distances, filter_lags

__all__ = [
    "LoopConfig",
    "LoopCandidate",
    "PeriodEstimate",
    "Selection",
    "lag_profile",
    "estimate_period",
    "select_loop",
    "best_loop_from_features",
    "CompoundLoop",
    "schedule_transitions",
    "compound_loop",
    "primitive_loops",
]


@dataclasses.dataclass(frozen=True)
class LoopConfig:
    """Length limits and preferences for the loop.

    Attributes
    ----------
    min_length, max_length : int, optional
        Loop length limits in frames; default from ``min_seconds`` /
        ``max_seconds`` and the clip's fps.
    min_seconds, max_seconds : float
        Used when the frame limits are not given.
    cycles : int
        Cycles in the loop (``--cycles``).
    gait : {'biped', 'any'}
        ``'biped'``: the cycle is a whole stride (two steps).
    max_seam : float
        A loop whose seam ratio exceeds this is not good; nor is any loop
        when the lag profile has no minimum at all (nothing repeats).
    alternatives : int
        How many distinct alternatives to report.
    period_tolerance : float
        Lengths within this fraction of the cycle count as the cycle.
    two_cycle_gain : float
        Two cycles replace one only when their seam ratio is below this
        fraction of the one-cycle seam ratio.
    """

    min_length: int | None = None
    max_length: int | None = None
    min_seconds: float = 0.25
    max_seconds: float = 4.0
    cycles: int = 1
    gait: str = "biped"
    max_seam: float = 1.5
    alternatives: int = 4
    period_tolerance: float = 0.12
    two_cycle_gain: float = 0.7

    def __post_init__(self):
        if self.gait not in ("biped", "any"):
            raise ValueError(f"gait must be 'biped' or 'any', got {self.gait!r}")
        if self.cycles < 1:
            raise ValueError(f"cycles must be >= 1, got {self.cycles!r}")
        for name in ("min_length", "max_length"):
            v = getattr(self, name)
            if v is not None and v < 2:
                raise ValueError(f"{name} must be at least 2 frames, got {v!r}")
        if self.min_length and self.max_length and self.min_length > self.max_length:
            raise ValueError(f"min_length {self.min_length!r} > max_length {self.max_length!r}")
        if not 0 < self.min_seconds <= self.max_seconds:
            raise ValueError(
                f"need 0 < min_seconds <= max_seconds, got {self.min_seconds!r}, {self.max_seconds!r}"
            )
        if not self.max_seam > 0:
            raise ValueError(f"max_seam must be positive, got {self.max_seam!r}")

    def length_limits(self, fps: float, n_frames: int) -> tuple[int, int]:
        """``(min_length, max_length)`` in frames for a clip."""
        lo = (
            self.min_length
            if self.min_length is not None
            else max(2, int(math.floor(self.min_seconds * fps)))
        )
        hi = self.max_length if self.max_length is not None else int(math.ceil(self.max_seconds * fps))
        hi = min(hi, n_frames - 1)
        return lo, hi


@dataclasses.dataclass(frozen=True)
class LoopCandidate:
    """A loop start..stop (inclusive), 0-based source frames.

    Attributes
    ----------
    start, stop : int
    length : int
        ``stop - start + 1``.
    cost : float
        ``D'[stop + 1, start]``.
    seam_ratio : float
    kind : str
        What the candidate is: 'cycle', '2 cycles', 'half cycle (legs swapped)', ...
    """

    start: int
    stop: int
    length: int
    cost: float
    seam_ratio: float
    kind: str = "cycle"

    def seconds(self, fps: float) -> float:
        return self.length / fps

    def as_dict(self, fps: float) -> dict:
        return {
            "start": self.start,
            "stop": self.stop,
            "length": self.length,
            "seconds": round(self.seconds(fps), 4),
            "cost": round(float(self.cost), 6),
            "seam_ratio": round(float(self.seam_ratio), 4),
            "kind": self.kind,
        }


@dataclasses.dataclass(frozen=True)
class PeriodEstimate:
    """How the cycle length was chosen.

    Attributes
    ----------
    period_frames : int
        The cycle the loop is built on.
    step_frames : int or None
        For a biped, one step (half the stride).
    minima : tuple of int
        Lags where the lag profile has minima.
    profile : (L + 1,) ndarray of float32
        The lag profile (NaN outside the length limits).
    choice : str
        The reasoning, in words, for the report.
    """

    period_frames: int
    step_frames: int | None
    minima: tuple[int, ...]
    profile: np.ndarray
    choice: str


@dataclasses.dataclass(frozen=True)
class Selection:
    """The chosen loop, whether it is good, and what else was considered.

    ``verdict`` says why the loop is not good ('' when it is).
    """

    best: LoopCandidate | None
    good: bool
    alternatives: tuple[LoopCandidate, ...]
    period: PeriodEstimate | None
    length_limits: tuple[int, int]
    max_seam: float
    verdict: str = ""


#: A cycle needs some lag whose frames differ at least this many ordinary steps.
_MIN_MOTION = 1.3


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
    return [int(p + lo) for p in _prominent_minima(padded, 0.08 * span) if p < seg.size]


def _dip_near_half(prof: np.ndarray, lag: int) -> int | None:
    """A real dip of the profile near ``lag / 2``: interior, with a rise on both sides."""
    q = max(1, lag // 4)
    lo, hi = max(2, int(round(lag * 0.4))), int(round(lag * 0.6))
    finite = prof[np.isfinite(prof)]
    if finite.size == 0 or hi - lo < 0:
        return None
    span = float(finite.max() - finite.min())
    best = None
    for h in range(lo, hi + 1):
        if h - q < 0 or h + q >= prof.size or not np.isfinite(prof[h - q : h + q + 1]).all():
            continue
        left, right = prof[h - q : h].max(), prof[h + 1 : h + q + 1].max()
        if prof[h] <= prof[h - 1] and prof[h] <= prof[h + 1] and min(left, right) - prof[h] > 0.08 * span:
            if best is None or prof[h] < prof[best]:
                best = h
    return best


def _near(minima: list[int], target: float, tol: float) -> int | None:
    best = None
    for m in minima:
        if abs(m - target) <= max(2.0, tol * target) and (
            best is None or abs(m - target) < abs(best - target)
        ):
            best = m
    return best


def estimate_period(
    dp_lags: np.ndarray, *, min_length: int, max_length: int, gait: str = "biped", tolerance: float = 0.12
) -> PeriodEstimate | None:
    """Find the motion's cycle length from the lag profile (see module docs).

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
    if half is not None and half >= 2:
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


def select_loop(dp_lags: np.ndarray, *, fps: float, config: LoopConfig = LoopConfig()) -> Selection:
    """Pick the best loop from filtered distances in lag form.

    Parameters
    ----------
    dp_lags : (N, L + 1) ndarray of float32
        ``D'`` in lag form; NaN where invalid (garbage frames, clip ends), so
        every candidate lies in one run of usable frames.
    fps : float
    config : LoopConfig

    Returns
    -------
    Selection
        ``best`` is None only when no candidate fits the limits.
    """
    n = dp_lags.shape[0]
    lo, hi = config.length_limits(fps, n)
    hi = min(hi, dp_lags.shape[1] - 1)
    lag1 = dp_lags[:, 1] if dp_lags.shape[1] > 1 else np.full(n, np.nan, np.float32)
    period = (
        estimate_period(
            dp_lags, min_length=lo, max_length=hi, gait=config.gait, tolerance=config.period_tolerance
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
        return Selection(
            None,
            False,
            (),
            period,
            (lo, hi),
            config.max_seam,
            f"no loop of {lo}-{hi} frames fits the usable frames: {_room(lag1)}",
        )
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
    moves = bool(np.nanmax(period.profile) >= _MIN_MOTION) if np.isfinite(period.profile).any() else False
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


# ------------------------------------------------------------ compound loops
@dataclasses.dataclass(frozen=True)
class CompoundLoop:
    """Several primitive loops played as one (Video Textures sec. 3.5).

    Attributes
    ----------
    transitions : tuple of LoopCandidate
        The primitive loops (backward jumps stop -> start), in play order; the
        last one closes the cycle.
    length : int
        Frames in one pass: the sum of the primitive loops' lengths.
    cost : float
        The sum of their costs.
    frames : tuple of int
        Source frames in play order, ``length`` of them.
    """

    transitions: tuple[LoopCandidate, ...]
    length: int
    cost: float
    frames: tuple[int, ...]

    @property
    def worst_seam_ratio(self) -> float:
        return max(t.seam_ratio for t in self.transitions)


def schedule_transitions(loops) -> tuple[tuple[LoopCandidate, ...], tuple[int, ...]] | None:
    """Order primitive loops so that they play as one cycle, or None if they cannot.

    The loop with the latest ``stop`` is taken first; from its ``start`` the
    clip plays forward, taking each remaining jump at the first chance (the
    unused loop with the smallest ``stop`` not before the current frame),
    until it reaches the first loop's ``stop`` again and closes the cycle.
    Every loop must be used exactly once.

    Returns
    -------
    (transitions, frames) or None
    """
    loops = list(loops)
    if not loops:
        return None
    first = max(range(len(loops)), key=lambda k: (loops[k].stop, -loops[k].start))
    rest = loops[:first] + loops[first + 1 :]
    pos = loops[first].start
    order: list[LoopCandidate] = []
    frames: list[int] = []
    while rest:
        ahead = [c for c in rest if c.stop >= pos]
        if not ahead:
            return None
        nxt = min(ahead, key=lambda c: (c.stop, c.start))
        frames.extend(range(pos, nxt.stop + 1))
        order.append(nxt)
        rest.remove(nxt)
        pos = nxt.start
    if pos > loops[first].stop:
        return None
    frames.extend(range(pos, loops[first].stop + 1))
    order.append(loops[first])
    return tuple(order), tuple(frames)


def compound_loop(
    primitives, *, length: int, tolerance: int = 0, max_primitives: int = 24, keep: int = 6
) -> CompoundLoop | None:
    """The cheapest compound loop of a requested length, by dynamic programming.

    Parameters
    ----------
    primitives : sequence of LoopCandidate
        Candidate primitive loops (e.g. the best few of each length); the
        cheapest ``max_primitives`` are used, each any number of times.
    length : int
        Frames wanted in one pass.
    tolerance : int
        Accept lengths within this many frames of ``length``.
    keep : int
        Multisets kept per length in the table (the DP over (length,
        transitions) keeps the cheapest few, since some cannot be scheduled).

    Returns
    -------
    CompoundLoop or None
        None when no schedulable combination has that length.
    """
    if length < 2:
        raise ValueError(f"length must be >= 2, got {length!r}")
    prims = sorted(primitives, key=lambda c: c.cost)[:max_primitives]
    if not prims:
        return None
    top = length + tolerance
    # table[l] = cheapest multisets (cost, counts tuple) of total length l
    table: list[list[tuple[float, tuple[int, ...]]]] = [[] for _ in range(top + 1)]
    table[0] = [(0.0, ())]
    for total in range(1, top + 1):
        cands: dict[tuple[int, ...], float] = {}
        for k, p in enumerate(prims):
            if p.length > total:
                continue
            for cost, combo in table[total - p.length]:
                if combo and k < combo[-1]:
                    continue  # build each multiset in one (sorted) order
                new = combo + (k,)
                c = cost + p.cost
                if c < cands.get(new, np.inf):
                    cands[new] = c
        table[total] = sorted(((c, m) for m, c in cands.items()), key=lambda x: x[0])[:keep]
    best: CompoundLoop | None = None
    for total in range(max(2, length - tolerance), top + 1):
        for cost, combo in table[total]:
            scheduled = schedule_transitions([prims[k] for k in combo])
            if scheduled is None:
                continue
            order, frames = scheduled
            if best is None or cost < best.cost:
                best = CompoundLoop(order, len(frames), float(cost), frames)
            break  # the cheapest schedulable multiset of this length
    return best
