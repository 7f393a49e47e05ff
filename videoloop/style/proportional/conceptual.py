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

Measured over the whole walk in the body's sagittal plane (up, forward;
heading removed), in leg lengths: ``lean`` is how far the head is ahead of
the pelvis; ``curve`` the mean forward bulge of the spine's inner points
(abdomen, chest, neck) from the straight line pelvis -> head (negative: a
'C' open to the front). The leading part is the one furthest ahead of that
line. The thresholds (:class:`ConceptualConfig`) were set on the Bandai
Namco walks; the classification is a reading aid, not a measurement the
style tools depend on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...mocap.body import BodyMap, find_body, measure
from ...mocap.motion import Motion, forward_kinematics
from ...mocap.pose import facing, to_body_frame
from .variables import chest_joint

__all__ = ["POSES", "ConceptualConfig", "ConceptualPose", "classify_walk"]

#: Pose letter -> (apparent centre of gravity, spine, associated emotions).
POSES: dict[str, tuple[str, str, str]] = {
    "A": ("head/neck", "C-shaped (hunched forward)", "sadness, depression, worry, anger, hurry, fear"),
    "B": ("chest", "arched (opposite to A)", "happiness, joy, pride"),
    "C": ("abdomen", "arched as B", "satisfaction, relaxation, serenity"),
    "D": ("pelvis", "curved back further than C", "sensuality, arrogance, fear, hurry"),
}


@dataclass(frozen=True)
class ConceptualConfig:
    """Thresholds, in leg lengths.

    Parameters
    ----------
    head_lead : float
        Head this far ahead of the pelvis: pose A.
    c_curve : float
        Spine bulging backward by more than this (a 'C'): pose A.
    pelvis_lead : float
        Head this far behind the pelvis (leaning back): pose D.
    """

    head_lead: float = 0.08
    c_curve: float = 0.012
    pelvis_lead: float = -0.05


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
    """

    pose: str
    centre_of_gravity: str
    lean: float
    curve: float
    ahead: dict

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
        }

    def describe(self) -> str:
        """One line for people."""
        return (
            f"pose {self.pose}: apparent centre of gravity {self.centre_of_gravity}, spine "
            f"{POSES[self.pose][1]} (head {self.lean:+.3f} leg lengths ahead of the pelvis, "
            f"spine bulge {self.curve:+.3f}); {POSES[self.pose][2]}"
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
    c = config
    if lean > c.head_lead or curve < -c.c_curve:
        pose = "A"
    elif lean < c.pelvis_lead:
        pose = "D"
    elif ahead["chest"] >= ahead["abdomen"]:
        pose = "B"
    else:
        pose = "C"
    return ConceptualPose(pose=pose, centre_of_gravity=POSES[pose][0], lean=lean, curve=curve, ahead=ahead)
