"""A walk measured at its key poses: the matrix of proportional values, per step foot.

:func:`measure_walk` finds the steps of a walk, takes the fifteen position
variables and the segment orientations at the five key poses of each step,
and averages them over the steps that start with the same foot (left steps
and right steps are kept apart, so an asymmetric walk - a limp - keeps its
asymmetry). It also measures the walk's timing: step duration and the
hips' travel per step in leg lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ...mocap.body import BodyMap, Measurements, find_body, measure
from ...mocap.conventions import UP_AXIS
from ...mocap.gait import Step, analyse_gait
from ...mocap.motion import Motion, forward_kinematics
from .variables import (
    KEY_POSES,
    WalkFrame,
    key_frames,
    position_variables,
    segment_rotations,
    usable_steps,
    walk_frame,
)

__all__ = ["FEET", "WalkMeasurement", "measure_walk", "walk_steps"]

FEET: tuple[str, ...] = ("left", "right")


@dataclass(frozen=True, eq=False)
class WalkMeasurement:
    """A walk's proportional values at its key poses.

    Parameters
    ----------
    values : dict of {'left', 'right'} to (5, 15) ndarray
        Mean position variables at the five key poses of the steps starting
        with that foot (NaN when the walk has no such step).
    orientations : dict of {'left', 'right'} to dict of str to (5, 3, 3) ndarray
        Mean walk-frame segment orientations at the key poses.
    phases : dict of {'left', 'right'} to (5,) ndarray
        Mean position of each key pose within its step (0 contact .. 1 second contact).
    steps : tuple of (Step, (5,) tuple of int)
        The steps measured and their key frames.
    measures : Measurements
    step_s : float
        Median step duration, seconds.
    step_length : float
        Median travel of the hips over a step, leg lengths.
    frame : WalkFrame
    """

    values: dict
    orientations: dict
    phases: dict
    steps: tuple
    measures: Measurements
    step_s: float
    step_length: float
    frame: WalkFrame

    @property
    def speed(self) -> float:
        """Average speed, leg lengths per second."""
        return self.step_length / self.step_s


def walk_steps(motion: Motion, body: BodyMap, positions: np.ndarray) -> list[tuple[Step, tuple]]:
    """The usable steps of a walk with their five key frames."""
    gait = analyse_gait(motion, body=body)
    h = positions[:, body.hips, UP_AXIS]
    return [(s, key_frames(s, h)) for s in usable_steps(gait, motion.n_frames)]


def _mean_rotation(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).mean().as_matrix()


def measure_walk(
    motion: Motion,
    *,
    body: BodyMap | None = None,
    steps: list | None = None,
) -> WalkMeasurement:
    """Measure a walk's proportional variables at the key poses of its steps.

    Parameters
    ----------
    motion : Motion
    body : BodyMap, optional
    steps : list of (Step, (5,) tuple of int), optional
        Steps and key frames to measure at (default: found by the gait
        analysis; give another walk's to measure an edit of it at the same frames).

    Raises
    ------
    ValueError
        No usable step (not a walk, or too short).
    """
    body = body or find_body(motion.skeleton)
    fk = forward_kinematics(motion)
    P = fk.positions
    steps = walk_steps(motion, body, P) if steps is None else list(steps)
    if not steps:
        raise ValueError(
            f"{motion.name or 'the motion'}: no walking steps found (the proportional model needs a walk "
            "with at least one step from one foot's strike to the other's)"
        )
    m = measure(motion, body=body)
    step_frames = float(np.median([s.frames for s, _ in steps]))
    frame = walk_frame(P, body, fps=motion.fps, step_frames=step_frames)
    V = position_variables(P, body, frame, m)
    segs = segment_rotations(fk.rotations, body, frame)
    values, orients, phases = {}, {}, {}
    for foot in FEET:
        mine = [k for s, k in steps if s.foot == foot]
        if not mine:
            values[foot] = np.full((len(KEY_POSES), V.shape[1]), np.nan)
            orients[foot] = {k: np.tile(np.eye(3), (len(KEY_POSES), 1, 1)) for k in segs}
            phases[foot] = np.linspace(0, 1, len(KEY_POSES))
            continue
        idx = np.array(mine)  # (n_steps, 5)
        values[foot] = V[idx].mean(axis=0)
        orients[foot] = {
            k: np.stack([_mean_rotation(R[idx[:, i]]) for i in range(len(KEY_POSES))])
            for k, R in segs.items()
        }
        phases[foot] = ((idx - idx[:, :1]) / np.maximum(idx[:, -1:] - idx[:, :1], 1)).mean(axis=0)
    horiz = [a for a in range(3) if a != UP_AXIS]
    travel = [np.linalg.norm(P[e, body.hips, horiz] - P[c, body.hips, horiz]) for s, (c, _, _, _, e) in steps]
    return WalkMeasurement(
        values=values,
        orientations=orients,
        phases=phases,
        steps=tuple(steps),
        measures=m,
        step_s=step_frames * motion.frame_time_s,
        step_length=float(np.median(travel)) / m.leg_length,
        frame=frame,
    )
