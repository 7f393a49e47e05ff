"""The four-pose conceptual model of Romeo et al. (Table 1): which part of the body leads a walk.

Poses, by the *apparent centre of gravity* (the part that leads) and the
spine's curve:

====  ==========================  ====================================  ==============================
pose  apparent centre of gravity  spine                                 associated emotions
====  ==========================  ====================================  ==============================
A     head or neck                curved into a 'C' (hunched forward)   sadness, worry, anger, hurry
B     chest                       opposite to A (arched, chest out)     happiness, joy, pride
C     abdomen                     curved as B                           satisfaction, relaxation
D     pelvis                      curved back further than C            sensuality, arrogance
====  ==========================  ====================================  ==============================

How the model is read (from the paper's section 4 and its Table 1):

- the *spine's curve* separates A from the rest: A is the only pose with
  a 'C'-shaped spine (hunched: the upper trunk and neck tilted forward
  more than the lower trunk); B, C and D are arched ("opposite to A",
  "curved as B", "curved back further than C");
- among the arched poses the apparent centre of gravity *drops* - chest
  (B), abdomen (C), pelvis (D) - as the trunk is carried further back
  ("the model structures the poses to show the apparent COG dropping in
  height"): a trunk leaning forward from the pelvis is led by the chest, an
  upright one by the abdomen, one leaning back by the pelvis.

Measured over the whole walk in the body's sagittal plane (up, forward;
heading removed), from mean joint positions relative to the hips:
``trunk_lean_deg`` is the lower trunk's tilt (pelvis -> chest) from the
vertical, forward positive; ``spine_bend_deg`` the upper part's tilt
(chest -> head) minus the lower's, positive when the spine bends forward
into a 'C'. Also reported: ``lean``, how far the head is ahead of the pelvis
(leg lengths), and ``ahead``, how far the abdomen, chest and neck are ahead
of the straight line pelvis -> head.

The thresholds (:class:`ConceptualConfig`) are calibrated on the shared
Bandai Namco takes of the emotions the paper's Table 1 names: sad, angry
and not-confident (sadness, anger, worry/fear) as A, happy and proud
(happiness, pride) as B, feminine and chimpira (sensuality, arrogance) as
D; no take shows the C emotions (satisfaction, relaxation, serenity).
``python -m evaluation.conceptual_poses`` prints the features and the
emotion -> pose confusion over all takes. The classification is a reading
aid, not a measurement the style tools depend on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...mocap.body import BodyMap, find_body, measure
from ...mocap.motion import Motion, forward_kinematics
from ...mocap.pose import facing, to_body_frame
from .variables import chest_joint

__all__ = ["POSES", "ConceptualConfig", "ConceptualPose", "classify_walk", "calibrate"]

#: Pose letter -> (apparent centre of gravity, spine, associated emotions).
POSES: dict[str, tuple[str, str, str]] = {
    "A": ("head/neck", "C-shaped (hunched forward)", "sadness, depression, worry, anger, hurry, fear"),
    "B": ("chest", "arched (opposite to A)", "happiness, joy, pride"),
    "C": ("abdomen", "arched as B", "satisfaction, relaxation, serenity"),
    "D": ("pelvis", "curved back further than C", "sensuality, arrogance, fear, hurry"),
}


@dataclass(frozen=True)
class ConceptualConfig:
    """Thresholds, in degrees (see the module docstring for how they were set).

    Parameters
    ----------
    c_bend_deg : float
        A spine bending forward by more than this is 'C'-shaped: pose A.
        Between the arched examples (at most -3.5, feminine_002) and the
        hunched ones (at least +5.1, sad_001): their midpoint (chimpira's
        two takes, arrogance in the paper, are hunched too and stay A).
    chest_lean_deg : float
        An arched spine whose lower trunk leans forward by more than this
        is led by the chest: pose B.
    pelvis_lean_deg : float
        ... by less than this (upright or back), by the pelvis: pose D;
        between the two, by the abdomen: pose C. The B examples lean at
        least +1.8 (but proud_001, -2.3), the D examples at most -0.2: C is
        the middle half of that gap. All three are what :func:`calibrate`
        gives on those takes, rounded to 0.1 degree.
    """

    c_bend_deg: float = 0.8
    chest_lean_deg: float = 1.3
    pelvis_lean_deg: float = 0.3

    def __post_init__(self):
        if not self.pelvis_lean_deg <= self.chest_lean_deg:
            raise ValueError(
                f"need pelvis_lean_deg <= chest_lean_deg, got {self.pelvis_lean_deg!r}, {self.chest_lean_deg!r}"
            )


@dataclass(frozen=True)
class ConceptualPose:
    """A walk's pose in the conceptual model.

    Parameters
    ----------
    pose : {'A', 'B', 'C', 'D'}
    centre_of_gravity : str
        The leading part.
    lean : float
        Head ahead of the pelvis, leg lengths.
    curve : float
        Forward bulge of the spine from the pelvis-head line, leg lengths.
    ahead : dict of str to float
        Each part's distance ahead of the pelvis-head line, leg lengths.
    trunk_lean_deg : float
        The lower trunk's (pelvis -> chest) tilt from the vertical, forward positive.
    spine_bend_deg : float
        The upper part's (chest -> head) tilt minus the lower trunk's: > 0 a 'C'.
    """

    pose: str
    centre_of_gravity: str
    lean: float
    curve: float
    ahead: dict
    trunk_lean_deg: float = 0.0
    spine_bend_deg: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {
            "pose": self.pose,
            "centre_of_gravity": self.centre_of_gravity,
            "spine": POSES[self.pose][1],
            "emotions": POSES[self.pose][2],
            "lean": round(self.lean, 4),
            "curve": round(self.curve, 4),
            "ahead": {k: round(v, 4) for k, v in self.ahead.items()},
            "trunk_lean_deg": round(self.trunk_lean_deg, 2),
            "spine_bend_deg": round(self.spine_bend_deg, 2),
        }

    def describe(self) -> str:
        """One line for people."""
        return (
            f"pose {self.pose}: apparent centre of gravity {self.centre_of_gravity}, spine "
            f"{POSES[self.pose][1]} (trunk leaning {self.trunk_lean_deg:+.1f} degrees, spine bent "
            f"{self.spine_bend_deg:+.1f} degrees forward, head {self.lean:+.3f} leg lengths ahead of the "
            f"pelvis); {POSES[self.pose][2]}"
        )


def _chain_points(body: BodyMap) -> dict[str, int]:
    abdomen = body.spine[0] if body.spine else body.hips
    neck = body.neck[0] if body.neck else chest_joint(body)
    return {"abdomen": abdomen, "chest": chest_joint(body), "neck": neck}


def classify_walk(
    motion: Motion, *, body: BodyMap | None = None, config: ConceptualConfig = ConceptualConfig()
) -> ConceptualPose:
    """Classify a walk into the poses A-D of the conceptual model.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> classify_walk(synthetic_walk(n_strides=2).motion).pose in "ABCD"
    True
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    ll = measure(motion, body=body).leg_length
    fwd = facing(P, body, fps=motion.fps, smooth_s=0.5)
    rel = to_body_frame(P - P[:, body.hips : body.hips + 1], fwd).mean(axis=0) / ll  # (J, 3)
    head = rel[body.head]
    pts = _chain_points(body)
    ahead = {}
    for name, j in pts.items():
        y, z = rel[j, 1], rel[j, 2]
        t = y / head[1] if abs(head[1]) > 1e-9 else 0.0
        ahead[name] = float(z - t * head[2])
    lean = float(head[2])
    curve = float(np.mean([ahead[k] for k in ("abdomen", "chest", "neck")]))
    chest = rel[pts["chest"]]
    trunk = _tilt_deg(chest)
    bend = _tilt_deg(head - chest) - trunk
    c = config
    if bend > c.c_bend_deg:
        pose = "A"
    elif trunk > c.chest_lean_deg:
        pose = "B"
    elif trunk >= c.pelvis_lean_deg:
        pose = "C"
    else:
        pose = "D"
    return ConceptualPose(
        pose=pose,
        centre_of_gravity=POSES[pose][0],
        lean=lean,
        curve=curve,
        ahead=ahead,
        trunk_lean_deg=trunk,
        spine_bend_deg=bend,
    )


