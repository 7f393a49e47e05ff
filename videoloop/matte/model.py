"""Fitting a matte to a clip's samples, and applying it to any frame."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import os
import threading
import warnings

import cv2
import numpy as np

from ..errors import InputUnreadable
from .backdrop import ShiftReference, backdrop_image, estimate_backdrop, frame_gain, shift_image
from .chroma import INSET_FRAC, KeyEstimate, border_pixels, estimate_key, unmix_edges, unspill
from .cleanup import LABEL_SIDE, edge_radius, refine_edges, soft_ramp, static_garbage, subject_mask
from .colour import KeyAxes
from .config import MatteConfig
from .difference import DifferenceBackground, match_exposure, median_background, noise_sigma, ringing_gate
from .score import MIN_PLAUSIBLE, score_alphas

__all__ = ["MatteModel", "fit_matte", "AUTO_MIN_SATURATION", "AUTO_MIN_MATCH", "MAX_ASPECT_MISMATCH"]

#: ``method='auto'`` picks chroma when the border key is at least this saturated ...
AUTO_MIN_SATURATION = 0.4
#: ... and at least this fraction of the border pixels key out as background.
AUTO_MIN_MATCH = 0.7
#: A plate (or frame) whose aspect ratio differs by more than this is refused.
MAX_ASPECT_MISMATCH = 0.02
#: :meth:`MatteModel.anything_outside` looks at about this many pixels
#: along the frame's longer side.
COARSE_SIDE = 100
#: ``jitter='auto'`` corrects the shift when a sample moves more than this (px) ...
JITTER_PX = 0.5
#: ... and then allows for a frame still this far off (px) after the correction: the noise
#: at an edge of the background grows with its gradient (``DifferenceBackground(align_px=)``).
#: Phase correlation lands within 0.3 px on 90% of the ``shaky`` class's frames, PNG or H.264. Without
#: the allowance its edges made auto pick ``none``; 0.5 / 0.75 / 1 / 1.5 px gave matte errors
#: (MSE) of 0.00024 / 0.00022 / 0.00028 / 0.00037 on the PNG frames and 0.0023 / 0.0013 /
#: 0.00086 / 0.00069 on H.264 ones, the true 24-frame loop at each.
JITTER_ALIGN_PX = 1.0

#: Mattes whose partly transparent edge pixels :meth:`MatteModel.unspill` un-mixes from the
#: background near them (a chroma key does it with its spill removal).
UNMIXED_METHODS = ("backdrop",)
#: ... and ``exposure='auto'`` the gain when a sample's differs by more than this.
EXPOSURE_SPREAD = 0.04
#: Auto keeps the difference matte unless another candidate scores this much higher.
AUTO_PREFER_DIFFERENCE = 0.1
_SUBTRACTORS = ("mog2",)
#: :meth:`MatteModel.alpha_batch` mattes this many frames at once (at most one a core).
ALPHA_BATCH_THREADS = 4


class MatteModel:
    """A matte fitted to one clip: turns any of its frames into alpha.

    Made by :func:`fit_matte`; not constructed directly.

    Attributes
    ----------
    method : {'chroma', 'difference', 'none'}
        The method in use (``'auto'`` resolved).
    config : MatteConfig
        The configuration it was fitted with.
    key : KeyEstimate or None
        The chroma key (chroma only).
    picked : str
        Why this method (and key) was chosen.
    """

    def __init__(
        self,
        *,
        method,
        config,
        picked,
        fit_shape,
        key=None,
        background=None,
        background_desc=None,
        garbage=None,
        border_match=None,
        plate_gain=(1.0, 1.0, 1.0),
        exposure=False,
        jitter=False,
        subtractor=None,
        candidates=None,
    ):
        self.method = method
        self.config = config
        self.picked = picked
        self.key = key
        self._fit_shape = tuple(fit_shape)
        self._axes = KeyAxes(key.rgb) if key is not None else None
        self._background = background
        self._background_desc = background_desc
        self._garbage = garbage
        self._border_match = border_match
        self._tol = config.tolerances(method) if method != "none" else None
        self._garbage_cache: dict[tuple[int, int], np.ndarray | None] = {}
        self._background_cache: dict[tuple[int, int], np.ndarray] = {}
        self._coarse_cache: dict[int, DifferenceBackground] = {}
        self._plate_gain = np.asarray(plate_gain, dtype=np.float32)
        self._exposure = bool(exposure)
        self._jitter = bool(jitter)
        self._subtractor = subtractor
        self._lock = threading.Lock()
        self._shift_ref = None
        # the backdrop's own colour, where an edge pixel of an un-mixed matte has no clear pixel near
        self._backdrop_rgb = (
            np.median(background.image.reshape(-1, 3), axis=0).astype(np.float32)
            if method in UNMIXED_METHODS
            else None
        )
        self._ringing = config.ringing_frac or 0.0  # None: no source known, see MatteConfig
        self.candidates = list(candidates or [])

    # -- alpha ---------------------------------------------------------------

    def alpha(self, frame: np.ndarray) -> np.ndarray:
        """The subject's alpha in one frame.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
            RGB, at any resolution with the clip's aspect ratio (the
            analysis size or the full size).

        Returns
        -------
        (H, W) ndarray of float32
            In [0, 1]: 1 subject, 0 background (screen, shadow, fringe).

        Raises
        ------
        ValueError
            When `frame` is not an (H, W, 3) uint8 array, or its aspect ratio
            is not the clip's.
        """
        frame = _check_frame(frame, "frame")
        if self.method == "none":
            return np.ones(frame.shape[:2], dtype=np.float32)
        _check_aspect(frame.shape, self._fit_shape, what="frame")
        if self.method == "chroma":
            return self._chroma_alpha(frame)
        return self._difference_alpha(frame)

    def alpha_in(self, frame: np.ndarray, window) -> np.ndarray:
        """The subject's alpha inside `window` of a frame, matting that region alone.

        Much cheaper than :meth:`alpha` when the window is small. Every rule
        that depends on the frame's size (the speck and hole areas, the edge
        band's width) is that of the whole frame, so where the subject and
        everything near it lie well inside the window the result equals
        ``alpha(frame)`` there. A piece cut by the window's edge is judged by
        its part inside, and a piece outside is not seen: callers check both
        (:meth:`window_is_clear`, :meth:`anything_outside`) and fall back to
        :meth:`alpha`.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
            The whole frame, at the fitted (analysis) resolution for the
            difference method.
        window : Box
            Inside the frame.

        Returns
        -------
        (window.height, window.width) ndarray of float32
        """
        frame = _check_frame(frame, "frame")
        h, w = frame.shape[:2]
        if not (0 <= window.top < window.bottom <= h and 0 <= window.left < window.right <= w):
            raise ValueError(f"window: {window} is not inside the {w}x{h} frame")
        if self.method == "none":
            return np.ones((window.height, window.width), dtype=np.float32)
        # pieces are labelled on blocks of the frame (see subject_mask): put
        # the window's sides on block boundaries so its blocks are the frame's
        block = max(1, int(round(max(h, w) / LABEL_SIDE)))
        top, left = window.top - window.top % block, window.left - window.left % block
        bottom = min(h, -(-window.bottom // block) * block)
        right = min(w, -(-window.right // block) * block)
        if (top, left, bottom, right) != (window.top, window.left, window.bottom, window.right):
            grown = type(window)(top, left, bottom, right)
            return self.alpha_in(frame, grown)[
                window.top - top : window.bottom - top, window.left - left : window.right - left
            ]
        win = (slice(window.top, window.bottom), slice(window.left, window.right))
        _check_aspect(frame.shape, self._fit_shape, what="frame")
        if self.method != "chroma" and (
            frame.shape[:2] != self._background.shape or self._jitter or self._subtractor is not None
        ):
            return self._difference_alpha(frame)[win]
        sub = frame[win]
        garbage = self._garbage_at((h, w))
        garbage = None if garbage is None else garbage[win]
        if self.method == "chroma":
            raw = soft_ramp(self._axes.distance(sub), *self._tol)
            background = None
        else:
            gain = frame_gain(frame, self._background.image) if self._exposure else None
            # scored with the pixels the ringing gate looks at round the window, as the whole frame is
            r = MatteConfig.RINGING_PX if self._ringing > 0 else 0
            top, left = max(0, window.top - r), max(0, window.left - r)
            grown = (slice(top, min(h, window.bottom + r)), slice(left, min(w, window.right + r)))
            score = self._background.score(frame[grown], window=grown, gain=gain)
            score = ringing_gate(score, self._ringing, r)
            score = score[window.top - top : window.bottom - top, window.left - left : window.right - left]
            raw = soft_ramp(score, *self._tol)
            background = self._gained(self._background.image[win], gain)  # per pixel: the window's alone
        cfg = self.config
        mask = subject_mask(
            raw,
            garbage=garbage,
            min_area_frac=cfg.min_area_frac,
            max_hole_frac=cfg.max_hole_frac,
            frame_shape=(h, w),
            enclosed_frac=cfg.enclosed_frac,
            close_frac=cfg.close_frac,
            frame=sub,
        )
        return refine_edges(
            sub, raw, mask, edge_px=edge_radius((h, w), cfg.edge_frac), background=background, garbage=garbage
        )

    def anything_outside(self, frame: np.ndarray, window) -> bool:
        """Whether a coarse look at the whole frame finds subject-like pixels outside `window`.

        The raw matte of a grid of pixels about ``COARSE_SIDE`` wide (every
        4th pixel of a 400-px frame), thresholded at 0.5 as :meth:`alpha`'s
        pieces are: a new piece anywhere in the frame shows up here, so
        :meth:`alpha_in` can be trusted when this is False and
        :meth:`window_is_clear` is True.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
            At the fitted resolution for the difference method (else True).
        window : Box
        """
        if self.method == "none":
            return False
        if self.method != "chroma" and (self._jitter or self._subtractor is not None):
            return True  # the whole frame is matted: alpha_in crops it
        h, w = frame.shape[:2]
        step = max(1, max(h, w) // COARSE_SIDE)
        sub = np.ascontiguousarray(frame[::step, ::step])
        if self.method == "chroma":
            raw = self._axes.distance(sub)
        elif (h, w) == self._background.shape:
            gain = frame_gain(frame, self._background.image) if self._exposure else None
            raw = self._coarse_background(step).score(sub, gain=gain)
        else:
            return True
        core = soft_ramp(raw, *self._tol) >= 0.5
        garbage = self._garbage_at((h, w))
        if garbage is not None:
            core &= ~garbage[::step, ::step]
        # a coarse pixel on or next to a side inside the frame counts as
        # outside: a piece cut by that side must be seen whole
        top = -(-window.top // step) + 1 if window.top > 0 else 0
        left = -(-window.left // step) + 1 if window.left > 0 else 0
        bottom = window.bottom // step - 1 if window.bottom < h else core.shape[0]
        right = window.right // step - 1 if window.right < w else core.shape[1]
        inside = core[top : max(top, bottom), left : max(left, right)]
        return bool(np.count_nonzero(core) > np.count_nonzero(inside))

    def _coarse_background(self, step: int):
        if step not in self._coarse_cache:
            bg = self._background
            self._coarse_cache[step] = DifferenceBackground(
                np.ascontiguousarray(bg.image[::step, ::step]), bg.sigma, shadow_floor=bg.shadow_floor
            )
        return self._coarse_cache[step]

    def window_is_clear(self, alpha: np.ndarray, window, frame_shape: tuple[int, int]) -> bool:
        """Whether :meth:`alpha_in`'s result stands for the whole frame's.

        True when no subject pixel lies within reach of a window side that
        is inside the frame (a side on the frame's own border cannot cut
        anything); the reach is what edge refinement looks across: the edge
        band and the neighbourhood its colours are taken from.

        Parameters
        ----------
        alpha : (h, w) ndarray of float32
            ``alpha_in(frame, window)``.
        window : Box
        frame_shape : (int, int)
            ``(H, W)`` of the whole frame.
        """
        h, w = frame_shape[:2]
        reach = 2 * edge_radius((h, w), self.config.edge_frac) + 3
        if 2 * reach >= min(alpha.shape):
            return False
        solid = alpha > 0
        sides = (
            (window.top > 0, solid[:reach]),
            (window.bottom < h, solid[-reach:]),
            (window.left > 0, solid[:, :reach]),
            (window.right < w, solid[:, -reach:]),
        )
        return not any(inside and band.any() for inside, band in sides)

    def alpha_batch(self, frames: np.ndarray) -> np.ndarray:
        """:meth:`alpha` of each frame of a ``(T, H, W, 3)`` uint8 stack.

        Returns
        -------
        (T, H, W) ndarray of float32
            Identical to calling :meth:`alpha` on each frame (done in up to
            :data:`ALPHA_BATCH_THREADS` threads).
        """
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3:
            raise ValueError(f"frames: expected a (T, H, W, 3) array, got shape {frames.shape}")
        out = np.empty(frames.shape[:3], dtype=np.float32)
        # side by side: OpenCV and numpy release the GIL, each frame's alpha is its own (the
        # caches filled on the way hold the same values whichever thread fills them)
        workers = max(1, min(ALPHA_BATCH_THREADS, os.cpu_count() or 1, len(frames)))
        if workers == 1:
            for i, frame in enumerate(frames):
                out[i] = self.alpha(frame)
            return out
        with concurrent.futures.ThreadPoolExecutor(workers, thread_name_prefix="videoloop-alpha") as pool:
            for i, a in enumerate(pool.map(self.alpha, frames)):
                out[i] = a
        return out

    def _chroma_alpha(self, frame: np.ndarray) -> np.ndarray:
        raw = soft_ramp(self._axes.distance(frame), *self._tol)
        return self._clean(frame, raw)

    def _difference_alpha(self, frame: np.ndarray) -> np.ndarray:
        # The score needs the noise level, known at the fitted resolution
        # only: the subject is found there, and its edges are refined at the
        # frame's own resolution against the background resized to it.
        shape = frame.shape[:2]
        work_shape = self._background.shape
        work = _resize(frame, work_shape)
        background, gain, (dx, dy) = self._for_frame(work)
        raw = self._raw(work, background, gain)
        mask = self._mask(raw, work)
        if shape == work_shape:
            return self._refine(frame, raw, mask, background=self._gained(background.image, gain))
        size = (shape[1], shape[0])
        raw = cv2.resize(raw, size, interpolation=cv2.INTER_LINEAR)
        soft = cv2.resize(mask.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)
        mask = (soft >= 0.5).astype(np.uint8)
        plate = self._background_at(shape)
        if dx or dy:
            plate = shift_image(plate, dx * shape[1] / work_shape[1], dy * shape[0] / work_shape[0])
        return self._refine(frame, raw, mask, background=self._gained(plate, gain))

    def _for_frame(self, work: np.ndarray):
        """The background for one frame (moved with it), its gain, and the shift."""
        background, gain, shift = self._background, None, (0.0, 0.0)
        if self._jitter:
            if self._shift_ref is None:  # the fitted background's grey and window, made once
                self._shift_ref = ShiftReference(background.image)
            dx, dy = self._shift_ref.shift_of(work)
            if abs(dx) > 0.25 or abs(dy) > 0.25:
                background, shift = background.shifted(dx, dy), (dx, dy)
        if self._exposure:
            gain = frame_gain(work, background.image)
        return background, gain, shift

    def _raw(self, work: np.ndarray, background, gain) -> np.ndarray:
        if self._subtractor is None:
            score = ringing_gate(background.score(work, gain=gain), self._ringing, MatteConfig.RINGING_PX)
            return soft_ramp(score, *self._tol)
        with self._lock:  # OpenCV's subtractors are not thread-safe
            fg = self._subtractor.apply(cv2.cvtColor(work, cv2.COLOR_RGB2BGR), learningRate=0)
        return (fg == 255).astype(np.float32)  # 127 marks a shadow

    @staticmethod
    def _gained(image: np.ndarray, gain) -> np.ndarray:
        if gain is None:
            return image
        return np.clip(image.astype(np.float32) * gain + 0.5, 0, 255).astype(np.uint8)

    def _clean(self, frame, raw) -> np.ndarray:
        return self._refine(frame, raw, self._mask(raw, frame))

    def _mask(self, raw, frame=None) -> np.ndarray:
        cfg = self.config
        return subject_mask(
            raw,
            garbage=self._garbage_at(raw.shape),
            min_area_frac=cfg.min_area_frac,
            max_hole_frac=cfg.max_hole_frac,
            enclosed_frac=cfg.enclosed_frac,
            close_frac=cfg.close_frac,
            frame=frame,
        )

    def _refine(self, frame, raw, mask, *, background=None) -> np.ndarray:
        shape = raw.shape
        return refine_edges(
            frame,
            raw,
            mask,
            edge_px=edge_radius(shape, self.config.edge_frac),
            background=background,
            garbage=self._garbage_at(shape),
        )

    def _background_at(self, shape) -> np.ndarray:
        """The background at another resolution: the plate itself when it is that sharp."""
        shape = tuple(shape)
        if shape not in self._background_cache:
            plate = self.config.background
            if plate is not None and plate.shape[0] > self._background.shape[0]:
                image = _resize(plate, shape).astype(np.float32) * self._plate_gain
                image = np.clip(image + 0.5, 0, 255).astype(np.uint8)
            else:
                image = _resize(self._background.image, shape)
            self._background_cache[shape] = image
        return self._background_cache[shape]

    def _garbage_at(self, shape) -> np.ndarray | None:
        shape = tuple(shape)
        if self._garbage is None or not self._garbage.any():
            return None
        if shape not in self._garbage_cache:
            g = self._garbage.astype(np.uint8)
            if g.shape != shape:
                g = cv2.resize(g, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
            self._garbage_cache[shape] = g.astype(bool)
        return self._garbage_cache[shape]

    # -- colours -------------------------------------------------------------

    def unspill(self, frame: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """The subject's colours with the key's spill removed.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
        alpha : (H, W) ndarray of float32
            This frame's :meth:`alpha`.

        Returns
        -------
        (H, W, 3) ndarray of uint8
            A new array: spill removed and partly transparent edge pixels
            un-mixed from the screen (chroma with ``despill=True``); edge
            pixels un-mixed from the backdrop near them (``UNMIXED_METHODS``);
            a copy of `frame` otherwise.
        """
        frame = _check_frame(frame, "frame")
        alpha = np.asarray(alpha, dtype=np.float32)
        if alpha.shape != frame.shape[:2]:
            raise ValueError(f"alpha: shape {alpha.shape} does not match the frame's {frame.shape[:2]}")
        if self.method in UNMIXED_METHODS:
            return self._unmixed(frame, alpha)
        if self.method != "chroma" or not self.config.despill:
            return frame.copy()
        return unspill(frame, alpha, self._axes)

    def _unmixed(self, frame: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """`frame` with its partly transparent pixels un-mixed from the background near them."""
        out = frame.copy()
        found = unmix_edges(frame, alpha, self._backdrop_rgb)
        if found is not None:
            roi, f, _ = found
            out[roi] = (np.clip(f, 0.0, 255.0) + 0.5).astype(np.uint8)
        return out

    def premultiplied(self, frame: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """The subject's colours premultiplied by alpha, cheaply (for features).

        An edge pixel is a mix ``I = a F + (1 - a) B``, so its premultiplied
        colour is ``a F = I - (1 - a) B``. Chroma with ``despill=True`` takes
        ``B`` as the key colour (where :meth:`unspill` uses the local
        screen), clamps to ``[0, 255 a]`` and removes spill, which commutes
        with premultiplying; otherwise it is ``a I``. About half the cost of
        :meth:`unspill` followed by premultiplying (0.5 against 1.2 ms for a
        130x75 box), and the same on opaque pixels, but for warm ones in the
        edge band, where :meth:`unspill` lowers the key further (see
        :func:`~videoloop.matte.chroma.unspill`).

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
        alpha : (H, W) ndarray of float32

        Returns
        -------
        (H, W, 3) ndarray of float32
            In ``0..255 * alpha``.
        """
        frame = _check_frame(frame, "frame")
        alpha = np.asarray(alpha, dtype=np.float32)
        if alpha.shape != frame.shape[:2]:
            raise ValueError(f"alpha: shape {alpha.shape} does not match the frame's {frame.shape[:2]}")
        f = frame.astype(np.float32)
        a = alpha[..., None]
        if self.method != "chroma" or not self.config.despill:
            return np.multiply(f, a, out=f)
        f -= (1.0 - a) * self._axes.rgb.astype(np.float32)
        np.clip(f, 0.0, 255.0 * a, out=f)
        # the gentle limit only: the edge band's stronger one (unspill) would cost a distance
        # transform of every analysed frame, for colours the features hardly see
        f -= self._axes.spill(f)[..., None] * self._axes.spill_dir.astype(np.float32)
        return np.maximum(f, 0.0, out=f)

    # -- report --------------------------------------------------------------

    @property
    def garbage_frac(self) -> float:
        """Fraction of the frame discarded as the screen's fringe."""
        return 0.0 if self._garbage is None else float(self._garbage.mean())

    def describe(self) -> dict:
        """What the matte is, for ``report.json`` (JSON-able).

        Returns
        -------
        dict
            ``method``, ``picked`` and, for chroma, ``key`` ('#rrggbb'),
            ``key_source``, ``key_hue``, ``key_saturation``, ``border_match``;
            for difference,
            ``background`` ('plate' or 'median of K frames'), ``plate`` (its
            name) and ``noise_sigma``; the tolerances and the fringe
            discarded.
        """
        out: dict = {"method": self.method, "picked": self.picked}
        if self.candidates:
            out["candidates"] = self.candidates
        if self.method == "none":
            return out
        inner, outer = self._tol
        if self.method == "chroma":
            if isinstance(self.config.key, tuple):
                source = "given"
            elif not self.key.found:
                source = "nominal (no such screen colour on the borders)"
            elif self.config.key == "auto":
                source = "borders"
            else:
                source = f"borders ({self.config.key} hues)"
            out.update(
                key=self.key.hex,
                key_source=source,
                key_hue=self.key.hue_name,
                key_saturation=round(self.key.saturation, 3),
                despill=self.config.despill,
            )
            if self._border_match is not None:
                out["border_match"] = round(self._border_match, 3)
        else:
            out.update(self._background_desc)
            out["noise_sigma"] = [round(float(s), 2) for s in self._background.sigma]
            out["shadow_floor"] = self._background.shadow_floor
            out["exposure_corrected"] = self._exposure
            out["jitter_corrected"] = self._jitter
        out.update(
            inner=inner,
            outer=outer,
            garbage_frac=round(self.garbage_frac, 4),
            fit_size=[self._fit_shape[1], self._fit_shape[0]],
        )
        return out

    def __repr__(self) -> str:
        extra = f", key={self.key.hex!r}" if self.key is not None else ""
        return f"MatteModel(method={self.method!r}{extra})"


