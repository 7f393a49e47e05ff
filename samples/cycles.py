"""Synthetic cycles for the step-or-stride decision (``--gait auto``), with known answers.

- ``tired_walk``: a render-like walker crossing a textured scene slowly
  (short strides, one step longer than the other) with a non-integer cycle
  of 33.25 frames, entering and leaving the frame: its lag profile's first
  minimum (33) is already the whole stride, though the legs' silhouettes
  show no clear dip at its half;
- ``brisk_walk``: the same walker crossing with a 24-frame stride whose
  first minimum is a step (12): the stride is twice it;
- ``dark_walk``: a walker in dark clothes (both sides nearly the same
  colour) crossing a textured scene, stride 26 frames: the first minimum is
  a step (13), which only the biped reading doubles;
- ``pendulum``: a bob on a rod swinging on green, period 30 frames;
- ``gallop``: a four-legged runner in place on green (filmed tracking it),
  the legs striking one after another (a rotary gallop), period 14 frames;
- ``jumping_jack``: :func:`samples.footage.make_footage`'s, period 20.

The last three repeat once a cycle: no left and right half to tell apart.
:func:`make_cycle` returns a :class:`CycleClip`.

Examples
--------
>>> c = make_cycle("pendulum", n_frames=4)
>>> c.frames.shape, c.period_frames, c.gait
((4, 180, 240, 3), 30.0, 'any')
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from .footage import make_footage
from .synthetic import SCREEN_RGB, WalkerSpec, iter_walker, render_walker

__all__ = ["CycleClip", "make_cycle", "CYCLE_CLASSES"]


@dataclasses.dataclass(frozen=True)
class CycleClip:
    """A synthetic cyclic clip and its known answers.

    Attributes
    ----------
    name : str
    frames : (T, H, W, 3) ndarray of uint8
    alpha : (T, H, W) ndarray of float32
    fps : float
    period_frames : float
        The true cycle (a biped's whole stride; may be non-integer).
    gait : {'biped', 'any'}
        What ``--gait auto`` should decide.
    what : str
    """

    name: str
    frames: np.ndarray
    alpha: np.ndarray
    fps: float
    period_frames: float
    gait: str
    what: str = ""


#: name -> (what it shows, default frame count)
CYCLE_CLASSES = {
    "tired_walk": ("a tired, uneven walker crossing a textured scene, stride 33.25 frames", 230),
    "brisk_walk": ("a walker crossing a textured scene, stride 24 frames (steps of 12)", 130),
    "dark_walk": ("a walker in dark clothes crossing a textured scene, stride 26 frames (steps of 13)", 120),
    "pendulum": ("a pendulum swinging on green, period 30 frames", 100),
    "gallop": ("a four-legged runner galloping in place on green, period 14 frames", 70),
    "jumping_jack": ("jumping jacks on a black stage, period 20 frames", 80),
}


def _screen(h: int, w: int) -> np.ndarray:
    """A slightly uneven green screen, ``(h, w, 3)`` float32."""
    y = np.linspace(-1, 1, h, dtype=np.float32)[:, None, None]
    x = np.linspace(-1, 1, w, dtype=np.float32)[None, :, None]
    return np.asarray(SCREEN_RGB["green"], np.float32) * (1.0 - 0.06 * (x * x + y * y))


def _draw(cover_fn, n: int, size: tuple[int, int], colour, seed: int):
    """Frames and alpha of shapes drawn 4x supersampled by ``cover_fn(k, canvas, ss)`` over green."""
    w, h = size
    ss = 4
    rng = np.random.default_rng(seed)
    bg = _screen(h, w)
    frames = np.empty((n, h, w, 3), np.uint8)
    alpha = np.empty((n, h, w), np.float32)
    for k in range(n):
        canvas = np.zeros((h * ss, w * ss), np.uint8)
        shade = np.zeros((h * ss, w * ss), np.uint8)
        cover_fn(k, canvas, shade, ss)
        a = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255
        s = cv2.resize(shade, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255
        body = np.asarray(colour, np.float32) * (1 - 0.45 * s[..., None])
        img = a[..., None] * body + (1 - a[..., None]) * bg + rng.normal(0, 1.5, bg.shape)
        frames[k] = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        alpha[k] = a
    return frames, alpha


def _pt(p) -> tuple[int, int]:
    return int(p[0]), int(p[1])


def _pendulum(n: int, period: float):
    w, h = 240, 180

    def cover(k, canvas, shade, ss):
        theta = math.radians(38) * math.cos(2 * math.pi * k / period)
        px, py = w / 2 * ss, 0.12 * h * ss
        length = 0.62 * h * ss
        bx, by = px + length * math.sin(theta), py + length * math.cos(theta)
        cv2.line(canvas, (int(px), int(py)), (int(bx), int(by)), 255, int(0.025 * h * ss))
        cv2.circle(canvas, (int(bx), int(by)), int(0.09 * h * ss), 255, -1)
        cv2.circle(shade, (int(bx + 0.03 * h * ss), int(by + 0.03 * h * ss)), int(0.05 * h * ss), 255, -1)

    return _draw(cover, n, (w, h), (200, 60, 60), seed=11)


def _gallop(n: int, period: float):
    """A horse-like runner: body, neck and head, four two-part legs struck in sequence."""
    w, h = 260, 180
    # rotary gallop: hind left, hind right, fore left, fore right, each a fraction of the cycle later
    offsets = {"hind_far": 0.0, "hind_near": 0.12, "fore_far": 0.45, "fore_near": 0.57}

    def cover(k, canvas, shade, ss):
        ph = k / period
        lift = 0.05 * h * ss * math.sin(2 * math.pi * ph)
        pitch = 0.06 * math.sin(2 * math.pi * ph + 1.0)
        cx, cy = 0.5 * w * ss, 0.45 * h * ss - lift
        half = 0.27 * w * ss
        hip = (cx - half * math.cos(pitch), cy + half * math.sin(pitch))
        sho = (cx + half * math.cos(pitch), cy - half * math.sin(pitch))
        cv2.line(canvas, _pt(hip), _pt(sho), 255, int(0.2 * h * ss))
        neck = (sho[0] + 0.13 * w * ss, sho[1] - 0.2 * h * ss + 0.04 * h * ss * math.sin(2 * math.pi * ph))
        cv2.line(canvas, _pt(sho), _pt(neck), 255, int(0.1 * h * ss))
        head = (neck[0] + 0.07 * w * ss, neck[1] + 0.05 * h * ss)
        cv2.line(canvas, _pt(neck), _pt(head), 255, int(0.08 * h * ss))
        tail = (hip[0] - 0.1 * w * ss, hip[1] + 0.08 * h * ss * (1 + math.sin(2 * math.pi * ph)))
        cv2.line(canvas, _pt(hip), _pt(tail), 255, int(0.03 * h * ss))
        for name, off in offsets.items():
            root = hip if name.startswith("hind") else sho
            q = 2 * math.pi * (ph - off)
            swing = math.radians(32) * math.sin(q)
            bend = math.radians(10 + 45 * max(0.0, math.cos(q)))  # the knee folds on the way forward
            seg = 0.2 * h * ss
            knee = (root[0] + seg * math.sin(swing), root[1] + seg * math.cos(swing))
            a2 = swing - bend if name.startswith("fore") else swing + bend
            hoof = (knee[0] + seg * math.sin(a2), knee[1] + seg * math.cos(a2))
            # the far legs are shaded darker
            for img in (canvas, shade) if name.endswith("far") else (canvas,):
                cv2.line(img, _pt(root), _pt(knee), 255, int(0.05 * h * ss))
                cv2.line(img, _pt(knee), _pt(hoof), 255, int(0.035 * h * ss))

    return _draw(cover, n, (w, h), (150, 95, 60), seed=12)


def _uneven_walk(n: int, period: float, *, unevenness: float, sub: int = 2):
    """A tired walker crossing a textured scene, one step longer than the other.

    The gait's phase runs unevenly through each stride, ``t / P + u sin(2 pi t / P) / (2 pi)``
    (``u`` = `unevenness`), so the second step takes longer than the first
    and the legs swapped no longer match at exactly half the stride; the
    stride itself still repeats every `period` frames. Frames are picked
    from a walker rendered `sub` times finer in time (feet stay planted).
    """
    t = np.arange(n)
    phase = t / period + unevenness * np.sin(2 * np.pi * t / period) / (2 * np.pi)
    want = np.rint(phase * period * sub).astype(int)
    spec = WalkerSpec(
        width=240,
        height=180,
        n_frames=int(want.max()) + 1,
        period_frames=period * sub,
        mode="cross",
        background="textured",
        stride_frac=0.42,
        figure_height_frac=0.55,
        start_x_frac=1.2,
        noise_sigma=1.5,
        flicker=0.01,
        seed=8,
    )
    keep = set(want.tolist())
    got = {item.index: (item.frame, item.alpha) for item in iter_walker(spec) if item.index in keep}
    return np.stack([got[i][0] for i in want]), np.stack([got[i][1] for i in want])


def make_cycle(name: str, *, n_frames: int | None = None) -> CycleClip:
    """Render one synthetic cycle class.

    Parameters
    ----------
    name : str
        A key of :data:`CYCLE_CLASSES`.
    n_frames : int, optional
        Frames to render (default: the class's).

    Returns
    -------
    CycleClip

    Raises
    ------
    ValueError
        For an unknown class name.
    """
    if name not in CYCLE_CLASSES:
        raise ValueError(f"cycle class: expected one of {sorted(CYCLE_CLASSES)}, got {name!r}")
    what, default_n = CYCLE_CLASSES[name]
    n = default_n if n_frames is None else int(n_frames)
    if name == "tired_walk":
        f, a = _uneven_walk(n, 33.25, unevenness=0.85)
        return CycleClip(name, f, a, 25.0, 33.25, "biped", what)
    if name in ("brisk_walk", "dark_walk"):
        period = 24.0 if name == "brisk_walk" else 26.0
        c = render_walker(
            WalkerSpec(
                n_frames=n,
                period_frames=period,
                clothes="light" if name == "brisk_walk" else "dark",
                mode="cross",
                background="textured",
                stride_frac=0.7,
                figure_height_frac=0.55,
                noise_sigma=1.5,
                flicker=0.01,
                seed=8,
            )
        )
        return CycleClip(name, c.frames, c.alpha, 25.0, period, "biped", what)
    if name == "jumping_jack":
        c = make_footage("jumping_jack", n_frames=n)
        return CycleClip(name, c.frames, c.alpha, 25.0, c.period_frames, "any", what)
    period = 30.0 if name == "pendulum" else 14.0
    f, a = (_pendulum if name == "pendulum" else _gallop)(n, period)
    return CycleClip(name, f, a, 25.0, period, "any", what)
