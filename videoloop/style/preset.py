"""Style presets as JSON files, and the library folder that holds them.

A preset file (``<library>/styles/<name>.json``) holds::

    {"format": "videoloop-style-preset", "version": 2, "name": "elderly",
     "method": "...", "timing": {"ratio": 1.07, ...}, "strength": 0.3,
     "source": {"neutral": {...}, "styled": {...}, "licence": "...", ...},
     "reference": {"Hips": [x, y, z, w], ...},
     "roles": {"Hips": "hips", "Spine": "spine.0", "UpperLeg_L": "left_upper_leg", ...},
     "frames": {"Hips": [x, y, z, w], ...},
     "measures": {"leg_length": 80.07, "frame_time_s": 0.0333333},
     "channels": [{"joint": "Spine", "kind": "rotation", "axis": "x",
                   "x": [...], "y": [...]}, ...]}

Rotation maps are in degrees relative to the reference rotation, translation
maps in file units per neutral frame. ``roles`` and ``frames`` (version 2)
let the preset apply to a skeleton of another family
(:func:`~videoloop.style.characteristics.embed`); version 1 presets, without
them, are still read and apply to their own skeleton. A damaged file raises
:class:`~videoloop.errors.InputUnreadable` naming what is wrong.
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputUnreadable
from ..fsutil import atomic_file
from ..locations import resolve_library
from .characteristics import FORMAT, READABLE_VERSIONS, VERSION, ChannelMap, StylePreset
from .proportional.learn import Timing
from .proportional.preset import proportional_from_dict
from .proportional.variables import KEY_POSES, POSITION_VARIABLES, ROTATION_VARIABLES
from .transfer import TransferFunction

#: Accepted ``timing.ratio`` (styled / neutral step time) of a preset of either method: stated
#: once, in :attr:`videoloop.style.proportional.learn.Timing.RATIO_RANGE`.
TIMING_RATIO_RANGE = Timing.RATIO_RANGE
#: Largest preset file read (bytes).
MAX_PRESET_BYTES = 64 << 20

__all__ = [
    "save_preset",
    "load_preset",
    "preset_to_dict",
    "preset_from_dict",
    "styles_dir",
    "PresetInfo",
    "preset_holds",
    "list_presets",
    "resolve_style",
    "parse_style_spec",
]

METHOD = "characteristic mapping of key-pose pairs (Angare & De Martino), relative rotation vectors"


def _num(v: float, digits: int) -> float:
    return float(round(float(v), digits))


def preset_to_dict(preset: StylePreset, *, digits: int = 4) -> dict:
    """The JSON-ready dict of a preset, numbers rounded to ``digits`` decimals."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": preset.name,
        "method": METHOD,
        "timing": {
            "ratio": _num(preset.timing_ratio, 6),
            "neutral_step_frames": preset.source.get("neutral_step_frames"),
            "styled_step_frames": preset.source.get("styled_step_frames"),
        },
        "smoothing": preset.smoothing,
        "source": preset.source,
        "reference": {k: [_num(v, 8) for v in q] for k, q in preset.reference.items()},
        "roles": dict(preset.roles),
        "frames": {k: [_num(v, 8) for v in q] for k, q in preset.frames.items()},
        "measures": {k: _num(v, 8) for k, v in preset.measures.items()},
        "channels": [
            {"joint": c.joint, "kind": c.kind, "axis": c.axis, **_rounded_knots(c.function, digits)}
            for c in preset.channels
        ],
    }


def _rounded_knots(f: TransferFunction, digits: int) -> dict:
    """Knots rounded to ``digits`` decimals; knots whose x round alike are merged (y averaged)."""
    x = np.round(f.x, digits)
    ux, inv = np.unique(x, return_inverse=True)
    y = np.bincount(inv, weights=f.y) / np.bincount(inv)
    return {"x": [_num(v, digits) for v in ux], "y": [_num(v, digits) for v in y]}


class _Damaged(Exception):
    pass


def _need(d, key, kind, where):
    if not isinstance(d, dict) or key not in d:
        raise _Damaged(f"{where} has no {key!r}")
    v = d[key]
    if kind is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _Damaged(f"{where}.{key} must be a finite number, got {v!r}")
        return float(v)
    if not isinstance(v, kind):
        raise _Damaged(f"{where}.{key} must be a {kind.__name__}, got {type(v).__name__}")
    return v


def _knots(ch, key, where):
    v = _need(ch, key, list, where)
    if not v or not all(
        isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v
    ):
        raise _Damaged(f"{where}.{key} must be a non-empty list of finite numbers")
    return np.array(v, dtype=np.float64)