def fit_matte(samples: np.ndarray, config: MatteConfig) -> MatteModel:
    """Fit a matte to frames sampled over a clip.

    Parameters
    ----------
    samples : (K, H, W, 3) ndarray of uint8
        Frames spread over the clip (K of about 20 to 60), at the analysis
        resolution. More samples make the key, the median background and
        the static fringe more reliable; the fringe needs at least 5.
    config : MatteConfig

    Returns
    -------
    MatteModel

    Raises
    ------
    ValueError
        When `samples` is not a non-empty (K, H, W, 3) uint8 stack.
    InputUnreadable
        When the background plate's aspect ratio differs from the samples'
        by more than 2%.

    Warns
    -----
    UserWarning
        ``method='chroma'`` with ``key='auto'`` on borders with no saturated
        colour (pure green is used).

    Examples
    --------
    >>> frames = np.zeros((8, 60, 80, 3), np.uint8); frames[..., 1] = 200
    >>> for k in range(8):
    ...     frames[k, 20:50, 5 + 8 * k: 15 + 8 * k] = (200, 120, 90)
    >>> model = fit_matte(frames, MatteConfig())
    >>> model.method, model.describe()['key']
    ('chroma', '#00c800')
    >>> float(model.alpha(frames[3])[30, 30])
    1.0
    """
    if not isinstance(config, MatteConfig):
        raise ValueError(f"config: expected a MatteConfig, got {type(config).__name__}")
    samples = np.asarray(samples)
    if samples.ndim != 4 or samples.shape[-1] != 3 or samples.dtype != np.uint8 or len(samples) == 0:
        raise ValueError(
            f"samples: expected a non-empty (K, H, W, 3) uint8 array, got {samples.dtype} {samples.shape}"
        )
    fit_shape = samples.shape[1:3]
    if config.method == "none":
        return MatteModel(method="none", config=config, picked="requested: --matte none", fit_shape=fit_shape)
    if config.method == "difference":
        return _fit_difference(samples, config, "requested: --matte difference")
    if config.method == "backdrop":
        return _fit_backdrop(samples, config, "requested: --matte backdrop", estimate_backdrop(samples))
    if config.method in _SUBTRACTORS:
        return _fit_subtractor(samples, config, f"requested: --matte {config.method}", config.method)
    if config.method == "auto" and config.background is not None:
        return _fit_difference(samples, config, "auto: a background plate was given")

    key, match = _border_key(samples, config)
    if config.method == "chroma":
        if key.saturation == 0.0:
            warnings.warn(
                "chroma matte: the frame borders have no saturated colour to key; "
                "using pure green (give --key, or use --matte difference)",
                UserWarning,
                stacklevel=2,
            )
            axes = KeyAxes((0, 255, 0))
            key = KeyEstimate((0, 255, 0), axes.hue, axes.chroma_len, 0.0, found=False)
        return _fit_chroma(samples, config, key, match, "requested: --matte chroma")

    described = f"{key.hex}, saturation {key.saturation:.2f}, {match:.0%} of border pixels match"
    if key.saturation >= AUTO_MIN_SATURATION and match >= AUTO_MIN_MATCH:
        picked = f"auto: borders are a uniform saturated {key.hue_name} ({described})"
        return _fit_chroma(samples, config, key, match, picked)
    why = []
    if key.saturation < AUTO_MIN_SATURATION:
        why.append(f"saturation below {AUTO_MIN_SATURATION:.2f}")
    if match < AUTO_MIN_MATCH:
        why.append(f"match below {AUTO_MIN_MATCH:.0%}")
    why_not = f"borders are not a uniform saturated key colour (best {described}: {', '.join(why)})"
    return _auto_without_screen(samples, config, why_not)


