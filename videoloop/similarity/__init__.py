"""Features, distances, filtered distances and transition probabilities."""

from .config import SimilarityConfig
from .distance import (
    banded_distances,
    binomial_weights,
    dense_to_lags,
    distance_matrix,
    filter_diagonals,
    filter_lags,
)
from .features import (
    NEUTRAL_GREY,
    FeatureConfig,
    assemble_features,
    feature_scale,
    features_from_thumbnails,
    thumbnail,
)
from .transitions import default_sigma, future_cost, prune_transitions, transition_probabilities

__all__ = [
    "SimilarityConfig",
    "FeatureConfig",
    "features_from_thumbnails",
    "NEUTRAL_GREY",
    "assemble_features",
    "banded_distances",
    "binomial_weights",
    "default_sigma",
    "dense_to_lags",
    "distance_matrix",
    "feature_scale",
    "filter_diagonals",
    "filter_lags",
    "future_cost",
    "prune_transitions",
    "thumbnail",
    "transition_probabilities",
]
