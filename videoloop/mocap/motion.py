"""The motion model: a skeleton, its channels over time, and what follows from them.

A :class:`Motion` is exactly what a BVH file holds: a :class:`Skeleton`
(joint names, parents, offsets, each joint's channel list in file order, end
sites) and a ``(T, C)`` array of channel values in file order (degrees and
file units), plus the exact frame time. Everything else is computed from it:
local rotations as quaternions, forward kinematics to world positions, skeleton
measurements, resampling. Conventions (axes, units, quaternion order, Euler
order strings) are those of :mod:`videoloop.mocap.conventions`.

Edits (:func:`with_local_rotations`, :func:`with_root_positions`,
:func:`resample`, :func:`cut`, :func:`join`, :meth:`Motion.replace`) return
new objects; arrays held by a motion are read-only.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from .conventions import UP_AXIS, euler_order, fps_from_frame_time

__all__ = [
    "Skeleton",
    "Motion",
    "Kinematics",
    "local_rotations",
    "local_translations",
    "forward_kinematics",
    "with_local_rotations",
    "with_root_positions",
    "shift_world",
    "turned",
    "translation_joint",
    "euler_nearest",
    "unwrap_euler",
    "quat_slerp",
    "resample",
    "resample_at",
    "cut",
    "join",
    "to_rotvecs",
    "from_rotvecs",
]


def _frozen(a, dtype=np.float64) -> np.ndarray:
    arr = np.array(a, dtype=dtype, copy=True)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy as a BVH file declares it.

    Joints are in file (depth-first) order, so a parent always comes before
    its children.

    Parameters
    ----------
    names : tuple of str
        Joint names, unique.
    parents : tuple of int
        Index of each joint's parent, ``-1`` for a root.
    offsets : (J, 3) ndarray of float64
        Each joint's OFFSET from its parent (file units).
    channels : tuple of tuple of str
        Each joint's channel names in file order (``"Xposition"``, ...,
        ``"Zrotation"``); empty for a joint without channels.
    end_sites : tuple of ((3,) ndarray of float64 or None)
        The OFFSET of each joint's End Site, or None.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    end_sites: tuple

    def __post_init__(self):
        n = len(self.names)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "parents", tuple(int(p) for p in self.parents))
        object.__setattr__(self, "offsets", _frozen(self.offsets).reshape(n, 3))
        object.__setattr__(self, "channels", tuple(tuple(c) for c in self.channels))
        object.__setattr__(
            self,
            "end_sites",
            tuple(None if e is None else _frozen(e).reshape(3) for e in self.end_sites),
        )
        if not (len(self.parents) == len(self.channels) == len(self.end_sites) == n):
            raise ValueError("names, parents, offsets, channels and end_sites must have one entry per joint")
        if len(set(self.names)) != n:
            raise ValueError(f"names must be unique, got {self.names!r}")
        open_chain: list[int] = []  # the ancestors of the previous joint, root first
        for j, p in enumerate(self.parents):
            while open_chain and open_chain[-1] != p:
                open_chain.pop()
            if p != -1 and not open_chain:
                raise ValueError(
                    f"parents[{j}] = {p!r}: joints must be in depth-first (file) order, each joint's "
                    "parent being the previous joint or one of its ancestors"
                )
            open_chain.append(j)

    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.names)

    @cached_property
    def channel_start(self) -> np.ndarray:
        """``(J + 1,)`` int: joint ``j``'s channels are columns ``start[j]:start[j+1]``."""
        return np.concatenate([[0], np.cumsum([len(c) for c in self.channels])]).astype(int)

    @property
    def n_channels(self) -> int:
        """Total number of channels C."""
        return int(self.channel_start[-1])

    def index(self, name: str) -> int:
        """Index of the joint called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"no joint named {name!r}; joints are {', '.join(self.names)}") from None

    def children(self, j: int) -> list[int]:
        """Indices of joint ``j``'s children."""
        return [k for k, p in enumerate(self.parents) if p == j]

    def descendants(self, j: int) -> list[int]:
        """Indices of joint ``j`` and every joint below it."""
        out = [j]
        for k in range(j + 1, self.n_joints):
            if self.parents[k] in out:
                out.append(k)
        return out

    def rotation_order(self, j: int) -> str:
        """scipy intrinsic order string of joint ``j``'s rotation channels (``""`` if none)."""
        return euler_order(self.channels[j])

    def column(self, j: int, channel: str) -> int | None:
        """Column of joint ``j``'s channel ``channel`` in the values array, or None."""
        if channel not in self.channels[j]:
            return None
        return int(self.channel_start[j] + self.channels[j].index(channel))

    def channel_names(self) -> list[str]:
        """``"Joint.Channel"`` for every column, in file order."""
        return [f"{n}.{c}" for n, chans in zip(self.names, self.channels) for c in chans]

    def same_as(self, other: Skeleton, *, atol: float = 1e-9) -> bool:
        """True when ``other`` has the same joints, channels and offsets."""
        return (
            self.names == other.names
            and self.parents == other.parents
            and self.channels == other.channels
            and np.allclose(self.offsets, other.offsets, atol=atol)
        )


