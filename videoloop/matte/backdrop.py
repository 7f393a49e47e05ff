"""A plain-backdrop key, and the per-frame corrections for footage with no screen.

**Backdrop**: a uniform dark or light, unsaturated backdrop (a black stage, a
white cyclorama) is keyed like a screen with no hue: the background is a
smooth surface (a quadratic per channel) fitted to the pixels that look like
the border's colour, so it holds where the subject never moves off its spot
(the temporal median would contain the subject there).

**Exposure** (:func:`frame_gain`): a frame's gain per channel against the
background, the median ratio over a coarse grid of bright-enough pixels,
which removes exposure flicker and white-balance drift.

**Jitter** (:func:`frame_shift`): a frame's global shift against the
background by phase correlation, for a shaking tripod or slow hand-held
drift; the background is moved with the frame.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from .chroma import border_pixels

__all__ = [
    "BackdropEstimate",
    "estimate_backdrop",
    "backdrop_image",
    "frame_gain",
    "frame_shift",
    "shift_image",
    "BACKDROP_MAX_SATURATION",
    "BACKDROP_MAX_SPREAD",
]

#: A backdrop's border colour has at most this chroma (0..1 of its brightness) ...
BACKDROP_MAX_SATURATION = 0.12
#: ... and its border pixels' brightness a robust spread of at most this (0..255) ...
BACKDROP_MAX_SPREAD = 12.0
#: ... and is darker than this (dark) or lighter than ``255 - this`` (light).
BACKDROP_LEVEL = 80
#: Coarse grid step (pixels) of the exposure and jitter estimates.
GRID = 4


@dataclasses.dataclass(frozen=True)
class BackdropEstimate:
    """The border's colour and whether it is a plain backdrop.

    Attributes
    ----------
    rgb : (int, int, int)
    saturation : float
        Chroma over brightness.
    spread : float
        Robust spread of the border's brightness (0..255).
    kind : {'dark', 'light', 'mid'}
    plain : bool
        Uniform, unsaturated and dark or light.
    why : str
    """

    rgb: tuple[int, int, int]
    saturation: float
    spread: float
    kind: str
    plain: bool
    why: str


def estimate_backdrop(samples: np.ndarray) -> BackdropEstimate:
    """Whether the frame borders are a plain dark or light backdrop.

    Parameters
    ----------
    samples : (K, H, W, 3) ndarray of uint8

    Returns
    -------
    BackdropEstimate

    Examples
    --------
    >>> s = np.full((4, 40, 60, 3), 12, np.uint8); s[:, 10:30, 25:35] = 200
    >>> estimate_backdrop(s).plain, estimate_backdrop(s).kind
    (True, 'dark')
    """
    px = border_pixels(samples).astype(np.float32)
    rgb = np.median(px, axis=0)
    level = float(rgb.mean())
    sat = float((rgb.max() - rgb.min()) / max(rgb.max(), 1.0))
    lum = px.mean(axis=1)
    spread = float(1.4826 * np.median(np.abs(lum - np.median(lum))))
    kind = "dark" if level <= BACKDROP_LEVEL else "light" if level >= 255 - BACKDROP_LEVEL else "mid"
    why = []
    if sat > BACKDROP_MAX_SATURATION:
        why.append(f"saturation {sat:.2f} above {BACKDROP_MAX_SATURATION}")
    if spread > BACKDROP_MAX_SPREAD:
        why.append(f"brightness spread {spread:.1f} above {BACKDROP_MAX_SPREAD}")
    if kind == "mid":
        why.append(f"level {level:.0f} neither dark nor light")
    desc = (
        f"#{''.join(f'{int(round(v)):02x}' for v in rgb)}, {kind}, saturation {sat:.2f}, spread {spread:.1f}"
    )
    return BackdropEstimate(
        rgb=tuple(int(round(v)) for v in rgb),
        saturation=round(sat, 3),
        spread=round(spread, 2),
        kind=kind,
        plain=not why,
        why=desc + ("" if not why else ": " + ", ".join(why)),
    )


def backdrop_image(samples: np.ndarray, est: BackdropEstimate, *, tolerance: float = 3.0) -> np.ndarray:
    """The backdrop as a smooth surface over the whole frame.

    A quadratic in x and y per channel, fitted by least squares to the
    pixels of the samples' median that lie within `tolerance` times the
    border's spread (at least 6 grey levels) of the border colour: the
    subject, even one that never moves, is left out.

    Returns
    -------
    (H, W, 3) ndarray of uint8
    """
    med = np.median(samples[:, ::GRID, ::GRID], axis=0).astype(np.float32)
    gh, gw = med.shape[:2]
    h, w = samples.shape[1:3]
    tol = max(6.0, tolerance * est.spread)
    near = np.abs(med - np.asarray(est.rgb, np.float32)).max(axis=2) <= tol
    ys, xs = np.mgrid[0:gh, 0:gw].astype(np.float64)
    ys, xs = (ys * GRID + GRID / 2) / h - 0.5, (xs * GRID + GRID / 2) / w - 0.5

    def design(y, x):
        return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1)

    if near.sum() < 12:
        return np.broadcast_to(np.asarray(est.rgb, np.uint8), (h, w, 3)).copy()
    a = design(ys[near], xs[near])
    coef, *_ = np.linalg.lstsq(a, med[near].astype(np.float64), rcond=None)
    fy, fx = np.mgrid[0:h, 0:w].astype(np.float64)
    full = design((fy + 0.5) / h - 0.5, (fx + 0.5) / w - 0.5) @ coef
    return np.clip(full + 0.5, 0, 255).astype(np.uint8)


def frame_gain(frame: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Per-channel gain of a frame against its background (median ratio on a coarse grid).

    Pixels darker than 20 in the background are left out (their ratio is
    noise); the subject covers a minority of the grid and barely moves the
    median. Clipped to [0.5, 2].

    Returns
    -------
    (3,) ndarray of float32

    Examples
    --------
    >>> bg = np.full((40, 40, 3), 100, np.uint8)
    >>> [round(float(g), 2) for g in frame_gain((bg * 1.1).astype(np.uint8), bg)]
    [1.1, 1.1, 1.1]
    """
    f = frame[::GRID, ::GRID].reshape(-1, 3).astype(np.float32)
    b = background[::GRID, ::GRID].reshape(-1, 3).astype(np.float32)
    gain = np.ones(3, np.float32)
    for c in range(3):
        ok = b[:, c] >= 20
        if ok.sum() >= 50:
            gain[c] = np.median(f[ok, c] / b[ok, c])
    return np.clip(gain, 0.5, 2.0).astype(np.float32)


