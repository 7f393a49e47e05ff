"""The proportional walk model of Romeo et al. ("A Reusable Model for Emotional Biped
Walk-Cycle Animation with Implicit Retargeting").

An emotion is a matrix of proportional values (positions relative to the
hips divided by the body's own shoulder width, hip width, leg length and arm
length; pelvis, spine, neck and wrist rotations) at the five key poses of a
step, learned from a neutral and an emotional walk (:func:`learn_proportional`)
and saved as a JSON preset in the library. :func:`embed_proportional`
inverts the equations on any biped target, interpolates the offsets over
its cycle, adds them to the target's own animation and solves the legs and
arms by two-bone IK (bone lengths unchanged, planted feet kept), blending
several emotions with weights and stretching time to the emotions' speed and
cadence. :func:`classify_walk` places a walk in the paper's four poses A-D.
"""

from .apply import EmbedConfig, EmbeddedWalk, embed_proportional, embed_with_facts
from .blend import Blend, blend_presets
from .conceptual import POSES, ConceptualPose, classify_walk
from .learn import METHOD, ProportionalPreset, Timing, learn_proportional
from .measure import WalkMeasurement, measure_walk
from .preset import FORMAT, VERSION, proportional_from_dict, proportional_to_dict, save_proportional
from .variables import KEY_POSES, POSITION_VARIABLES, ROTATION_VARIABLES

__all__ = [
    "ProportionalPreset",
    "Timing",
    "learn_proportional",
    "embed_proportional",
    "embed_with_facts",
    "EmbeddedWalk",
    "EmbedConfig",
    "Blend",
    "blend_presets",
    "measure_walk",
    "WalkMeasurement",
    "classify_walk",
    "ConceptualPose",
    "POSES",
    "proportional_to_dict",
    "proportional_from_dict",
    "save_proportional",
    "FORMAT",
    "VERSION",
    "METHOD",
    "KEY_POSES",
    "POSITION_VARIABLES",
    "ROTATION_VARIABLES",
]
