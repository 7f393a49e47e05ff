"""Blending several emotions with weights ("a little bit sad", sad=0.3 and proud=0.5).

Offsets blend linearly at the key poses: the position offsets (proportions)
and the rotation offsets (rotation vectors) are weighted sums; the timing
factors blend geometrically (``ratio = prod(ratio_i ** w_i)``), so weight 0
is no change and weights add like exponents. ``strength`` multiplies every
weight (the blend factor of ``style embed``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .learn import ProportionalPreset
from .measure import FEET

__all__ = ["Blend", "blend_presets"]


@dataclass(frozen=True, eq=False)
class Blend:
    """The weighted offsets of one or more emotions.

    Parameters
    ----------
    positions : dict of {'left', 'right'} to (5, 15) ndarray
        Weighted position offsets at the key poses.
    rotations : dict of {'left', 'right'} to (5, 5, 3) ndarray
        Weighted rotation offsets, rotation vectors in degrees.
    styled : dict of {'left', 'right'} to (5, 15) ndarray
        Weighted sum of the emotions' own values (for ``values='emotion'``).
    weight : float
        Sum of the weights.
    ratio : float
        Step-duration factor.
    stride_scale : float
        Step-length factor.
    names : tuple of (str, float)
        The emotions and their effective weights.
    """

    positions: dict
    rotations: dict
    styled: dict
    weight: float
    ratio: float
    stride_scale: float
    names: tuple


def blend_presets(styles, *, strength: float = 1.0) -> Blend:
    """Blend presets with weights.

    Parameters
    ----------
    styles : ProportionalPreset or sequence of (ProportionalPreset, float)
    strength : float
        Multiplies every weight (>= 0).

    Raises
    ------
    ValueError
        No preset, a preset of another method, a negative strength or a non-finite weight.
    """
    if isinstance(styles, ProportionalPreset):
        styles = [(styles, 1.0)]
    styles = list(styles)
    if not styles:
        raise ValueError("give at least one style preset")
    if not (np.isfinite(strength) and strength >= 0):
        raise ValueError(f"strength must be finite and >= 0, got {strength!r}")
    pos = {f: np.zeros((5, 15)) for f in FEET}
    rot = {f: np.zeros((5, 5, 3)) for f in FEET}
    sty = {f: np.zeros((5, 15)) for f in FEET}
    log_ratio = log_stride = total = 0.0
    names = []
    for preset, w in styles:
        if not isinstance(preset, ProportionalPreset):
            raise ValueError(f"{getattr(preset, 'name', preset)!r} is not a proportional preset")
        if not np.isfinite(w):
            raise ValueError(f"the weight of {preset.name!r} must be finite, got {w!r}")
        w = float(w) * strength
        for f in FEET:
            pos[f] += w * preset.offsets(f)
            rot[f] += w * preset.rotations[f]
            sty[f] += w * preset.styled[f]
        log_ratio += w * np.log(preset.timing.ratio)
        log_stride += w * np.log(preset.timing.stride_scale)
        total += w
        names.append((preset.name, w))
    ratio = float(np.exp(log_ratio))
    return Blend(
        positions=pos,
        rotations=rot,
        styled=sty,
        weight=total,
        ratio=ratio,
        stride_scale=float(np.exp(log_stride)),
        names=tuple(names),
    )
