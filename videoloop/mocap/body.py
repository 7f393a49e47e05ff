"""Which joint is which: hips, spine, head, arms and legs of a biped skeleton.

BVH files name joints freely (``Foot_L``, ``LeftFoot``, ``LeftAnkle``,
``mixamorig:LeftFoot``, ``foot.L``). :func:`find_body` finds the feet, hands
and head by name (the families and words are in
:mod:`videoloop.mocap.skeletons`), then everything else by the hierarchy,
skipping zero-length joints: a leg is the foot, the joint above it (knee)
and the one above that (hip joint); the hips joint is the lowest common
ancestor of the two legs; the spine is the chain from the hips to the head.
A :class:`~videoloop.mocap.skeletons.JointMap` names what the families do
not; :func:`body_roles` gives every found joint its role name. The body
parts that style edits can be limited to (``torso``, ``head_neck``,
``arms``, ``legs``) follow from that. :func:`measure` measures the body and
guesses its length unit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .conventions import UP_AXIS
from .motion import Motion, Skeleton, forward_kinematics
from .skeletons import ROLE_WORDS, JointMap, SkeletonUnrecognised, base_name, guess_units, side_of

__all__ = [
    "Leg",
    "Arm",
    "BodyMap",
    "BODY_PARTS",
    "find_body",
    "body_roles",
    "side_of",
    "Measurements",
    "measure",
    "JointMap",
    "SkeletonUnrecognised",
]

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


def _rest_positions(sk: Skeleton) -> np.ndarray:
    """Joint positions of the rest pose (OFFSETs only), ``(J, 3)``."""
    pos = np.zeros((sk.n_joints, 3))
    for j, p in enumerate(sk.parents):
        pos[j] = sk.offsets[j] + (pos[p] if p >= 0 else 0.0)
    return pos


def _ancestors(sk: Skeleton, j: int) -> list[int]:
    out = []
    while sk.parents[j] >= 0:
        j = sk.parents[j]
        out.append(j)
    return out


def _distinct_ancestors(sk: Skeleton, j: int, rest: np.ndarray, tol: float) -> list[int]:
    """Ancestors of ``j`` at distinct rest positions, nearest first; of joints sharing a place
    (zero-length bones: CMU's ``LHipJoint``, roll joints), the one nearest the root."""
    out: list[int] = []
    here = rest[j]
    for a in _ancestors(sk, j):
        if np.linalg.norm(rest[a] - here) <= tol:
            if out:
                out[-1] = a  # same place as the previous one: keep the one nearer the root
            continue
        out.append(a)
        here = rest[a]
    return out


def _by_words(sk: Skeleton, words, side) -> list[int]:
    return [
        j
        for j, name in enumerate(sk.names)
        if side_of(name) == side and any(w in base_name(name) for w in words)
    ]


def _shallowest(sk: Skeleton, cands: list[int]) -> int | None:
    # the shallowest candidate: 'LeftFoot' before 'LeftFootEnd' / 'LeftToe...'
    return min(cands, key=lambda j: (len(_ancestors(sk, j)), j)) if cands else None


_HELPER = re.compile(r"^(ik|fk|mch|ctrl|org)|target|pole|ctrl|control|helper|locator|effector")


def _limb_end(sk: Skeleton, cands: list[int], rest: np.ndarray, tol: float) -> int | None:
    """The shallowest candidate that ends a limb: not a rig helper (``ik_foot_l``, ``hand_target``),
    with at least three joints at other places above it (two limb joints and the body)."""
    real = [j for j in cands if not _HELPER.search(base_name(sk.names[j]))]
    limbs = [j for j in real if len(_distinct_ancestors(sk, j, rest, tol)) >= 3]
    return _shallowest(sk, limbs or real or cands)


def _named(sk: Skeleton, joint_map: JointMap | None, role: str):
    """The index (or tuple for chains) a joint map gives a role, or None."""
    if joint_map is None or role not in joint_map.roles:
        return None
    value = joint_map.roles[role]
    names = value if isinstance(value, tuple) else (value,)
    bad = [n for n in names if n not in sk.names]
    if bad:
        raise SkeletonUnrecognised(
            (role,),
            f"{joint_map.source} maps {role} to {', '.join(map(repr, bad))}, not a joint of this skeleton",
        )
    idx = tuple(sk.names.index(n) for n in names)
    return idx if isinstance(value, tuple) else idx[0]


def _limb(sk, rest, tol, end: int, given: dict) -> list[int]:
    """The two joints above a limb's end (knee and hip, or elbow and shoulder) and the next one."""
    chain = _distinct_ancestors(sk, end, rest, tol)
    lower = given.get("lower")
    upper = given.get("upper")
    if lower is None:
        lower = chain[0] if chain else None
    if upper is None and lower is not None:
        above = _distinct_ancestors(sk, lower, rest, tol)
        upper = above[0] if above else None
    return [lower, upper]


def _head_by_structure(sk: Skeleton, left_hand: int, right_hand: int) -> int | None:
    """No joint named head: the end of the longest chain up from where the arms meet (Rigify's
    ``spine.006``)."""
    la = _ancestors(sk, left_hand)
    ra = set(_ancestors(sk, right_hand))
    chest = next((j for j in la if j in ra), None)
    if chest is None:
        return None
    arms = set(sk.descendants(left_hand)) | set(sk.descendants(right_hand)) | set(la) | ra
    best, best_depth = None, 0
    for j in sk.descendants(chest)[1:]:
        if j in arms or sk.children(j):
            continue
        chain = [a for a in _ancestors(sk, j) if a in set(sk.descendants(chest))]
        if any(a in arms and a != chest for a in chain):
            continue
        if len(chain) > best_depth:
            best, best_depth = j, len(chain)
    return best


def find_body(skeleton: Skeleton, *, joint_map: JointMap | None = None) -> BodyMap:
    """Find the biped roles of a skeleton's joints, by name and structure.

    Feet, hands and head are found by name (:mod:`videoloop.mocap.skeletons`);
    knees, hips, elbows, shoulders and clavicles by the hierarchy above them,
    skipping zero-length joints; the hips joint is the lowest common ancestor
    of the two legs; the spine is the chain from the hips to the head.

    Parameters
    ----------
    skeleton : Skeleton
    joint_map : JointMap, optional
        Joints given by role (a ``--joint-map`` file); the roles it leaves
        out are found as usual.

    Raises
    ------
    SkeletonUnrecognised
        (a ``ValueError``) naming the roles that could not be found, on one line.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> sk = synthetic_walk(n_strides=1).motion.skeleton
    >>> body = find_body(sk)
    >>> sk.names[body.hips], [sk.names[j] for j in body.spine], sk.names[body.left_leg.foot]
    ('Hips', ['Spine', 'Chest'], 'Foot_L')
    """
    sk = skeleton
    rest = _rest_positions(sk)
    tol = 1e-6 * max(1.0, float(np.ptp(rest, axis=0).max()) if sk.n_joints else 1.0)
    found: dict[str, object] = {}
    for side in ("left", "right"):
        for role, words in (("foot", ROLE_WORDS["foot"]), ("hand", ROLE_WORDS["hand"])):
            j = _named(sk, joint_map, f"{side}_{role}")
            found[f"{side}_{role}"] = (
                j if j is not None else _limb_end(sk, _by_words(sk, words, side), rest, tol)
            )
    head = _named(sk, joint_map, "head")
    if head is None:
        head = _limb_end(sk, _by_words(sk, ROLE_WORDS["head"], None), rest, tol)
    if head is None and found["left_hand"] is not None and found["right_hand"] is not None:
        head = _head_by_structure(sk, found["left_hand"], found["right_hand"])
    found["head"] = head
    missing = [r for r in ("left_foot", "right_foot", "left_hand", "right_hand", "head") if found[r] is None]
    if missing:
        raise SkeletonUnrecognised(
            missing, f"no joint named as the {', '.join(m.replace('_', ' ') for m in missing)}"
        )
    legs, arm_chains = {}, {}
    for side in ("left", "right"):
        foot = found[f"{side}_foot"]
        given = {
            "lower": _named(sk, joint_map, f"{side}_lower_leg"),
            "upper": _named(sk, joint_map, f"{side}_upper_leg"),
        }
        lower, upper = _limb(sk, rest, tol, foot, given)
        if lower is None or upper is None:
            raise SkeletonUnrecognised(
                (f"{side}_lower_leg", f"{side}_upper_leg"),
                f"the {side} foot {sk.names[foot]!r} has no knee and hip above it",
            )
        toe = _named(sk, joint_map, f"{side}_toe")
        if toe is None:
            toes = [
                j
                for j in sk.descendants(foot)[1:]
                if any(w in base_name(sk.names[j]) for w in ("toe", "ball"))
            ]
            toe = _shallowest(sk, toes) if toes else (sk.children(foot)[0] if sk.children(foot) else None)
        legs[side] = Leg(upper=upper, lower=lower, foot=foot, toe=toe)
        hand = found[f"{side}_hand"]
        given = {
            "lower": _named(sk, joint_map, f"{side}_lower_arm"),
            "upper": _named(sk, joint_map, f"{side}_upper_arm"),
        }
        lower, upper = _limb(sk, rest, tol, hand, given)
        if lower is None or upper is None:
            raise SkeletonUnrecognised(
                (f"{side}_lower_arm", f"{side}_upper_arm"),
                f"the {side} hand {sk.names[hand]!r} has no elbow and shoulder above it",
            )
        arm_chains[side] = (hand, lower, upper)
    hips = _named(sk, joint_map, "hips")
    if hips is None:
        la = [legs["left"].upper] + _ancestors(sk, legs["left"].upper)
        ra = set([legs["right"].upper] + _ancestors(sk, legs["right"].upper))
        common = [j for j in la if j in ra]
        if not common:
            raise SkeletonUnrecognised(("hips",), "the two legs have no common ancestor (hips)")
        hips = common[0]
    head = found["head"]
    head_chain = list(reversed(_ancestors(sk, head)))
    if hips not in head_chain:
        raise SkeletonUnrecognised(("hips", "head"), f"the head {sk.names[head]!r} is not above the hips")
    chain = head_chain[head_chain.index(hips) + 1 :]
    neck = _named(sk, joint_map, "neck")
    if neck is None:
        neck = tuple(j for j in chain if "neck" in base_name(sk.names[j]))
    spine = _named(sk, joint_map, "spine")
    if spine is None:
        spine = tuple(j for j in chain if j not in neck and (not neck or j < min(neck)))
    spine_set = set(spine) | {hips} | set(neck)
    arm_maps = {}
    for side, (hand, lower, upper) in arm_chains.items():
        clav = _named(sk, joint_map, f"{side}_clavicle")
        if clav is None:
            p = sk.parents[upper]
            clav = None if p < 0 or p in spine_set else p
        arm_maps[side] = Arm(clavicle=clav, upper=upper, lower=lower, hand=hand)
    arm_roots = [a.clavicle if a.clavicle is not None else a.upper for a in arm_maps.values()]
    arm_joints = sorted({k for r in arm_roots for k in sk.descendants(r)})
    leg_roots = []
    for leg in legs.values():
        r = leg.upper
        while sk.parents[r] != hips and sk.parents[r] >= 0:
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
        spine=tuple(spine),
        neck=tuple(neck),
        head=head,
        left_leg=legs["left"],
        right_leg=legs["right"],
        left_arm=arm_maps["left"],
        right_arm=arm_maps["right"],
        parts=parts,
    )