def _tilt_deg(v: np.ndarray) -> float:
    """Forward tilt from the vertical of a body-frame vector (X left, Y up, Z forward), degrees."""
    return float(np.degrees(np.arctan2(v[2], v[1])))


def _stump(x: np.ndarray, above: np.ndarray) -> tuple[float, float]:
    """The threshold ``t`` for which ``x > t`` agrees with ``above`` most often: the middle of the
    widest gap between sorted values among the best; returns ``(t, gap width)``."""
    v = np.unique(x)
    cuts = np.concatenate([[v[0] - 1.0], 0.5 * (v[1:] + v[:-1]), [v[-1] + 1.0]])
    score = np.array([np.sum((x > t) == above) for t in cuts])
    best = np.flatnonzero(score == score.max())
    lows = np.concatenate([[v[0] - 2.0], v])
    highs = np.concatenate([v, [v[-1] + 2.0]])
    gaps = highs[best] - lows[best]
    k = best[int(np.argmax(gaps))]
    return float(cuts[k]), float(highs[k] - lows[k])


def calibrate(examples) -> ConceptualConfig:
    """Thresholds from walks of known pose (the paper's Table 1 emotions).

    ``c_bend_deg`` separates the A examples from the others by the spine's
    bend with the fewest errors (the middle of the widest such gap); among
    the examples it does not call A, ``chest_lean_deg`` and
    ``pelvis_lean_deg`` split the B examples from the D ones by the trunk's
    lean the same way, C taking the middle half of that gap.

    Parameters
    ----------
    examples : iterable of (ConceptualPose, str)
        A classified walk and the pose its emotion has in the paper.

    Examples
    --------
    >>> def pose(trunk, bend):
    ...     return ConceptualPose("?", "", 0.0, 0.0, {}, trunk_lean_deg=trunk, spine_bend_deg=bend)
    >>> calibrate([(pose(0, 10), "A"), (pose(0, 6), "A"), (pose(5, -4), "B"), (pose(-3, -6), "D")])
    ConceptualConfig(c_bend_deg=1.0, chest_lean_deg=3.0, pelvis_lean_deg=-1.0)
    """
    ex = [(float(c.trunk_lean_deg), float(c.spine_bend_deg), p) for c, p in examples]
    bend = np.array([b for _, b, _ in ex])
    is_a = np.array([p == "A" for *_, p in ex])
    t_a, _ = _stump(bend, is_a)
    rest = [(t, p) for t, b, p in ex if b <= t_a and p in ("B", "D")]
    trunk = np.array([t for t, _ in rest])
    t_b, gap = _stump(trunk, np.array([p == "B" for _, p in rest]))
    return ConceptualConfig(c_bend_deg=t_a, chest_lean_deg=t_b + gap / 4, pelvis_lean_deg=t_b - gap / 4)
