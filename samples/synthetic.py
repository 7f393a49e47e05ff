"""Synthetic walker clips with known answers.

A side-view articulated 2-D walker (head, torso, two arms of upper arm,
forearm and hand, two legs of thigh, shin and foot) is drawn with analytic
anti-aliasing over a green or blue screen, a static textured scene, or plain
grey. Everything the project needs to check itself against is known exactly:

- the gait is a function of ``phase = t / period_frames`` only, so the pose
  repeats exactly every ``period_frames`` frames (which may be a non-integer
  float, like real footage);
- the legs (and arms) of the two sides are half a cycle apart, so frame
  ``t + period/2`` has nearly the same silhouette as frame ``t`` with the legs
  swapped; the near-side limbs are lighter and the far-side limbs darker, so
  the colours tell a full stride (``period_frames``) from a step
  (``step_frames``);
- in ``'cross'`` mode the walker advances ``stride_px`` whole pixels per
  cycle with its stance foot planted (no sliding), so frame ``t + P`` is frame
  ``t`` shifted by exactly ``direction * stride_px`` pixels;
- ``alpha`` is the subject's true coverage. The cast shadow darkens the
  background but is not subject: its alpha is 0.

Coordinates: frames are ``(H, W, 3)`` uint8 RGB, alpha ``(H, W)`` float32 in
[0, 1], boxes :class:`videoloop.track.Box` (bottom/right exclusive).

Examples
--------
>>> spec = WalkerSpec(width=96, height=72, n_frames=4, period_frames=8, mode="in_place")
>>> clip = render_walker(spec)
>>> clip.frames.shape, clip.frames.dtype, clip.alpha.dtype
((4, 72, 96, 3), dtype('uint8'), dtype('float32'))
>>> clip.step_frames
4.0
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from videoloop.track import Box

__all__ = [
    "WalkerSpec",
    "WalkerFrame",
    "SyntheticClip",
    "iter_walker",
    "render_walker",
    "render_background",
    "WalkerGeometry",
    "walker_geometry",
    "render_nonperiodic",
    "SCREEN_RGB",
]

#: Nominal screen colours (before the screen's unevenness), RGB.
SCREEN_RGB = {"green": (56, 168, 72), "blue": (36, 74, 192)}

_MODES = ("cross", "in_place")
_BACKGROUNDS = ("green", "blue", "textured", "plain")
_CLOTHES = ("light", "dark")

# Body proportions in units of the figure's standing height.
_ANKLE_H = 0.045
_HEEL_BACK = 0.032
_TOE_FWD = 0.118
_SHIN = 0.245
_THIGH = 0.245
_TORSO = 0.285
_UPPER_ARM = 0.170
_FOREARM = 0.150
_HEAD_R = 0.063
# Gait timing (fractions of the cycle, from this foot's heel strike).
_FOOT_FLAT = 0.10
_HEEL_RISE = 0.42
_TOE_OFF = 0.62
_PITCH_STRIKE = math.radians(16.0)
_PITCH_TOE_OFF = math.radians(-38.0)
_REACH = 0.975
_SHADOW_STRENGTH = 0.45

# (near, far) colours per body part; 'light' tells the sides apart, 'dark' barely.
_PALETTES = {
    "light": {
        "torso": (204, 84, 62),
        "arm": ((242, 150, 108), (128, 46, 38)),
        "leg": ((228, 196, 128), (104, 72, 42)),
        "shoe": ((92, 70, 62), (34, 26, 24)),
        "hand": ((232, 186, 156), (168, 124, 100)),
        "head": (232, 186, 156),
        "hair": (62, 40, 30),
    },
    "dark": {
        "torso": (60, 54, 58),
        "arm": ((66, 60, 64), (56, 50, 54)),
        "leg": ((52, 50, 54), (46, 44, 48)),
        "shoe": ((32, 30, 30), (28, 26, 26)),
        "hand": ((226, 182, 152), (214, 170, 142)),
        "head": (226, 182, 152),
        "hair": (40, 30, 26),
    },
}


@dataclass(frozen=True)
class WalkerSpec:
    """What to render: size, gait, motion, background, noise.

    Parameters
    ----------
    width, height : int
        Frame size in pixels (each >= 16).
    n_frames : int
        Number of frames (>= 1).
    period_frames : float
        Frames per full gait cycle (two steps); an int or a non-integer float,
        >= 8.
    mode : {'cross', 'in_place'}
        ``'cross'``: the walker crosses the frame at the speed of its stride
        (feet planted). ``'in_place'``: it stays put, as on a treadmill.
    direction : {-1, +1}
        Walks toward the left (-1) or the right (+1) of the frame.
    background : {'green', 'blue', 'textured', 'plain'}
        A slightly uneven green or blue screen with a floor, a static
        colourful procedural scene, or neutral grey.
    shadow : bool
        Cast a soft shadow on the floor, behind and under the feet.
    noise_sigma : float
        Standard deviation of the per-pixel Gaussian noise, in grey levels.
    flicker : float
        Per-frame global gain is drawn uniformly from ``1 +- flicker``.
    figure_height_frac : float
        Standing height of the figure as a fraction of ``height``.
    start_x_frac : float or None
        Pelvis position at frame 0 as a fraction of ``width`` (may lie outside
        [0, 1]). None: in ``'cross'`` mode the path is centred on the frame,
        in ``'in_place'`` mode the walker is centred.
    seed : int
        Seed of the noise, flicker and textured scene.
    clothes : {'light', 'dark'}
        ``'light'``: near-side limbs clearly lighter than far-side ones;
        ``'dark'``: both sides nearly the same dark colour (the hard case).
    stride_frac : float
        Stride length (distance a foot travels per cycle) as a fraction of the
        figure height; rounded to whole pixels (:func:`walker_geometry`).
    floor_frac : float
        Image row of the floor contact line as a fraction of ``height``.
    """

    width: int = 320
    height: int = 240
    n_frames: int = 96
    period_frames: float = 24
    mode: str = "cross"
    direction: int = -1
    background: str = "green"
    shadow: bool = True
    noise_sigma: float = 2.0
    flicker: float = 0.02
    figure_height_frac: float = 0.6
    start_x_frac: float | None = None
    seed: int = 0
    clothes: str = "light"
    stride_frac: float = 0.75
    floor_frac: float = 0.88

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 16:
                raise ValueError(f"{name} must be an int >= 16, got {value!r}")
        if not isinstance(self.n_frames, (int, np.integer)) or self.n_frames < 1:
            raise ValueError(f"n_frames must be an int >= 1, got {self.n_frames!r}")
        if not np.isfinite(self.period_frames) or self.period_frames < 8:
            raise ValueError(f"period_frames must be >= 8, got {self.period_frames!r}")
        choices = {"mode": _MODES, "background": _BACKGROUNDS, "clothes": _CLOTHES}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.direction not in (-1, 1):
            raise ValueError(f"direction must be -1 or +1, got {self.direction!r}")
        if not 0.05 <= self.figure_height_frac <= 1.0:
            raise ValueError(f"figure_height_frac must be in [0.05, 1], got {self.figure_height_frac!r}")
        if not 0.2 <= self.stride_frac <= 1.5:
            raise ValueError(f"stride_frac must be in [0.2, 1.5], got {self.stride_frac!r}")
        if not 0.3 <= self.floor_frac <= 1.0:
            raise ValueError(f"floor_frac must be in [0.3, 1], got {self.floor_frac!r}")
        if self.noise_sigma < 0:
            raise ValueError(f"noise_sigma must be >= 0, got {self.noise_sigma!r}")
        if not 0 <= self.flicker < 0.5:
            raise ValueError(f"flicker must be in [0, 0.5), got {self.flicker!r}")


@dataclass(frozen=True)
class WalkerFrame:
    """One rendered frame.

    Attributes
    ----------
    index : int
        Frame index, 0-based.
    frame : (H, W, 3) ndarray of uint8
        RGB image.
    alpha : (H, W) ndarray of float32
        Ground-truth subject coverage in [0, 1]; the shadow is not subject.
    box : Box or None
        Bounding box of ``alpha > 0``; None when the walker is out of view.
    """

    index: int
    frame: np.ndarray
    alpha: np.ndarray
    box: Box | None


@dataclass(frozen=True)
class SyntheticClip:
    """A whole rendered clip and its ground truth.

    Attributes
    ----------
    frames : (T, H, W, 3) ndarray of uint8
    alpha : (T, H, W) ndarray of float32
    boxes : tuple of (Box or None)
        Per-frame bounding box of ``alpha > 0``.
    period_frames : float
        True full-cycle period (a stride: both legs).
    step_frames : float
        Half the period (one step: the legs swapped).
    background_plate : (H, W, 3) ndarray of uint8
        Clean plate: the background without subject, shadow, noise or flicker.
    spec : WalkerSpec
    """

    frames: np.ndarray
    alpha: np.ndarray
    boxes: tuple
    period_frames: float
    step_frames: float
    background_plate: np.ndarray
    spec: WalkerSpec


@dataclass(frozen=True)
class _Geometry:
    figure_px: float
    stride_px: int
    floor_y: float
    start_x: float
    hip_coeffs: np.ndarray  # Fourier coefficients of hip height over the phase


@dataclass(frozen=True)
class WalkerGeometry:
    """Pixel measures of the walker a spec produces.

    Attributes
    ----------
    figure_px : float
        Standing height of the figure (head top to soles).
    stride_px : int
        Pixels travelled per cycle in ``'cross'`` mode (a whole number, so
        frames a period apart are exact shifts); 0 in ``'in_place'`` mode.
    speed_px_per_frame : float
        Signed horizontal speed (negative: toward the left).
    floor_y : float
        Image row of the floor contact line.
    start_x : float
        Pelvis column at frame 0.
    """

    figure_px: float
    stride_px: int
    speed_px_per_frame: float
    floor_y: float
    start_x: float


def walker_geometry(spec: WalkerSpec) -> WalkerGeometry:
    """Pixel measures of the walker a spec produces.

    Parameters
    ----------
    spec : WalkerSpec

    Returns
    -------
    WalkerGeometry

    Examples
    --------
    >>> g = walker_geometry(WalkerSpec(height=240, figure_height_frac=0.5))
    >>> g.figure_px, g.stride_px, g.speed_px_per_frame
    (120.0, 90, -3.75)
    """
    geom = _geometry(spec)
    travel = geom.stride_px if spec.mode == "cross" else 0
    return WalkerGeometry(
        figure_px=geom.figure_px,
        stride_px=travel,
        speed_px_per_frame=spec.direction * travel / spec.period_frames,
        floor_y=geom.floor_y,
        start_x=geom.start_x,
    )


def _geometry(spec: WalkerSpec) -> _Geometry:
    figure_px = spec.figure_height_frac * spec.height
    stride_px = max(1, round(spec.stride_frac * figure_px))
    floor_y = spec.floor_frac * spec.height
    if spec.start_x_frac is not None:
        start_x = spec.start_x_frac * spec.width
    elif spec.mode == "cross":
        travel = stride_px * (spec.n_frames - 1) / spec.period_frames
        start_x = spec.width / 2 - spec.direction * travel / 2
    else:
        start_x = spec.width / 2
    stride = stride_px / figure_px
    return _Geometry(figure_px, stride_px, floor_y, start_x, _hip_coefficients(stride))


# --------------------------------------------------------------------- gait


def _rot(x: float, y: float, angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return x * c - y * s, x * s + y * c


def _smooth(u: float) -> float:
    """Minimum-jerk ease from 0 to 1 on [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


def _foot(phase: float, stride: float) -> tuple[float, float, float]:
    """Ankle (x relative to the pelvis, y above the floor) and foot pitch.

    ``phase`` is this foot's phase (0 = heel strike). Units: figure height.
    During stance the contact point is fixed in the world while the pelvis
    advances ``stride * phase``; during swing the ankle travels one stride.
    """
    phase %= 1.0
    heel_x = stride * 0.28 - _HEEL_BACK  # heel strike ahead of the pelvis
    toe_x = heel_x + _HEEL_BACK + _TOE_FWD
    if phase < _FOOT_FLAT:  # heel rocker: the foot rolls down about the heel
        pitch = _PITCH_STRIKE * (1.0 - _smooth(phase / _FOOT_FLAT))
        dx, dy = _rot(_HEEL_BACK, _ANKLE_H, pitch)
        x, y = heel_x + dx, dy
    elif phase < _HEEL_RISE:  # foot flat
        pitch, x, y = 0.0, heel_x + _HEEL_BACK, _ANKLE_H
    elif phase < _TOE_OFF:  # toe rocker: the heel rises about the toe
        pitch = _PITCH_TOE_OFF * _smooth((phase - _HEEL_RISE) / (_TOE_OFF - _HEEL_RISE))
        dx, dy = _rot(-_TOE_FWD, _ANKLE_H, pitch)
        x, y = toe_x + dx, dy
    else:  # swing: from toe-off to the next heel strike one stride ahead
        u = (phase - _TOE_OFF) / (1.0 - _TOE_OFF)
        x0, y0 = _rot(-_TOE_FWD, _ANKLE_H, _PITCH_TOE_OFF)
        x0, y0 = toe_x + x0, y0
        x1, y1 = _rot(_HEEL_BACK, _ANKLE_H, _PITCH_STRIKE)
        x1, y1 = heel_x + stride + x1, y1
        pitch = _PITCH_TOE_OFF + (_PITCH_STRIKE - _PITCH_TOE_OFF) * _smooth(u / 0.75)
        x = x0 + (x1 - x0) * _smooth(u)
        y = y0 + (y1 - y0) * u + 0.04 * math.sin(math.pi * u) ** 2
        # keep heel and toe above the floor
        low = min(y + _rot(-_HEEL_BACK, -_ANKLE_H, pitch)[1], y + _rot(_TOE_FWD, -_ANKLE_H, pitch)[1])
        y -= min(low, 0.0)
    return x - stride * phase, y, pitch


def _hip_coefficients(stride: float, n: int = 480, harmonics: int = 8) -> np.ndarray:
    """Fourier series of the pelvis height: as high as both legs allow, smooth."""
    phases = np.arange(n) / n
    reach = _REACH * (_THIGH + _SHIN)
    raw = np.empty(n)
    for i, ph in enumerate(phases):
        heights = []
        for foot_phase in (ph, ph + 0.5):
            x, y, _ = _foot(foot_phase, stride)
            heights.append(y + math.sqrt(max(reach * reach - x * x, 0.0)))
        raw[i] = min(heights)
    spectrum = np.fft.rfft(raw)
    spectrum[harmonics + 1 :] = 0
    smooth = np.fft.irfft(spectrum, n)
    spectrum[0] -= n * max(0.0, float(np.max(smooth - raw)))  # stay below the reach
    return spectrum[: harmonics + 1] / n


def _hip_height(coeffs: np.ndarray, phase: float) -> float:
    k = np.arange(len(coeffs))
    terms = coeffs * np.exp(2j * np.pi * k * phase)
    return float(terms[0].real + 2.0 * terms[1:].real.sum())


def _knee(hip, ankle, *, thigh: float = _THIGH, shin: float = _SHIN):
    """Two-link IK in the sagittal plane; the knee bends forward (+x)."""
    vx, vy = ankle[0] - hip[0], ankle[1] - hip[1]
    d = min(math.hypot(vx, vy), 0.9999 * (thigh + shin))
    cos_a = (thigh * thigh + d * d - shin * shin) / (2 * thigh * d)
    a = math.acos(min(1.0, max(-1.0, cos_a)))
    ux, uy = _rot(vx / max(d, 1e-9), vy / max(d, 1e-9), a)
    return hip[0] + thigh * ux, hip[1] + thigh * uy


def _pose(phase: float, stride: float, hip_coeffs: np.ndarray) -> dict:
    """Joint positions (x forward from the pelvis, y up from the floor)."""
    hip = (0.0, _hip_height(hip_coeffs, phase))
    lean = math.radians(4.0)
    shoulder = (hip[0] + _TORSO * math.sin(lean), hip[1] + _TORSO * math.cos(lean))
    neck = (shoulder[0] + 0.012, shoulder[1] + 0.045)
    head = (shoulder[0] + 0.03, shoulder[1] + 0.118)
    joints = {"hip": hip, "shoulder": shoulder, "neck": neck, "head": head}
    for side, offset in (("near", 0.0), ("far", 0.5)):
        ax, ay, pitch = _foot(phase + offset, stride)
        joints[f"{side}_ankle"] = (ax, ay)
        joints[f"{side}_knee"] = _knee(hip, (ax, ay))
        hx, hy = _rot(-_HEEL_BACK, -_ANKLE_H, pitch)
        tx, ty = _rot(_TOE_FWD, -_ANKLE_H, pitch)
        joints[f"{side}_heel"] = (ax + hx, ay + hy * 0.5)
        joints[f"{side}_toe"] = (ax + tx, ay + ty + 0.012)
        # the arm swings against the leg of the same side
        swing = -math.cos(2 * math.pi * (phase + offset - 0.03))
        upper = math.radians(2.0 + 19.0 * swing)
        elbow = upper + math.radians(24.0 + 14.0 * swing)
        ex, ey = _rot(0.0, -_UPPER_ARM, upper)
        elbow_xy = (shoulder[0] + ex, shoulder[1] + ey)
        wx, wy = _rot(0.0, -_FOREARM, elbow)
        joints[f"{side}_elbow"] = elbow_xy
        joints[f"{side}_wrist"] = (elbow_xy[0] + wx, elbow_xy[1] + wy)
    return joints


# ---------------------------------------------------------------- drawing


def _parts(palette: dict) -> list:
    """Drawing list, back to front: (kind, (joint, joint), (radius, radius), colour).

    Radii are in units of the figure height; index 0 of a palette pair is the
    near side, 1 the far side.
    """

    def arm(side, i):
        return [
            ("seg", ("shoulder", f"{side}_elbow"), (0.033, 0.027), palette["arm"][i]),
            ("seg", (f"{side}_elbow", f"{side}_wrist"), (0.026, 0.021), palette["arm"][i]),
            ("seg", (f"{side}_wrist", f"{side}_wrist"), (0.027, 0.027), palette["hand"][i]),
        ]

    def leg(side, i):
        return [
            ("seg", ("hip", f"{side}_knee"), (0.052, 0.037), palette["leg"][i]),
            ("seg", (f"{side}_knee", f"{side}_ankle"), (0.037, 0.026), palette["leg"][i]),
            ("seg", (f"{side}_heel", f"{side}_toe"), (0.024, 0.018), palette["shoe"][i]),
            ("seg", (f"{side}_ankle", f"{side}_heel"), (0.024, 0.022), palette["shoe"][i]),
        ]

    body = [
        ("seg", ("hip", "shoulder"), (0.064, 0.068), palette["torso"]),
        ("seg", ("shoulder", "neck"), (0.030, 0.028), palette["head"]),
        ("seg", ("head", "head"), (_HEAD_R, _HEAD_R), palette["head"]),
        ("hair", ("head", "head"), (_HEAD_R, _HEAD_R), palette["hair"]),
    ]
    return arm("far", 1) + leg("far", 1) + body + leg("near", 0) + arm("near", 0)


def _coverage_segment(xs, ys, p0, p1, r0, r1) -> np.ndarray:
    """Anti-aliased coverage of a tapered capsule (distances in pixels)."""
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    length2 = dx * dx + dy * dy
    px, py = xs - p0[0], ys - p0[1]
    if length2 < 1e-12:
        t = np.zeros_like(px)
    else:
        t = np.clip((px * dx + py * dy) / length2, 0.0, 1.0)
    dist = np.hypot(px - t * dx, py - t * dy)
    return np.clip(0.5 + (r0 + (r1 - r0) * t) - dist, 0.0, 1.0)


def _coverage_hair(xs, ys, centre, radius, forward) -> np.ndarray:
    """Hair cap: the back and top of the head circle."""
    cx, cy = centre
    disc = np.clip(0.5 + radius - np.hypot(xs - cx, ys - cy), 0.0, 1.0)
    # half plane: behind a line tilted across the head, and above the brow
    nx, ny = -forward * 0.6, -0.8  # pointing back and up (image y grows down)
    side = np.clip(0.5 + ((xs - cx) * nx + (ys - cy) * ny) + 0.25 * radius, 0.0, 1.0)
    return disc * side


def _render_patch(parts: list, origin, shape, forward):
    """Draw the figure into a patch; returns premultiplied RGB and alpha (float32)."""
    top, left = origin
    h, w = shape
    rgb = np.zeros((h, w, 3), np.float32)
    alpha = np.zeros((h, w), np.float32)
    for kind, (p0, p1), (r0, r1), colour in parts:
        pad = max(r0, r1) + 1.5
        x0 = max(int(math.floor(min(p0[0], p1[0]) - pad)) - left, 0)
        x1 = min(int(math.ceil(max(p0[0], p1[0]) + pad)) - left, w)
        y0 = max(int(math.floor(min(p0[1], p1[1]) - pad)) - top, 0)
        y1 = min(int(math.ceil(max(p0[1], p1[1]) + pad)) - top, h)
        if x1 <= x0 or y1 <= y0:
            continue
        ys, xs = np.mgrid[y0 + top : y1 + top, x0 + left : x1 + left].astype(np.float32)
        xs += 0.5
        ys += 0.5
        if kind == "hair":
            cov = _coverage_hair(xs, ys, p0, r0, forward)
        else:
            cov = _coverage_segment(xs, ys, p0, p1, r0, r1)
        cov = cov.astype(np.float32)
        keep = (1.0 - cov)[..., None]
        rgb[y0:y1, x0:x1] = rgb[y0:y1, x0:x1] * keep + cov[..., None] * np.asarray(colour, np.float32)
        alpha[y0:y1, x0:x1] = alpha[y0:y1, x0:x1] * keep[..., 0] + cov
    return rgb, alpha


@dataclass(frozen=True)
class _Patch:
    rgb: np.ndarray  # (h, w, 3) float32, premultiplied by alpha
    alpha: np.ndarray  # (h, w) float32
    top: int  # frame row of the patch's first row
    left: int  # frame column of the patch's first column
    pelvis_x: float  # pelvis column inside the patch
    floor_y: float  # floor row inside the patch


def _phase(index: int, period: float) -> tuple[int, float]:
    """Whole cycles and phase in [0, 1) of frame ``index``, exact for int periods."""
    if float(period).is_integer():
        cycles, rem = divmod(index, int(period))
        return cycles, rem / int(period)
    cycles = math.floor(index / period)
    return cycles, index / period - cycles


def _figure(spec: WalkerSpec, geom: _Geometry, index: int) -> _Patch:
    """Render frame ``index``'s figure in a patch.

    The patch moves by whole pixels from cycle to cycle and everything inside
    it is computed from the phase alone, so frames a cycle apart are exact
    shifts of each other.
    """
    cycles, phase = _phase(index, spec.period_frames)
    moving = spec.mode == "cross"
    base_x = geom.start_x + (spec.direction * geom.stride_px * phase if moving else 0.0)
    shift = spec.direction * geom.stride_px * cycles if moving else 0
    fig = geom.figure_px
    joints = _pose(phase, geom.stride_px / fig, geom.hip_coeffs)
    px = {k: (base_x + spec.direction * x * fig, geom.floor_y - y * fig) for k, (x, y) in joints.items()}
    left = int(math.floor(min(x for x, _ in px.values()) - 0.1 * fig - 3))
    top = int(math.floor(min(y for _, y in px.values()) - 0.1 * fig - 3))
    right = int(math.ceil(max(x for x, _ in px.values()) + 0.1 * fig + 3))
    bottom = int(math.ceil(geom.floor_y + 0.05 * fig + 3))
    parts = [
        (kind, (px[a], px[b]), (r0 * fig, r1 * fig), colour)
        for kind, (a, b), (r0, r1), colour in _parts(_PALETTES[spec.clothes])
    ]
    rgb, alpha = _render_patch(parts, (top, left), (bottom - top, right - left), spec.direction)
    return _Patch(rgb, alpha, top, left + shift, base_x - left, geom.floor_y - top)


def _shadow(patch: _Patch, spec: WalkerSpec, geom: _Geometry) -> tuple[np.ndarray, int, int]:
    """Cast shadow of the figure on the floor: ``(mask, top, left)`` in frame pixels.

    The silhouette is flattened onto the floor and pushed behind the walker
    (a light high in front of it), blurred, and joined by a soft contact pool
    under the feet. ``mask`` is float32 in [0, 1]: the fraction of light taken.
    """
    fig = geom.figure_px
    squash, skew = 0.16, 0.45 * -spec.direction
    sigma = max(0.6, 0.012 * fig)
    extra = int(math.ceil(abs(skew) * fig + 4 * sigma)) + 2
    fy = patch.floor_y
    oy = int(math.floor(fy - 0.22 * fig))  # shadow patch top, in alpha-patch rows
    out_h = int(math.ceil(fy + 0.05 * fig + 4 * sigma)) + 2 - oy
    out_w = patch.alpha.shape[1] + 2 * extra
    # inverse map, shadow patch (x', y') -> alpha patch (x, y), from the
    # projection y' = fy - (fy - y) * squash, x' = x + (fy - y) * skew
    m = np.array(
        [
            [1.0, skew / squash, -extra - skew * (fy - oy) / squash],
            [0.0, 1.0 / squash, fy - (fy - oy) / squash],
        ]
    )
    cast = cv2.warpAffine(
        patch.alpha,
        m,
        (out_w, out_h),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=0,
    )
    cast = cv2.GaussianBlur(cast, (0, 0), sigma)
    ys, xs = np.mgrid[0:out_h, 0:out_w].astype(np.float32) + 0.5
    cx = patch.pelvis_x + extra - spec.direction * 0.04 * fig
    cy = fy - oy - 0.012 * fig
    pool = np.exp(-(((xs - cx) / (0.2 * fig)) ** 2) - ((ys - cy) / (0.02 * fig)) ** 2)
    mask = np.clip(np.maximum(cast, 0.75 * pool), 0.0, 1.0) * np.float32(_SHADOW_STRENGTH)
    return mask.astype(np.float32), patch.top + oy, patch.left - extra


# ------------------------------------------------------------- backgrounds


def _smooth_noise(rng: np.random.Generator, shape, cells: int) -> np.ndarray:
    """Zero-mean, unit-ish smooth noise: a coarse random grid upsampled."""
    h, w = shape
    gh = max(2, round(cells * h / max(h, w)))
    gw = max(2, round(cells * w / max(h, w)))
    grid = rng.standard_normal((gh, gw)).astype(np.float32)
    return cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)


