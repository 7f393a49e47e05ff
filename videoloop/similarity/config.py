"""The similarity stage's settings: features, the diagonal filter, sigma, dense or banded."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from .features import FeatureConfig

__all__ = ["SimilarityConfig"]


@dataclasses.dataclass(frozen=True)
class SimilarityConfig:
    """How frames become distances and transition probabilities.

    Attributes
    ----------
    features : FeatureConfig
    filter_m : int
        Diagonal filter half-width m (2m taps over neighbouring frames, which
        keeps the dynamics); 0 disables it.
    sigma : float, optional
        Transition-probability sigma; default a small multiple of the mean D'.
    dense_limit : int
        Clips with more usable frames than this use banded distances (only
        the lags a loop can have) instead of the dense matrix.
    """

    features: FeatureConfig = FeatureConfig()
    filter_m: int = 2
    sigma: float | None = None
    dense_limit: int = 1500

    #: Allowed ``filter_m``.
    FILTER_M_RANGE: ClassVar[tuple[int, int]] = (0, 8)

    def __post_init__(self):
        lo, hi = self.FILTER_M_RANGE
        if not lo <= self.filter_m <= hi:
            raise ValueError(f"filter_m must be in {lo}..{hi}, got {self.filter_m!r}")
        if self.sigma is not None and not self.sigma > 0:
            raise ValueError(f"sigma must be positive, got {self.sigma!r}")
        if self.dense_limit < 0:
            raise ValueError(f"dense_limit must be >= 0, got {self.dense_limit!r}")
