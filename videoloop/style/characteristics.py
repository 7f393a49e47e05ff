"""Embedding characteristics into a walk (Angare & De Martino, "Manipulation of
Motion Capture Animation by Characteristics").

:func:`learn` takes a neutral walk and the same walk performed with a
characteristic (elderly, sad, ...), pairs the key frames at the four key poses
(contact, down, passing, up) of the same steps in both, and builds one
:class:`~videoloop.style.transfer.TransferFunction` per channel, plus the
timing ratio (the paper's 44 -> 47 frames for elderly). :func:`embed` applies
a :class:`StylePreset` (or a weighted mix of several, like mixing colours) to
a range of frames of any walk on the same kind of skeleton, with a smooth
hand-over at the range's edges, retiming the range by the ratio; it can be
limited to body parts (torso, head_neck, arms, legs) and scaled by a strength.

Channels are those of :mod:`videoloop.style.space`: each joint's rotation
relative to the neutral's mean rotation (a rotation vector in degrees, so no
channel wraps at +-180 degrees), and the hips' frame-to-frame displacement in
the heading frame. The paper writes the map as ``v' = v . f(v)``; here
``f`` is the map itself, ``v' = f(v)`` (for translations, on differences:
``d' = f(d)``, then integrated).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from ..mocap.body import BODY_PARTS, BodyMap, body_roles, find_body, measure
from ..mocap.feet import plant_feet
from ..mocap.gait import Gait, Step, analyse_gait
from ..mocap.motion import Motion, forward_kinematics, local_translations, resample_at
from .proportional.learn import Timing
from .space import TRANSLATION_AXES, _yaw, compose, decompose, relative_channels
from .transfer import TransferFunction

__all__ = [
    "ChannelMap",
    "StylePreset",
    "learn",
    "embed",
    "pair_steps",
    "mix_ratio",
    "joint_frames",
    "FORMAT",
    "VERSION",
    "READABLE_VERSIONS",
]

FORMAT = "videoloop-style-preset"
VERSION = 2
#: Preset versions this videoloop reads (1: no joint roles, own skeleton only).
READABLE_VERSIONS = (1, 2)
_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class ChannelMap:
    """The transformation function of one channel.

    Parameters
    ----------
    joint : str
        Joint name.
    kind : {'rotation', 'translation'}
    axis : {'x', 'y', 'z'} for rotations, {'lateral', 'vertical', 'forward'} for translations
    function : TransferFunction
        Rotations in degrees (relative to the preset's reference), translations
        in file units per (neutral) frame.
    """

    joint: str
    kind: str
    axis: str
    function: TransferFunction

    def __post_init__(self):
        if self.kind == "rotation" and self.axis not in _AXES:
            raise ValueError(f"axis of a rotation must be one of {_AXES}, got {self.axis!r}")
        if self.kind == "translation" and self.axis not in TRANSLATION_AXES:
            raise ValueError(f"axis of a translation must be one of {TRANSLATION_AXES}, got {self.axis!r}")
        if self.kind not in ("rotation", "translation"):
            raise ValueError(f"kind must be 'rotation' or 'translation', got {self.kind!r}")


@dataclass(frozen=True, eq=False)
class StylePreset:
    """A learned characteristic: per-channel maps, the reference rotations, the timing ratio.

    Parameters
    ----------
    name : str
    channels : tuple of ChannelMap
    reference : dict of str to (4,) ndarray
        Each mapped joint's reference rotation (the neutral walk's mean),
        quaternion ``(x, y, z, w)``; the hips' is in the heading frame.
    timing_ratio : float
        Styled step duration over neutral step duration (> 1: slower).
    smoothing : float
        The mean-filter amount the maps were built with (``strength`` in presets written before it was renamed).
    source : dict
        Provenance: the walks learned from, steps paired, licence.
    roles : dict of str to str
        Each mapped joint's role (:func:`~videoloop.mocap.body.body_roles`:
        ``'hips'``, ``'spine.0'``, ``'left_upper_leg'``, ...), so the preset
        applies to a skeleton of another family (empty in presets saved
        before version 2, which apply only to their own skeleton).
    frames : dict of str to (4,) ndarray
        Each mapped joint's frame at the reference pose in the body's heading
        frame (X left, Y up, Z forward), quaternion: what turns a rotation
        of this joint into one of another skeleton's joint of the same role.
    measures : dict
        ``leg_length`` (file units) and ``frame_time_s`` of the neutral walk,
        to rescale the hips' travel maps on another skeleton.
    """

    name: str
    channels: tuple
    reference: dict
    timing_ratio: float
    smoothing: float = 0.0
    source: dict = field(default_factory=dict)
    roles: dict = field(default_factory=dict)
    frames: dict = field(default_factory=dict)
    measures: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.name:
            raise ValueError("name must not be empty")
        if not (np.isfinite(self.timing_ratio) and self.timing_ratio > 0):
            raise ValueError(f"timing_ratio must be positive, got {self.timing_ratio!r}")

    def channel(self, joint: str, axis: str) -> ChannelMap:
        """The map of ``joint``'s channel ``axis``."""
        for c in self.channels:
            if c.joint == joint and c.axis == axis:
                return c
        raise KeyError(f"{self.name}: no channel {joint}.{axis}")

    @property
    def joints(self) -> tuple[str, ...]:
        """Names of the joints with rotation maps."""
        return tuple(dict.fromkeys(c.joint for c in self.channels if c.kind == "rotation"))