def render_background(spec: WalkerSpec) -> np.ndarray:
    """The clean background plate of a spec (no subject, shadow, noise, flicker).

    Parameters
    ----------
    spec : WalkerSpec

    Returns
    -------
    (H, W, 3) ndarray of uint8
    """
    h, w = spec.height, spec.width
    rng = np.random.default_rng([spec.seed, 7919])
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    v, u = (ys + 0.5) / h, (xs + 0.5) / w
    floor_y = spec.floor_frac * h
    horizon = (floor_y - 0.12 * spec.figure_height_frac * h) / h
    floor = np.clip((v - horizon) / 0.04 + 0.5, 0.0, 1.0)[..., None]
    if spec.background in ("green", "blue"):
        screen = np.asarray(SCREEN_RGB[spec.background], np.float32)
        shade = 0.92 + 0.10 * v - 0.16 * ((u - 0.5) ** 2 + 0.6 * (v - 0.45) ** 2)
        shade = shade + 0.025 * _smooth_noise(rng, (h, w), 5)
        wall = screen * shade[..., None]
        floor_col = screen * np.float32(1.06) * (0.97 + 0.04 * v)[..., None]
        plate = wall * (1 - floor) + floor_col * floor
    elif spec.background == "plain":
        plate = np.full((h, w, 3), 128.0, np.float32)
    else:
        plate = _textured(rng, u, v, floor, horizon)
    return np.clip(np.rint(plate), 0, 255).astype(np.uint8)


