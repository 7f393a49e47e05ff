"""Procedural walk modifications of Lehtonen & Takala: posture, motion paths, timing.

Each modification takes a :class:`~videoloop.mocap.Motion` and returns a new
one; none needs a styled reference take.

- :mod:`.paths`: longer or shorter motion paths by multiresolution filtering
  of bone-direction vectors (:func:`modify_paths`);
- :mod:`.feet`: foot-slide repair after a path change (:func:`repair_feet`);
- :mod:`.timing`: constant speed or added acceleration per limb, duration
  kept (:func:`retime`);
- :mod:`.posture`: posture differences between still poses, presets of the
  paper's set on the body's own proportions, with fade-out
  (:func:`apply_posture`);
- :mod:`.recipes`: the paper's intended styles as named recipes, and
  :func:`modify`, which applies a whole :class:`ModifyConfig` in the paper's
  order (paths, feet, timing, posture); :func:`precompute_variants` and
  :func:`blend_variants`, the paper's off-line versions and their run-time
  interpolation.

Example::

    from videoloop.mocap import read_bvh, write_bvh
    from videoloop.style.modify import modify, recipe_config
    sad = modify(read_bvh("walk.bvh"), config=recipe_config("sad"))
    write_bvh(sad, "sad_walk.bvh")
"""

from .feet import FeetConfig, FootSlide, foot_slide, repair_feet, support_runs
from .paths import BandSplit, PathConfig, band_edges, band_gains, band_split, filter_signal, modify_paths
from .posture import (
    POSTURE_PRESETS,
    FadeConfig,
    PostureChange,
    apply_posture,
    fade_weights,
    mean_key_pose,
    pose_at,
    posture_difference,
    posture_preset,
    preset_pose,
)
from .recipes import (
    MODIFICATIONS,
    PATH_GAINS,
    RECIPES,
    TIMING_AMOUNTS,
    ModifyConfig,
    Recipe,
    Variants,
    blend_variants,
    interpolate,
    modify,
    posture_last,
    precompute_variants,
    recipe_config,
)
from .timing import (
    TIMING_MODES,
    TimingConfig,
    frame_durations,
    limb_groups,
    limb_warps,
    retime,
    warp_positions,
)

__all__ = [
    "PathConfig",
    "BandSplit",
    "band_edges",
    "band_split",
    "band_gains",
    "filter_signal",
    "modify_paths",
    "FeetConfig",
    "FootSlide",
    "repair_feet",
    "foot_slide",
    "support_runs",
    "TIMING_MODES",
    "TimingConfig",
    "frame_durations",
    "warp_positions",
    "limb_groups",
    "limb_warps",
    "retime",
    "POSTURE_PRESETS",
    "PostureChange",
    "FadeConfig",
    "pose_at",
    "mean_key_pose",
    "posture_difference",
    "preset_pose",
    "posture_preset",
    "fade_weights",
    "apply_posture",
    "PATH_GAINS",
    "TIMING_AMOUNTS",
    "MODIFICATIONS",
    "Recipe",
    "RECIPES",
    "ModifyConfig",
    "recipe_config",
    "modify",
    "interpolate",
    "Variants",
    "precompute_variants",
    "blend_variants",
    "posture_last",
]