def _auto_without_screen(samples, config, why_not: str) -> MatteModel:
    """Score each candidate matte on the samples; the best plausible one, else ``none``."""
    est = estimate_backdrop(samples)
    makers = [("difference", lambda p: _fit_difference(samples, config, p))]
    if est.plain:
        makers.append(("backdrop", lambda p: _fit_backdrop(samples, config, p, est)))
    makers += [(m, lambda p, m=m: _fit_subtractor(samples, config, p, m)) for m in _SUBTRACTORS]
    tried = []
    for name, make in makers:
        model = make("")
        score = score_alphas(model.alpha_batch(samples))
        tried.append((name, model, score))
    candidates = [{"method": n, **sc.as_dict()} for n, _, sc in tried]
    candidates.append({"method": "chroma", "score": 0.0, "why": why_not})
    if not est.plain:
        candidates.append({"method": "backdrop", "score": 0.0, "why": f"not a plain backdrop ({est.why})"})
    best_name, best, best_score = max(tried, key=lambda t: t[2].score)
    diff = tried[0]
    if best_name != "difference" and best_score.score < diff[2].score + AUTO_PREFER_DIFFERENCE:
        best_name, best, best_score = diff
    if best_score.score < MIN_PLAUSIBLE and max(sc.present for _, _, sc in tried) < 0.1:
        # nothing moves in any pilot: no subject, not a clip that cycles as a whole
        diff[1].picked = f"auto: {why_not}; nothing differs from the background in any candidate"
        diff[1].candidates = candidates
        return diff[1]
    if best_score.score < MIN_PLAUSIBLE:
        scores = ", ".join(f"{n} {sc.score:.2f}" for n, _, sc in tried)
        if max(sc.score for _, _, sc in tried) < MIN_PLAUSIBLE:
            why = f"all below {MIN_PLAUSIBLE}"
        else:  # another scored higher, but not by AUTO_PREFER_DIFFERENCE: the difference matte is kept
            why = (
                f"none more than {AUTO_PREFER_DIFFERENCE} above difference, "
                f"whose {diff[2].score:.2f} is below {MIN_PLAUSIBLE}"
            )
        picked = f"auto: no matte is plausible (scores {scores}; {why}): the whole frame is the subject"
        candidates.append({"method": "none", "score": None, "why": "fallback"})
        return MatteModel(
            method="none", config=config, picked=picked, fit_shape=samples.shape[1:3], candidates=candidates
        )
    parts = best_score.as_dict()
    picked = (
        f"auto: {why_not}; {best_name} scored best ({best_score.score:.2f}: one piece {parts['dominant']:.0%}, "
        f"area stable {parts['stable']:.2f}, inside the frame {parts['inside']:.0%}, "
        f"shape consistent {parts['consistent']:.2f})"
    )
    best.picked = picked
    best.candidates = candidates
    return best