@dataclass(frozen=True, eq=False)
class Motion:
    """A skeleton animated over T frames.

    Parameters
    ----------
    skeleton : Skeleton
    values : (T, C) ndarray of float64
        Channel values in file order: rotations in degrees, positions in file
        units.
    frame_time_s : float
        Seconds per frame, exactly as in the file.
    name : str, optional
        A label (the file name when read from a file).
    """

    skeleton: Skeleton
    values: np.ndarray
    frame_time_s: float
    name: str = ""

    def __post_init__(self):
        vals = _frozen(self.values)
        if vals.ndim != 2 or vals.shape[1] != self.skeleton.n_channels:
            raise ValueError(f"values must be (T, {self.skeleton.n_channels}), got shape {vals.shape!r}")
        if not (self.frame_time_s > 0 and np.isfinite(self.frame_time_s)):
            raise ValueError(f"frame_time_s must be positive and finite, got {self.frame_time_s!r}")
        object.__setattr__(self, "values", vals)
        object.__setattr__(self, "frame_time_s", float(self.frame_time_s))

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.values.shape[0])

    @property
    def fps(self) -> float:
        """Frame rate, snapped to the nominal rate (see :func:`fps_from_frame_time`)."""
        return fps_from_frame_time(self.frame_time_s)

    @property
    def duration_s(self) -> float:
        """``n_frames * frame_time_s``."""
        return self.n_frames * self.frame_time_s

    def replace(self, **changes) -> Motion:
        """A new motion with fields replaced (``values=``, ``frame_time_s=``, ...)."""
        return dataclasses.replace(self, **changes)

    def channel(self, joint: str, channel: str) -> np.ndarray:
        """``(T,)`` values of one channel, e.g. ``motion.channel("Hips", "Yposition")``."""
        j = self.skeleton.index(joint)
        col = self.skeleton.column(j, channel)
        if col is None:
            raise ValueError(f"joint {joint!r} has no channel {channel!r}")
        return self.values[:, col]

    def __repr__(self) -> str:
        return (
            f"Motion({self.name!r}, joints={self.skeleton.n_joints}, "
            f"channels={self.skeleton.n_channels}, frames={self.n_frames}, fps={self.fps:g})"
        )


@dataclass(frozen=True, eq=False)
class Kinematics:
    """World pose of every joint in every frame (the result of forward kinematics).

    Parameters
    ----------
    positions : (T, J, 3) ndarray of float64
        World position of each joint.
    rotations : (T, J, 3, 3) ndarray of float64
        World rotation matrix of each joint (joint frame to world).
    end_sites : (T, J, 3) ndarray of float64
        World position of each joint's End Site (NaN where it has none).
    """

    positions: np.ndarray
    rotations: np.ndarray
    end_sites: np.ndarray


# ----------------------------------------------------------------- rotations


def _euler_rotations(angles_deg: np.ndarray, order: str) -> Rotation:
    return Rotation.from_euler(order, angles_deg, degrees=True)


def local_rotations(motion: Motion) -> np.ndarray:
    """Each joint's rotation relative to its parent, as quaternions.

    Parameters
    ----------
    motion : Motion

    Returns
    -------
    (T, J, 4) ndarray of float64
        Unit quaternions ``(x, y, z, w)``; identity for joints without
        rotation channels.
    """
    sk = motion.skeleton
    T = motion.n_frames
    q = np.zeros((T, sk.n_joints, 4))
    q[..., 3] = 1.0
    for j in range(sk.n_joints):
        order = sk.rotation_order(j)
        if not order:
            continue
        cols = [sk.column(j, f"{a}rotation") for a in order]
        q[:, j] = _euler_rotations(motion.values[:, cols], order).as_quat()
    return q


