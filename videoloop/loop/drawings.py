"""Drawn animation: find the cycle in distinct drawings, then map it back to frames.

A drawn character is shown as *drawings*, each held for a few frames ("on
twos": two frames a drawing at 24 fps), and a frame-rate conversion adds
more holds (a 3:2-like cadence) or *blended in-betweens* (a mix of two
drawings). Over raw frames the lag profile is blurred by the holds (a hold
is a step of zero, so "an ordinary step" means little) and a loop may cut a
hold in half. So:

1. :func:`split_drawings` labels every frame *held* (it repeats the one
   before) or *blended* (it lies between its neighbours, a mix of the two),
   the same rules :func:`videoloop.track.drawn_cadence` reports with; the
   other frames are *keys*, each the first frame of a new drawing;
2. :func:`select_drawn_loop` compares the keys' features only (one vector a
   drawing) and finds the cycle in drawings: the shortest lag at which the
   drawings repeat exactly (an animator's cycle), or else the lag profile's
   period (:func:`~videoloop.loop.period.estimate_period`, with the gait);
3. a loop of ``P`` drawings starting at drawing ``a`` is the frames from key
   ``a`` up to the frame before key ``a + P``: its length in frames is right
   for that start and its seam falls between two drawings. Starts are
   ranked by the seam in frames, so the holds' timing counts too; when one
   cycle of drawings does not repeat the raw frames exactly (a 9-drawing
   stride at 2.5 frames a drawing is 22 or 23 frames), the fewest whole
   cycles that do (45 frames) are taken, within the length limits.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..similarity import banded_distances, filter_lags
from ..track import held_and_blended
from .config import LoopCandidate, LoopConfig, PeriodEstimate, Selection
from .period import estimate_period, lag_profile

__all__ = ["Drawings", "DrawnCycle", "split_drawings", "select_drawn_loop"]

#: A lag repeats *exactly* when its median filtered distance is at most this
#: fraction of an ordinary step from drawing to drawing (and the raw frames
#: around a seam when they differ by at most this many drawing steps). Not
#: 0: a movie's compression leaves a near-zero residue (0.12 at h264 CRF 23
#: on the run on twos, against 0.54 for its nearest non-repeat).
EXACT = 0.25
#: Fewer distinct drawings than this: no cycle can be told from drawings.
_MIN_DRAWINGS = 8


@dataclasses.dataclass(frozen=True)
class Drawings:
    """Which frames start a new drawing.

    Attributes
    ----------
    keys : (D,) ndarray of int
        Row (frame) of each drawing's first unblended frame, increasing.
    held, blended : (N,) ndarray of bool
        Frames repeating the one before; frames mixing their neighbours.
    """

    keys: np.ndarray
    held: np.ndarray
    blended: np.ndarray

    @property
    def frames_per_drawing(self) -> float:
        return len(self.held) / max(1, len(self.keys))


def split_drawings(glimpses: np.ndarray) -> Drawings:
    """Label held frames and blended in-betweens; the rest are keys (new drawings).

    Parameters
    ----------
    glimpses : (N, d) ndarray of float
        A small copy of each consecutive whole frame (identical pixels give
        identical vectors; see :func:`videoloop.scan.glimpse`).

    Returns
    -------
    Drawings

    Examples
    --------
    >>> g = np.repeat(np.arange(5, dtype=np.float32), 2)[:, None] * np.ones((1, 3), np.float32)
    >>> split_drawings(g).keys.tolist()
    [0, 2, 4, 6, 8]
    """
    f = np.asarray(glimpses, np.float32)
    if len(f) < 3:
        return Drawings(np.arange(len(f)), np.zeros(len(f), bool), np.zeros(len(f), bool))
    held, blended = held_and_blended(f)
    # a blend that ends the clip's first frames cannot start a drawing either
    keys = np.flatnonzero(~held & ~blended)
    return Drawings(keys, held, blended)


@dataclasses.dataclass(frozen=True)
class DrawnCycle:
    """The cycle found in drawings and how it maps to frames (for the report).

    Attributes
    ----------
    drawings, held, blended : int
        Distinct drawings (keys), held frames and blended in-betweens analysed.
    frames_per_drawing : float
    cycle_drawings : int
        Drawings in one cycle of the motion.
    cycle_frames : float
        That cycle in frames (the mean over its starts: 22.5 for 9 drawings
        at 2.5 frames a drawing).
    exact : bool
        Whether the drawings repeat exactly after ``cycle_drawings``.
    loop_drawings, loop_frames : int
        The loop's length in drawings and in frames.
    raw_repeat : bool
        Whether the loop's raw frames repeat exactly (the seam in frames is
        as small as a hold).
    first_drawing : int
        Index (among the keys) of the loop's first drawing.
    """

    drawings: int
    held: int
    blended: int
    frames_per_drawing: float
    cycle_drawings: int
    cycle_frames: float
    exact: bool
    loop_drawings: int
    loop_frames: int
    raw_repeat: bool
    first_drawing: int

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _median_profile(lags: np.ndarray) -> np.ndarray:
    """The median of ``D'`` at each lag, in units of the median step (NaN where no pair)."""
    lag1 = lags[:, 1] if lags.shape[1] > 1 else np.array([np.nan])
    v = lag1[np.isfinite(lag1)]
    scale = float(np.median(v)) if v.size and np.median(v) > 0 else 1.0
    with np.errstate(all="ignore"):
        valid = np.isfinite(lags)
        out = np.full(lags.shape[1], np.nan)
        for lag in np.flatnonzero(valid.any(axis=0)):
            out[lag] = np.median(lags[valid[:, lag], lag]) / scale
    return out