def _textured(rng, u, v, floor, horizon) -> np.ndarray:
    """A static, colourful, non-uniform procedural room (no screen)."""
    h, w = u.shape
    wall = np.stack([150 + 40 * v, 170 + 20 * u, 190 - 30 * v], axis=-1)
    wall += 14 * _smooth_noise(rng, (h, w), 9)[..., None]
    colours = np.array(
        [
            [70, 110, 170],
            [90, 160, 150],
            [150, 110, 170],
            [170, 180, 110],
            [60, 140, 90],
            [120, 130, 200],
            [40, 90, 110],
        ],
        np.float32,
    )
    for _ in range(6):  # posters / doors / shelves
        cu, cv_ = rng.uniform(0.05, 0.95), rng.uniform(0.08, horizon - 0.08)
        hu, hv = rng.uniform(0.04, 0.12), rng.uniform(0.05, 0.16)
        inside = (np.abs(u - cu) < hu) & (np.abs(v - cv_) < hv)
        col = colours[rng.integers(len(colours))] + 18 * rng.standard_normal(3)
        wall[inside] = col + 10 * np.sin(40 * u[inside] + 25 * v[inside])[:, None]
    for _ in range(4):  # round shapes
        cu, cv_, r = rng.uniform(0.1, 0.9), rng.uniform(0.1, horizon - 0.1), rng.uniform(0.03, 0.07)
        inside = (u - cu) ** 2 + ((v - cv_) * h / w) ** 2 < r * r
        wall[inside] = colours[rng.integers(len(colours))]
    # a cool grey tiled floor, tiles foreshortened toward the horizon
    depth = np.maximum(v - horizon, 0.0) + 0.02
    tiles = (np.floor((u - 0.5) / depth * 0.08 * 6) + np.floor(1.0 / depth)) % 2
    stone = np.stack([140 + 30 * tiles, 150 + 25 * tiles, 165 + 20 * tiles], axis=-1)
    stone += 8 * _smooth_noise(rng, (h, w), 24)[..., None]
    plate = (wall * (1 - floor) + stone * floor).astype(np.float32)
    # a lens is never perfectly sharp: soft edges also survive 4:2:0 chroma
    plate = cv2.GaussianBlur(plate, (0, 0), max(0.8, 0.006 * max(h, w)))
    plate += 3 * rng.standard_normal((h, w, 1)).astype(np.float32)  # fine grain
    return plate