def _border_key(samples, config) -> tuple[KeyEstimate, float]:
    """The key (estimated or given) and the fraction of border pixels it keys out.

    The fraction is the better of the outer ring of border bands and the
    inner one (see :func:`~videoloop.matte.chroma.border_pixels`), so that a
    screen ending near the frame's edge still counts as uniform.
    """
    rings = [border_pixels(samples), border_pixels(samples, inset_frac=INSET_FRAC)]
    if isinstance(config.key, tuple):
        axes = KeyAxes(config.key)
        key = KeyEstimate(config.key, axes.hue, axes.chroma_len, 1.0)
    else:
        key = estimate_key(np.concatenate(rings), hue=None if config.key == "auto" else config.key)
        if key.saturation == 0.0:
            return key, 0.0
        axes = KeyAxes(key.rgb)
    inner, outer = config.tolerances("chroma")
    match = max(float(np.mean(axes.distance(px.reshape(-1, 1, 3)) <= 0.5 * (inner + outer))) for px in rings)
    return key, match


def _fit_chroma(samples, config, key, match, picked) -> MatteModel:
    axes = KeyAxes(key.rgb)
    inner, outer = config.tolerances("chroma")
    raw = np.stack([soft_ramp(axes.distance(s), inner, outer) for s in samples])
    garbage = static_garbage(raw, margin_frac=config.margin_frac)
    return MatteModel(
        method="chroma",
        config=config,
        picked=picked,
        fit_shape=samples.shape[1:3],
        key=key,
        garbage=garbage,
        border_match=match,
    )


