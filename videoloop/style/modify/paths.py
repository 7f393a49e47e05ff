"""Longer or shorter motion paths by multiresolution filtering (Lehtonen & Takala 3.2).

Bruderlin and Williams' motion signal processing: each signal is split into
frequency bands without phase shift, chosen bands are multiplied by a gain,
and the bands are summed back. The split is a Laplacian pyramid of
zero-phase Gaussian low-pass filters whose cut-offs halve from the Nyquist
rate (:func:`band_edges`): band ``k`` holds what the low-pass at edge ``k``
keeps and the one at edge ``k + 1`` removes, and what is left below the last
edge is the residual, so the bands and the residual sum back to the signal
exactly. At 100 fps the bands whose centre lies in 1.0-12.5 Hz span
0.78-12.5 Hz (the paper's "middle bands"); at 30 fps 0.94-15 Hz.

Joint rotations are filtered as the paper does, as two orthogonal vectors
pointing along the bone (the rotated direction to the joint's child, and one
perpendicular to it), then orthonormalised and turned back into rotations:
bone lengths stay exact, and nothing wraps or locks as Euler angles do. The
travel joint's position is filtered with the same gains (its straight-line
travel sits in the residual: the signals are padded by an odd reflection
about their ends, so a steady walk's ramp has no band content). Other
position channels are left alone. Gain 1 on every band is the identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from ...mocap.motion import (
    Motion,
    Skeleton,
    local_rotations,
    local_translations,
    translation_joint,
    with_local_rotations,
    with_root_positions,
)
from ._rotations import matrices, quats_of, unit

__all__ = [
    "PathConfig",
    "BandSplit",
    "band_edges",
    "band_split",
    "band_gains",
    "filter_signal",
    "bone_vectors",
    "from_bone_vectors",
    "modify_paths",
]

# sigma (frames) of a Gaussian whose frequency response is 1/2 at f cycles per frame: sqrt(ln 2 / 2) / (pi f)
_HALF_POWER = np.sqrt(np.log(2.0) / 2.0) / np.pi


@dataclass(frozen=True)
class PathConfig:
    """How the motion paths are changed.

    Parameters
    ----------
    gain : float
        Multiplier of the chosen bands: < 1 shorter paths, > 1 longer, 1 none.
    bands_hz : (float, float)
        The bands whose (geometric) centre frequency lies in ``lo..hi`` Hz get
        the gain (the paper: the middle bands, 1.0-12.5 Hz).
    min_hz : float
        The pyramid's last edge is the lowest octave edge at or above this;
        everything slower is the residual, never changed.
    """

    gain: float = 1.0
    bands_hz: tuple = (1.0, 12.5)
    min_hz: float = 0.25

    def __post_init__(self):
        lo, hi = self.bands_hz
        if not (np.isfinite(self.gain) and self.gain >= 0):
            raise ValueError(f"gain must be finite and >= 0, got {self.gain!r}")
        if not (0 < lo < hi):
            raise ValueError(f"bands_hz must be (lo, hi) with 0 < lo < hi, got {self.bands_hz!r}")
        if not self.min_hz > 0:
            raise ValueError(f"min_hz must be positive, got {self.min_hz!r}")
        object.__setattr__(self, "bands_hz", (float(lo), float(hi)))


@dataclass(frozen=True, eq=False)
class BandSplit:
    """A signal split into frequency bands.

    Parameters
    ----------
    bands : (K, T, ...) ndarray of float64
        Band ``k`` covers ``edges_hz[k + 1] .. edges_hz[k]``, highest first.
    residual : (T, ...) ndarray of float64
        What lies below ``edges_hz[-1]``.
    edges_hz : (K + 1,) ndarray of float64
        Band edges, descending from the Nyquist rate.
    """

    bands: np.ndarray
    residual: np.ndarray
    edges_hz: np.ndarray

    @property
    def centres_hz(self) -> np.ndarray:
        """``(K,)`` geometric centre of each band."""
        return np.sqrt(self.edges_hz[:-1] * self.edges_hz[1:])

    def total(self, gains=None) -> np.ndarray:
        """``residual + sum_k gains[k] * bands[k]`` (all gains 1 by default): ``(T, ...)``."""
        g = np.ones(len(self.bands)) if gains is None else np.asarray(gains, dtype=np.float64)
        return self.residual + np.tensordot(g, self.bands, axes=1)


def band_edges(fps: float, *, min_hz: float = 0.25) -> np.ndarray:
    """Octave band edges ``fps/2, fps/4, ...`` down to the last one at or above ``min_hz``.

    Examples
    --------
    >>> band_edges(30.0).tolist()
    [15.0, 7.5, 3.75, 1.875, 0.9375, 0.46875]
    >>> band_edges(100.0, min_hz=0.5).tolist()
    [50.0, 25.0, 12.5, 6.25, 3.125, 1.5625, 0.78125]
    """
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    edges = [fps / 2.0]
    while edges[-1] / 2.0 >= min_hz:
        edges.append(edges[-1] / 2.0)
    return np.array(edges)


def _pad_odd(x: np.ndarray, n: int) -> np.ndarray:
    """Pad along axis 0 by an odd reflection about the end samples (keeps lines straight)."""
    n = min(n, len(x) - 1)
    if n < 1:
        return x
    head = 2.0 * x[:1] - x[n:0:-1]
    tail = 2.0 * x[-1:] - x[-2 : -n - 2 : -1]
    return np.concatenate([head, x, tail])


def _lowpass(x: np.ndarray, cutoff_hz: float, fps: float) -> np.ndarray:
    sigma = _HALF_POWER / (cutoff_hz / fps)
    n = int(np.ceil(4 * sigma))
    pad = min(n, len(x) - 1)
    y = gaussian_filter1d(_pad_odd(x, n), sigma=sigma, axis=0, mode="nearest", truncate=4.0)
    return y[pad : pad + len(x)] if pad > 0 else y


def band_split(signal: np.ndarray, *, fps: float, min_hz: float = 0.25) -> BandSplit:
    """Split a signal into octave bands with zero-phase Gaussian low-pass filters.

    Parameters
    ----------
    signal : (T, ...) ndarray of float64
        Time along axis 0.
    fps : float
        Frame rate: the band edges follow it.
    min_hz : float
        See :func:`band_edges`.

    Returns
    -------
    BandSplit
        ``split.total()`` equals ``signal`` (to rounding).

    Examples
    --------
    >>> x = np.sin(np.linspace(0, 20, 200))[:, None]
    >>> s = band_split(x, fps=30.0)
    >>> s.bands.shape, bool(np.allclose(s.total(), x, atol=1e-12))
    ((5, 200, 1), True)
    """
    x = np.asarray(signal, dtype=np.float64)
    edges = band_edges(fps, min_hz=min_hz)
    levels = [x] + [_lowpass(x, e, fps) if len(x) > 1 else x for e in edges[1:]]
    bands = np.stack([levels[k] - levels[k + 1] for k in range(len(edges) - 1)]) if len(edges) > 1 else None
    if bands is None:
        bands = np.zeros((0,) + x.shape)
    return BandSplit(bands=bands, residual=levels[-1], edges_hz=edges)


def band_gains(edges_hz: np.ndarray, bands_hz, gain: float) -> np.ndarray:
    """``(K,)`` gains: ``gain`` for bands whose centre lies in ``bands_hz``, 1 elsewhere.

    Examples
    --------
    >>> band_gains(band_edges(100.0), (1.0, 12.5), 2.0).tolist()  # 0.78-12.5 Hz of 50-0.39 Hz
    [1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 1.0]
    """
    e = np.asarray(edges_hz, dtype=np.float64)
    centres = np.sqrt(e[:-1] * e[1:])
    lo, hi = bands_hz
    return np.where((centres >= lo) & (centres <= hi), float(gain), 1.0)


def filter_signal(signal: np.ndarray, *, fps: float, config: PathConfig = PathConfig()) -> np.ndarray:
    """A signal with its chosen bands multiplied by the gain: ``(T, ...)``."""
    split = band_split(signal, fps=fps, min_hz=config.min_hz)
    return split.total(band_gains(split.edges_hz, config.bands_hz, config.gain))


def _bone_axes(skeleton: Skeleton) -> np.ndarray:
    """``(J, 3, 3)``: per joint, columns u (toward the child), w (perpendicular), u x w, in its frame."""
    sk = skeleton
    out = np.empty((sk.n_joints, 3, 3))
    for j in range(sk.n_joints):
        kids = sk.children(j)
        cands = [sk.offsets[k] for k in kids] + [sk.end_sites[j]] + [sk.offsets[j]]
        u = next((c for c in cands if c is not None and np.linalg.norm(c) > 1e-9), np.array([1.0, 0, 0]))
        u = unit(u)
        ref = np.eye(3)[int(np.argmin(np.abs(u)))]
        w = unit(ref - (ref @ u) * u)
        out[j] = np.stack([u, w, np.cross(u, w)], axis=1)
    return out


def bone_vectors(motion: Motion) -> np.ndarray:
    """Each joint's local rotation as two orthogonal vectors along and across its bone.

    Returns
    -------
    (T, J, 2, 3) ndarray of float64
        ``[..., 0, :]`` the rotated direction to the joint's child (or its End
        Site, or its own offset for a joint whose bone has no length),
        ``[..., 1, :]`` a rotated direction perpendicular to it, both in the
        parent's frame.
    """
    axes = _bone_axes(motion.skeleton)
    R = matrices(local_rotations(motion))  # (T, J, 3, 3)
    v = np.einsum("tjab,jbk->tjka", R, axes[:, :, :2])
    return v


def from_bone_vectors(vectors: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Local rotations (quaternions ``(T, J, 4)``) from (filtered) bone vectors ``(T, J, 2, 3)``.

    The vectors are orthonormalised first (the bone direction kept, the
    second vector made perpendicular to it).
    """
    axes = _bone_axes(skeleton)
    a = unit(vectors[..., 0, :])
    b = vectors[..., 1, :]
    b = unit(b - np.sum(a * b, axis=-1, keepdims=True) * a)
    c = np.cross(a, b)
    frame = np.stack([a, b, c], axis=-1)  # (T, J, 3, 3) columns
    R = frame @ np.swapaxes(axes, -1, -2)[None]
    return quats_of(R)