# --------------------------------------------------------------- the clips


def _compose(spec: WalkerSpec, geom: _Geometry, plate_f: np.ndarray, index: int) -> WalkerFrame:
    h, w = spec.height, spec.width
    patch = _figure(spec, geom, index)
    rng = np.random.default_rng([spec.seed, index, 1])
    gain = np.float32(1.0 + spec.flicker * rng.uniform(-1.0, 1.0))
    out = plate_f * gain
    if spec.shadow:
        mask, s_top, s_left = _shadow(patch, spec, geom)
        region = _clip_region(s_top, s_left, mask.shape, (h, w))
        if region is not None:
            (fy0, fy1, fx0, fx1), (py0, py1, px0, px1) = region
            out[fy0:fy1, fx0:fx1] *= 1.0 - mask[py0:py1, px0:px1, None]
    alpha = np.zeros((h, w), np.float32)
    region = _clip_region(patch.top, patch.left, patch.alpha.shape, (h, w))
    if region is not None:
        (fy0, fy1, fx0, fx1), (py0, py1, px0, px1) = region
        a = patch.alpha[py0:py1, px0:px1]
        alpha[fy0:fy1, fx0:fx1] = a
        out[fy0:fy1, fx0:fx1] = patch.rgb[py0:py1, px0:px1] * gain + out[fy0:fy1, fx0:fx1] * (
            1.0 - a[..., None]
        )
    if spec.noise_sigma > 0:
        out += _gaussian_noise(rng, (h, w, 3), spec.noise_sigma)
    np.rint(out, out=out)
    np.clip(out, 0, 255, out=out)
    return WalkerFrame(index=index, frame=out.astype(np.uint8), alpha=alpha, box=_box(alpha))