def _quats(d: dict, where: str) -> dict:
    out = {}
    for joint, q in d.items():
        arr = np.array(q, dtype=np.float64) if isinstance(q, list) and len(q) == 4 else None
        if arr is None or not np.isfinite(arr).all() or not 0.5 < np.linalg.norm(arr) < 1.5:
            raise _Damaged(f"{where}[{joint!r}] must be a unit quaternion [x, y, z, w]")
        out[joint] = arr / np.linalg.norm(arr)
    return out


def preset_from_dict(d: dict) -> StylePreset:
    """Rebuild a preset from :func:`preset_to_dict`'s dict.

    Raises
    ------
    ValueError
        The dict is not a valid preset (message says what is wrong).
    """
    try:
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise _Damaged(f'not a style preset ("format" is not {FORMAT!r})')
        if d.get("version") not in READABLE_VERSIONS:
            raise _Damaged(
                f"preset version {d.get('version')!r} is not supported (this videoloop reads "
                f"{', '.join(map(str, READABLE_VERSIONS))})"
            )
        name = _need(d, "name", str, "preset")
        timing = _need(d, "timing", dict, "preset")
        ratio = _need(timing, "ratio", float, "timing")
        lo, hi = TIMING_RATIO_RANGE
        if not lo <= ratio <= hi:
            raise _Damaged(f"timing.ratio must be in {lo:g}..{hi:g}, got {ratio!r}")
        # "strength" in presets written before the learn option was renamed --smoothing
        smoothing = _need(d, "smoothing" if "smoothing" in d else "strength", float, "preset")
        source = _need(d, "source", dict, "preset")
        bones = source.get("bones", {})
        if not isinstance(bones, dict) or not all(
            isinstance(v, list)
            and len(v) == 3
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
            for v in bones.values()
        ):
            raise _Damaged("source.bones must map joint names to [x, y, z] directions")
        reference = _quats(_need(d, "reference", dict, "preset"), "reference")
        roles, frames, measures = {}, {}, {}
        if d["version"] >= 2:
            roles = _need(d, "roles", dict, "preset")
            if not all(isinstance(v, str) for v in roles.values()):
                raise _Damaged("roles must map joint names to role names")
            frames = _quats(_need(d, "frames", dict, "preset"), "frames")
            measures = {
                k: _need(_need(d, "measures", dict, "preset"), k, float, "measures")
                for k in ("leg_length", "frame_time_s")
            }
        channels = []
        for i, ch in enumerate(_need(d, "channels", list, "preset")):
            where = f"channels[{i}]"
            joint = _need(ch, "joint", str, where)
            kind = _need(ch, "kind", str, where)
            axis = _need(ch, "axis", str, where)
            x, y = _knots(ch, "x", where), _knots(ch, "y", where)
            if kind == "rotation" and joint not in reference:
                raise _Damaged(f"{where}: joint {joint!r} has no reference rotation")
            try:
                channels.append(ChannelMap(joint, kind, axis, TransferFunction(x, y)))
            except ValueError as err:
                raise _Damaged(f"{where} ({joint}.{axis}): {err}") from None
        if not channels:
            raise _Damaged('the preset holds no channel maps ("channels" is empty)')
        return StylePreset(
            name=name,
            channels=tuple(channels),
            reference=reference,
            timing_ratio=ratio,
            smoothing=smoothing,
            source=source,
            roles=roles,
            frames=frames,
            measures=measures,
        )
    except _Damaged as err:
        raise ValueError(str(err)) from None


def save_preset(preset: StylePreset, path, *, force: bool = False, digits: int = 4) -> Path:
    """Write a preset as JSON, atomically.

    Raises
    ------
    OutputRefused
        The file exists without ``force``, or cannot be written.
    """
    text = json.dumps(preset_to_dict(preset, digits=digits), indent=1, separators=(",", ": "))
    with atomic_file(path, force=force) as tmp:
        Path(tmp).write_text(text + "\n", encoding="utf-8")
    return Path(path)