def modify_paths(motion: Motion, *, config: PathConfig = PathConfig()) -> Motion:
    """A new motion with longer (gain > 1) or shorter (gain < 1) motion paths.

    Parameters
    ----------
    motion : Motion
    config : PathConfig

    Returns
    -------
    Motion
        Same skeleton, frames and frame time; rotation channels and the
        travel joint's position channels changed. Feet may slide: repair
        them with :func:`videoloop.style.modify.feet.repair_feet`.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=2).motion
    >>> same = modify_paths(w, config=PathConfig(gain=1.0))
    >>> float(np.abs(same.values - w.values).max()) < 1e-6
    True
    """
    if motion.n_frames < 2:
        return motion.replace()
    sk = motion.skeleton
    fps = motion.fps
    rot_joints = [j for j in range(sk.n_joints) if sk.rotation_order(j)]
    vec = bone_vectors(motion)
    T = motion.n_frames
    flat = vec[:, rot_joints].reshape(T, -1)
    filtered = filter_signal(flat, fps=fps, config=config).reshape(T, len(rot_joints), 2, 3)
    new_vec = np.array(vec, copy=True)
    new_vec[:, rot_joints] = filtered
    quats = local_rotations(motion)
    quats[:, rot_joints] = from_bone_vectors(new_vec, sk)[:, rot_joints]
    out = with_local_rotations(motion, quats, joints=rot_joints)
    movers = {translation_joint(motion)} | {
        j
        for j in range(sk.n_joints)
        if sk.parents[j] < 0 and any(c.endswith("position") for c in sk.channels[j])
    }
    t = local_translations(motion)
    for j in sorted(movers):
        out = with_root_positions(out, filter_signal(t[:, j], fps=fps, config=config), joint=j)
    return out
