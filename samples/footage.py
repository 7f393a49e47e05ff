"""Synthetic clips of the footage people actually have, with known answers.

Each class stands for a kind of real footage on which a plain difference
matte or a box-centred crop fails (issue 12), and is made by code from the
articulated walker of :mod:`samples.synthetic` or a drawn jumping jack:

- ``outdoor_small``: a small walker (about 30 px tall) crossing a textured
  scene with strong noise and exposure flicker;
- ``shaky``: a walker crossing a textured scene filmed from a shaking
  tripod (the whole frame moves a few pixels, smoothly);
- ``inplace_black``: dark clothes walking in place on a black stage
  (dark on dark; the subject never leaves its spot);
- ``inplace_white``: light clothes walking in place on a white cyclorama
  (light on light);
- ``feet_cut``: a walker in place whose feet are below the frame's bottom
  edge in every frame;
- ``drawn_twos``: a flat-shaded character on green, drawn on twos at 24 fps
  and converted to 30 fps with blended in-betweens;
- ``jumping_jack``: a one-repeat cycle (no left/right legs to tell apart) on
  a black stage, framed so tightly that the hands leave the frame's sides;
- ``cut_rise``: ``feet_cut`` whose walker rises into view through the cut
  bottom edge over the first ``_RISE_FRAMES`` frames (entering through a
  cut side: those frames are not usable);
- ``photographs``: a walker as a sequence of separate prints (a Muybridge
  series played as a movie): each frame its own exposure, white balance,
  framing shift and dark border, so no matte fits and the whole frame cycles;
- ``blink``: dark clothes crossing a dark blue-grey wall, where in some frames
  (listed in :attr:`FootageClip.blinks`) the leading limb is pulled most of
  the way to the wall's colour (a compression burst, a flash of glare): the
  matte loses it for that frame while the frames around see it.

:func:`make_footage` returns a :class:`FootageClip`: the frames, the true
alpha (where known), the true period and what a correct result looks like.

Examples
--------
>>> clip = make_footage("feet_cut", n_frames=6)
>>> clip.frames.shape[0], clip.period_frames, clip.cut_sides
(6, 24.0, ('bottom',))
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from .synthetic import WalkerSpec, render_background, render_walker

__all__ = ["FootageClip", "make_footage", "FOOTAGE_CLASSES"]


@dataclasses.dataclass(frozen=True)
class FootageClip:
    """A synthetic clip of one footage class and its known answers.

    Attributes
    ----------
    name : str
    frames : (T, H, W, 3) ndarray of uint8
    alpha : (T, H, W) ndarray of float32
        The subject's true coverage.
    period_frames : float
        The true cycle (a whole stride for a walker).
    fps : float
    cut_sides : tuple of str
        Sides that cut the subject in (nearly) every frame.
    drawn_on : int
        Frames each drawing is held for at the drawing's frame rate (1: live).
    gait : {'biped', 'any'}
        ``'any'`` for a one-repeat cycle.
    what : str
        One line: what the clip shows.
    blinks : tuple of int
        Frames where a limb was made to blink out of the matte (``blink`` only).
    camera_shift : (T, 2) ndarray of float, optional
        Each frame's ``(dx, dy)`` camera shake in pixels (``shaky`` only).
    """

    name: str
    frames: np.ndarray
    alpha: np.ndarray
    period_frames: float
    fps: float
    cut_sides: tuple[str, ...] = ()
    drawn_on: int = 1
    gait: str = "biped"
    what: str = ""
    blinks: tuple[int, ...] = ()
    camera_shift: np.ndarray | None = None


def _walker(n_frames: int, **kw):
    return render_walker(WalkerSpec(n_frames=n_frames, **kw))


def _recompose(clip, backdrop: float, *, lighten: float = 0.0, noise: float = 2.0, seed: int = 0):
    """A noise-free walker on plain grey put on another plain backdrop, with noise.

    The walker's premultiplied colour is ``frame - (1 - alpha) * grey``; the
    new frame is that over ``backdrop``. ``lighten`` moves the subject's
    colours toward white by that fraction.
    """
    a = clip.alpha[..., None]
    fg = clip.frames.astype(np.float32) - (1.0 - a) * 128.0
    if lighten:
        fg = fg + lighten * (255.0 * a - fg)
    out = fg + (1.0 - a) * np.float32(backdrop)
    rng = np.random.default_rng(seed)
    out += rng.normal(0.0, noise, out.shape).astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def _shake(frames: np.ndarray, alpha: np.ndarray, amplitude: float, seed: int):
    """Move every frame by a smooth random shift of up to `amplitude` px: ``(frames, alpha, (T, 2) shifts)``."""
    rng = np.random.default_rng(seed)
    n = len(frames)
    t = np.arange(n)
    dx = sum(rng.uniform(0.3, 1.0) * np.sin(2 * np.pi * t / p + rng.uniform(0, 6)) for p in (7.3, 13.1, 29.0))
    dy = sum(rng.uniform(0.3, 1.0) * np.sin(2 * np.pi * t / p + rng.uniform(0, 6)) for p in (5.9, 17.7))
    dx *= amplitude / max(1e-6, np.abs(dx).max())
    dy *= amplitude / max(1e-6, np.abs(dy).max())
    h, w = frames.shape[1:3]
    out_f, out_a = np.empty_like(frames), np.empty_like(alpha)
    for k in range(n):
        m = np.float32([[1, 0, dx[k]], [0, 1, dy[k]]])
        out_f[k] = cv2.warpAffine(frames[k], m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        out_a[k] = cv2.warpAffine(alpha[k], m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    return out_f, out_a, np.stack([dx, dy], axis=1)


def _drawn_twos(n_frames: int):
    """Drawn on twos at 24 fps (12 drawings a cycle of 24), converted to 30 fps by blending."""
    n24 = int(math.ceil(n_frames * 24 / 30)) + 2
    clip = _walker(
        n24, period_frames=24, mode="in_place", noise_sigma=0.0, flicker=0.0, shadow=False, clothes="light"
    )
    held = np.arange(n24) // 2 * 2  # each drawing shown twice
    f24 = clip.frames[held].astype(np.float32)
    a24 = clip.alpha[held]
    t = np.arange(n_frames) * 24.0 / 30.0
    i0 = np.floor(t).astype(int)
    w = (t - i0).astype(np.float32)
    frames = f24[i0] * (1 - w[:, None, None, None]) + f24[i0 + 1] * w[:, None, None, None]
    alpha = a24[i0] * (1 - w[:, None, None]) + a24[i0 + 1] * w[:, None, None]
    # flat cel colours: quantise to a few levels, as a cel painter's palette
    frames = np.clip(np.rint(frames), 0, 255).astype(np.uint8)
    return frames, alpha.astype(np.float32)


def _jumping_jack(n_frames: int, period: float, size=(150, 260), seed: int = 0):
    """A figure doing jumping jacks on a black stage, drawn 3x supersampled."""
    w, h = size
    ss = 3
    rng = np.random.default_rng(seed)
    frames = np.empty((n_frames, h, w, 3), np.uint8)
    alpha = np.empty((n_frames, h, w), np.float32)
    body = np.array([92, 70, 62], np.float32)
    skin = np.array([200, 160, 130], np.float32)
    for k in range(n_frames):
        s = 0.5 - 0.5 * math.cos(2 * math.pi * k / period)
        lift = 10 * math.sin(math.pi * s) * ss
        cx, hip_y = w / 2 * ss, (0.6 * h) * ss - lift
        shoulder_y = hip_y - 0.27 * h * ss
        arm = math.radians(10 + 160 * s)  # from the hips to above the head
        leg = math.radians(4 + 24 * s)
        cover_b = np.zeros((h * ss, w * ss), np.uint8)
        cover_s = np.zeros((h * ss, w * ss), np.uint8)
        th = int(0.055 * h * ss)
        cv2.line(cover_b, (int(cx), int(hip_y)), (int(cx), int(shoulder_y)), 255, int(0.12 * h * ss))
        for side in (-1, 1):
            hand = (
                int(cx + side * (0.05 * h * ss + 0.3 * h * ss * math.sin(arm))),
                int(shoulder_y + 0.3 * h * ss * math.cos(arm)),
            )
            cv2.line(cover_s, (int(cx + side * 0.05 * h * ss), int(shoulder_y)), hand, 255, th)
            foot = (
                int(cx + side * 0.33 * h * ss * math.sin(leg)),
                int(hip_y + 0.33 * h * ss * math.cos(leg)),
            )
            cv2.line(cover_b, (int(cx + side * 0.03 * h * ss), int(hip_y)), foot, 255, int(0.07 * h * ss))
        cv2.circle(cover_s, (int(cx), int(shoulder_y - 0.08 * h * ss)), int(0.065 * h * ss), 255, -1)
        a_s = cv2.resize(cover_s, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255
        a_b = cv2.resize(cover_b, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255
        a_b = a_b * (1 - a_s)
        a = np.clip(a_s + a_b, 0, 1)
        img = a_s[..., None] * skin + a_b[..., None] * body + (1 - a[..., None]) * 12.0
        img += rng.normal(0, 2.0, img.shape)
        frames[k] = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        alpha[k] = a
    return frames, alpha


def _photographs(n_frames: int, seed: int = 1):
    """A walker in place as separate prints (shot tracking it, as Muybridge's were): per frame a
    gain of 0.75-1.25, a white balance of +-8%, a framing shift of up to 6 px and a dark border
    3-9 px wide."""
    c = _walker(n_frames, period_frames=12, mode="in_place", background="textured", seed=seed)
    rng = np.random.default_rng(seed)
    out = np.empty_like(c.frames)
    for k, f in enumerate(c.frames):
        gain = rng.uniform(0.75, 1.25) * rng.uniform(0.92, 1.08, 3)
        dy, dx = rng.integers(-6, 7, 2)
        x = np.roll(f.astype(np.float32) * gain.astype(np.float32), (dy, dx), axis=(0, 1))
        b = int(rng.integers(3, 10))
        x[:b], x[-b:], x[:, :b], x[:, -b:] = 20, 20, 20, 20
        out[k] = np.clip(x, 0, 255).astype(np.uint8)
    return out, c.alpha


#: ``cut_rise``: the walker rises this many px into view over this many frames.
_RISE_PX = 80
_RISE_FRAMES = 30
#: ``blink``: the wall's colour, how far the limb is pulled toward it, and the blob's radius
#: (a fraction of the figure's height) around the leading extremity.
_BLINK_WALL = (30.0, 38.0, 52.0)
_BLINK_PULL = 0.85
_BLINK_RADIUS = 0.14


def _blink(n_frames: int, seed: int = 8):
    """Dark clothes crossing a dark wall; a limb blinks out in every fifth frame or so."""
    c = _walker(
        n_frames,
        period_frames=24,
        background="plain",
        clothes="dark",
        noise_sigma=0.0,
        flicker=0.0,
        shadow=False,
        seed=seed,
    )
    a = c.alpha[..., None]
    wall = np.asarray(_BLINK_WALL, np.float32)
    out = c.frames.astype(np.float32) - (1.0 - a) * 128.0 + (1.0 - a) * wall
    rng = np.random.default_rng(seed)
    h, w = c.frames.shape[1:3]
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    radius = _BLINK_RADIUS * 0.6 * h
    blinks, k = [], int(rng.integers(3, 6))
    while k < n_frames:
        pts = np.argwhere(c.alpha[k] > 0.5)
        if len(pts) > 200:
            # the leading extremity: the subject's pixel furthest along the walk (the walker goes left)
            low = pts[pts[:, 0] > np.median(pts[:, 0])]
            y, x = low[np.argmin(low[:, 1])] if rng.random() < 0.5 else pts[np.argmin(pts[:, 1])]
            blob = np.exp(-((ys - y) ** 2 + (xs - x) ** 2) / (2 * radius**2))
            out[k] += (_BLINK_PULL * blob)[..., None] * a[k] * (wall - out[k])
            blinks.append(k)
        k += int(rng.integers(4, 7))
    out += rng.normal(0.0, 2.0, out.shape).astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8), c.alpha, tuple(blinks)


def make_footage(name: str, *, n_frames: int | None = None) -> FootageClip:
    """Render one synthetic footage class.

    Parameters
    ----------
    name : str
        A key of :data:`FOOTAGE_CLASSES`.
    n_frames : int, optional
        Frames to render (default: the class's, a few cycles).

    Returns
    -------
    FootageClip

    Raises
    ------
    ValueError
        For an unknown class name.
    """
    if name not in FOOTAGE_CLASSES:
        raise ValueError(f"footage class: expected one of {sorted(FOOTAGE_CLASSES)}, got {name!r}")
    what, default_n = FOOTAGE_CLASSES[name]
    n = default_n if n_frames is None else int(n_frames)
    common = dict(name=name, fps=25.0, what=what)
    if name == "outdoor_small":
        c = _walker(
            n,
            period_frames=24,
            background="textured",
            figure_height_frac=0.13,
            stride_frac=0.75,
            noise_sigma=5.0,
            flicker=0.08,
            shadow=True,
            start_x_frac=0.85,
            seed=3,
        )
        return FootageClip(frames=c.frames, alpha=c.alpha, period_frames=24.0, **common)
    if name == "shaky":
        c = _walker(
            n, period_frames=24, background="textured", figure_height_frac=0.45, start_x_frac=0.8, seed=4
        )
        f, a, shift = _shake(c.frames, c.alpha, 3.0, seed=4)
        return FootageClip(frames=f, alpha=a, period_frames=24.0, camera_shift=shift, **common)
    if name in ("inplace_black", "inplace_white"):
        dark = name == "inplace_black"
        c = _walker(
            n,
            period_frames=26,
            mode="in_place",
            background="plain",
            clothes="dark" if dark else "light",
            noise_sigma=0.0,
            flicker=0.0,
            shadow=False,
            seed=5,
        )
        f = _recompose(c, 10.0 if dark else 240.0, lighten=0.0 if dark else 0.55, seed=5)
        return FootageClip(frames=f, alpha=c.alpha, period_frames=26.0, **common)
    if name == "feet_cut":
        c = _walker(n, period_frames=24, mode="in_place", background="green", figure_height_frac=0.7, seed=6)
        keep = int(0.8 * c.frames.shape[1])
        return FootageClip(
            frames=np.ascontiguousarray(c.frames[:, :keep]),
            alpha=np.ascontiguousarray(c.alpha[:, :keep]),
            period_frames=24.0,
            cut_sides=("bottom",),
            **common,
        )
    if name == "drawn_twos":
        f, a = _drawn_twos(n)
        return FootageClip(frames=f, alpha=a, period_frames=30.0, drawn_on=2, **{**common, "fps": 30.0})
    if name == "cut_rise":
        c = _walker(n, period_frames=24, mode="in_place", background="green", figure_height_frac=0.7, seed=6)
        keep = int(0.8 * c.frames.shape[1])
        plate = render_background(WalkerSpec(n_frames=1, background="green", figure_height_frac=0.7, seed=6))
        f, a = c.frames.copy(), c.alpha.copy()
        for k in range(min(n, _RISE_FRAMES)):
            drop = int(round(_RISE_PX * (1 - k / _RISE_FRAMES)))
            if drop:
                f[k, drop:], a[k, drop:] = c.frames[k, :-drop], c.alpha[k, :-drop]
                f[k, :drop], a[k, :drop] = plate[:drop], 0.0
        return FootageClip(
            frames=np.ascontiguousarray(f[:, :keep]),
            alpha=np.ascontiguousarray(a[:, :keep]),
            period_frames=24.0,
            cut_sides=("bottom",),
            **common,
        )
    if name == "photographs":
        f, a = _photographs(n)
        return FootageClip(frames=f, alpha=a, period_frames=12.0, **common)
    if name == "blink":
        f, a, blinks = _blink(n)
        return FootageClip(frames=f, alpha=a, period_frames=24.0, blinks=blinks, **common)
    f, a = _jumping_jack(n, 20.0)
    return FootageClip(
        frames=f, alpha=a, period_frames=20.0, cut_sides=("left", "right"), gait="any", **common
    )


#: name -> (what it shows, default frame count)
FOOTAGE_CLASSES = {
    "outdoor_small": ("a 30-px walker crossing a textured scene, noise 5, exposure flicker 8%", 100),
    "shaky": ("a walker crossing a textured scene, shaking tripod (up to 3 px)", 100),
    "inplace_black": ("dark clothes walking in place on a black stage", 90),
    "inplace_white": ("light clothes walking in place on a white cyclorama", 90),
    "feet_cut": ("walking in place on green, feet below the bottom edge", 90),
    "drawn_twos": ("a character drawn on twos at 24 fps, converted to 30 fps with blends", 100),
    "jumping_jack": ("jumping jacks on a black stage, hands out of the frame's sides", 80),
    "cut_rise": ("feet_cut, rising into view through the bottom edge over the first 30 frames", 110),
    "photographs": ("a walker as separate prints: own exposure, framing and border each frame", 48),
    "blink": ("dark clothes crossing a dark wall, the leading limb blinking out every ~5th frame", 96),
}