_NORMAL_LEVELS = np.array([statistics.NormalDist().inv_cdf((k + 0.5) / 256) for k in range(256)], np.float32)


def _gaussian_noise(rng: np.random.Generator, shape, sigma: float) -> np.ndarray:
    """Gaussian noise quantised to 256 equiprobable levels (tails cut at 2.9 sigma).

    Several times faster than ``rng.standard_normal`` at 1080p, which matters
    when benchmarks render minutes of footage.
    """
    levels = rng.integers(0, 256, size=shape, dtype=np.uint8)
    return cv2.LUT(levels, _NORMAL_LEVELS * np.float32(sigma))


def _clip_region(top: int, left: int, shape, frame_shape):
    """Overlap of a patch placed at (top, left) with the frame, as slices."""
    ph, pw = shape
    fh, fw = frame_shape
    fy0, fx0 = max(top, 0), max(left, 0)
    fy1, fx1 = min(top + ph, fh), min(left + pw, fw)
    if fy1 <= fy0 or fx1 <= fx0:
        return None
    return (fy0, fy1, fx0, fx1), (fy0 - top, fy1 - top, fx0 - left, fx1 - left)


def _box(alpha: np.ndarray) -> Box | None:
    rows = np.flatnonzero(alpha.max(axis=1) > 0)
    if rows.size == 0:
        return None
    cols = np.flatnonzero(alpha.max(axis=0) > 0)
    return Box(int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1)