def body_roles(body: BodyMap) -> dict[int, str]:
    """Joint index -> role (:data:`~videoloop.mocap.skeletons.ROLES`; spine and neck joints as
    ``spine.0``, ``spine.1``, ... and ``neck.0``, ... from the hips upward).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> sk = synthetic_walk(n_strides=1).motion.skeleton
    >>> roles = body_roles(find_body(sk))
    >>> [(sk.names[j], roles[j]) for j in sorted(roles)][:4]
    [('Hips', 'hips'), ('Spine', 'spine.0'), ('Chest', 'spine.1'), ('Neck', 'neck.0')]
    """
    out = {body.hips: "hips", body.head: "head"}
    out.update({j: f"spine.{k}" for k, j in enumerate(body.spine)})
    out.update({j: f"neck.{k}" for k, j in enumerate(body.neck)})
    for side in ("left", "right"):
        leg, arm = getattr(body, f"{side}_leg"), getattr(body, f"{side}_arm")
        for role, j in (
            ("upper_leg", leg.upper),
            ("lower_leg", leg.lower),
            ("foot", leg.foot),
            ("toe", leg.toe),
            ("clavicle", arm.clavicle),
            ("upper_arm", arm.upper),
            ("lower_arm", arm.lower),
            ("hand", arm.hand),
        ):
            if j is not None:
                out[j] = f"{side}_{role}"
    return out


