"""Proportional presets as JSON, beside the keyframe presets in ``<library>/styles/``.

A file holds::

    {"format": "videoloop-proportional-style", "version": 1, "name": "sad",
     "method": "proportional", "key_poses": ["contact", ...],
     "position_variables": ["hip.x", ...], "rotation_variables": ["pelvis", ...],
     "neutral": {"left": [[15 values] x 5 key poses], "right": ...},
     "styled": {...}, "rotations": {"left": [[[x, y, z] x 5 variables] x 5 key poses], ...},
     "phases": {...}, "timing": {"neutral_step_s": ..., "styled_step_s": ...,
     "neutral_step_length": ..., "styled_step_length": ..., "ratio": ..., "stride_scale": ...},
     "source": {"neutral": {"name", "path", "frames", "fps", "steps", "measures": {...}}, ...},
     "conceptual": {"neutral": {"pose": "C", ...}, "styled": {"pose": "A", ...}}}

Position values are proportions of the source body's measures; rotations
are walk-frame rotation vectors in degrees; step lengths are in leg lengths.
:func:`videoloop.style.preset.load_preset` reads these files too (it hands
them to :func:`proportional_from_dict`), so ``style list`` and ``--style
NAME`` treat both methods alike.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ...fsutil import atomic_file
from .learn import METHOD, ProportionalPreset, Timing
from .measure import FEET
from .variables import KEY_POSES, POSITION_VARIABLES, ROTATION_VARIABLES

__all__ = ["FORMAT", "VERSION", "proportional_to_dict", "proportional_from_dict", "save_proportional"]

FORMAT = "videoloop-proportional-style"
VERSION = 1


def _r(a, digits):
    return np.round(np.asarray(a, dtype=np.float64), digits).tolist()


def proportional_to_dict(preset: ProportionalPreset, *, digits: int = 5) -> dict:
    """The JSON-ready dict of a proportional preset."""
    t = preset.timing
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": preset.name,
        "method": METHOD,
        "key_poses": list(KEY_POSES),
        "position_variables": list(POSITION_VARIABLES),
        "rotation_variables": list(ROTATION_VARIABLES),
        "neutral": {f: _r(preset.neutral[f], digits) for f in FEET},
        "styled": {f: _r(preset.styled[f], digits) for f in FEET},
        "rotations": {f: _r(preset.rotations[f], 3) for f in FEET},
        "phases": {f: _r(preset.phases[f], 4) for f in FEET},
        "timing": {
            "neutral_step_s": round(t.neutral_step_s, 5),
            "styled_step_s": round(t.styled_step_s, 5),
            "neutral_step_length": round(t.neutral_step_length, 5),
            "styled_step_length": round(t.styled_step_length, 5),
            "ratio": round(t.ratio, 5),
            "stride_scale": round(t.stride_scale, 5),
            "speed_ratio": round(t.speed_ratio, 5),
        },
        "source": preset.source,
        "conceptual": preset.conceptual,
    }


def _array(d: dict, key: str, shape: tuple) -> dict:
    v = d.get(key)
    if not isinstance(v, dict):
        raise ValueError(f"{key!r} must be an object with 'left' and 'right'")
    out = {}
    for f in FEET:
        try:
            a = np.array(v[f], dtype=np.float64)
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"{key}.{f} is missing or not numbers") from None
        if a.shape != shape or not np.isfinite(a).all():
            raise ValueError(f"{key}.{f} must be finite numbers of shape {shape}, got {a.shape}")
        out[f] = a
    return out


def _positive(d: dict, key: str) -> float:
    v = d.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"timing.{key} must be a positive number, got {v!r}")
    return float(v)


def proportional_from_dict(d: dict) -> ProportionalPreset:
    """Rebuild a preset from :func:`proportional_to_dict`'s dict.

    Raises
    ------
    ValueError
        Not a valid proportional preset (the message says what is wrong).
    """
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ValueError(f'not a proportional style preset ("format" is not {FORMAT!r})')
    if d.get("version") != VERSION:
        raise ValueError(
            f"proportional preset version {d.get('version')!r} is not supported (reads {VERSION})"
        )
    name = d.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError("'name' must be a non-empty string")
    if d.get("position_variables", list(POSITION_VARIABLES)) != list(POSITION_VARIABLES):
        raise ValueError("the preset's position variables are not those this videoloop uses")
    n, p = len(KEY_POSES), len(POSITION_VARIABLES)
    timing = d.get("timing")
    if not isinstance(timing, dict):
        raise ValueError("'timing' must be an object")
    t = Timing(
        *(_positive(timing, k) for k in ("neutral_step_s", "styled_step_s")),
        *(_positive(timing, k) for k in ("neutral_step_length", "styled_step_length")),
    )
    src = d.get("source", {})
    concept = d.get("conceptual", {})
    return ProportionalPreset(
        name=name,
        neutral=_array(d, "neutral", (n, p)),
        styled=_array(d, "styled", (n, p)),
        rotations=_array(d, "rotations", (n, len(ROTATION_VARIABLES), 3)),
        phases=_array(d, "phases", (n,)),
        timing=t,
        source=src if isinstance(src, dict) else {},
        conceptual=concept if isinstance(concept, dict) else {},
    )


def save_proportional(preset: ProportionalPreset, path, *, force: bool = False) -> Path:
    """Write a proportional preset as JSON, atomically.

    Raises
    ------
    OutputRefused
        The file exists without ``force``, or cannot be written.
    """
    text = json.dumps(proportional_to_dict(preset), indent=1, separators=(",", ": "))
    with atomic_file(path, force=force) as tmp:
        Path(tmp).write_text(text + "\n", encoding="utf-8")
    return Path(path)