def _corrections(samples, image, config):
    """Whether to correct exposure and jitter, the samples aligned, and the background again."""
    ref = ShiftReference(image) if config.jitter != "off" else None
    shifts = np.array([ref.shift_of(x) for x in samples]) if ref is not None else None
    jitter = config.jitter == "on" or (
        config.jitter == "auto" and shifts is not None and float(np.abs(shifts).max()) > JITTER_PX
    )
    aligned = samples
    if jitter:
        aligned = np.stack([shift_image(x, -dx, -dy) for x, (dx, dy) in zip(samples, shifts)])
    gains = np.array([frame_gain(x, image) for x in aligned]) if config.exposure != "off" else None
    exposure = config.exposure == "on" or (
        config.exposure == "auto" and gains is not None and float(np.abs(gains - 1.0).max()) > EXPOSURE_SPREAD
    )
    if exposure:
        aligned = np.stack(
            [np.clip(x.astype(np.float32) / g + 0.5, 0, 255).astype(np.uint8) for x, g in zip(aligned, gains)]
        )
    return exposure, jitter, aligned


def _fit_difference(samples, config, picked) -> MatteModel:
    shape = samples.shape[1:3]
    gain = np.ones(3, dtype=np.float32)
    if config.background is not None:
        _check_aspect(config.background.shape, shape, what="plate", name=config.background_name)
        image, gain = match_exposure(_resize(config.background, shape), samples)
        desc = {
            "background": "plate",
            "plate": config.background_name,
            "plate_gain": [round(float(g), 3) for g in gain],
        }
        exposure, jitter, aligned = _corrections(samples, image, config)
    else:
        image = median_background(samples)
        exposure, jitter, aligned = _corrections(samples, image, config)
        if exposure or jitter:  # the median again, of the corrected samples
            image = median_background(aligned)
        desc = {"background": f"median of {len(samples)} frames"}
    return _background_model(
        "difference", aligned, config, picked, image, desc, config.shadow_floor, exposure, jitter, gain
    )


