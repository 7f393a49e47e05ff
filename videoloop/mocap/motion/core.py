"""The motion model: :class:`Skeleton`, :class:`Motion`, local rotations and translations, forward kinematics."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import euler_order, fps_from_frame_time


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