def local_translations(motion: Motion) -> np.ndarray:
    """Each joint's translation from its parent: OFFSET, replaced by position channels.

    Returns
    -------
    (T, J, 3) ndarray of float64
    """
    sk = motion.skeleton
    t = np.broadcast_to(sk.offsets, (motion.n_frames, sk.n_joints, 3)).copy()
    for j in range(sk.n_joints):
        for axis, a in enumerate("XYZ"):
            col = sk.column(j, f"{a}position")
            if col is not None:
                t[:, j, axis] = motion.values[:, col]
    return t


def forward_kinematics(motion: Motion) -> Kinematics:
    """World positions and rotations of every joint, vectorised over frames.

    Examples
    --------
    >>> from videoloop.mocap.synth import turning_joint
    >>> fk = forward_kinematics(turning_joint(n_frames=91))
    >>> fk.positions.shape
    (91, 4, 3)
    >>> np.round(fk.end_sites[90, 3], 6)  # the tip after turning 90 degrees about Z
    array([-30.,  10.,   0.])
    """
    sk = motion.skeleton
    R_local = Rotation.from_quat(local_rotations(motion).reshape(-1, 4)).as_matrix()
    R_local = R_local.reshape(motion.n_frames, sk.n_joints, 3, 3)
    t_local = local_translations(motion)
    T, J = motion.n_frames, sk.n_joints
    pos = np.empty((T, J, 3))
    rot = np.empty((T, J, 3, 3))
    ends = np.full((T, J, 3), np.nan)
    for j, p in enumerate(sk.parents):
        if p < 0:
            rot[:, j] = R_local[:, j]
            pos[:, j] = t_local[:, j]
        else:
            rot[:, j] = rot[:, p] @ R_local[:, j]
            pos[:, j] = pos[:, p] + np.einsum("tab,tb->ta", rot[:, p], t_local[:, j])
        if sk.end_sites[j] is not None:
            ends[:, j] = pos[:, j] + rot[:, j] @ sk.end_sites[j]
    return Kinematics(positions=pos, rotations=rot, end_sites=ends)


def _euler_alternatives(angles: np.ndarray, order: str) -> np.ndarray:
    """All equivalent 3-angle Euler triples (radians) modulo 2 pi: ``(2, ..., 3)``."""
    a = angles
    if len(order) != 3:
        return a[None]
    if order[0] == order[2]:  # proper Euler (ZXZ...): (a, b, c) ~ (a + pi, -b, c + pi)
        alt = np.stack([a[..., 0] + np.pi, -a[..., 1], a[..., 2] + np.pi], axis=-1)
    else:  # Tait-Bryan: (a, b, c) ~ (a + pi, pi - b, c + pi)
        alt = np.stack([a[..., 0] + np.pi, np.pi - a[..., 1], a[..., 2] + np.pi], axis=-1)
    return np.stack([a, alt])


def euler_nearest(angles_deg: np.ndarray, reference_deg: np.ndarray, order: str) -> np.ndarray:
    """The Euler triple equivalent to ``angles_deg`` that is nearest ``reference_deg``.

    Adds multiples of 360 degrees and, for 3-axis orders, also considers the
    second triple describing the same rotation, so a channel never jumps by
    360 (or flips through gimbal lock) where a nearby value exists.

    Parameters
    ----------
    angles_deg, reference_deg : (..., k) ndarray of float64
        Angles in degrees, ``k = len(order)``.
    order : str
        scipy intrinsic order string.

    Returns
    -------
    (..., k) ndarray of float64

    Examples
    --------
    >>> euler_nearest(np.array([179.0, 0, -179.0]), np.array([-178.0, 0, 178.0]), "ZXY")
    array([-181.,    0.,  181.])
    """
    a = np.deg2rad(np.asarray(angles_deg, dtype=np.float64))
    ref = np.deg2rad(np.asarray(reference_deg, dtype=np.float64))
    cands = _euler_alternatives(a, order)
    cands = ref + (cands - ref + np.pi) % (2 * np.pi) - np.pi
    dist = np.sum((cands - ref) ** 2, axis=-1)
    best = np.argmin(dist, axis=0)
    out = np.take_along_axis(cands, best[None, ..., None], axis=0)[0]
    return np.rad2deg(out)


