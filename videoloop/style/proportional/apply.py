"""Applying emotions to a walk while keeping its own animation (Romeo et al., section 6).

:func:`embed_proportional`:

1. finds the target's steps and key poses (contact, down, passing, up,
   second contact) and measures its body (shoulder width, hip width, leg
   length, arm length) and walk frame;
2. blends the emotions' offsets at the key poses (:func:`~.blend.blend_presets`)
   and attaches them to the target's own key poses, left steps and right
   steps apart;
3. interpolates them over every frame (monotone cubic through the key
   poses; faded in and out over a step where the walk starts and stops or
   where the frame range ends);
4. inverts the equations on the target body: proportions times the
   target's own measures give world offsets of the hips, ankles and wrists,
   added to the target's animation (so a limp or any quirk stays);
5. turns the pelvis, spreads the spine and neck rotations over their
   joints, and solves legs and arms by two-bone IK
   (:func:`videoloop.mocap.ik.two_bone_ik`): only joint rotations change, so
   bone lengths stay exact; the feet keep their world orientation, and a foot's
   offset is held constant over each of the target's contacts, so planted feet
   stay planted;
6. stretches time to the emotions' cadence and scales the travel to their
   step length, so the walk moves at the emotions' average speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.ndimage import gaussian_filter1d, maximum_filter1d
from scipy.spatial.transform import Rotation

from ...mocap.body import BodyMap, find_body, measure
from ...mocap.conventions import UP_AXIS
from ...mocap.gait import Gait, analyse_gait
from ...mocap.ik import swing, two_bone_ik
from ...mocap.motion import (
    Motion,
    forward_kinematics,
    local_rotations,
    local_translations,
    resample_at,
    translation_joint,
    with_local_rotations,
    with_root_positions,
)
from .blend import Blend, blend_presets
from .learn import check_ratio
from .variables import key_frames, position_variables, usable_steps, walk_frame

__all__ = ["EmbedConfig", "EmbeddedWalk", "embed_proportional", "embed_with_facts", "offset_curves"]


@dataclass(frozen=True)
class EmbedConfig:
    """Settings of :func:`embed_proportional`.

    Parameters
    ----------
    strength : float
        Multiplies every emotion's weight: 0 none, 1 as learned.
    retime : bool
        Stretch time to the emotions' cadence and scale the travel to their
        step length (their average speed).
    stride : bool or None
        Scale the travel to the emotions' step length (default: as ``retime``).
    values : {'offset', 'emotion'}
        ``'offset'`` (default) adds each emotion's change from its own
        neutral walk to the target's key poses; ``'emotion'`` moves the
        target's key-pose positions to the emotion's values (the target's
        own key-pose posture is replaced, its in-between motion kept).
    start, end : int or None
        Frame range (end exclusive) to change; outside it the walk fades
        back to its own over ``ramp_steps``.
    ramp_steps : float
        Length of the fades, in steps.
    """

    strength: float = 1.0
    retime: bool = True
    stride: bool | None = None
    values: str = "offset"
    start: int = 0
    end: int | None = None
    ramp_steps: float = 1.0

    def __post_init__(self):
        if self.values not in ("offset", "emotion"):
            raise ValueError(f"values must be 'offset' or 'emotion', got {self.values!r}")
        if not (np.isfinite(self.strength) and self.strength >= 0):
            raise ValueError(f"strength must be finite and >= 0, got {self.strength!r}")
        if self.ramp_steps < 0:
            raise ValueError(f"ramp_steps must be >= 0, got {self.ramp_steps!r}")


def _ramp(T: int, a: float, b: float, width: float) -> np.ndarray:
    """1 on [a, b], cosine down to 0 over ``width`` frames outside."""
    t = np.arange(T, dtype=np.float64)
    out = np.ones(T)
    w = max(width, 1e-9)
    for side in (t < a, t > b):
        d = np.where(t < a, a - t, t - b)[side]
        out[side] = np.where(d >= w, 0.0, 0.5 + 0.5 * np.cos(np.pi * d / w))
    return out


def offset_curves(
    n_frames: int, steps: list, blend: Blend, *, own_values: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The blended key-pose offsets interpolated over every frame.

    Parameters
    ----------
    n_frames : int
    steps : list of (Step, (5,) tuple of int)
        The target's steps and key frames.
    blend : Blend
    own_values : (T, 15) ndarray, optional
        The target's position variables (for ``values='emotion'``).

    Returns
    -------
    positions : (T, 15) ndarray
    rotations : (T, 5, 3) ndarray
        Rotation vectors, degrees.
    first, last : float
        The first and last key frame.
    """
    keys: dict[int, list] = {}
    for s, frames in steps:
        for i, t in enumerate(frames):
            pos = blend.positions[s.foot][i]
            if own_values is not None:
                pos = blend.styled[s.foot][i] - blend.weight * own_values[t]
            keys.setdefault(int(t), []).append((pos, blend.rotations[s.foot][i]))
    tk = np.array(sorted(keys), dtype=np.float64)
    pos = np.array([np.mean([p for p, _ in keys[int(t)]], axis=0) for t in tk])
    rot = np.array([np.mean([r for _, r in keys[int(t)]], axis=0) for t in tk])
    t = np.clip(np.arange(n_frames, dtype=np.float64), tk[0], tk[-1])
    if len(tk) == 1:
        return np.repeat(pos, n_frames, 0), np.repeat(rot, n_frames, 0), tk[0], tk[-1]
    P = PchipInterpolator(tk, pos, axis=0)(t)
    R = PchipInterpolator(tk, rot.reshape(len(tk), -1), axis=0)(t).reshape(n_frames, *rot.shape[1:])
    return P, R, float(tk[0]), float(tk[-1])


