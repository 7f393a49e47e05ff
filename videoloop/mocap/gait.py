"""Gait analysis of a mocap walk: foot contacts, steps, key poses, the cycle.

A foot is in contact while its ankle or toe is near its lowest height and
nearly still. A *step* runs from one foot's heel strike to the other's. Each
step has the four key poses of Williams' walk (as used by Angare & De
Martino): **contact** (the front foot strikes), **down** (pelvis lowest,
between contact and passing), **passing** (the swing foot passes the planted
one), **up** (pelvis highest, between passing and the next contact). The
walk's cycle (one stride, two steps) is chosen by the same selection as for
video, :func:`videoloop.loop.best_loop_from_features`, on
:func:`~videoloop.mocap.pose.pose_features`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_closing, binary_opening

from .body import BodyMap, find_body, measure
from .conventions import UP_AXIS
from .motion import Motion, forward_kinematics
from .pose import pose_features, travel_direction

__all__ = [
    "GaitConfig",
    "FootContacts",
    "Step",
    "Gait",
    "KEY_POSES",
    "foot_contacts",
    "find_steps",
    "analyse_gait",
    "walk_cycle",
]

#: The key poses of a step, in order.
KEY_POSES: tuple[str, ...] = ("contact", "down", "passing", "up")


@dataclass(frozen=True)
class GaitConfig:
    """Thresholds of the contact detector.

    Parameters
    ----------
    height_tol : float
        A foot point is down while within this fraction of the leg length of
        its own lowest height (its 5th percentile over the clip).
    speed_tol : float
        ... and moving slower than this many leg lengths per second
        (horizontally).
    min_run_s : float
        Contacts and gaps shorter than this (seconds) are removed.
    """

    height_tol: float = 0.04
    speed_tol: float = 0.35
    min_run_s: float = 0.07


@dataclass(frozen=True, eq=False)
class FootContacts:
    """Per-frame foot contacts.

    Parameters
    ----------
    left, right : (T,) ndarray of bool
        True where the foot is planted.
    """

    left: np.ndarray
    right: np.ndarray

    def strikes(self, foot: str) -> np.ndarray:
        """Frames where ``foot`` ('left' or 'right') touches down (a contact starts after a gap)."""
        c = {"left": self.left, "right": self.right}[foot]
        return np.flatnonzero(c[1:] & ~c[:-1]) + 1


@dataclass(frozen=True)
class Step:
    """One step: ``foot`` strikes at ``contact``; key poses follow; the other foot strikes at ``end``."""

    foot: str
    contact: int
    down: int
    passing: int
    up: int
    end: int

    @property
    def frames(self) -> int:
        """Duration in frames (``end - contact``)."""
        return self.end - self.contact

    def key_frames(self) -> tuple[int, int, int, int]:
        """``(contact, down, passing, up)``."""
        return (self.contact, self.down, self.passing, self.up)


@dataclass(frozen=True, eq=False)
class Gait:
    """The gait of a walk.

    Parameters
    ----------
    contacts : FootContacts
    steps : tuple of Step
    step_frames : float
        Median step duration, frames (nan when no step).
    stride_frames : float
        Twice ``step_frames``: the expected cycle length.
    """

    contacts: FootContacts
    steps: tuple
    step_frames: float
    stride_frames: float


def _clean(mask: np.ndarray, n: int) -> np.ndarray:
    if n < 1 or mask.size == 0:
        return mask
    s = np.ones(2 * n + 1, dtype=bool)
    pad = 2 * n + 1
    m = np.pad(mask, pad, mode="edge")
    m = binary_closing(binary_opening(m, structure=s), structure=s)
    return m[pad:-pad]


def _foot_points(body: BodyMap, side: str):
    leg = body.left_leg if side == "left" else body.right_leg
    return [leg.foot] + ([leg.toe] if leg.toe is not None else [])


def foot_contacts(
    motion: Motion,
    *,
    config: GaitConfig = GaitConfig(),
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
) -> FootContacts:
    """Detect foot contacts from the height and horizontal speed of ankles and toes.

    Parameters
    ----------
    motion : Motion
    config : GaitConfig
    body : BodyMap, optional
    positions : (T, J, 3) ndarray, optional
        Precomputed world positions.

    Returns
    -------
    FootContacts

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=2)
    >>> c = foot_contacts(w.motion)
    >>> c.strikes("left").tolist(), c.strikes("right").tolist()
    ([36], [18, 54])
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    leg = measure(motion, body=body).leg_length
    fps = motion.fps
    n = max(0, int(round(config.min_run_s * fps / 2)))
    out = {}
    for side in ("left", "right"):
        down = np.zeros(len(P), dtype=bool)
        for j in _foot_points(body, side):
            h = P[:, j, UP_AXIS]
            low = np.percentile(h, 5)
            horiz = np.delete(P[:, j], UP_AXIS, axis=1)
            speed = (
                np.linalg.norm(np.gradient(horiz, axis=0), axis=1) * fps if len(P) > 1 else np.zeros(len(P))
            )
            down |= (h - low < config.height_tol * leg) & (speed < config.speed_tol * leg)
        out[side] = _clean(down, n)
    return FootContacts(left=out["left"], right=out["right"])


