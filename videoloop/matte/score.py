"""How plausible a matte's silhouettes are, for ``--matte auto`` to choose among candidates.

A matte that found the subject gives, in each pilot frame, one dominant
compact piece whose area hardly changes and whose box does not span the
frame, with a shape that stays alike from frame to frame. A matte built from
compression noise, exposure drift or camera shake gives specks all over the
frame, or boxes the size of the frame. :func:`score_alphas` turns that into
one number in [0, 1] with its parts.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

__all__ = ["MatteScore", "score_alphas", "MIN_PLAUSIBLE"]

#: A candidate scoring below this is not a plausible matte.
MIN_PLAUSIBLE = 0.08
#: A subject smaller than this fraction of the frame is missing in that frame (the track's
#: "small" floor, ``TrackConfig.min_area_frac``: a 25-px walker in a 320x240 frame covers about
#: 0.0025). It was 0.002, which made a walker a tenth of the frame's height "missing" in every
#: pilot: its best candidate scored 0.0 (``python -m evaluation.tuned_constants``).
_MIN_AREA_FRAC = 0.0005
#: A box covering more than this fraction of the frame spans it.
_SPAN_AREA_FRAC = 0.7
_SHAPE_SIDE = 24


@dataclasses.dataclass(frozen=True)
class MatteScore:
    """A candidate matte's plausibility on the pilot frames.

    Attributes
    ----------
    score : float
        Product of the parts, in [0, 1] (`present` counts only below 0.3,
        `consistent` is scaled by 0.6, a walker's usual value, and capped).
    present : float
        Fraction of pilots with a subject.
    dominant : float
        Mean share of the subject's pixels in its largest piece.
    stable : float
        ``1 - coefficient of variation`` of the subject's area (>= 0).
    inside : float
        Fraction of pilots whose box covers less than ``_SPAN_AREA_FRAC`` of the frame.
    consistent : float
        Mean overlap (IoU) of each pilot's silhouette, scaled to its box,
        with the median silhouette.
    """

    score: float
    present: float
    dominant: float
    stable: float
    inside: float
    consistent: float

    def as_dict(self) -> dict:
        return {k: round(float(v), 3) for k, v in dataclasses.asdict(self).items()}


def score_alphas(alphas: np.ndarray) -> MatteScore:
    """Score a candidate matte from its alphas of the pilot frames.

    Parameters
    ----------
    alphas : (K, H, W) ndarray of float32

    Returns
    -------
    MatteScore

    Examples
    --------
    >>> a = np.zeros((6, 60, 80), np.float32)
    >>> for k in range(6):
    ...     a[k, 10:50, 10 + 8 * k: 22 + 8 * k] = 1
    >>> score_alphas(a).score
    1.0
    >>> score_alphas(np.ones((6, 60, 80), np.float32)).score
    0.0
    """
    k, h, w = alphas.shape
    areas, dominant, inside, shapes = [], [], [], []
    for a in alphas:
        mask = (a > 0.5).astype(np.uint8)
        total = int(mask.sum())
        if total < _MIN_AREA_FRAC * h * w:
            continue
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        big = int(np.argmax(stats[1:, cv2.CC_STAT_AREA])) + 1
        dominant.append(stats[big, cv2.CC_STAT_AREA] / total)
        areas.append(total)
        rows = np.flatnonzero(mask.any(axis=1))
        cols = np.flatnonzero(mask.any(axis=0))
        bh, bw = rows[-1] + 1 - rows[0], cols[-1] + 1 - cols[0]
        inside.append(bh * bw < _SPAN_AREA_FRAC * h * w)
        crop = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1].astype(np.float32)
        shapes.append(cv2.resize(crop, (_SHAPE_SIDE, _SHAPE_SIDE), interpolation=cv2.INTER_AREA) > 0.5)
    present = len(areas) / max(k, 1)
    if not areas:
        return MatteScore(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    areas = np.asarray(areas, np.float64)
    stable = max(0.0, 1.0 - float(areas.std() / areas.mean()))
    median_shape = np.median(np.stack(shapes).astype(np.float32), axis=0) > 0.5
    ious = []
    for s in shapes:
        union = np.count_nonzero(s | median_shape)
        ious.append(np.count_nonzero(s & median_shape) / union if union else 0.0)
    consistent = float(np.mean(ious))
    dom = float(np.mean(dominant))
    ins = float(np.mean(inside))
    # consistency of a walker's poses is ~0.6: scale so that counts as good
    # a walker crossing the frame is absent from many pilots: only a subject
    # seen in few of them counts against the matte
    score = min(1.0, present / 0.3) * dom * stable * ins * min(1.0, consistent / 0.6)
    return MatteScore(round(score, 4), present, dom, stable, ins, consistent)