@dataclass(frozen=True)
class Measurements:
    """Skeleton measurements in file units (medians over the frames).

    ``leg_length``: hip joint to ankle along the bones; ``arm_length``:
    shoulder to wrist along the bones; ``hip_width``: between the two hip
    joints; ``shoulder_width``: between the two shoulder joints. Each is the
    mean of left and right where it applies. ``height``: the hips' median
    height above the lowest foot point plus the hips-to-head distance (a
    standing height without the skull above the head joint). ``units``: the
    unit the file is in, guessed from the leg length
    (:func:`~videoloop.mocap.skeletons.guess_units`: ``'cm'``, ``'in'``,
    ``'m'``, ``'mm'``, ``'cmu'`` or ``'unknown'``), and ``metres_per_unit``
    the scale that makes the leg a human's.
    """

    shoulder_width: float
    hip_width: float
    leg_length: float
    arm_length: float
    height: float = float("nan")
    units: str = "unknown"
    metres_per_unit: float = float("nan")


def measure(
    motion: Motion, *, body: BodyMap | None = None, positions: np.ndarray | None = None
) -> Measurements:
    """Measure a skeleton from its forward kinematics (``positions``, ``(T, J, 3)``, when already computed).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> m = measure(synthetic_walk(n_strides=1).motion)
    >>> round(m.leg_length, 6), round(m.hip_width, 6), round(m.arm_length, 6), m.units
    (88.0, 18.0, 53.0, 'cm')
    """

    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions

    def dist(a, b):
        return np.linalg.norm(P[:, a] - P[:, b], axis=-1)

    def chain(joints):
        return float(np.median(sum(dist(joints[i], joints[i + 1]) for i in range(len(joints) - 1))))

    ll, rl, la, ra = body.left_leg, body.right_leg, body.left_arm, body.right_arm
    leg = 0.5 * (chain([ll.upper, ll.lower, ll.foot]) + chain([rl.upper, rl.lower, rl.foot]))
    feet = [j for lg in (ll, rl) for j in (lg.foot, lg.toe) if j is not None]
    ground = float(np.percentile(P[:, feet, UP_AXIS].min(axis=1), 5))
    height = float(np.median(P[:, body.hips, UP_AXIS]) - ground + np.median(dist(body.hips, body.head)))
    units = guess_units(leg)
    return Measurements(
        shoulder_width=float(np.median(dist(la.upper, ra.upper))),
        hip_width=float(np.median(dist(ll.upper, rl.upper))),
        leg_length=leg,
        arm_length=0.5 * (chain([la.upper, la.lower, la.hand]) + chain([ra.upper, ra.lower, ra.hand])),
        height=height,
        units=units.name,
        metres_per_unit=units.metres_per_unit,
    )