def find_steps(
    motion: Motion,
    contacts: FootContacts,
    *,
    body: BodyMap | None = None,
    positions: np.ndarray | None = None,
) -> tuple[Step, ...]:
    """The steps of a walk and their key poses.

    Steps run from one heel strike to the next strike of the other foot;
    strikes of the same foot in a row (a shuffle) end no step.

    Returns
    -------
    tuple of Step
        In time order; empty when fewer than two alternating strikes.
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    strikes = sorted(
        [(int(f), "left") for f in contacts.strikes("left")]
        + [(int(f), "right") for f in contacts.strikes("right")]
    )
    hips_h = P[:, body.hips, UP_AXIS]
    steps = []
    for (c, foot), (e, other) in zip(strikes, strikes[1:]):
        if foot == other or e - c < 3:
            continue
        stance = (body.left_leg if foot == "left" else body.right_leg).foot
        swing = (body.right_leg if foot == "left" else body.left_leg).foot
        fwd = travel_direction(P, body, start=c, stop=e + 1)
        ahead = (P[c : e + 1, swing] - P[c : e + 1, stance]) @ fwd  # < 0 behind, > 0 in front
        cross = np.flatnonzero((ahead[:-1] < 0) & (ahead[1:] >= 0))
        if cross.size:
            k = cross[0]
            passing = c + k + (1 if abs(ahead[k + 1]) < abs(ahead[k]) else 0)
        else:
            passing = c + int(np.argmin(np.abs(ahead)))
        passing = int(min(max(passing, c + 1), e - 1))
        down = c + int(np.argmin(hips_h[c : passing + 1]))
        up = passing + int(np.argmax(hips_h[passing : e + 1]))
        up = min(up, e - 1)
        steps.append(Step(foot=foot, contact=c, down=down, passing=passing, up=up, end=e))
    return tuple(steps)


def analyse_gait(motion: Motion, *, config: GaitConfig = GaitConfig(), body: BodyMap | None = None) -> Gait:
    """Contacts, steps with key poses, and step / stride durations of a walk.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> g = analyse_gait(synthetic_walk(n_strides=3, stride_frames=40).motion)
    >>> [s.key_frames() for s in g.steps[:2]], g.stride_frames
    ([(20, 25, 32, 36), (40, 45, 52, 56)], 40.0)
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    contacts = foot_contacts(motion, config=config, body=body, positions=P)
    steps = find_steps(motion, contacts, body=body, positions=P)
    step_frames = float(np.median([s.frames for s in steps])) if steps else float("nan")
    return Gait(contacts=contacts, steps=steps, step_frames=step_frames, stride_frames=2 * step_frames)


def walk_cycle(
    motion: Motion,
    *,
    min_length: int | None = None,
    max_length: int | None = None,
    gait: Gait | None = None,
    config=None,
    m: int = 2,
):
    """The walk's seamless cycle, chosen by the video-looping selection on pose features.

    When no limits are given and steps are found, the cycle is held to
    0.8 .. 1.25 times the stride (two steps), so that a half cycle (one step,
    legs swapped at the seam) cannot win. The selection runs with
    ``LoopConfig(gait='any')``: unlike silhouettes, pose features tell the
    legs apart, so the first repeat of the features is the stride itself.

    ``config`` (a :class:`~videoloop.loop.LoopConfig`) carries the user's
    seam threshold, cycles and length limits; its gait is always ``'any'``.

    Returns
    -------
    videoloop.loop.Selection
        ``.best`` is the cycle (a ``LoopCandidate``: start..stop inclusive,
        length, seam ratio), ``.good`` whether its seam is good enough.

    Raises
    ------
    videoloop.errors.NoLoopFound
        From the selection, when no candidate fits.
    """
    from ..loop import LoopConfig, best_loop_from_features

    config = config or LoopConfig()
    if min_length is None and max_length is None:
        min_length, max_length = config.min_length, config.max_length
    if min_length is None and max_length is None:
        gait = gait or analyse_gait(motion)
        if np.isfinite(gait.stride_frames):
            min_length = max(2, int(np.floor(0.8 * gait.stride_frames)))
            max_length = int(np.ceil(1.25 * gait.stride_frames))
    # pose features tell the left leg from the right, so the first repeat already is the
    # stride: the selection must not double it as it does for silhouettes (gait='biped')
    return best_loop_from_features(
        pose_features(motion),
        fps=motion.fps,
        min_length=min_length,
        max_length=max_length,
        m=m,
        config=dataclasses.replace(config, gait="any"),
    )