def iter_walker(spec: WalkerSpec) -> Iterator[WalkerFrame]:
    """Render a walker clip one frame at a time.

    Memory does not grow with ``n_frames``, so minutes of 1080p can be made.
    Frame ``t`` depends only on ``spec`` and ``t`` (not on earlier frames).

    Parameters
    ----------
    spec : WalkerSpec

    Yields
    ------
    WalkerFrame
    """
    geom = _geometry(spec)
    plate_f = render_background(spec).astype(np.float32)
    for index in range(spec.n_frames):
        yield _compose(spec, geom, plate_f, index)


def render_walker(spec: WalkerSpec) -> SyntheticClip:
    """Render a whole walker clip in memory with its ground truth.

    Parameters
    ----------
    spec : WalkerSpec

    Returns
    -------
    SyntheticClip
    """
    frames = np.empty((spec.n_frames, spec.height, spec.width, 3), np.uint8)
    alpha = np.empty((spec.n_frames, spec.height, spec.width), np.float32)
    boxes = []
    for item in iter_walker(spec):
        frames[item.index] = item.frame
        alpha[item.index] = item.alpha
        boxes.append(item.box)
    return SyntheticClip(
        frames=frames,
        alpha=alpha,
        boxes=tuple(boxes),
        period_frames=float(spec.period_frames),
        step_frames=float(spec.period_frames) / 2.0,
        background_plate=render_background(spec),
        spec=spec,
    )


