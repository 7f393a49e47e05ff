"""The loop stage's settings and results: :class:`LoopConfig`, candidates, the period, the selection."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: ``LoopConfig.gait`` choices.
GAITS = ("auto", "biped", "any")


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
    gait : {'auto', 'biped', 'any'}
        ``'biped'``: the cycle is a whole stride (two steps); ``'any'``: the
        first repeat is the cycle; ``'auto'``: decided from the motion (see
        :func:`videoloop.loop.estimate_period`).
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
    gait: str = "auto"
    max_seam: float = 1.5
    alternatives: int = 4
    period_tolerance: float = 0.12
    two_cycle_gain: float = 0.7

    def __post_init__(self):
        if self.gait not in GAITS:
            raise ValueError(f"gait must be one of {GAITS}, got {self.gait!r}")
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

    @classmethod
    def from_limits(cls, min_length=None, max_length=None, **fields) -> LoopConfig:
        """A config from length limits as a user gives them: frames or seconds.

        Parameters
        ----------
        min_length, max_length : (unit, number), optional
            ``('s', 0.4)`` for seconds, ``('f', 12)`` for frames (``--min-length 0.4s``).
            A limit in seconds given alone moves the other default just enough
            to stay consistent (``--min-length 5s`` raises the 4 s maximum to 5 s).
        **fields
            Any other :class:`LoopConfig` field.

        >>> LoopConfig.from_limits(min_length=("s", 5.0)).max_seconds
        5.0
        >>> LoopConfig.from_limits(max_length=("f", 30)).max_length
        30
        """
        kw = dict(fields)
        for name, value, other in (("min", min_length, max_length), ("max", max_length, min_length)):
            if value is None:
                continue
            unit, number = value
            if unit == "s":
                kw[f"{name}_seconds"] = number
                if other is None and name == "min":
                    kw["max_seconds"] = max(cls.max_seconds, number)
                if other is None and name == "max":
                    kw["min_seconds"] = min(cls.min_seconds, number)
            else:
                kw[f"{name}_length"] = int(number)
        return cls(**kw)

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
    drawings : dict, optional
        For drawn animation found over its distinct drawings: the cycle in
        drawings and in frames (:meth:`videoloop.loop.drawings.DrawnCycle.as_dict`).
    """

    period_frames: int
    step_frames: int | None
    minima: tuple[int, ...]
    profile: np.ndarray
    choice: str
    drawings: dict | None = None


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


def thesis_line(total_frames: int, loop: LoopCandidate) -> str:
    """The thesis' summary: ``Total frames: 131, best frames: 88-55, range: 33``.

    The thesis names a loop by its transition, from the last frame back to the
    first, and its range as their difference.

    >>> thesis_line(131, LoopCandidate(55, 88, 34, 1.0, 0.9))
    'Total frames: 131, best frames: 88-55, range: 33'
    """
    return f"Total frames: {total_frames}, best frames: {loop.stop}-{loop.start}, range: {loop.stop - loop.start}"