def _frame_candidates(
    dp_lags: np.ndarray,
    lag1: np.ndarray,
    keys: np.ndarray,
    cycle: int,
    lo: int,
    hi: int,
    kind: str,
    raw: tuple[np.ndarray, float, int],
) -> list[tuple[LoopCandidate, float]]:
    """Loops of ``cycle`` drawings, each from a key to the frame before the key ``cycle`` later.

    Each with its raw seam error (see :func:`_raw_seam`); those whose raw
    frames repeat exactly first, then by seam ratio.
    """
    out = []
    for a in range(len(keys) - cycle):
        s, length = int(keys[a]), int(keys[a + cycle] - keys[a])
        if not lo <= length <= hi or length >= dp_lags.shape[1] or s + length >= dp_lags.shape[0]:
            continue
        cost = float(dp_lags[s, length])
        steps = lag1[s : s + length - 1]
        steps = steps[np.isfinite(steps)]
        if not np.isfinite(cost) or steps.size < length - 1 or not np.median(steps) > 0:
            continue
        cand = LoopCandidate(s, s + length - 1, length, cost, cost / float(np.median(steps)), kind)
        out.append((cand, _raw_seam(*raw, s, length)))
    out.sort(key=lambda cr: (cr[1] > EXACT, cr[0].seam_ratio, cr[0].cost))
    return out


def _raw_seam(features: np.ndarray, scale: float, reach: int, start: int, length: int) -> float:
    """The largest raw-frame difference across the seam, in drawing steps.

    Frames ``start + j`` against ``start + length + j`` for ``|j| <= reach``
    (a hold and more on each side, where they exist): 0 when the holds'
    timing repeats too, not only the drawings (the filtered seam cost can
    miss a hold one frame short right after the seam).
    """
    n = len(features)
    j = np.arange(max(-reach, -start), min(reach, n - 1 - start - length) + 1)
    if j.size == 0:
        return float("inf")
    d = np.linalg.norm(features[start + j] - features[start + length + j], axis=1)
    return float(d.max() / scale)