# ------------------------------------------------------------ no good loop


def render_nonperiodic(
    width: int = 320,
    height: int = 240,
    n_frames: int = 80,
    seed: int = 0,
    *,
    background: str = "green",
    noise_sigma: float = 2.0,
) -> np.ndarray:
    """A clip with nothing periodic in it: the "no good loop" case.

    A cluster of coloured blobs drifts, turns and changes shape along smooth
    random walks (no pose ever comes back), while the camera shakes over a
    textured background (a green screen with tracking marks, or the textured
    room).

    Parameters
    ----------
    width, height : int
        Frame size (each >= 16).
    n_frames : int
        Number of frames (>= 1).
    seed : int
    background : {'green', 'textured'}
        ``'green'`` keeps a keyable subject, so a matte finds the blobs and the
        loop search (not the matte) is what must fail.
    noise_sigma : float
        Per-pixel Gaussian noise in grey levels.

    Returns
    -------
    (T, H, W, 3) ndarray of uint8
    """
    if background not in ("green", "textured"):
        raise ValueError(f"background must be 'green' or 'textured', got {background!r}")
    spec = WalkerSpec(
        width=width,
        height=height,
        n_frames=n_frames,
        background=background,
        seed=seed,
        noise_sigma=noise_sigma,
    )
    rng = np.random.default_rng([seed, 104729])
    margin = max(4, round(0.04 * max(width, height)))
    big = dataclasses.replace(spec, width=width + 2 * margin, height=height + 2 * margin)
    plate = render_background(big).astype(np.float32)
    if background == "green":
        plate = _tracking_marks(plate, rng, margin)
    # smooth random walks with long-memory velocities: nothing comes back
    shake = _smooth_walk(rng, n_frames, 2, step=0.03 * margin, memory=0.9, pull=0.01, limit=0.9 * margin)
    n_blobs = 5
    centre = _smooth_walk(rng, n_frames, 2, step=0.004 * width, pull=0.002, limit=0.3 * width)
    offsets = _smooth_walk(
        rng, n_frames, 2 * n_blobs, step=0.004 * height, pull=0.004, limit=0.2 * height, spread=0.07 * height
    )
    sizes = np.exp(_smooth_walk(rng, n_frames, 2 * n_blobs, step=0.012, pull=0.004, limit=0.6, spread=0.2))
    angles = _smooth_walk(rng, n_frames, n_blobs, step=0.012, pull=0.0, limit=np.inf, spread=1.5)
    colours = np.array(
        [[210, 90, 70], [230, 190, 120], [120, 70, 50], [200, 120, 160], [240, 230, 210]], np.float32
    )
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float32) + 0.5
    frames = np.empty((n_frames, height, width, 3), np.uint8)
    for t in range(n_frames):
        m = np.array([[1.0, 0.0, margin + shake[t, 0]], [0.0, 1.0, margin + shake[t, 1]]])
        frame = cv2.warpAffine(
            plate,
            m,
            (width, height),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REFLECT,
        )
        for b in range(n_blobs):
            cx = width / 2 + centre[t, 0] + offsets[t, 2 * b] - shake[t, 0]
            cy = height * 0.55 + centre[t, 1] * 0.3 + offsets[t, 2 * b + 1] - shake[t, 1]
            a = 0.09 * height * sizes[t, 2 * b]
            bb = 0.05 * height * sizes[t, 2 * b + 1]
            reach = max(a, bb) + 2.0
            y0, y1 = max(int(cy - reach), 0), min(int(cy + reach) + 1, height)
            x0, x1 = max(int(cx - reach), 0), min(int(cx + reach) + 1, width)
            if y1 <= y0 or x1 <= x0:
                continue
            cov = _ellipse_coverage(xs[y0:y1, x0:x1], ys[y0:y1, x0:x1], (cx, cy), (a, bb), angles[t, b])
            region = frame[y0:y1, x0:x1]
            frame[y0:y1, x0:x1] = region * (1.0 - cov[..., None]) + colours[b] * cov[..., None]
        if noise_sigma > 0:
            frame += _gaussian_noise(rng, frame.shape, noise_sigma)
        frames[t] = np.clip(np.rint(frame), 0, 255).astype(np.uint8)
    return frames