def _grey(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32)


def frame_shift(frame: np.ndarray, background: np.ndarray) -> tuple[float, float]:
    """The frame's global ``(dx, dy)`` shift against the background, by phase correlation.

    The subject would pull the estimate with it (a walker bobbing in place
    moves a large part of the frame), so pixels far from the background
    moved by the estimate so far are replaced by that background, and the
    shift is estimated again (three rounds), starting from no shift. A
    jump of a few pixels makes every edge of the background far from the
    unmoved background, and replacing them pulls that start back towards
    zero (on H.264 frames of the ``shaky`` class, a quarter of the frames
    ended 2-4 px off). So the rounds are run a second time from the whole
    frame's own estimate when it differs by more than a pixel, and their
    end wins when it leaves clearly fewer far pixels; on a steady camera
    the first stands.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> bg = cv2.GaussianBlur(rng.integers(0, 255, (64, 80, 3), dtype=np.uint8), (0, 0), 2)
    >>> moved = np.roll(bg, (2, -3), axis=(0, 1))
    >>> [round(v) for v in frame_shift(moved, bg)]
    [-3, 2]
    """
    return ShiftReference(background).shift_of(frame)


class ShiftReference:
    """A background ready for :func:`frame_shift` (its grey image and window, made once).

    Parameters
    ----------
    background : (H, W, 3) ndarray of uint8
    """

    def __init__(self, background: np.ndarray) -> None:
        self.grey = _grey(background)
        self.window = cv2.createHanningWindow((self.grey.shape[1], self.grey.shape[0]), cv2.CV_32F)
        self._kernel = np.ones((5, 5), np.uint8)

    def shift_of(self, frame: np.ndarray) -> tuple[float, float]:
        """``frame_shift(frame, background)``."""
        a, b = self.grey, _grey(frame)
        dx, dy = self._rounds(a, b, 0.0, 0.0)
        (wx, wy), _ = cv2.phaseCorrelate(a, b, self.window)  # the whole frame, subject and all
        if math.hypot(wx - dx, wy - dy) > _SAME_SHIFT_PX:
            ox, oy = self._rounds(a, b, wx, wy)
            # clearly fewer: a fractional shift smooths the moved background, and with it the
            # noise, so a wrong end a fraction of a pixel away can have a few far pixels less
            if self._far_pixels(a, b, ox, oy) < _CLEARLY_FEWER * self._far_pixels(a, b, dx, dy):
                dx, dy = ox, oy
        return float(dx), float(dy)

    def _rounds(self, a: np.ndarray, b: np.ndarray, dx: float, dy: float) -> tuple[float, float]:
        """Three rounds of phase correlation with the far pixels replaced, from ``(dx, dy)``."""
        for _ in range(3):
            moved = shift_image(a, dx, dy) if (dx or dy) else a
            # |b - moved| > _FAR_GREY and the where below, in OpenCV: the same float32 values
            far = cv2.dilate(cv2.compare(cv2.absdiff(b, moved), _FAR_GREY, cv2.CMP_GT), self._kernel)
            (dx, dy), _ = cv2.phaseCorrelate(a, cv2.copyTo(moved, far, b.copy()), self.window)
        return dx, dy

    @staticmethod
    def _far_pixels(a: np.ndarray, b: np.ndarray, dx: float, dy: float) -> int:
        """How many pixels of `b` are far from `a` moved by ``(dx, dy)``: the subject, and edges where it is wrong."""
        moved = shift_image(a, dx, dy) if (dx or dy) else a
        return cv2.countNonZero(cv2.compare(cv2.absdiff(b, moved), _FAR_GREY, cv2.CMP_GT))


#: :func:`frame_shift` leaves out pixels this far (grey levels) from the moved background.
_FAR_GREY = 24.0
#: :func:`frame_shift` runs its rounds again from the whole frame's estimate when that is this far (px)
#: off, and takes their end when it leaves fewer than this fraction of the far pixels. On a steady
#: camera the whole frame's estimate is pulled by the subject (up to 1.2 px on the scan tests'
#: textured clip) to an end with a few percent fewer far pixels; an end 2-4 px off, as on the
#: compressed ``shaky`` frames, has several times more.
_SAME_SHIFT_PX = 1.0
_CLEARLY_FEWER = 0.8


def shift_image(image: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """`image` moved by ``(dx, dy)`` pixels (edges replicated)."""
    m = np.float32([[1, 0, dx], [0, 1, dy]])
    return cv2.warpAffine(
        image, m, (image.shape[1], image.shape[0]), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