def select_drawn_loop(
    dp_lags: np.ndarray,
    features: np.ndarray,
    drawings: Drawings,
    *,
    fps: float,
    config: LoopConfig | None = None,
    usable: np.ndarray | None = None,
    legs: np.ndarray | None = None,
    crossing: bool | None = None,
    m: int = 2,
    what: str = "drawn animation analysed over its",
) -> tuple[Selection, DrawnCycle] | None:
    """The loop of a drawn animation, found over its distinct drawings (see module docs).

    Parameters
    ----------
    dp_lags : (N, L + 1) ndarray of float32
        ``D'`` of every frame in lag form (the seam in frames is read there).
    features : (N, d) ndarray of float32
        Every frame's feature vector; only the keys' are compared.
    drawings : Drawings
    fps : float
    config : LoopConfig
        The length limits stay in frames; ``gait``, ``cycles`` and
        ``max_seam`` apply as for live footage.
    usable : (N,) ndarray of bool, optional
    legs : (N, d2) ndarray of float32, optional
        The legs' silhouettes (the step-or-stride decision, in drawings).
    crossing : bool, optional
    m : int
        Half-width of the diagonal filter (in drawings here).
    what : str
        How the period's choice text names what was analysed (a GIF whose held drawings are stored
        once says so).

    Returns
    -------
    (Selection, DrawnCycle) or None
        None when there are too few drawings or no cycle of drawings fits
        the limits (the caller then selects over every frame).
    """
    config = LoopConfig() if config is None else config
    n = dp_lags.shape[0]
    usable = np.ones(n, bool) if usable is None else np.asarray(usable, bool)
    keys = drawings.keys
    if len(keys) < _MIN_DRAWINGS:
        return None
    lo, hi = config.length_limits(fps, n)
    hi = min(hi, dp_lags.shape[1] - 1)
    per = drawings.frames_per_drawing
    gaps = np.diff(keys)
    lo_d = max(2, int(lo // max(1.0, float(gaps.max()))))
    hi_d = min(len(keys) - 1, int(math.ceil(hi / max(1.0, float(gaps.min())))))
    if hi_d < lo_d:
        return None
    # a drawing is usable when all its frames are
    until = np.append(keys[1:], n)
    ok = np.array([usable[a:b].all() for a, b in zip(keys, until)])
    draw_lags = filter_lags(banded_distances(features[keys], max_lag=hi_d + 1, valid=ok), m=m)
    shape = (
        None if legs is None else filter_lags(banded_distances(legs[keys], max_lag=hi_d + 1, valid=ok), m=m)
    )
    est = estimate_period(
        draw_lags,
        min_length=lo_d,
        max_length=hi_d,
        gait=config.gait,
        tolerance=config.period_tolerance,
        shape_lags=shape,
        crossing=crossing,
    )
    med = _median_profile(draw_lags)
    exact = [lag for lag in range(lo_d, hi_d + 1) if np.isfinite(med[lag]) and med[lag] <= EXACT]
    if not exact and est is None:
        return None
    lag1 = dp_lags[:, 1] if dp_lags.shape[1] > 1 else np.full(n, np.nan, np.float32)
    f = np.asarray(features, np.float32)
    jumps = np.linalg.norm(f[keys[1:]] - f[keys[:-1]], axis=1)
    scale = float(np.median(jumps)) if np.median(jumps) > 0 else 1.0
    raw = (f, scale, int(gaps.max()) + 1)
    k0 = config.cycles
    name = "cycle" if k0 == 1 else f"{k0} cycles"
    # the exact repeat first; when its frames do not fit the length limits, the lag profile's period
    options = [(exact[0], True)] if exact else []
    if est is not None and (not exact or est.period_frames != exact[0]):
        options.append((est.period_frames, False))
    main, cycle, too_long = [], 0, ""
    for cycle, is_exact in options:
        main = _frame_candidates(dp_lags, lag1, keys, k0 * cycle, lo, hi, name, raw)
        if main:
            break
        if is_exact:
            too_long = (
                f"; the drawings repeat exactly every {cycle}, but no loop of them fits {lo}-{hi} frames"
            )
    if not main:
        return None
    exact = [cycle] if exact and cycle == exact[0] else []
    (best, best_raw), note = main[0], ""
    # the fewest whole cycles whose raw frames repeat exactly (the holds' timing too)
    k = k0
    while best_raw > EXACT and (k + k0) * cycle <= hi_d:
        k += k0
        more = _frame_candidates(dp_lags, lag1, keys, k * cycle, lo, hi, f"{k} cycles", raw)
        if more and more[0][1] <= EXACT:
            best, best_raw = more[0]
            note = (
                f"one cycle of {cycle} drawings is {main[0][0].length} frames, where the holds' timing "
                f"does not repeat (a raw-frame jump of {main[0][1]:.2f} drawing steps at the seam); the raw "
                f"frames repeat exactly after {k} cycles, {best.length} frames"
            )
            break
    pool = {"2 cycles": _frame_candidates(dp_lags, lag1, keys, 2 * cycle, lo, hi, "2 cycles", raw)}
    if not note and k0 == 1 and pool["2 cycles"]:
        two, two_raw = pool["2 cycles"][0]
        if two.seam_ratio < config.two_cycle_gain * best.seam_ratio:
            (best, best_raw), note = (two, two_raw), "two cycles are clearly better than one"
    step_d = None if exact or est is None or est.step_frames is None else est.step_frames
    if step_d:
        pool["half cycle (legs swapped)"] = _frame_candidates(
            dp_lags, lag1, keys, step_d, lo, hi, "half cycle (legs swapped)", raw
        )
    pools = [[c for c, _ in cands] for cands in (*pool.values(), main[1:])]
    alts = _alternatives(best, pools, config.alternatives)
    spans = keys[cycle:] - keys[:-cycle]
    cycle_frames = float(np.mean(spans))
    first = int(np.searchsorted(keys, best.start))
    loop_d = int(np.searchsorted(keys, best.stop + 1) - first)
    facts = DrawnCycle(
        drawings=len(keys),
        held=int(drawings.held.sum()),
        blended=int(drawings.blended.sum()),
        frames_per_drawing=round(per, 3),
        cycle_drawings=int(cycle),
        cycle_frames=round(cycle_frames, 3),
        exact=bool(exact),
        loop_drawings=loop_d,
        loop_frames=best.length,
        raw_repeat=bool(best_raw <= EXACT),
        first_drawing=first,
    )
    how = (
        f"the drawings repeat exactly every {cycle}"
        if exact
        else f"in drawings, {est.choice}" + ("" if cycle == est.period_frames else f"; cycle {cycle}")
    )
    choice = (
        f"{what} {len(keys)} distinct drawings ({per:.2f} frames a drawing: "
        f"{facts.held} held frames and {facts.blended} blended in-betweens collapsed); {how}: a cycle of "
        f"{cycle} drawings is {cycle_frames:.2f} frames; the loop is {loop_d} drawings, {best.length} frames, "
        f"from drawing {first} (frame {best.start}), its seam between two drawings"
    )
    if note:
        choice += "; " + note
    choice += too_long
    prof = lag_profile(dp_lags)
    shown = np.full_like(prof, np.nan)
    shown[2 : hi + 1] = prof[2 : hi + 1]
    minima = tuple(sorted({int(round(p * per)) for p in (est.minima if est is not None else ())}))
    period = PeriodEstimate(
        period_frames=int(round(cycle_frames)),
        step_frames=None if not step_d else int(round(step_d * per)),
        minima=minima,
        profile=shown,
        choice=choice,
        drawings=facts.as_dict(),
    )
    if best.seam_ratio > config.max_seam:
        verdict = f"best seam ratio {best.seam_ratio:.2f} is over the threshold {config.max_seam:.2f}"
    elif not exact and not est.minima:
        verdict = "nothing repeats: the lag profile of the drawings has no minimum"
    else:
        verdict = ""
    return Selection(best, not verdict, alts, period, (lo, hi), config.max_seam, verdict), facts


def _alternatives(best: LoopCandidate, pools: list, limit: int) -> tuple[LoopCandidate, ...]:
    """The best of each kind first, then the rest; none overlapping ``best`` or each other."""
    alts: list[LoopCandidate] = []

    def clash(c):
        return any(
            abs(c.start - o.start) < max(3, o.length // 3) and abs(c.length - o.length) <= 2
            for o in [best, *alts]
        )

    for cands in pools[:-1]:
        for c in cands:
            if len(alts) >= limit:
                break
            if not clash(c):
                alts.append(c)
                break
    for c in pools[-1]:
        if len(alts) >= limit:
            break
        if not clash(c):
            alts.append(c)
    return tuple(alts)