def unwrap_euler(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Make a joint's Euler channels continuous over time.

    Each frame's triple is replaced by its equivalent nearest the previous
    frame's (see :func:`euler_nearest`); the first frame is kept.

    Parameters
    ----------
    angles_deg : (T, k) ndarray of float64
    order : str

    Returns
    -------
    (T, k) ndarray of float64
        The same rotations, without 360-degree jumps or gimbal flips.

    Examples
    --------
    >>> unwrap_euler(np.array([[170.0], [-175.0], [-160.0]]), "Z")
    array([[170.],
           [185.],
           [200.]])
    """
    out = np.array(angles_deg, dtype=np.float64, copy=True)
    for t in range(1, len(out)):
        out[t] = euler_nearest(out[t], out[t - 1], order)
    return out


def _as_euler(quats: np.ndarray, order: str) -> np.ndarray:
    """Euler angles (degrees) of quaternions for a 1-3 axis order."""
    full = order
    if len(order) < 3:
        full = order + "".join(a for a in "XYZ" if a not in order)[: 3 - len(order)]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Gimbal lock detected")
        e = Rotation.from_quat(quats.reshape(-1, 4)).as_euler(full, degrees=True)
    return e.reshape(quats.shape[:-1] + (3,))[..., : len(order)]


def with_local_rotations(motion: Motion, quats: np.ndarray, *, joints=None) -> Motion:
    """A new motion whose rotation channels encode the given local rotations.

    Euler angles are chosen nearest the motion's current channel values
    (:func:`euler_nearest`), so the channels stay continuous and close to
    the original. Joints with fewer than three rotation channels can only
    take rotations about their axes; the rest of the rotation is dropped.

    Parameters
    ----------
    motion : Motion
    quats : (T, J, 4) ndarray of float64
        Local rotations, ``(x, y, z, w)``, for every joint.
    joints : iterable of int, optional
        Only these joints are changed (default: every joint with rotation
        channels).

    Returns
    -------
    Motion
    """
    sk = motion.skeleton
    quats = np.asarray(quats, dtype=np.float64)
    if quats.shape != (motion.n_frames, sk.n_joints, 4):
        raise ValueError(f"quats must be {(motion.n_frames, sk.n_joints, 4)}, got {quats.shape!r}")
    vals = np.array(motion.values, copy=True)
    for j in range(sk.n_joints) if joints is None else joints:
        order = sk.rotation_order(j)
        if not order:
            continue
        cols = [sk.column(j, f"{a}rotation") for a in order]
        e = _as_euler(quats[:, j], order)
        vals[:, cols] = (
            euler_nearest(e, vals[:, cols], order)
            if len(order) == 3
            else (vals[:, cols] + (e - vals[:, cols] + 180.0) % 360.0 - 180.0)
        )
    return motion.replace(values=vals)


def with_root_positions(motion: Motion, positions: np.ndarray, *, joint: int | None = None) -> Motion:
    """A new motion with joint ``joint``'s position channels set to ``positions``.

    Parameters
    ----------
    positions : (T, 3) ndarray of float64
        Local translation (parent frame) of the joint; only the axes the joint
        has position channels for are written.
    joint : int, optional
        Default: the first joint with position channels that moves.
    """
    sk = motion.skeleton
    j = translation_joint(motion) if joint is None else joint
    positions = np.asarray(positions, dtype=np.float64)
    if positions.shape != (motion.n_frames, 3):
        raise ValueError(f"positions must be {(motion.n_frames, 3)}, got {positions.shape!r}")
    vals = np.array(motion.values, copy=True)
    for axis, a in enumerate("XYZ"):
        col = sk.column(j, f"{a}position")
        if col is not None:
            vals[:, col] = positions[:, axis]
    return motion.replace(values=vals)


def shift_world(motion: Motion, delta: np.ndarray, *, joint: int | None = None) -> Motion:
    """A new motion whose body is moved by world offsets ``delta`` (T, 3) in each frame.

    The offset goes into the position channels of ``joint`` (default: the
    nearest joint at or above the hips that has position channels, found as
    :func:`translation_joint`), through its parent's world rotation.
    """
    sk = motion.skeleton
    delta = np.asarray(delta, dtype=np.float64)
    if delta.shape != (motion.n_frames, 3):
        raise ValueError(f"delta must be {(motion.n_frames, 3)}, got {delta.shape!r}")
    j = translation_joint(motion) if joint is None else joint
    p = sk.parents[j]
    if p >= 0:
        R = forward_kinematics(motion).rotations[:, p]
        local = np.einsum("tba,tb->ta", R, delta)
    else:
        local = delta
    return with_root_positions(motion, local_translations(motion)[:, j] + local, joint=j)


def turned(motion: Motion, degrees: float) -> Motion:
    """A new motion turned by ``degrees`` about the up axis through the origin.

    Every root joint's rotation and translation is turned; nothing else
    changes (the walk now heads elsewhere).

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=1).motion
    >>> t = turned(w, 90.0)
    >>> np.round(forward_kinematics(t).positions[-1, 0], 3)  # the hips went toward +X instead of +Z
    array([43.333, 89.066,  0.   ])
    """
    axis = "XYZ"[UP_AXIS]
    R = Rotation.from_euler(axis, [degrees], degrees=True)
    q = local_rotations(motion)
    t = local_translations(motion)
    roots = [j for j, p in enumerate(motion.skeleton.parents) if p < 0]
    for j in roots:
        q[:, j] = (R * Rotation.from_quat(q[:, j])).as_quat()
    out = with_local_rotations(motion, q, joints=roots)
    for j in roots:
        if any(c.endswith("position") for c in motion.skeleton.channels[j]):
            out = with_root_positions(out, R.apply(t[:, j]), joint=j)
    return out


def translation_joint(motion: Motion) -> int:
    """The joint whose position channels carry the body's travel.

    The position-channel joint whose local translation varies most over the
    clip (a dummy root that stays put loses to the hips below it).
    """
    sk = motion.skeleton
    t = local_translations(motion)
    best, best_var = None, -1.0
    for j in range(sk.n_joints):
        if not any(c.endswith("position") for c in sk.channels[j]):
            continue
        var = float(np.ptp(t[:, j], axis=0).sum()) if motion.n_frames else 0.0
        if var > best_var + 1e-9:
            best, best_var = j, var
    if best is None:
        raise ValueError("the skeleton has no position channels")
    return best


def to_rotvecs(quats: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (radians) of quaternions ``(..., 4)``."""
    q = np.asarray(quats, dtype=np.float64)
    return Rotation.from_quat(q.reshape(-1, 4)).as_rotvec().reshape(q.shape[:-1] + (3,))


