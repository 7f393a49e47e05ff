"""Compound loops (Video Textures): primitive loops scheduled into one longer loop of a given length."""

from __future__ import annotations

import dataclasses

import numpy as np

from .config import LoopCandidate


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


#: A primitive loop counts as whole strides when its length is within this fraction of the cycle
#: (at least one frame) of a whole number of cycles.
STRIDE_TOLERANCE = 0.06


def whole_strides(length: int, period_frames: float, *, tolerance: float = STRIDE_TOLERANCE) -> bool:
    """Whether a loop of ``length`` frames is a whole number (>= 1) of cycles of ``period_frames``.

    A loop of half a walk cycle swaps the legs at its seam: a compound loop
    must be built from primitive loops that obey the same stride rule as a
    plain loop.

    Examples
    --------
    >>> whole_strides(38, 38.2), whole_strides(77, 38.2), whole_strides(20, 41), whole_strides(60, 41)
    (True, True, False, False)
    """
    k = round(length / period_frames)
    return k >= 1 and abs(length - k * period_frames) <= max(1.0, tolerance * period_frames)


def stride_lengths_near(length: int, period_frames: float) -> tuple[int, ...]:
    """The whole-stride lengths (k cycles, rounded) just below and above ``length``.

    Examples
    --------
    >>> stride_lengths_near(96, 38), stride_lengths_near(20, 41)
    ((76, 114), (41,))
    """
    k = length / period_frames
    out = sorted({max(1, int(k)), max(1, int(k) + 1)})
    return tuple(round(n * period_frames) for n in out if round(n * period_frames) != length)


def compound_loop(
    primitives,
    *,
    length: int,
    tolerance: int = 0,
    max_primitives: int = 24,
    keep: int = 6,
    period_frames: float | None = None,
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
    period_frames : float, optional
        The motion's cycle (a biped's stride): only primitive loops of whole
        cycles are used (:func:`whole_strides`), so that no jump swaps the
        legs. None uses every primitive.

    Returns
    -------
    CompoundLoop or None
        None when no schedulable combination has that length.
    """
    if length < 2:
        raise ValueError(f"length must be >= 2, got {length!r}")
    if period_frames is not None:
        primitives = [c for c in primitives if whole_strides(c.length, period_frames)]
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