# ------------------------------------------------------------------ learning


def _usable_steps(gait: Gait) -> list[Step]:
    steps = list(gait.steps)
    if len(steps) >= 4:  # the first and last step start / end the walk
        steps = steps[1:-1]
    if not steps:
        return steps
    med = float(np.median([s.frames for s in steps]))
    return [s for s in steps if 0.6 * med <= s.frames <= 1.6 * med]


def pair_steps(neutral: Gait, styled: Gait) -> list[tuple[Step, Step]]:
    """Pair the steps of two walks: same foot, in order, centred on each walk's middle steps.

    The first and last step of each walk (starting and stopping) and steps
    far from the walk's median duration are left out.
    """
    a, b = _usable_steps(neutral), _usable_steps(styled)
    if not a or not b:
        return []
    n = min(len(a), len(b))
    ia, ib = (len(a) - n) // 2, (len(b) - n) // 2
    if a[ia].foot != b[ib].foot:  # shift one walk by a step so the feet agree
        if ib + n < len(b):
            ib += 1
        elif ia + n < len(a):
            ia += 1
        else:
            n -= 1
            ib += 1
    return [(a[ia + k], b[ib + k]) for k in range(n) if a[ia + k].foot == b[ib + k].foot]


def _source_of(m: Motion, path) -> dict:
    return {"name": m.name, "path": str(path) if path else None, "frames": m.n_frames, "fps": m.fps}


def _fixed_offsets(m: Motion) -> dict:
    """Each joint's local translation where it does not move (position channels replace OFFSETs)."""
    t = local_translations(m)
    if len(t) == 0:
        return dict(zip(m.skeleton.names, m.skeleton.offsets))
    still = np.ptp(t, axis=0).max(axis=1) < 1e-6
    return {name: t[0, j] for j, name in enumerate(m.skeleton.names) if still[j]}


def _bone_directions(m: Motion) -> dict:
    """Unit direction of each fixed, non-zero bone (the joint frames the maps live in)."""
    out = {}
    for name, off in _fixed_offsets(m).items():
        n = float(np.linalg.norm(off))
        if n > 1e-6:
            out[name] = [round(float(v) / n, 3) for v in off]
    return out


def _bones_differ(motion: Motion, preset: StylePreset) -> list[str]:
    """Joints whose fixed bone points more than 30 degrees away from the preset's skeleton's."""
    bones = preset.source.get("bones") or {}
    off = _fixed_offsets(motion)
    bad = []
    for name, d in bones.items():
        o = off.get(name)
        if o is None or np.linalg.norm(o) < 1e-6:
            continue
        cos = float(np.dot(o, d) / (np.linalg.norm(o) * max(np.linalg.norm(d), 1e-9)))
        if cos < np.cos(np.deg2rad(30)):
            bad.append(name)
    return bad


def _by_role(motion: Motion, preset: StylePreset) -> bool:
    """Whether ``preset`` must be applied by joint role (another skeleton) rather than by name."""
    names = set(motion.skeleton.names)
    same = all(j in names for j in preset.joints) and not _bones_differ(motion, preset)
    if same:
        return False
    if preset.roles and preset.frames:
        return True
    bad = _bones_differ(motion, preset)
    if bad:
        warnings.warn(
            f"style {preset.name!r} was learned on a skeleton whose bones point elsewhere ({', '.join(bad[:4])}"
            f"{', ...' if len(bad) > 4 else ''}) and has no joint roles (an old preset); its maps assume "
            "that skeleton's joint frames, so the result will be wrong: learn the style again",
            stacklevel=3,
        )
    if not set(preset.reference) & names:
        raise ValueError(
            f"style {preset.name!r} maps joints {', '.join(sorted(preset.reference)[:4])}, ...; "
            "none of them is in this skeleton, and the preset has no joint roles (learn it again)"
        )
    return False


