"""Body-frame poses: the heading of a walker and per-frame pose features.

The *body frame* of a frame is centred on the hips joint, with +Y up, +Z
the direction the body faces (heading: horizontal, smoothed over time) and
+X the performer's left. Poses in it do not change when the walker travels
or turns, so they can be compared across frames and across clips;
:func:`pose_features` turns them into the per-frame vectors the similarity
engine compares (the mocap counterpart of matted video thumbnails).

To find the cycle of a BVH walk with the video-looping selection::

    from videoloop.mocap import read_bvh
    from videoloop.mocap.pose import pose_features
    motion = read_bvh(path)
    features = pose_features(motion)            # (T, d) float32
    # videoloop.loop.best_loop_from_features(features, fps=motion.fps, ...)
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .body import BodyMap, body_roles, find_body, measure
from .conventions import UP_AXIS
from .motion import Motion, forward_kinematics

__all__ = [
    "facing",
    "travel_direction",
    "to_body_frame",
    "body_positions",
    "pose_features",
    "feature_joints",
    "mean_posture",
    "posture_gap",
]


def _horizontal_unit(v: np.ndarray) -> np.ndarray:
    v = np.array(v, dtype=np.float64, copy=True)
    v[..., UP_AXIS] = 0.0
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n < 1e-12, 1.0, n)


def facing(positions: np.ndarray, body: BodyMap, *, fps: float, smooth_s: float = 0.25) -> np.ndarray:
    """The horizontal direction the body faces in each frame.

    The left-right line through the hip joints and the one through the
    shoulders, averaged and smoothed over ``smooth_s`` seconds (so the
    pelvis' twist within a step does not count), turned 90 degrees.

    Parameters
    ----------
    positions : (T, J, 3) ndarray of float64
        World joint positions (from :func:`~videoloop.mocap.motion.forward_kinematics`).
    body : BodyMap
    fps : float
    smooth_s : float
        Gaussian sigma of the smoothing, seconds (0 for none).

    Returns
    -------
    (T, 3) ndarray of float64
        Unit horizontal vectors.
    """
    lat = _horizontal_unit(positions[:, body.left_leg.upper] - positions[:, body.right_leg.upper])
    lat = lat + _horizontal_unit(positions[:, body.left_arm.upper] - positions[:, body.right_arm.upper])
    if smooth_s > 0 and len(lat) > 1:
        lat = gaussian_filter1d(lat, sigma=smooth_s * fps, axis=0, mode="nearest")
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    return _horizontal_unit(np.cross(lat, up))


def travel_direction(
    positions: np.ndarray, body: BodyMap, *, start: int = 0, stop: int | None = None
) -> np.ndarray:
    """The horizontal direction the hips travel from ``start`` to ``stop - 1``: ``(3,)`` unit.

    Falls back to the mean facing direction when the hips barely move (less
    than 1 % of the path's largest extent, or not at all).
    """
    stop = len(positions) if stop is None else stop
    hips = positions[start:stop, body.hips]
    d = hips[-1] - hips[0]
    d[UP_AXIS] = 0.0
    if np.linalg.norm(d) > 1e-6 and np.linalg.norm(d) > 0.01 * float(np.ptp(hips, axis=0).max()):
        return d / np.linalg.norm(d)
    f = facing(positions[start:stop], body, fps=1.0, smooth_s=0).mean(axis=0)
    return _horizontal_unit(f)


def to_body_frame(vectors: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """Express world vectors in the frame (left, up, forward) given by ``forward``.

    Parameters
    ----------
    vectors : (T, ..., 3) ndarray
    forward : (T, 3) or (3,) ndarray
        Horizontal unit vectors (per frame, or one for all).

    Returns
    -------
    (T, ..., 3) ndarray of float64
        Components along (left, up, forward): X = left, Y = up, Z = forward.
    """
    f = np.asarray(forward, dtype=np.float64)
    up = np.zeros(3)
    up[UP_AXIS] = 1.0
    left = np.cross(up, f)
    basis = np.stack([left, np.broadcast_to(up, f.shape), f], axis=-2)  # (..., 3 axes, 3)
    v = np.asarray(vectors, dtype=np.float64)
    if basis.ndim == 2:
        return v @ basis.T
    extra = v.ndim - 2
    b = basis.reshape(basis.shape[:1] + (1,) * extra + (3, 3))
    return np.einsum("...ab,...b->...a", b, v)


def body_positions(
    motion: Motion,
    *,
    body: BodyMap | None = None,
    forward: str | np.ndarray = "facing",
    positions: np.ndarray | None = None,
) -> np.ndarray:
    """Joint positions relative to the hips, in the body frame.

    Parameters
    ----------
    motion : Motion
    body : BodyMap, optional
    forward : {'facing', 'travel'} or (3,) ndarray
        Heading per frame from :func:`facing`, one heading for the clip from
        :func:`travel_direction`, or a given unit vector.
    positions : (T, J, 3) ndarray, optional
        Precomputed world positions.

    Returns
    -------
    (T, J, 3) ndarray of float64
        X = left, Y = up, Z = forward, hips at the origin.
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions if positions is None else positions
    if isinstance(forward, str):
        if forward == "facing":
            fwd = facing(P, body, fps=motion.fps)
        elif forward == "travel":
            fwd = travel_direction(P, body)
        else:
            raise ValueError(f"forward must be 'facing', 'travel' or a vector, got {forward!r}")
    else:
        fwd = _horizontal_unit(np.asarray(forward, dtype=np.float64))
    return to_body_frame(P - P[:, body.hips : body.hips + 1], fwd)


def feature_joints(body: BodyMap) -> list[int]:
    """The joints pose features describe: every joint with a role but the hips, in file order."""

    return sorted(j for j in body_roles(body) if j != body.hips)


def pose_features(motion: Motion, *, body: BodyMap | None = None, velocity_s: float = 0.1) -> np.ndarray:
    """Per-frame pose vectors for the similarity engine.

    Each frame's vector holds the joints with a role below the hips
    (:func:`feature_joints`: spine, neck, head, legs, arms; not fingers, end
    joints or CMU's zero-length ``LHipJoint``, so that skeletons of
    different families give comparable vectors) relative to the hips in the
    body frame, the hips' height above its median, and the
    velocities of all of these plus the hips' horizontal velocity in the body
    frame. Lengths are divided by the leg length, and velocities multiplied
    by ``velocity_s`` (a displacement over that many seconds), so one vector
    does not depend on the performer's size or the frame rate.

    Parameters
    ----------
    motion : Motion
    body : BodyMap, optional
    velocity_s : float
        Weight of the velocities, seconds.

    Returns
    -------
    (T, d) ndarray of float32
        ``d = 2 * (3 * J_body + 1) + 3`` with ``J_body`` the :func:`feature_joints`.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=3, stride_frames=30)
    >>> f = pose_features(w.motion)
    >>> f.shape, f.dtype
    ((90, 125), dtype('float32'))
    >>> bool(np.linalg.norm(f[10] - f[40]) < 1e-3 < np.linalg.norm(f[10] - f[25]))  # one stride apart
    True
    """
    body = body or find_body(motion.skeleton)
    fk = forward_kinematics(motion)
    P = fk.positions
    scale = measure(motion, body=body, positions=P).leg_length
    fwd = facing(P, body, fps=motion.fps)
    joints = feature_joints(body)
    rel = to_body_frame(P[:, joints] - P[:, body.hips : body.hips + 1], fwd) / scale
    hips = P[:, body.hips]
    height = (hips[:, UP_AXIS] - np.median(hips[:, UP_AXIS]))[:, None] / scale
    pose = np.concatenate([rel.reshape(len(P), -1), height], axis=1)
    T = len(P)
    if T > 1:
        vel = np.gradient(pose, axis=0) * motion.fps * velocity_s
        travel = to_body_frame(np.gradient(hips, axis=0), fwd) * motion.fps * velocity_s / scale
    else:
        vel = np.zeros_like(pose)
        travel = np.zeros((T, 3))
    return np.concatenate([pose, vel, travel], axis=1).astype(np.float32)


def mean_posture(motion: Motion, *, middle: float = 0.6, body: BodyMap | None = None) -> np.ndarray:
    """A walk's posture: mean joint positions relative to the hips, heading removed.

    Over the middle ``middle`` fraction of the frames, every joint below the
    hips relative to the hips, rotated about the vertical so that the walking
    direction over those frames (:func:`travel_direction`) is +Z.

    Returns
    -------
    (J_body, 3) ndarray of float64
        In file units; X = left, Y = up, Z = forward.
    """
    if not 0 < middle <= 1:
        raise ValueError(f"middle must be in (0, 1], got {middle!r}")
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    T = len(P)
    a = int(round(0.5 * (1 - middle) * T))
    b = max(a + 1, int(round(0.5 * (1 + middle) * T)))
    fwd = travel_direction(P, body, start=a, stop=b)
    joints = [j for j in motion.skeleton.descendants(body.hips) if j != body.hips]
    rel = to_body_frame(P[a:b][:, joints] - P[a:b][:, body.hips : body.hips + 1], fwd)
    return rel.mean(axis=0)


def posture_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance between corresponding joints of two postures (file units)."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b), axis=-1).mean())