def _fit_backdrop(samples, config, picked, est) -> MatteModel:
    image = backdrop_image(samples, est)
    exposure, _, aligned = _corrections(samples, image, dataclasses.replace(config, jitter="off"))
    # on a light backdrop a light subject is only a little darker: only a faint shadow is shadow
    floor = max(config.shadow_floor, 0.9) if est.kind == "light" else config.shadow_floor
    desc = {"background": "backdrop", "backdrop": est.why}
    return _background_model("backdrop", aligned, config, picked, image, desc, floor, exposure, False)


def _fit_subtractor(samples, config, picked, kind) -> MatteModel:
    history = max(50, 2 * len(samples))
    sub = cv2.createBackgroundSubtractorMOG2(history=history, varThreshold=16, detectShadows=True)
    bgr = [cv2.cvtColor(x, cv2.COLOR_RGB2BGR) for x in samples]
    for _ in range(2):  # learn, then learn again with the model settled
        for x in bgr:
            sub.apply(x)
    image = cv2.cvtColor(sub.getBackgroundImage(), cv2.COLOR_BGR2RGB)
    desc = {"background": f"{kind} learnt on {len(samples)} frames (two passes)"}
    return _background_model(
        kind, samples, config, picked, image, desc, config.shadow_floor, False, False, subtractor=sub
    )