def _chain_index(role: str) -> tuple[str, int] | None:
    head, _, k = role.partition(".")
    return (head, int(k)) if head in ("spine", "neck") and k.isdigit() else None


def _role_plan(motion: Motion, body: BodyMap, dec, preset: StylePreset, rows) -> dict:
    """Target joint -> (source joint, reference quat, target-to-source axes (3, 3), scale) by role.

    A chain of another length (3 spine joints for 2) takes the source joint
    at the same relative height, its rotation scaled by ``n_source / n_target``.
    """
    by_role = {r: name for name, r in preset.roles.items()}
    counts = {c: sum(1 for r in preset.roles.values() if r.startswith(c + ".")) for c in ("spine", "neck")}
    roles_t = body_roles(body)
    counts_t = {c: sum(1 for r in roles_t.values() if r.startswith(c + ".")) for c in ("spine", "neck")}
    frames_t = joint_frames(motion, dec, rows)
    plan = {}
    for j in dec.joints:
        role = roles_t.get(j)
        if role is None:
            continue
        scale = 1.0
        chain = _chain_index(role)
        if chain is not None:
            c, k = chain
            n, m = counts[c], counts_t[c]
            if n == 0:
                continue
            src_k = int(round(k * (n - 1) / (m - 1))) if m > 1 else (n - 1) // 2
            role, scale = f"{c}.{src_k}", n / m
        src = by_role.get(role)
        if src is None or src not in preset.frames or src not in preset.reference:
            continue
        ref = Rotation.from_quat(dec.rotations[rows, j]).mean().as_quat()
        axes = (Rotation.from_quat(preset.frames[src]).inv() * Rotation.from_quat(frames_t[j])).as_matrix()
        plan[j] = (src, ref, axes, scale)
    return plan


def _name_plan(motion: Motion, dec, preset: StylePreset) -> dict:
    names = motion.skeleton.names
    return {
        j: (names[j], preset.reference[names[j]], np.eye(3), 1.0)
        for j in dec.joints
        if names[j] in preset.reference
    }


def joint_frames(motion: Motion, dec, rows) -> dict[int, np.ndarray]:
    """Each decomposed joint's frame in the heading frame, averaged over ``rows``: joint -> (4,) quat.

    For the hips this is its style-space rotation itself (relative to the
    heading frame); for every other joint its world rotation with the
    heading's yaw removed.
    """

    fk = forward_kinematics(motion)
    yaw = _yaw(dec.heading[rows])
    out = {}
    for j in dec.joints:
        if j == dec.body.hips:
            r = Rotation.from_quat(dec.rotations[rows, j])
        else:
            r = yaw.inv() * Rotation.from_matrix(fk.rotations[rows, j])
        out[j] = r.mean().as_quat()
    return out


