"""Skeleton families: joint names by role, joint maps, units.

:func:`videoloop.mocap.body.find_body` finds a biped's joints by *name and
structure*. Names are read after :func:`base_name` strips a namespace
(``mixamorig:``, ``Bip01 ``), a side marker (``Left``, ``L``, ``_L``,
``.L``, ``l_``) and case, so the families below all reduce to the same few
words:

==========  ===============  ======================  ===================  ============
role        Bandai Namco     CMU (two conversions)   Mixamo               Blender
==========  ===============  ======================  ===================  ============
hips        Hips             Hips                    mixamorig:Hips       hips/pelvis
upper_leg   UpperLeg_L       LeftHip / LeftUpLeg     mixamorig:LeftUpLeg  thigh.L
lower_leg   LowerLeg_L       LeftKnee / LeftLeg      mixamorig:LeftLeg    shin.L
foot        Foot_L           LeftAnkle / LeftFoot    mixamorig:LeftFoot   foot.L
toe         Toes_L           LeftToe / LeftToeBase   mixamorig:LeftToeBase toe.L
clavicle    Shoulder_L       LeftCollar / -          mixamorig:LeftShoulder shoulder.L
upper_arm   UpperArm_L       LeftShoulder / LeftArm  mixamorig:LeftArm    upper_arm.L
lower_arm   LowerArm_L       LeftElbow / LeftForeArm mixamorig:LeftForeArm forearm.L
hand        Hand_L           LeftWrist / LeftHand    mixamorig:LeftHand   hand.L
head        Head             Head                    mixamorig:Head       head
==========  ===============  ======================  ===================  ============

Unreal-style names (``pelvis``, ``thigh_l``, ``calf_l``, ``foot_l``, ``ball_l``,
``clavicle_l``, ``upperarm_l``, ``lowerarm_l``, ``hand_l``) read the same way;
rig helpers such as ``ik_foot_l`` or ``hand_target`` are never taken for a
limb's end, nor is a joint with fewer than three joints above it.

Only the ends (feet, hands, head) need their names; knees, hips, elbows and
shoulders follow from the hierarchy, skipping joints of zero length (CMU's
``LHipJoint``), and the names in :data:`ROLE_WORDS` settle the rest. For
anything else a *joint map* names the joints: a JSON object from role to
joint name (see :data:`ROLES`; ``spine`` and ``neck`` take lists), e.g.
``{"hips": "pelvis", "left_foot": "l_foot_jnt", ...}``. Roles it leaves out
are found as usual.

Units are not assumed: :func:`guess_units` compares the leg length (hip
joint to ankle) with a human's.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputUnreadable
from ..inputs import read_json

__all__ = [
    "ROLES",
    "REQUIRED_ROLES",
    "SIDE_ROLES",
    "ROLE_WORDS",
    "SkeletonUnrecognised",
    "base_name",
    "side_of",
    "JointMap",
    "load_joint_map",
    "parse_joint_map",
    "Units",
    "UNITS",
    "guess_units",
]

#: Limb roles, each taken on both sides as ``left_<role>`` / ``right_<role>``.
SIDE_ROLES: tuple[str, ...] = (
    "upper_leg",
    "lower_leg",
    "foot",
    "toe",
    "clavicle",
    "upper_arm",
    "lower_arm",
    "hand",
)

#: Every role a joint map may name. ``spine`` and ``neck`` are chains (lists).
ROLES: tuple[str, ...] = ("hips", "spine", "neck", "head") + tuple(
    f"{side}_{r}" for side in ("left", "right") for r in SIDE_ROLES
)

#: Roles every biped must have (the others may be absent: no toes, no clavicles).
REQUIRED_ROLES: tuple[str, ...] = ("hips", "head") + tuple(
    f"{side}_{r}"
    for side in ("left", "right")
    for r in ("upper_leg", "lower_leg", "foot", "upper_arm", "lower_arm", "hand")
)

#: Words (of :func:`base_name`) that name a joint of each role.
ROLE_WORDS: dict[str, tuple[str, ...]] = {
    "hips": ("hips", "pelvis", "hip", "root"),
    "head": ("head",),
    "neck": ("neck", "lowerneck", "upperneck", "neck1", "neck2"),
    "upper_leg": ("upleg", "upperleg", "thigh", "hip", "femur", "legupper", "thighbone"),
    "lower_leg": ("leg", "lowerleg", "knee", "shin", "calf", "tibia", "leglower", "crus"),
    "foot": ("foot", "ankle"),
    "toe": ("toe", "toes", "toebase", "ball", "toe0", "toes0"),
    "clavicle": ("shoulder", "collar", "clavicle", "clav"),
    "upper_arm": ("arm", "upperarm", "shoulder", "uparm", "humerus", "armupper"),
    "lower_arm": ("forearm", "lowerarm", "elbow", "radius", "armlower"),
    "hand": ("hand", "wrist"),
}


class SkeletonUnrecognised(ValueError):
    """The joints of some roles cannot be found.

    Parameters
    ----------
    missing : tuple of str
        The roles (:data:`ROLES`) not found.
    reason : str
        What was wrong, one line.
    """

    def __init__(self, missing, reason: str):
        self.missing = tuple(missing)
        self.reason = reason
        hint = " (give them with --joint-map FILE: JSON from role to joint name)" if self.missing else ""
        super().__init__(f"not a biped skeleton I recognise: {reason}{hint}")


_SIDE_WORDS = re.compile(r"^(left|right)|(left|right)$", re.I)


def _strip_namespace(name: str) -> str:
    n = re.split(r"[:|]", name)[-1]
    return re.sub(r"^(bip\d*|b_|def[-_]|jnt_|j_)\s*", "", n, flags=re.I)


def side_of(name: str) -> str | None:
    """``'left'``, ``'right'`` or None from a joint name.

    Examples
    --------
    >>> names = ["Foot_L", "LeftUpLeg", "r_ankle", "LHipJoint", "Bip01 R Thigh", "thigh.L", "lhand", "Hips"]
    >>> [side_of(n) for n in names]
    ['left', 'left', 'right', 'left', 'right', 'left', 'left', None]
    """
    n = re.split(r"[:|]", name)[-1]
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
    if re.match(r"^L[A-Z]", n) or re.match(r"^l(hand|fingers|thumb|foot|toe)", n):
        return "left"
    if re.match(r"^R[A-Z]", n) or re.match(r"^r(hand|fingers|thumb|foot|toe)", n):
        return "right"
    return None


def base_name(name: str) -> str:
    """A joint name without namespace, side marker, digits of a chain index, case or separators.

    Examples
    --------
    >>> [base_name(n) for n in ["mixamorig:LeftUpLeg", "UpperLeg_L", "thigh.L", "LHipJoint", "Bip01 L Calf"]]
    ['upleg', 'upperleg', 'thigh', 'hipjoint', 'calf']
    >>> [base_name(n) for n in ["LeftToe_End", "l_hand", "RightForeArm", "lowerneck", "spine.001"]]
    ['toeend', 'hand', 'forearm', 'lowerneck', 'spine']
    """
    n = _strip_namespace(name)
    toks = [t for t in re.split(r"[_.\s\-]+", n) if t]
    side = side_of(name)
    if side is not None:
        toks = [t for t in toks if t.lower() not in ("l", "r")]
        joined = "".join(toks)
        joined = _SIDE_WORDS.sub("", joined)
        if joined == "".join(toks) and re.match(r"^[LRlr][A-Z]", joined):
            joined = joined[1:]
        elif joined == "".join(toks) and re.match(r"^[lr](hand|fingers|thumb|foot|toe)", joined):
            joined = joined[1:]
    else:
        joined = "".join(toks)
    joined = re.sub(r"\d+$", "", joined.lower())
    return joined


@dataclass(frozen=True)
class JointMap:
    """Joint names given by role (a joint map file), for skeletons named some other way.

    Parameters
    ----------
    roles : dict of str to str or tuple of str
        Role (:data:`ROLES`) to joint name; ``spine`` and ``neck`` to a tuple
        of names from the hips upward.
    source : str
        Where the map came from (for messages).
    """

    roles: dict
    source: str = "<joint map>"

    def __post_init__(self):
        bad = [r for r in self.roles if r not in ROLES]
        if bad:
            raise ValueError(
                f"{self.source}: unknown role(s) {', '.join(map(repr, bad))}; roles are {', '.join(ROLES)}"
            )


def parse_joint_map(data, *, source: str = "<joint map>") -> JointMap:
    """A :class:`JointMap` from a decoded JSON object (role -> joint name, or list for spine/neck).

    Raises
    ------
    ValueError
        Not an object, an unknown role, or a value that is not a name (list for chains).
    """
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a joint map must be a JSON object from role to joint name")
    roles = {}
    for role, value in data.items():
        if role in ("spine", "neck"):
            vals = [value] if isinstance(value, str) else value
            if not isinstance(vals, list) or not all(isinstance(v, str) for v in vals):
                raise ValueError(f"{source}: {role!r} must be a joint name or a list of joint names")
            roles[role] = tuple(vals)
        else:
            if not isinstance(value, str) or not value:
                raise ValueError(f"{source}: {role!r} must be a joint name, got {value!r}")
            roles[role] = value
    return JointMap(roles=roles, source=source)


def load_joint_map(path) -> JointMap:
    """Read a joint map file (JSON).

    Raises
    ------
    videoloop.errors.InputUnreadable
        The file cannot be read, is not JSON, or is not a valid map.
    """

    p = Path(path)
    try:  # a regular file of at most 64 MB (a FIFO or /dev/zero is refused, never read)
        data = read_json(p, what="the joint map", follow=True)
    except OSError as err:
        raise InputUnreadable(p, f"cannot read the joint map: {err.strerror or err}") from err
    except ValueError as err:
        raise InputUnreadable(p, str(err)) from err
    try:
        return parse_joint_map(data, source=str(p))
    except ValueError as err:
        raise InputUnreadable(p, str(err).removeprefix(f"{p}: ")) from err


@dataclass(frozen=True)
class Units:
    """The length unit of a skeleton, as measured.

    Parameters
    ----------
    name : {'m', 'cm', 'mm', 'in', 'cmu'} or 'unknown'
        ``'cmu'``: the CMU database's ASF unit, 1/0.45 inch (5.64 cm).
    metres_per_unit : float
        From a human leg of :data:`HUMAN_LEG_M` (the guess, not the unit's nominal size).
    nominal_metres : float or None
        The named unit's size in metres.
    """

    name: str
    metres_per_unit: float
    nominal_metres: float | None


#: Length units a skeleton may be in, metres each.
UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "cmu": 0.0254 / 0.45}

#: A grown-up's leg, hip joint to ankle (metres): the yardstick of :func:`guess_units`.
HUMAN_LEG_M: float = 0.82


def guess_units(leg_length: float) -> Units:
    """The unit a skeleton is measured in, from its leg length (hip joint to ankle, file units).

    The nearest unit (on a log scale) to a leg of :data:`HUMAN_LEG_M`; a leg
    more than 1.6 times off every unit's gives ``'unknown'``.

    Examples
    --------
    >>> [guess_units(x).name for x in (80.1, 14.2, 0.85, 33.0, 880.0, 3.0)]
    ['cm', 'cmu', 'm', 'in', 'mm', 'unknown']
    """
    if not (leg_length > 0 and math.isfinite(leg_length)):
        return Units("unknown", float("nan"), None)
    mpu = HUMAN_LEG_M / leg_length
    name, size = min(UNITS.items(), key=lambda kv: abs(math.log(mpu / kv[1])))
    if abs(math.log(mpu / size)) > math.log(1.6):
        return Units("unknown", mpu, None)
    return Units(name, mpu, size)
