"""Style edits on mocap walks.

The first tool is the characteristic mapping of Angare & De Martino:
:func:`learn` a :class:`StylePreset` from a neutral and a styled walk, save
it as a JSON preset in the library, and :func:`embed` it (or a weighted mix
of several) into any walk on the same kind of skeleton.
"""

from .characteristics import ChannelMap, StylePreset, embed, learn, mix_ratio, pair_steps
from .preset import list_presets, load_preset, preset_to_dict, resolve_style, save_preset, styles_dir
from .transfer import TransferFunction

__all__ = [
    "StylePreset",
    "ChannelMap",
    "TransferFunction",
    "learn",
    "embed",
    "mix_ratio",
    "pair_steps",
    "save_preset",
    "load_preset",
    "preset_to_dict",
    "list_presets",
    "resolve_style",
    "styles_dir",
]