def learn(
    neutral: Motion,
    styled: Motion,
    *,
    name: str,
    smoothing: float = 0.5,
    neutral_path=None,
    styled_path=None,
    licence: str | None = None,
    joint_map=None,
) -> StylePreset:
    """Learn a characteristic from a neutral walk and the same walk performed with it.

    Parameters
    ----------
    neutral, styled : Motion
        Walks on skeletons with the same joint names.
    name : str
        The characteristic ("elderly", "sad", ...).
    smoothing : float
        Mean-filter amount in [0, 1] for every channel's map (0: none,
        1: complete average, i.e. a constant shift). The default 0.5 is the
        value that best reproduces the styled take itself on the Bandai
        Namco walks (``evaluation/style_transfer.py``, column "self").
    neutral_path, styled_path : str or Path, optional
        Recorded in the preset's provenance.
    licence : str, optional
        The licence of the source motions, recorded in the provenance.
    joint_map : JointMap, optional
        Names the joints of both walks' skeleton where the skeleton families
        do not (:mod:`videoloop.mocap.skeletons`).

    Returns
    -------
    StylePreset
        With each joint's role and frame, so it also applies to skeletons of
        other families (:func:`embed`).

    Raises
    ------
    ValueError
        The walks have no pairable steps, or their skeletons differ.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> n = synthetic_walk(n_strides=5).motion
    >>> old = synthetic_walk(n_strides=5, stride_frames=40, lean_deg=20, step_length=24).motion
    >>> p = learn(n, old, name="elderly")
    >>> round(p.timing_ratio, 3), p.source["pairs"]
    (1.111, 6)
    """
    if not 0.0 <= smoothing <= 1.0:
        raise ValueError(f"smoothing must be in [0, 1], got {smoothing!r}")
    body_n = find_body(neutral.skeleton, joint_map=joint_map)
    body_s = find_body(styled.skeleton, joint_map=joint_map)
    if neutral.skeleton.names[body_n.hips] != styled.skeleton.names[body_s.hips]:
        raise ValueError("neutral and styled must have the same hips joint")
    gn, gs = analyse_gait(neutral, body=body_n), analyse_gait(styled, body=body_s)
    pairs = pair_steps(gn, gs)
    if not pairs:
        raise ValueError(
            f"no steps to pair: {len(gn.steps)} in the neutral walk, {len(gs.steps)} in the styled one; "
            "both must be walks of several steps"
        )
    ratio = float(np.mean([b.frames for _, b in pairs]) / np.mean([a.frames for a, _ in pairs]))
    kn = np.array([f for a, _ in pairs for f in a.key_frames()])
    ks = np.array([f for _, b in pairs for f in b.key_frames()])
    dn, ds = decompose(neutral, body=body_n), decompose(styled, body=body_s)
    lo, hi = pairs[0][0].contact, pairs[-1][0].end
    channels, reference = [], {}
    for j in dn.joints:
        jname = neutral.skeleton.names[j]
        if jname not in styled.skeleton.names:
            continue
        js = styled.skeleton.index(jname)
        if js not in ds.joints:
            continue
        ref = Rotation.from_quat(dn.rotations[lo : hi + 1, j]).mean().as_quat()
        reference[jname] = ref
        cn = relative_channels(dn.rotations[kn, j], ref)
        cs = relative_channels(ds.rotations[ks, js], ref)
        for a, axis in enumerate(_AXES):
            f = TransferFunction.from_pairs(cn[:, a], cs[:, a], smoothing=smoothing)
            channels.append(ChannelMap(jname, "rotation", axis, f))
    hips = neutral.skeleton.names[body_n.hips]
    for a, axis in enumerate(TRANSLATION_AXES):
        f = TransferFunction.from_pairs(
            dn.displacement[kn, a], ds.displacement[ks, a] * ratio, smoothing=smoothing
        )
        channels.append(ChannelMap(hips, "translation", axis, f))
    source = {
        "neutral": _source_of(neutral, neutral_path),
        "styled": _source_of(styled, styled_path),
        "pairs": len(pairs),
        "steps": [[a.contact, a.end, b.contact, b.end, a.foot] for a, b in pairs],
        "key_poses": ["contact", "down", "passing", "up"],
        "neutral_step_frames": float(np.mean([a.frames for a, _ in pairs])),
        "styled_step_frames": float(np.mean([b.frames for _, b in pairs])),
        "licence": licence,
        "bones": _bone_directions(neutral),
    }
    names = neutral.skeleton.names
    roles_n = body_roles(body_n)
    frames = joint_frames(neutral, dn, np.arange(lo, hi + 1))
    return StylePreset(
        name=name,
        channels=tuple(channels),
        reference=reference,
        timing_ratio=ratio,
        smoothing=float(smoothing),
        source=source,
        roles={names[j]: roles_n[j] for j in dn.joints if j in roles_n and names[j] in reference},
        frames={names[j]: q for j, q in frames.items() if names[j] in reference},
        measures={
            "leg_length": float(measure(neutral, body=body_n).leg_length),
            "frame_time_s": float(neutral.frame_time_s),
        },
    )


# ------------------------------------------------------------------ embedding


def _weighted(style) -> list[tuple[StylePreset, float]]:
    if isinstance(style, StylePreset):
        return [(style, 1.0)]
    out = []
    for item in style:
        if isinstance(item, StylePreset):
            out.append((item, 1.0))
        else:
            p, w = item
            if not isinstance(p, StylePreset):
                raise TypeError(f"style must hold StylePreset objects, got {type(p).__name__}")
            if not np.isfinite(w):
                raise ValueError(f"weight of {p.name!r} must be finite, got {w!r}")
            out.append((p, float(w)))
    if not out:
        raise ValueError("style must name at least one preset")
    return out


