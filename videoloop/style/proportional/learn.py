"""Learning an emotion's matrix of proportional values from a neutral and an emotional walk.

:func:`learn_proportional` measures both walks at the five key poses of
their steps (:func:`~.measure.measure_walk`) and keeps, per step foot and key
pose, the neutral and the emotional values of the fifteen position variables
(so their difference, the emotion's offset, is in proportions of the body),
the five rotation offsets (walk-frame rotation vectors, degrees), and the
timing: step duration and step length of both walks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from ...mocap.body import find_body
from ...mocap.motion import Motion
from .conceptual import classify_walk
from .measure import FEET, WalkMeasurement, measure_walk
from .variables import KEY_POSES, POSITION_VARIABLES, ROTATION_VARIABLES, rotation_offsets

__all__ = ["Timing", "check_ratio", "ProportionalPreset", "learn_proportional", "METHOD"]

#: The ``method`` of a proportional preset.
METHOD = "proportional"


def check_ratio(ratio: float, what: str = "the step-duration ratio") -> float:
    """``ratio`` if it is within :attr:`Timing.RATIO_RANGE`, else ValueError naming ``what``."""
    lo, hi = Timing.RATIO_RANGE
    if not lo <= ratio <= hi:
        raise ValueError(f"{what} must be in {lo:g}..{hi:g}, got {ratio!r}")
    return ratio


@dataclass(frozen=True)
class Timing:
    """Step duration (s) and step length (leg lengths) of the neutral and the emotional walk.

    Raises
    ------
    ValueError
        A value that is not a positive finite number, or a step-duration
        ratio outside :attr:`RATIO_RANGE`.
    """

    #: Accepted step-duration ratio styled / neutral (``timing.ratio`` of every preset, either
    #: method, checked when one is read or a blend is made): beyond 0.1 .. 10 a walk would be
    #: resampled to ten times its length or more (a ratio of 1e6 took 8 GB).
    RATIO_RANGE: ClassVar[tuple[float, float]] = (0.1, 10.0)

    neutral_step_s: float
    styled_step_s: float
    neutral_step_length: float
    styled_step_length: float

    def __post_init__(self):
        for f in ("neutral_step_s", "styled_step_s", "neutral_step_length", "styled_step_length"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"timing.{f} must be a positive number, got {v!r}")
        check_ratio(self.ratio, "timing.ratio")

    @property
    def ratio(self) -> float:
        """Step-duration ratio styled / neutral (> 1: slower cadence)."""
        return self.styled_step_s / self.neutral_step_s

    @property
    def stride_scale(self) -> float:
        """Step-length ratio styled / neutral."""
        return self.styled_step_length / self.neutral_step_length

    @property
    def speed_ratio(self) -> float:
        """Speed ratio styled / neutral (``stride_scale / ratio``)."""
        return self.stride_scale / self.ratio


@dataclass(frozen=True, eq=False)
class ProportionalPreset:
    """An emotion as proportional values at the key poses (Romeo et al.).

    Parameters
    ----------
    name : str
    neutral, styled : dict of {'left', 'right'} to (5, 15) ndarray
        Position variables (:data:`POSITION_VARIABLES`) at the key poses
        (:data:`KEY_POSES`) of left steps and right steps.
    rotations : dict of {'left', 'right'} to (5, 5, 3) ndarray
        Rotation offsets (:data:`ROTATION_VARIABLES`), rotation vectors in degrees.
    phases : dict of {'left', 'right'} to (5,) ndarray
        Where the emotional walk's key poses fall in its steps (0..1).
    timing : Timing
    source : dict
        The source files, their measures and step counts, a licence.
    conceptual : dict
        The four-pose classification of both walks
        (:func:`~.conceptual.classify_walk`).
    """

    name: str
    neutral: dict
    styled: dict
    rotations: dict
    phases: dict
    timing: Timing
    source: dict = field(default_factory=dict)
    conceptual: dict = field(default_factory=dict)

    method = METHOD

    @property
    def timing_ratio(self) -> float:
        """Step-duration ratio (as the keyframe presets have it)."""
        return self.timing.ratio

    @property
    def channels(self) -> tuple[str, ...]:
        """The variables the preset holds (positions, then rotations)."""
        return POSITION_VARIABLES + ROTATION_VARIABLES

    def offsets(self, foot: str) -> np.ndarray:
        """``(5, 15)`` position offsets styled - neutral at the key poses of ``foot``'s steps."""
        return self.styled[foot] - self.neutral[foot]


def _describe(m: Motion, path, meas: WalkMeasurement) -> dict:
    return {
        "name": m.name or (Path(path).stem if path else ""),
        "path": str(path) if path is not None else None,
        "frames": m.n_frames,
        "fps": m.fps,
        "steps": {f: sum(1 for s, _ in meas.steps if s.foot == f) for f in FEET},
        "measures": {
            k: round(float(v), 4) if isinstance(v, (int, float)) else v
            for k, v in vars(meas.measures).items()
        },
        "step_s": round(meas.step_s, 4),
        "step_length": round(meas.step_length, 4),
    }


def _fill(values: dict, other: str) -> None:
    """A walk with steps of one foot only lends that foot's values to the other."""
    for f in FEET:
        if np.isnan(values[f]).any():
            values[f] = values[other if f != other else f].copy()


def learn_proportional(
    neutral: Motion,
    styled: Motion,
    *,
    name: str,
    neutral_path=None,
    styled_path=None,
    licence: str | None = None,
    joint_map=None,
) -> ProportionalPreset:
    """Learn an emotion from a neutral walk and an emotional walk of the same performer.

    ``joint_map`` (a :class:`videoloop.mocap.skeletons.JointMap`) names joints
    the finder cannot, on both skeletons.

    Returns
    -------
    ProportionalPreset
        A new object; the motions are not changed.

    Raises
    ------
    ValueError
        Either walk has no usable step, or a skeleton is not a biped's.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> n = synthetic_walk(n_strides=4).motion
    >>> p = learn_proportional(n, n, name="same")
    >>> float(abs(p.offsets("left")).max()) < 1e-9, p.timing.ratio
    (True, 1.0)
    """

    mn = measure_walk(neutral, body=find_body(neutral.skeleton, joint_map=joint_map))
    ms = measure_walk(styled, body=find_body(styled.skeleton, joint_map=joint_map))
    for meas in (mn, ms):
        have = [f for f in FEET if not np.isnan(meas.values[f]).any()]
        _fill(meas.values, have[0])
        if len(have) == 1:
            meas.orientations[FEET[1 - FEET.index(have[0])]] = meas.orientations[have[0]]
    rotations = {
        f: rotation_offsets(mn.orientations[f], ms.orientations[f]).reshape(len(KEY_POSES), -1, 3)
        for f in FEET
    }
    source = {
        "neutral": _describe(neutral, neutral_path, mn),
        "styled": _describe(styled, styled_path, ms),
        "licence": licence,
        "pairs": min(len(mn.steps), len(ms.steps)),
    }
    return ProportionalPreset(
        name=name,
        neutral={f: mn.values[f] for f in FEET},
        styled={f: ms.values[f] for f in FEET},
        rotations=rotations,
        phases={f: ms.phases[f] for f in FEET},
        timing=Timing(mn.step_s, ms.step_s, mn.step_length, ms.step_length),
        source=source,
        conceptual={
            "neutral": classify_walk(
                neutral, body=find_body(neutral.skeleton, joint_map=joint_map)
            ).to_dict(),
            "styled": classify_walk(styled, body=find_body(styled.skeleton, joint_map=joint_map)).to_dict(),
        },
    )
