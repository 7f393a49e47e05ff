"""Difference matting against a background (the thesis' Appendix 1, made soft).

The background is a clean plate or the per-pixel temporal median of the
samples (the subject moves, so each pixel shows the background in most
samples). A frame pixel ``I`` is compared with its background ``B`` after
dividing both by the footage's noise level (a robust standard deviation per
channel), following the brightness/chromaticity split of Horprasert et al.
(1999):

- brightness ratio ``beta = (I . B) / (B . B)``;
- chromatic residual ``|I - beta B|``: a change of colour;
- brightness excess ``|B| * dist(beta, [shadow_floor, 1])``: darker than a
  shadow can make the background, or brighter than the background.

A shadow (same chromaticity, darker by a ratio in ``[shadow_floor, 1]``)
scores 0 on both and stays background.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = [
    "median_background",
    "match_exposure",
    "noise_sigma",
    "ringing_gate",
    "DifferenceBackground",
    "MIN_SIGMA",
]

#: Floor of the noise estimate (0..255 units), so that a noise-free synthetic
#: clip does not turn one grey level of difference into a subject.
MIN_SIGMA = 1.5
_SUM = np.ones((1, 3), dtype=np.float32)


def median_background(samples: np.ndarray) -> np.ndarray:
    """Per-pixel temporal median of the samples.

    Parameters
    ----------
    samples : (K, H, W, 3) ndarray of uint8

    Returns
    -------
    (H, W, 3) ndarray of uint8

    Examples
    --------
    >>> s = np.zeros((3, 2, 2, 3), np.uint8); s[1] = 200
    >>> int(median_background(s).max())
    0
    """
    return np.median(samples, axis=0).round().astype(np.uint8)


def match_exposure(plate: np.ndarray, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale a clean plate per channel to the clip's exposure.

    A plate shot apart from the take often differs by a few grey levels of
    exposure or white balance, which would otherwise count as noise
    everywhere. The gain per channel is the median ratio of sample to plate
    over pixels that are not dark (the subject covers a minority of them).

    Parameters
    ----------
    plate : (H, W, 3) ndarray of uint8
        At the samples' resolution.
    samples : (K, H, W, 3) ndarray of uint8

    Returns
    -------
    plate : (H, W, 3) ndarray of uint8
        The corrected plate (a new array).
    gain : (3,) ndarray of float32
    """
    step = max(1, len(samples) // 8)
    ref = plate.astype(np.float32).reshape(-1, 3)[::7]
    sub = samples[::step].astype(np.float32).reshape(len(samples[::step]), -1, 3)[:, ::7]
    gain = np.ones(3, dtype=np.float32)
    for c in range(3):
        ok = ref[:, c] >= 20
        if ok.sum() >= 100:
            gain[c] = np.median(sub[:, ok, c] / ref[ok, c])
    gain = np.clip(gain, 0.5, 2.0)
    corrected = np.clip(plate.astype(np.float32) * gain + 0.5, 0, 255).astype(np.uint8)
    return corrected, gain


def _prepare(frame: np.ndarray) -> np.ndarray:
    # no blur: it would spread the subject into the narrow gaps between limbs
    return frame.astype(np.float32)


def noise_sigma(samples: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Robust per-channel noise of the samples around the background.

    The median absolute difference over all pixels and samples, times
    1.4826 (a Gaussian's sigma), floored at :data:`MIN_SIGMA`. The subject
    covers a minority of pixels, so it barely moves the median.

    Parameters
    ----------
    samples : (K, H, W, 3) ndarray of uint8
    background : (H, W, 3) ndarray of uint8 or float32

    Returns
    -------
    (3,) ndarray of float32
    """
    bg = _prepare(background)
    step = max(1, len(samples) // 12)
    diffs = [np.abs(_prepare(s) - bg).reshape(-1, 3)[::3] for s in samples[::step]]
    mad = np.median(np.concatenate(diffs), axis=0)
    return np.maximum(1.4826 * mad, MIN_SIGMA).astype(np.float32)


def ringing_gate(score: np.ndarray, frac: float, radius: int) -> np.ndarray:
    """Zero, in place, every score at most `frac` of the largest within `radius` pixels of it.

    Compression rings beside a strong edge by a fraction of the edge's own
    contrast; a pixel of the subject itself differs from the background
    about as much as the strongest pixel near it.

    Parameters
    ----------
    score : (H, W) ndarray of float32
        From :meth:`DifferenceBackground.score`.
    frac : float
        0 leaves `score` as it is.
    radius : int

    Returns
    -------
    (H, W) ndarray of float32
        `score` itself.

    Examples
    --------
    >>> s = np.zeros((1, 9), np.float32); s[0, 4] = 100; s[0, 2] = 8; s[0, 7] = 30
    >>> ringing_gate(s, 0.1, 3).tolist()
    [[0.0, 0.0, 0.0, 0.0, 100.0, 0.0, 0.0, 30.0, 0.0]]
    """
    if frac <= 0 or radius <= 0 or score.size == 0:
        return score
    near = cv2.dilate(score, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * radius + 1, 2 * radius + 1)))
    np.putmask(score, score <= np.float32(frac) * near, np.float32(0.0))
    return score


def _inv_noise(background: np.ndarray, sigma: np.ndarray, align_px: float) -> np.ndarray:
    """``(H, W, 3)`` float32: 1 / the noise at each pixel (see :class:`DifferenceBackground`)."""
    if align_px <= 0:
        return np.broadcast_to((1.0 / sigma).astype(np.float32), background.shape).copy()
    f = background.astype(np.float32)
    # Sobel's 3x3 kernels sum to 8x the slope in grey levels a pixel
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3, scale=1.0 / 8.0)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3, scale=1.0 / 8.0)
    var = (gx * gx + gy * gy) * np.float32(align_px * align_px) + (sigma * sigma).reshape(1, 1, 3)
    return (1.0 / np.sqrt(var)).astype(np.float32)


class DifferenceBackground:
    """A background image with its noise level, ready to score frames.

    Parameters
    ----------
    background : (H, W, 3) ndarray of uint8
        At the working resolution.
    sigma : (3,) array_like of float
        Noise per channel (see :func:`noise_sigma`).
    shadow_floor : float
        Darkest brightness ratio a shadow reaches.
    align_px : float
        How far (px) a frame may still be off the background after its shift
        is corrected (0: a steady camera). The noise at a pixel is then
        ``sqrt(sigma^2 + (align_px * |grad B|)^2)``: an edge of the
        background moved by a fraction of a pixel differs by about its
        gradient times that, which would otherwise light up every edge of a
        sharp background as subject.
    """

    def __init__(
        self,
        background: np.ndarray,
        sigma,
        *,
        shadow_floor: float,
        align_px: float = 0.0,
        _inv_sigma_img=None,
    ) -> None:
        self.image = background
        self.sigma = np.asarray(sigma, dtype=np.float32).reshape(3)
        self.shadow_floor = float(shadow_floor)
        self.align_px = float(align_px)
        self._inv_sigma = (1.0 / self.sigma).astype(np.float32)
        if _inv_sigma_img is None:  # (a moved copy of this background shares it: read only)
            _inv_sigma_img = _inv_noise(background, self.sigma, self.align_px)
        self._inv_sigma_img = _inv_sigma_img
        self._bw = cv2.multiply(_prepare(background), self._inv_sigma_img)  # whitened background
        self._bb = cv2.transform(cv2.multiply(self._bw, self._bw), _SUM) + np.float32(1e-6)
        self._bnorm = np.sqrt(self._bb)

    @property
    def shape(self) -> tuple[int, int]:
        return self.image.shape[:2]

    def shifted(self, dx: float, dy: float) -> DifferenceBackground:
        """The same background moved by ``(dx, dy)`` pixels (edges replicated)."""
        m = np.float32([[1, 0, dx], [0, 1, dy]])
        h, w = self.shape
        image = cv2.warpAffine(self.image, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        inv = self._inv_sigma_img
        if self.align_px > 0:  # the edges' allowance moves with them
            inv = cv2.warpAffine(inv, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return DifferenceBackground(
            image, self.sigma, shadow_floor=self.shadow_floor, align_px=self.align_px, _inv_sigma_img=inv
        )

    def score(self, frame: np.ndarray, *, window: tuple[slice, slice] | None = None, gain=None) -> np.ndarray:
        """Difference of a frame from the background, shadows discounted.

        Parameters
        ----------
        frame : (H, W, 3) ndarray of uint8
            Same size as the background, or as `window` of it.
        window : (slice, slice), keyword-only, optional
            Rows and columns of the background that `frame` covers.
        gain : (3,) array_like of float, keyword-only, optional
            The frame's exposure gain against the background (it is divided
            out first).

        Returns
        -------
        (H, W) ndarray of float32
            In noise units: 0 where the frame is the background or a shadow
            on it.
        """
        win = (slice(None), slice(None)) if window is None else window
        bw, bb = self._bw[win], self._bb[win]
        inv = self._inv_sigma_img[win]
        if gain is not None:
            inv = inv / np.asarray(gain, np.float32).reshape(1, 1, 3)
        iw = cv2.multiply(_prepare(frame), inv)
        ib = cv2.transform(cv2.multiply(iw, bw), _SUM)
        ii = cv2.transform(cv2.multiply(iw, iw), _SUM)
        beta = ib / bb
        # in place, the same float32 operations as
        # sqrt(max(ii - beta ib, 0) + (bnorm (max(floor - beta, 0) + max(beta - 1, 0)))^2)
        chroma2 = np.subtract(ii, np.multiply(beta, ib, out=ib), out=ii)
        np.maximum(chroma2, 0.0, out=chroma2)
        out_of_range = np.subtract(np.float32(self.shadow_floor), beta)
        np.maximum(out_of_range, 0.0, out=out_of_range)
        above = np.subtract(beta, 1.0, out=beta)
        out_of_range += np.maximum(above, 0.0, out=above)
        bright = np.multiply(self._bnorm[win], out_of_range, out=out_of_range)
        chroma2 += np.multiply(bright, bright, out=bright)
        return np.sqrt(chroma2, out=chroma2)