def load_preset(path) -> StylePreset:
    """Read a JSON preset.

    Raises
    ------
    InputUnreadable
        Missing, not JSON, or not a valid preset (with what is wrong).
    """
    p = Path(path)
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):  # a FIFO would block the read for ever
            raise InputUnreadable(p, "is not a regular file; a preset is a .json file")
        if st.st_size > MAX_PRESET_BYTES:
            raise InputUnreadable(p, f"{st.st_size} bytes is too large for a style preset")
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputUnreadable(p, "no such preset file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputUnreadable(p, f"cannot read the preset ({err})") from None
    try:
        d = json.loads(text)
    except RecursionError:
        raise InputUnreadable(p, "nested too deeply; not a style preset") from None
    except json.JSONDecodeError as err:
        raise InputUnreadable(
            p, f"line {err.lineno}: not valid JSON ({err.msg}); the preset is damaged"
        ) from None
    try:
        if isinstance(d, dict) and d.get("method") == "proportional":  # the proportional walk model's presets
            return proportional_from_dict(d)
        return preset_from_dict(d)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError) as err:
        # a field of the wrong shape (a dict where numbers are expected, ...) is damage too
        detail = str(err).splitlines()[0][:200] if str(err).strip() else type(err).__name__
        raise InputUnreadable(p, f"damaged style preset: {detail}") from None


def styles_dir(library=None) -> Path:
    """``<library>/styles`` (the library found as :func:`videoloop.locations.resolve_library` says)."""
    return resolve_library(library) / "styles"


@dataclass(frozen=True)
class PresetInfo:
    """One preset in the library, as :func:`list_presets` reports it (``error`` set when damaged)."""

    name: str
    path: Path
    timing_ratio: float | None
    channels: int
    learned_from: str
    licence: str | None
    error: str | None = None
    method: str | None = None
    holds: str = ""

    def describe(self) -> str:
        """What the preset holds, by method: ``"keyframe, 27 channel maps"``, ``"proportional, 5 key poses, ..."``."""
        return f"{self.method}, {self.holds}" if self.method else "damaged"


def preset_holds(preset) -> tuple[str, str]:
    """``(method, what it holds)`` of a loaded preset: ``("keyframe", "66 channel maps")``,
    ``("proportional", "5 key poses, 20 variables (15 positions, 5 rotations)")``."""
    if getattr(preset, "method", None) == "proportional":
        n_pos, n_rot = len(POSITION_VARIABLES), len(ROTATION_VARIABLES)
        return "proportional", (
            f"{len(KEY_POSES)} key poses, {n_pos + n_rot} variables ({n_pos} positions, {n_rot} rotations)"
        )
    return "keyframe", f"{len(preset.channels)} channel maps"


def list_presets(library=None) -> list[PresetInfo]:
    """The presets under ``<library>/styles/``, sorted by name; damaged ones carry ``error``."""
    folder = styles_dir(library)
    out = []
    for p in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        try:
            pr = load_preset(p)
        except InputUnreadable as err:
            out.append(PresetInfo(p.stem, p, None, 0, "", None, error=err.reason))
            continue
        src = pr.source
        frm = " -> ".join(str((src.get(k) or {}).get("name") or "?") for k in ("neutral", "styled"))
        method, holds = preset_holds(pr)
        out.append(
            PresetInfo(
                pr.name, p, pr.timing_ratio, len(pr.channels), frm, src.get("licence"), None, method, holds
            )
        )
    return out


def resolve_style(spec: str, library=None) -> StylePreset:
    """A preset from a name in the library or a path to a JSON file.

    Raises
    ------
    InputUnreadable
        Neither a preset file nor a preset name in the library.
    """
    p = Path(spec)
    if p.suffix.lower() == ".json" or p.exists() or os.sep in spec:
        return load_preset(p)
    candidate = styles_dir(library) / f"{spec}.json"
    if candidate.exists():
        return load_preset(candidate)
    have = ", ".join(i.name for i in list_presets(library)) or "none"
    raise InputUnreadable(
        candidate,
        f"no style preset named {spec!r} in {styles_dir(library)} (have: {have}); "
        "give a name from `videoloop style list` or a path to a .json preset",
    )


def parse_style_spec(spec: str) -> tuple[str, float]:
    """Split ``"sad=0.4"`` into ``("sad", 0.4)``; a bare name has weight 1.

    Examples
    --------
    >>> parse_style_spec("sad=0.4"), parse_style_spec("old")
    (('sad', 0.4), ('old', 1.0))
    """
    name, sep, weight = spec.rpartition("=")
    if not sep:
        return spec, 1.0
    try:
        w = float(weight)
    except ValueError:
        raise ValueError(f"style weight in {spec!r} is not a number") from None
    if not math.isfinite(w):
        raise ValueError(f"style weight in {spec!r} must be finite")
    if not name:
        raise ValueError(f"style {spec!r} has a weight but no name")
    return name, w
