"""Which joint is which: hips, spine, head, arms and legs of a humanoid skeleton.

BVH files name joints freely (``Foot_L``, ``LeftFoot``, ``l_ankle``,
``mixamorig:LeftFoot``). :func:`find_body` finds the feet, hands and head by
name, then everything else by the hierarchy: a leg is the foot, its parent
(knee) and grandparent (hip joint); the hips joint is the lowest common
ancestor of the two legs; the spine is the chain from the hips to the head.
The body parts that style edits can be limited to (``torso``, ``head_neck``,
``arms``, ``legs``) follow from that.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .motion import Motion, Skeleton, forward_kinematics

__all__ = ["Leg", "Arm", "BodyMap", "BODY_PARTS", "find_body", "side_of", "Measurements", "measure"]

#: Body parts style edits can be limited to.
BODY_PARTS: tuple[str, ...] = ("torso", "head_neck", "arms", "legs")


@dataclass(frozen=True)
class Leg:
    """Joint indices of one leg: hip joint (``upper``), knee (``lower``), ankle, toe (or None)."""

    upper: int
    lower: int
    foot: int
    toe: int | None


@dataclass(frozen=True)
class Arm:
    """Joint indices of one arm: clavicle (or None), shoulder (``upper``), elbow (``lower``), wrist."""

    clavicle: int | None
    upper: int
    lower: int
    hand: int


@dataclass(frozen=True)
class BodyMap:
    """The roles of a skeleton's joints.

    Parameters
    ----------
    hips : int
        The pelvis joint (parent of both legs' chains).
    spine : tuple of int
        Joints from just above the hips up to, excluding, the neck.
    neck : tuple of int
        Neck joints (may be empty).
    head : int
    left_leg, right_leg : Leg
    left_arm, right_arm : Arm
    parts : dict of str to tuple of int
        Every joint at or below the hips sorted into :data:`BODY_PARTS`.
    """

    hips: int
    spine: tuple[int, ...]
    neck: tuple[int, ...]
    head: int
    left_leg: Leg
    right_leg: Leg
    left_arm: Arm
    right_arm: Arm
    parts: dict

    def part_of(self, joint: int) -> str | None:
        """The body part of joint index ``joint`` (None above the hips, e.g. a dummy root)."""
        for name, joints in self.parts.items():
            if joint in joints:
                return name
        return None


def _clean(name: str) -> str:
    return re.split(r"[:|]", name)[-1]


def side_of(name: str) -> str | None:
    """``'left'``, ``'right'`` or None from a joint name.

    Examples
    --------
    >>> [side_of(n) for n in ["Foot_L", "LeftUpLeg", "r_ankle", "LHipJoint", "Bip01 R Thigh", "Root", "Hips"]]
    ['left', 'left', 'right', 'left', 'right', None, None]
    """
    n = _clean(name)
    low = n.lower()
    if "left" in low:
        return "left"
    if "right" in low:
        return "right"
    toks = [t for t in re.split(r"[_.\s\-]+", low) if t]
    if "l" in toks:
        return "left"
    if "r" in toks:
        return "right"
    if re.match(r"^L[A-Z]", n):
        return "left"
    if re.match(r"^R[A-Z]", n):
        return "right"
    return None


def _find(sk: Skeleton, words, side) -> list[int]:
    out = []
    for j, name in enumerate(sk.names):
        low = _clean(name).lower()
        if side_of(name) == side and any(w in low for w in words):
            out.append(j)
    return out


def _ancestors(sk: Skeleton, j: int) -> list[int]:
    out = []
    while sk.parents[j] >= 0:
        j = sk.parents[j]
        out.append(j)
    return out


def _pick(sk: Skeleton, cands: list[int], what: str) -> int:
    if not cands:
        raise ValueError(f"cannot find the {what} among joints {', '.join(sk.names)}")
    # the shallowest candidate: 'LeftFoot' before 'LeftFootEnd' / 'LeftToe...'
    return min(cands, key=lambda j: (len(_ancestors(sk, j)), j))


def find_body(skeleton: Skeleton) -> BodyMap:
    """Find the humanoid roles of a skeleton's joints.

    Raises
    ------
    ValueError
        Feet, hands or head cannot be found by name, or the hierarchy is not
        a humanoid's.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> sk = synthetic_walk(n_strides=1).motion.skeleton
    >>> body = find_body(sk)
    >>> sk.names[body.hips], [sk.names[j] for j in body.spine], sk.names[body.left_leg.foot]
    ('Hips', ['Spine', 'Chest'], 'Foot_L')
    """
    sk = skeleton
    legs, arms = {}, {}
    for side in ("left", "right"):
        foot = _pick(sk, _find(sk, ("foot", "ankle"), side), f"{side} foot")
        toes = [j for j in sk.descendants(foot)[1:] if "toe" in _clean(sk.names[j]).lower()]
        toe = min(toes) if toes else (sk.children(foot)[0] if sk.children(foot) else None)
        anc = _ancestors(sk, foot)
        if len(anc) < 3:
            raise ValueError(f"the {side} foot {sk.names[foot]!r} has no knee and hip above it")
        legs[side] = Leg(upper=anc[1], lower=anc[0], foot=foot, toe=toe)
        hand = _pick(sk, _find(sk, ("hand", "wrist"), side), f"{side} hand")
        anc = _ancestors(sk, hand)
        if len(anc) < 3:
            raise ValueError(f"the {side} hand {sk.names[hand]!r} has no elbow and shoulder above it")
        arms[side] = (hand, anc)
    head = _pick(sk, _find(sk, ("head",), None), "head")
    la, ra = _ancestors(sk, legs["left"].upper), _ancestors(sk, legs["right"].upper)
    common = [j for j in la if j in ra]
    if not common:
        raise ValueError("the two legs have no common ancestor (hips)")
    hips = common[0]
    head_chain = list(reversed(_ancestors(sk, head)))
    if hips not in head_chain:
        raise ValueError("the head is not above the hips")
    chain = head_chain[head_chain.index(hips) + 1 :]
    neck = tuple(j for j in chain if "neck" in _clean(sk.names[j]).lower())
    spine = tuple(j for j in chain if j not in neck and (not neck or j < min(neck)))
    spine_set = set(spine) | {hips}
    arm_maps = {}
    for side, (hand, anc) in arms.items():
        lower, upper = anc[0], anc[1]
        above = anc[2]
        clav = None if above in spine_set or above in neck else above
        arm_maps[side] = Arm(clavicle=clav, upper=upper, lower=lower, hand=hand)
    arm_roots = [a.clavicle if a.clavicle is not None else a.upper for a in arm_maps.values()]
    arm_joints = sorted({k for r in arm_roots for k in sk.descendants(r)})
    leg_roots = []
    for leg in legs.values():
        r = leg.upper
        while sk.parents[r] != hips:
            r = sk.parents[r]
        leg_roots.append(r)
    leg_joints = sorted({k for r in leg_roots for k in sk.descendants(r)})
    head_joints = sorted(set(neck) | set(sk.descendants(head)))
    taken = set(arm_joints) | set(leg_joints) | set(head_joints)
    torso = sorted(k for k in sk.descendants(hips) if k not in taken)
    parts = {
        "torso": tuple(torso),
        "head_neck": tuple(head_joints),
        "arms": tuple(arm_joints),
        "legs": tuple(leg_joints),
    }
    return BodyMap(
        hips=hips,
        spine=spine,
        neck=neck,
        head=head,
        left_leg=legs["left"],
        right_leg=legs["right"],
        left_arm=arm_maps["left"],
        right_arm=arm_maps["right"],
        parts=parts,
    )


@dataclass(frozen=True)
class Measurements:
    """Skeleton measurements in file units (medians over the frames).

    ``leg_length``: hip joint to ankle along the bones; ``arm_length``:
    shoulder to wrist along the bones; ``hip_width``: between the two hip
    joints; ``shoulder_width``: between the two shoulder joints. Each is the
    mean of left and right where it applies.
    """

    shoulder_width: float
    hip_width: float
    leg_length: float
    arm_length: float


def measure(motion: Motion, *, body: BodyMap | None = None) -> Measurements:
    """Measure a skeleton from its forward kinematics.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> m = measure(synthetic_walk(n_strides=1).motion)
    >>> round(m.leg_length, 6), round(m.hip_width, 6), round(m.arm_length, 6)
    (88.0, 18.0, 53.0)
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions

    def dist(a, b):
        return np.linalg.norm(P[:, a] - P[:, b], axis=-1)

    def chain(joints):
        return float(np.median(sum(dist(joints[i], joints[i + 1]) for i in range(len(joints) - 1))))

    ll, rl, la, ra = body.left_leg, body.right_leg, body.left_arm, body.right_arm
    return Measurements(
        shoulder_width=float(np.median(dist(la.upper, ra.upper))),
        hip_width=float(np.median(dist(ll.upper, rl.upper))),
        leg_length=0.5 * (chain([ll.upper, ll.lower, ll.foot]) + chain([rl.upper, rl.lower, rl.foot])),
        arm_length=0.5 * (chain([la.upper, la.lower, la.hand]) + chain([ra.upper, ra.lower, ra.hand])),
    )