def _background_model(
    method,
    samples,
    config,
    picked,
    image,
    desc,
    floor,
    exposure,
    jitter,
    gain=(1.0, 1.0, 1.0),
    subtractor=None,
) -> MatteModel:
    sigma = noise_sigma(samples, image)
    background = DifferenceBackground(
        image, sigma, shadow_floor=floor, align_px=JITTER_ALIGN_PX if jitter and subtractor is None else 0.0
    )
    model = MatteModel(
        method=method,
        config=config,
        picked=picked,
        fit_shape=samples.shape[1:3],
        background=background,
        background_desc=desc,
        plate_gain=gain,
        exposure=False,
        jitter=False,
        subtractor=subtractor,
    )
    # the fringe from the (already corrected) samples, then the corrections on
    raw = np.stack([model._raw(x, background, None) for x in samples])
    model._garbage = static_garbage(raw, margin_frac=config.margin_frac)
    model._exposure, model._jitter = exposure, jitter
    return model


def _check_frame(frame, name: str) -> np.ndarray:
    frame = np.asarray(frame)
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        raise ValueError(f"{name}: expected an (H, W, 3) uint8 RGB array, got {frame.dtype} {frame.shape}")
    return frame


def _check_aspect(shape, fit_shape, *, what: str, name: str = "") -> None:
    aspect = shape[1] / shape[0]
    fit_aspect = fit_shape[1] / fit_shape[0]
    tolerance = MAX_ASPECT_MISMATCH
    if what == "frame":  # a small analysis size rounds the aspect ratio
        tolerance += 1.0 / min(fit_shape[:2])
    if abs(aspect / fit_aspect - 1.0) <= tolerance:
        return
    size = f"{shape[1]}x{shape[0]}"
    fit = f"{fit_shape[1]}x{fit_shape[0]}"
    if what == "plate":
        raise InputUnreadable(
            name,
            f"the background plate is {size}, whose aspect ratio differs from the footage's "
            f"({fit}) by more than {MAX_ASPECT_MISMATCH:.0%}; give a plate shot with the same camera",
        )
    raise ValueError(f"{what}: size {size} does not have the aspect ratio of the fitted frames ({fit})")


def _resize(image: np.ndarray, shape) -> np.ndarray:
    h, w = shape
    if image.shape[:2] == (h, w):
        return image
    shrink = h * w < image.shape[0] * image.shape[1]
    return cv2.resize(image, (w, h), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