def mix_ratio(style, *, strength: float = 1.0) -> float:
    """The timing ratio of a weighted mix: ``prod(ratio_k ** (w_k * strength))``."""
    return float(np.prod([p.timing_ratio ** (w * strength) for p, w in _weighted(style)]))


def _hand_over(T: int, start: int, end: int, ramp: int) -> np.ndarray:
    h = np.zeros(T)
    h[start:end] = 1.0
    n = end - start
    r = min(ramp, n // 2)
    if r >= 1:
        up = 0.5 - 0.5 * np.cos(np.pi * (np.arange(r) + 0.5) / r)
        if start > 0:
            h[start : start + r] = up
        if end < T:
            h[end - r : end] = np.minimum(h[end - r : end], up[::-1])
    return h


def _part_joints(motion: Motion, body: BodyMap, parts) -> tuple[set[str], bool]:
    if parts is None:
        parts = BODY_PARTS
    parts = tuple(parts)
    bad = [p for p in parts if p not in BODY_PARTS]
    if bad or not parts:
        raise ValueError(f"parts must be a non-empty subset of {BODY_PARTS}, got {parts!r}")
    names = {motion.skeleton.names[j] for p in parts for j in body.parts[p]}
    return names, "legs" in parts


def _retime(motion: Motion, start: int, end: int, ratio: float, ramp: int) -> Motion:
    """Stretch frames start..end-1 to about ``ratio`` times as many, easing the rate at the edges."""
    T = motion.n_frames
    span = end - 1 - start
    if span < 1 or abs(ratio - 1.0) < 1e-9:
        return motion
    n_out = max(2, int(round(span * ratio)) + 1)
    u = np.arange(n_out - 1) + 0.5
    h = np.ones(n_out - 1)
    r = min(int(round(ramp * ratio)), (n_out - 1) // 2)
    if r >= 1:
        up = 0.5 - 0.5 * np.cos(np.pi * np.minimum(u, r) / r)
        if start > 0:
            h = np.minimum(h, up)
        if end < T:
            h = np.minimum(h, up[::-1])
    c = (span - (n_out - 1)) / h.sum()
    rate = 1.0 + c * h
    t_in = start + np.concatenate([[0.0], np.cumsum(rate)])
    t_in[-1] = end - 1
    times = np.concatenate([np.arange(start, dtype=float), t_in, np.arange(end, T, dtype=float)])
    return resample_at(motion, times)


def embed(
    motion: Motion,
    style,
    start: int = 0,
    end: int | None = None,
    *,
    strength: float = 1.0,
    parts=None,
    retime: bool = True,
    hand_over_s: float = 0.25,
    feet: bool = True,
    joint_map=None,
) -> Motion:
    """Embed a characteristic into frames ``start .. end - 1`` of a walk: the paper's ``embed(elderly, 0, 44)``.

    Parameters
    ----------
    motion : Motion
    style : StylePreset or sequence of (StylePreset, float)
        One preset, or several with weights, mixed additively: each moves
        the channels by ``weight * (f(v) - v)``, like mixing colours.
    start, end : int
        The frame range (end exclusive, default: to the last frame).
    strength : float
        Scales every preset's change and timing (0: none, 1: as learned; more
        exaggerates).
    parts : iterable of {'torso', 'head_neck', 'arms', 'legs'}, optional
        Limit the change to these body parts (default: all). The hips'
        travel belongs to the legs.
    retime : bool
        Stretch the range by the (mixed) timing ratio.
    hand_over_s : float
        Length of the cosine hand-over inside each edge of the range that
        has frames beyond it, seconds.
    feet : bool
        Afterwards, move the hips so the feet touch the ground and planted
        feet do not slide (:func:`~videoloop.mocap.feet.plant_feet`; the
        paper's feet IK controllers). The hips' mapped travel then only
        shows where no foot is planted.
    joint_map : JointMap, optional
        Names the walk's joints where the skeleton families do not.

    A preset learned on another skeleton (other joint names, or bones
    pointing elsewhere) is applied by joint *role*: each joint takes the map
    of the preset's joint of the same role (spine and neck chains of other
    lengths matched by height), its rotations turned from that joint's axes
    into this one's through both joints' frames in the body's heading frame;
    the channel values are taken relative to this walk's own mean rotation
    (it stands in for the neutral walk), and the hips' travel maps are
    rescaled by the leg lengths and frame times.

    Returns
    -------
    Motion
        A new motion; the range now has about ``ratio * (end - start)`` frames.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> n = synthetic_walk(n_strides=5).motion
    >>> old = synthetic_walk(n_strides=5, stride_frames=40, lean_deg=20).motion
    >>> out = embed(n, learn(n, old, name="elderly"), 0, 44)
    >>> out.n_frames - n.n_frames
    5
    """
    T = motion.n_frames
    end = T if end is None else end
    if not (0 <= start < end <= T):
        raise ValueError(f"need 0 <= start < end <= {T}, got start={start!r}, end={end!r}")
    if not (np.isfinite(strength) and strength >= 0):
        raise ValueError(f"strength must be >= 0, got {strength!r}")
    if retime:  # the preset's cap holds for the mix too (weights or --strength 1e9 took 7 GiB or overflowed)
        lo, hi = Timing.RATIO_RANGE
        log_ratio = sum(w * strength * math.log(p.timing_ratio) for p, w in _weighted(style))
        if not math.log(lo) <= log_ratio <= math.log(hi):
            raise ValueError(
                f"the mix's timing ratio is outside {lo:g}..{hi:g} (weights times --strength); "
                "lower them or embed with --no-retime"
            )
    if hand_over_s < 0:
        raise ValueError(f"hand_over_s must be >= 0, got {hand_over_s!r}")
    weighted = _weighted(style)
    body = find_body(motion.skeleton, joint_map=joint_map)
    roles = []
    for preset, _ in weighted:  # a loop, not a comprehension: the warning's stacklevel counts frames
        roles.append(_by_role(motion, preset))
    allowed, with_travel = _part_joints(motion, body, parts)
    dec = decompose(motion, body=body)
    ramp = int(round(hand_over_s * motion.fps))
    h = _hand_over(T, start, end, ramp)
    rows = np.flatnonzero(h > 0)
    names = motion.skeleton.names
    plans = [
        _role_plan(motion, body, dec, p, rows) if by_role else _name_plan(motion, dec, p)
        for (p, _), by_role in zip(weighted, roles)
    ]
    rot = np.array(dec.rotations, copy=True)
    disp = np.array(dec.displacement, copy=True)
    for j in dec.joints:
        if names[j] not in allowed:
            continue
        q = Rotation.from_quat(dec.rotations[rows, j])
        delta = np.zeros((rows.size, 3))
        for (preset, w), plan in zip(weighted, plans):
            if j not in plan:
                continue
            src, ref, axes, scale = plan[j]
            c = relative_channels(dec.rotations[rows, j], ref) @ axes.T  # in the source joint's axes
            styled = np.stack([preset.channel(src, a).function(c[:, k]) for k, a in enumerate(_AXES)], axis=1)
            change = (
                Rotation.from_rotvec(np.deg2rad(c)).inv() * Rotation.from_rotvec(np.deg2rad(styled))
            ).as_rotvec()
            delta += w * scale * (change @ axes)  # back in this joint's axes
        rot[rows, j] = (q * Rotation.from_rotvec(delta * (strength * h[rows])[:, None])).as_quat()
    if with_travel:
        leg_t = measure(motion, body=body).leg_length if any(roles) else 1.0
        for k, axis in enumerate(TRANSLATION_AXES):
            change = np.zeros(rows.size)
            for (preset, w), by_role in zip(weighted, roles):
                f = next(
                    (c.function for c in preset.channels if c.kind == "translation" and c.axis == axis), None
                )
                if f is None:
                    continue
                u = 1.0
                if by_role and preset.measures:
                    u = (preset.measures["leg_length"] / leg_t) * (
                        preset.measures["frame_time_s"] / motion.frame_time_s
                    )
                d = dec.displacement[rows, k] * u
                change += w * (f(d) - d) / u
            disp[rows, k] += strength * h[rows] * change
    out = compose(dec, rot, disp)
    if feet:
        out = plant_feet(out, motion, body=body)
    if retime:
        out = _retime(out, start, end, mix_ratio(weighted, strength=strength), ramp)
    label = "+".join(p.name if w == 1 else f"{p.name}={w:g}" for p, w in weighted)
    return out.replace(name=f"{motion.name}+{label}" if motion.name else label)