def _hold_contacts(D: np.ndarray, contact: np.ndarray) -> np.ndarray:
    """Make a foot's offset curve constant over each contact run, bridging the corrections linearly.

    Horizontally the offset is its mean over the run, vertically 0: a planted
    foot stays where the original's is, on the floor.
    """
    T = len(D)
    idx = np.flatnonzero(contact)
    if idx.size == 0:
        return D
    corr = np.zeros_like(D)
    starts = np.flatnonzero(np.diff(np.concatenate([[0], contact.astype(int)])) == 1)
    ends = np.flatnonzero(np.diff(np.concatenate([contact.astype(int), [0]])) == -1)
    for a, b in zip(starts, ends):
        held = D[a : b + 1].mean(axis=0)
        held[UP_AXIS] = 0.0
        corr[a : b + 1] = held - D[a : b + 1]
    t = np.arange(T)
    for k in range(D.shape[1]):
        corr[:, k] = np.interp(t, idx, corr[idx, k])
    return D + corr


def _rotvec_world(frame, rv_deg: np.ndarray) -> np.ndarray:
    return frame.vectors_to_world(np.deg2rad(rv_deg))


def _mats(rv: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(rv.reshape(-1, 3)).as_matrix().reshape(rv.shape[:-1] + (3, 3))


def _T(R: np.ndarray) -> np.ndarray:
    return np.swapaxes(R, -1, -2)


def _head_chain(sk, body: BodyMap) -> tuple[list[int], list[int]]:
    chain, j = [], body.head
    while j != body.hips and j >= 0:
        chain.append(j)
        j = sk.parents[j]
    chain.reverse()
    neck = [j for j in chain if j in body.neck or j == body.head]
    spine = [j for j in chain if j not in neck]
    return spine, neck


def _reach_drop(P: np.ndarray, body: BodyMap, targets: dict, step_frames: float, reach: float = 0.9995):
    """How far (T,) the hips must come down for both legs to reach their ankle targets (>= 0, smooth)."""
    need = np.zeros(len(P))
    for side, leg in (("left", body.left_leg), ("right", body.right_leg)):
        l1 = np.linalg.norm(P[:, leg.lower] - P[:, leg.upper], axis=-1)
        l2 = np.linalg.norm(P[:, leg.foot] - P[:, leg.lower], axis=-1)
        now = np.linalg.norm(P[:, leg.foot] - P[:, leg.upper], axis=-1)
        hi = np.maximum(reach * (l1 + l2), now)
        v = targets[side] - P[:, leg.upper]
        vy = v[:, UP_AXIS]
        vh2 = np.sum(v**2, axis=1) - vy**2
        y_ok = -np.sqrt(np.maximum(hi**2 - vh2, 0.0))  # the highest the target may be below the hip joint
        need = np.maximum(need, y_ok - vy)
    need = np.where(need > 1e-9 * float(np.median(l1)), need, 0.0)
    if need.max() <= 0:
        return need
    width = max(1, int(round(step_frames / 4)))
    smooth = gaussian_filter1d(maximum_filter1d(need, size=2 * width + 1, mode="nearest"), sigma=width / 2)
    return np.maximum(smooth, need)


def _shoulder_assist(clav, shoulder, elbow, wrist, target, *, reach=0.9995, max_deg=40.0):
    """The clavicle turn (T, 3, 3) that brings the shoulder toward an out-of-reach wrist target, or None."""
    l1 = np.linalg.norm(elbow - shoulder, axis=-1)
    l2 = np.linalg.norm(wrist - elbow, axis=-1)
    hi = np.maximum(reach * (l1 + l2), np.linalg.norm(wrist - shoulder, axis=-1))
    v = target - shoulder
    d = np.linalg.norm(v, axis=-1)
    excess = np.maximum(d - hi, 0.0)
    if excess.max() <= 1e-9 * float(np.median(l1)):
        return None
    arm = shoulder - clav
    want = arm + (excess / np.maximum(d, 1e-12))[:, None] * v
    R = swing(arm, want)
    rv = Rotation.from_matrix(R).as_rotvec()
    ang = np.linalg.norm(rv, axis=-1)
    cap = np.deg2rad(max_deg)
    rv = rv * np.where(ang > cap, cap / np.maximum(ang, 1e-12), 1.0)[:, None]
    return Rotation.from_rotvec(rv).as_matrix()


def _retime(motion: Motion, env: np.ndarray, ratio: float) -> Motion:
    """Stretch time by ``ratio`` where ``env`` is 1, smoothly less elsewhere."""
    local = 1.0 + env * (ratio - 1.0)  # output frames per input frame
    U = np.concatenate([[0.0], np.cumsum(0.5 * (local[1:] + local[:-1]))])
    n_out = int(round(U[-1])) + 1
    tau = np.interp(np.arange(n_out, dtype=np.float64) * U[-1] / max(n_out - 1, 1), U, np.arange(len(U)))
    return resample_at(motion, tau)


@dataclass(frozen=True, eq=False)
class EmbeddedWalk:
    """A styled walk and where its hands could not follow the proportional targets.

    The paper divides ``wrist.z`` by the leg length, so a long-legged,
    short-armed body is asked to swing a hand further, for its arm's length,
    than the source body did; where that is beyond the arm's reach (even with
    the clavicle's help) the arm straightens toward the target and stops short.

    Parameters
    ----------
    motion : Motion
        The styled walk (as :func:`embed_proportional` returns it).
    wrist_short : dict of {'left', 'right'} to (T,) ndarray of float64
        How far each hand stops short of its target, in arm lengths (0 where
        it is reached), per frame of the input walk (before any retiming).
    ankle_short : dict of {'left', 'right'} to (T,) ndarray of float64
        The same for the feet, in leg lengths: beyond the leg's reach, or
        below the floor (a foot point is never put lower than its resting
        height where the original's was above it).
    hips_drop : (T,) ndarray of float64
        How far the hips were lowered below their proportional target so
        that both legs reach their feet's places (leg lengths): ``ankle.x``
        is divided by the hip width, so hips three times wider ask the feet
        to step three times further out, beyond a 1.3x leg's reach.
    """

    motion: Motion
    wrist_short: dict
    ankle_short: dict
    hips_drop: np.ndarray


def embed_proportional(
    motion: Motion,
    styles,
    *,
    config: EmbedConfig = EmbedConfig(),
    body: BodyMap | None = None,
    gait: Gait | None = None,
) -> Motion:
    """Embed one or more emotions into a walk of any biped (see :func:`embed_with_facts`).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> from videoloop.style.proportional.learn import learn_proportional
    >>> w = synthetic_walk(n_strides=4).motion
    >>> p = learn_proportional(w, w, name="same")
    >>> out = embed_proportional(w, [(p, 0.5)])
    >>> out.n_frames == w.n_frames, float(np.abs(out.values - w.values).max()) < 1e-6
    (True, True)
    """
    return embed_with_facts(motion, styles, config=config, body=body, gait=gait).motion


def embed_with_facts(
    motion: Motion,
    styles,
    *,
    config: EmbedConfig = EmbedConfig(),
    body: BodyMap | None = None,
    gait: Gait | None = None,
) -> EmbeddedWalk:
    """Embed one or more emotions into a walk of any biped; say where the hands fell short.

    Parameters
    ----------
    motion : Motion
        The target walk (any supported skeleton, any unit and frame rate).
    styles : ProportionalPreset or sequence of (ProportionalPreset, float)
        Emotions and their weights.
    config : EmbedConfig
    body : BodyMap, optional
    gait : Gait, optional
        The target's steps and contacts (default: found by
        :func:`~videoloop.mocap.gait.analyse_gait`); give them to place the
        key poses at frames of your choosing.

    Returns
    -------
    EmbeddedWalk
        ``.motion``: a new motion on the same skeleton (only rotation channels
        and the travel channels change); retimed when ``config.retime``.
        ``.wrist_short``: where each hand's target was out of reach.

    Raises
    ------
    ValueError
        The target has no walking steps, or the styles are not proportional presets.
    """
    c = config
    blend = blend_presets(styles, strength=c.strength)
    if c.retime:  # each preset's ratio is in range; weights above 1 can take the blend beyond it
        check_ratio(
            blend.ratio, "the blended step-duration ratio (each timing.ratio to the power of its weight)"
        )
    body = body or find_body(motion.skeleton)
    sk = motion.skeleton
    T = motion.n_frames
    fk0 = forward_kinematics(motion)
    P0, R0 = fk0.positions, fk0.rotations
    gait = analyse_gait(motion, body=body) if gait is None else gait
    h = P0[:, body.hips, UP_AXIS]
    steps = [(s, key_frames(s, h)) for s in usable_steps(gait, T)]
    if not steps:
        raise ValueError(
            f"{motion.name or 'the motion'}: no walking steps found; the proportional model applies to walks"
        )
    m = measure(motion, body=body)
    sw, hw, ll, al = m.shoulder_width, m.hip_width, m.leg_length, m.arm_length
    step_frames = float(np.median([s.frames for s, _ in steps]))
    frame = walk_frame(P0, body, fps=motion.fps, step_frames=step_frames)
    own = position_variables(P0, body, frame, m) if c.values == "emotion" else None
    dpos, drot, first, last = offset_curves(T, steps, blend, own_values=own)
    end = T if c.end is None else c.end
    if not 0 <= c.start < end <= T:
        raise ValueError(f"the range {c.start}..{end} must lie in 0..{T} with start < end")
    ramp = c.ramp_steps * step_frames
    env = np.minimum(_ramp(T, first, last, ramp), _ramp(T, c.start, end - 1, ramp))
    dpos = dpos * env[:, None]
    drot = drot * env[:, None, None]

    # inverse equations: proportions x the target's measures -> walk-frame offsets -> world
    d = dpos
    dht = np.stack([d[:, 0] * hw, d[:, 1] * ll, d[:, 2] * ll], axis=1)
    travel = np.zeros((T, 3))
    if (c.retime if c.stride is None else c.stride) and abs(blend.stride_scale - 1.0) > 1e-12:
        step_o = np.diff(frame.origin, axis=0) * env[1:, None]
        step_o[:, UP_AXIS] = 0.0
        travel[1:] = (blend.stride_scale - 1.0) * np.cumsum(step_o, axis=0)
    hips_w = frame.vectors_to_world(dht) + travel
    ankles, wrists = {}, {}
    for side, o in (("left", 3), ("right", 6)):
        v = np.stack([d[:, o] * hw + dht[:, 0], d[:, o + 1] * al, d[:, o + 2] * ll + dht[:, 2]], axis=1)
        ankles[side] = frame.vectors_to_world(v) + travel
    for side, o in (("left", 9), ("right", 12)):
        v = np.stack(
            [d[:, o] * sw + dht[:, 0], d[:, o + 1] * al + dht[:, 1], d[:, o + 2] * ll + dht[:, 2]], axis=1
        )
        wrists[side] = frame.vectors_to_world(v) + travel
    rv = {k: _rotvec_world(frame, drot[:, i]) for i, k in enumerate(("pelvis", "spine", "neck", "wl", "wr"))}
    dP, dS = _mats(rv["pelvis"]), _mats(rv["spine"])

    # stage 1: travel, pelvis, spine and neck
    L = Rotation.from_quat(local_rotations(motion).reshape(-1, 4)).as_matrix().reshape(T, -1, 3, 3)
    W = R0.copy()
    hp = sk.parents[body.hips]
    W[:, body.hips] = dP @ R0[:, body.hips]
    L[:, body.hips] = (_T(R0[:, hp]) @ W[:, body.hips]) if hp >= 0 else W[:, body.hips]
    spine, neck = _head_chain(sk, body)
    for chain, extra, base in ((spine, rv["spine"], dP), (neck, rv["neck"], dS @ dP)):
        n = len(chain)
        for i, j in enumerate(chain, 1):
            W[:, j] = _mats(extra * (i / n)) @ base @ R0[:, j]
            L[:, j] = _T(W[:, sk.parents[j]]) @ W[:, j]
    changed = [body.hips] + spine + neck
    quats = Rotation.from_matrix(L.reshape(-1, 3, 3)).as_quat().reshape(T, -1, 4)
    staged = with_local_rotations(motion, quats, joints=changed)
    tj = body.hips if sum(ch.endswith("position") for ch in sk.channels[body.hips]) == 3 else None
    tj = translation_joint(motion) if tj is None else tj
    pj = sk.parents[tj]
    local_shift = np.einsum("tba,tb->ta", R0[:, pj], hips_w) if pj >= 0 else hips_w
    base_t = local_translations(motion)[:, tj]
    staged_rot = staged
    staged = with_root_positions(staged_rot, base_t + local_shift, joint=tj)
    fk1 = forward_kinematics(staged)
    targets, wanted = {}, {}
    for side, leg in (("left", body.left_leg), ("right", body.right_leg)):
        D = _hold_contacts(ankles[side], gait.contacts.left if side == "left" else gait.contacts.right)
        wanted[side] = P0[:, leg.foot] + D
        # no foot point below its resting height where the original's was above it
        for q in [leg.foot] + ([leg.toe] if leg.toe is not None else []):
            h = P0[:, q, UP_AXIS]
            D[:, UP_AXIS] = np.maximum(D[:, UP_AXIS], np.minimum(0.0, np.percentile(h, 5) - h))
        targets[side] = P0[:, leg.foot] + D
    drop = _reach_drop(fk1.positions, body, targets, step_frames)
    if drop.max() > 0:  # lower the hips where a leg could not reach its foot's place
        hips_w = hips_w.copy()
        hips_w[:, UP_AXIS] -= drop
        for side in wrists:  # the wrists are placed relative to the hips
            wrists[side] = wrists[side].copy()
            wrists[side][:, UP_AXIS] -= drop
        local_shift = np.einsum("tba,tb->ta", R0[:, pj], hips_w) if pj >= 0 else hips_w
        staged = with_root_positions(staged_rot, base_t + local_shift, joint=tj)
        fk1 = forward_kinematics(staged)
    P1, R1 = fk1.positions, fk1.rotations

    # stage 2: legs and arms by two-bone IK
    short, feet_short = {}, {}
    for side, leg in (("left", body.left_leg), ("right", body.right_leg)):
        target = targets[side]
        s = two_bone_ik(
            P1[:, leg.upper],
            P1[:, leg.lower],
            P1[:, leg.foot],
            target,
            upper=R1[:, leg.upper],
            lower=R1[:, leg.lower],
        )
        leg_len = np.linalg.norm(P1[:, leg.lower] - P1[:, leg.upper], axis=-1) + np.linalg.norm(
            P1[:, leg.foot] - P1[:, leg.lower], axis=-1
        )
        feet_short[side] = np.linalg.norm(wanted[side] - s.end, axis=-1) / leg_len
        L[:, leg.upper] = _T(R1[:, sk.parents[leg.upper]]) @ s.upper
        L[:, leg.lower] = _T(s.upper) @ s.lower
        L[:, leg.foot] = _T(s.lower) @ R0[:, leg.foot]
        changed += [leg.upper, leg.lower, leg.foot]
    for side, arm, dW in (
        ("left", body.left_arm, _mats(rv["wl"])),
        ("right", body.right_arm, _mats(rv["wr"])),
    ):
        target = P0[:, arm.hand] + wrists[side]
        root, mid, end = P1[:, arm.upper], P1[:, arm.lower], P1[:, arm.hand]
        Ru, Rl, parent_w = R1[:, arm.upper], R1[:, arm.lower], R1[:, sk.parents[arm.upper]]
        if arm.clavicle is not None:  # a hand out of reach takes the shoulder along (the clavicle turns)
            Rc = _shoulder_assist(P1[:, arm.clavicle], root, mid, end, target)
            if Rc is not None:
                cl = arm.clavicle
                Wc = Rc @ R1[:, cl]
                L[:, cl] = _T(R1[:, sk.parents[cl]]) @ Wc
                changed.append(cl)
                C = P1[:, cl]
                root, mid, end = (C + np.einsum("tab,tb->ta", Rc, x - C) for x in (root, mid, end))
                Ru, Rl, parent_w = Rc @ Ru, Rc @ Rl, Wc if sk.parents[arm.upper] == cl else Rc @ parent_w
        s = two_bone_ik(root, mid, end, target, upper=Ru, lower=Rl)
        arm_len = np.linalg.norm(mid - root, axis=-1) + np.linalg.norm(end - mid, axis=-1)
        short[side] = np.linalg.norm(target - s.end, axis=-1) / arm_len
        hand = dW @ (s.lower @ _T(R0[:, arm.lower])) @ R0[:, arm.hand]
        L[:, arm.upper] = _T(parent_w) @ s.upper
        L[:, arm.lower] = _T(s.upper) @ s.lower
        L[:, arm.hand] = _T(s.lower) @ hand
        changed += [arm.upper, arm.lower, arm.hand]
    quats = Rotation.from_matrix(L.reshape(-1, 3, 3)).as_quat().reshape(T, -1, 4)
    out = with_local_rotations(staged, quats, joints=changed)
    if c.retime and abs(blend.ratio - 1.0) > 1e-12:
        out = _retime(out, env, blend.ratio)
    return EmbeddedWalk(motion=out, wrist_short=short, ankle_short=feet_short, hips_drop=drop / ll)