def from_rotvecs(rotvecs: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` of rotation vectors ``(..., 3)`` (radians)."""
    r = np.asarray(rotvecs, dtype=np.float64)
    return Rotation.from_rotvec(r.reshape(-1, 3)).as_quat().reshape(r.shape[:-1] + (4,))


# ------------------------------------------------------------ resampling


def quat_slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation between quaternion arrays, elementwise.

    Parameters
    ----------
    q0, q1 : (..., 4) ndarray of float64
        Unit quaternions ``(x, y, z, w)``.
    u : (...) ndarray of float64
        Interpolation parameters in [0, 1], broadcast against the leading axes.

    Returns
    -------
    (..., 4) ndarray of float64
        Unit quaternions along the shorter arc.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-8
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(small, u, np.sin(u * theta) / safe)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def resample_at(motion: Motion, times: np.ndarray, *, frame_time_s: float | None = None) -> Motion:
    """A new motion sampled at fractional frame positions ``times``.

    Rotations are interpolated by slerp, positions linearly; the Euler
    channels of the result stay nearest the linearly interpolated originals.

    Parameters
    ----------
    motion : Motion
    times : (N,) ndarray of float64
        Frame positions in ``[0, T - 1]`` (clipped).
    frame_time_s : float, optional
        Frame time of the result (default: the motion's).
    """
    T = motion.n_frames
    if T == 0:
        raise ValueError("cannot resample a motion with no frames")
    t = np.clip(np.asarray(times, dtype=np.float64), 0.0, T - 1)
    i0 = np.floor(t).astype(int)
    i1 = np.minimum(i0 + 1, T - 1)
    u = t - i0
    lin = motion.values[i0] * (1.0 - u)[:, None] + motion.values[i1] * u[:, None]
    q = local_rotations(motion)
    qs = quat_slerp(q[i0], q[i1], np.broadcast_to(u[:, None], q[i0].shape[:-1]))
    out = motion.replace(values=lin, frame_time_s=frame_time_s or motion.frame_time_s)
    return with_local_rotations(out, qs)


def resample(motion: Motion, n_frames: int, *, keep_duration: bool = False) -> Motion:
    """Retime a motion to ``n_frames`` frames spanning the same first..last pose.

    Parameters
    ----------
    motion : Motion
    n_frames : int
        Number of frames of the result (>= 1; a one-frame motion repeats).
    keep_duration : bool
        False (default): the frame time is kept, so the motion plays slower
        or faster (a retime). True: the frame time changes so the duration
        stays (a change of frame rate).

    Examples
    --------
    >>> from videoloop.mocap.synth import turning_joint
    >>> m = resample(turning_joint(n_frames=45), 89)
    >>> m.n_frames, round(float(m.channel("Joint1", "Zrotation")[3]), 9)
    (89, 1.5)
    """
    if int(n_frames) != n_frames or n_frames < 1:
        raise ValueError(f"n_frames must be a positive integer, got {n_frames!r}")
    T = motion.n_frames
    times = np.linspace(0.0, T - 1, int(n_frames)) if n_frames > 1 else np.zeros(1)
    ft = motion.frame_time_s
    if keep_duration and n_frames > 1 and T > 1:
        ft = ft * (T - 1) / (n_frames - 1)
    return resample_at(motion, times, frame_time_s=ft)


def cut(motion: Motion, start: int, stop: int) -> Motion:
    """Frames ``start .. stop - 1`` as a new motion (Python slice semantics, no step)."""
    T = motion.n_frames
    if not (0 <= start < stop <= T):
        raise ValueError(f"need 0 <= start < stop <= {T}, got start={start!r}, stop={stop!r}")
    return motion.replace(values=motion.values[start:stop])


def join(first: Motion, second: Motion, *, blend_frames: int = 0) -> Motion:
    """``second`` appended to ``first``, its travel continuing where ``first`` ends.

    The second clip's root is moved horizontally so that its first frame
    starts where the first clip's last frame is; with ``blend_frames > 0``
    the last ``blend_frames`` of ``first`` cross-fade (slerp) into the first
    ``blend_frames`` of ``second``, shortening the result by that many frames.

    Raises
    ------
    ValueError
        The skeletons differ, or ``blend_frames`` is out of range.
    """
    if not first.skeleton.same_as(second.skeleton):
        raise ValueError("first and second must have the same skeleton (names, channels, offsets)")
    if not 0 <= blend_frames <= min(first.n_frames, second.n_frames):
        raise ValueError(
            f"blend_frames must be in 0..{min(first.n_frames, second.n_frames)}, got {blend_frames!r}"
        )
    j = translation_joint(first)
    horiz = [a for a in range(3) if a != UP_AXIS]
    p1 = local_translations(first)[:, j]
    p2 = local_translations(second)[:, j]
    shift = np.zeros(3)
    k = blend_frames
    anchor = first.n_frames - k if k else first.n_frames - 1
    shift[horiz] = p1[anchor, horiz] - p2[0, horiz]
    if k == 0:
        shift[horiz] += p1[-1, horiz] - p1[-2, horiz] if first.n_frames > 1 else 0.0
    second = with_root_positions(second, p2 + shift, joint=j)
    if k == 0:
        return first.replace(values=np.concatenate([first.values, second.values]))
    a, b = first.values[-k:], second.values[:k]
    w = 0.5 - 0.5 * np.cos(np.pi * (np.arange(k) + 0.5) / k)
    mixed = first.replace(values=a * (1 - w[:, None]) + b * w[:, None])
    qa = local_rotations(first.replace(values=a))
    qb = local_rotations(second.replace(values=b))
    mixed = with_local_rotations(mixed, quat_slerp(qa, qb, np.broadcast_to(w[:, None], qa.shape[:-1])))
    return first.replace(values=np.concatenate([first.values[:-k], mixed.values, second.values[k:]]))