def _smooth_walk(
    rng,
    n: int,
    dims: int,
    *,
    step: float,
    pull: float,
    limit: float,
    memory: float = 0.95,
    spread: float = 0.0,
) -> np.ndarray:
    """Integrated random walk (random velocity) pulled weakly toward 0 and bounded.

    Starts at a random position (standard deviation ``spread``), already moving.
    """
    out = np.zeros((n, dims))
    pos = np.clip(rng.normal(0.0, spread, dims), -limit, limit) if spread > 0 else np.zeros(dims)
    vel = rng.normal(0.0, step / math.sqrt(1.0 - memory**2), dims)  # already moving
    for t in range(n):
        vel = memory * vel + rng.normal(0.0, step, dims) - pull * pos
        pos = np.clip(pos + vel, -limit, limit)
        out[t] = pos
    return out


def _ellipse_coverage(xs, ys, centre, axes, angle) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    dx, dy = xs - centre[0], ys - centre[1]
    u = (dx * c + dy * s) / axes[0]
    v = (-dx * s + dy * c) / axes[1]
    q = np.sqrt(u * u + v * v)
    return np.clip((1.0 - q) * min(axes) + 0.5, 0.0, 1.0).astype(np.float32)


def _tracking_marks(plate: np.ndarray, rng, margin: int) -> np.ndarray:
    """Darker green crosses on a grid, as on a real screen (they show the shake)."""
    h, w = plate.shape[:2]
    out = plate.copy()
    step = max(8, round(min(h, w) / 5))
    arm, thick = max(2, step // 6), max(1, step // 30)
    for y in range(margin + step // 2, h - margin, step):
        for x in range(margin + step // 2, w - margin, step):
            jx, jy = rng.integers(-step // 6, step // 6 + 1, 2)
            cv2.line(out, (x + jx - arm, y + jy), (x + jx + arm, y + jy), (30, 110, 40), thick, cv2.LINE_AA)
            cv2.line(out, (x + jx, y + jy - arm), (x + jx, y + jy + arm), (30, 110, 40), thick, cv2.LINE_AA)
    return out
