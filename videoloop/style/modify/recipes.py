"""Combining the modifications, and the paper's intended styles as named recipes (3.5, Fig. 7).

The order is the paper's: motion paths are changed, the sliding feet are
repaired, the timing is changed, and the posture is changed last (:func:`modify`).
One addition: when the posture moves the legs (feet close or apart, a pose),
the feet are repaired once more against the walk before the posture, or the
pelvis' turn within a step would carry planted feet along.
:func:`interpolate` blends two versions of a motion; :func:`precompute_variants`
and :func:`blend_variants` are the paper's interactive scheme (short- and
long-path versions and their timing variants made off-line, interpolated at
run time, the posture added last).

The recipes are the paper's Fig. 7, letter for letter; the paper gives no
magnitudes, so the gains of "very short", "short" and "long" motion paths
and the timing amounts are ours (:data:`PATH_GAINS`, :data:`TIMING_AMOUNTS`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...mocap.body import BodyMap, find_body
from ...mocap.motion import Motion, local_rotations, quat_slerp, with_local_rotations
from .feet import FeetConfig, repair_feet
from .paths import PathConfig, modify_paths
from .posture import POSTURE_PRESETS, FadeConfig, PostureChange, apply_posture, mean_key_pose, posture_preset
from .timing import TimingConfig, retime

__all__ = [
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

#: Band gains of the paper's path modifications A, B, C.
PATH_GAINS: dict[str, float] = {"very_short": 0.25, "short": 0.5, "long": 1.5}

#: Amounts of the timing modifications D (added acceleration) and E (constant speed).
TIMING_AMOUNTS: dict[str, float] = {"accel": 1.0, "constant": 1.0}

#: The paper's modifications by letter: (kind, setting).
MODIFICATIONS: dict[str, tuple[str, object]] = {
    "A": ("paths", "very_short"),
    "B": ("paths", "short"),
    "C": ("paths", "long"),
    "D": ("timing", "accel"),
    "E": ("timing", "constant"),
    "F": ("posture", "hands_close"),
    "G": ("posture", "feet_close"),
    "H": ("posture", "head_down"),
    "I": ("posture", "feet_apart"),
    "J": ("posture", "elbows_out"),
}


@dataclass(frozen=True)
class Recipe:
    """An intended style as a combination of the paper's modifications.

    Parameters
    ----------
    name : str
    letters : str
        The modifications of the paper's Fig. 7 (``"BFG"``: short paths,
        hands close to body, feet close together).
    """

    name: str
    letters: str

    def __post_init__(self):
        bad = [c for c in self.letters if c not in MODIFICATIONS]
        if bad:
            raise ValueError(f"letters must be among {''.join(MODIFICATIONS)}, got {self.letters!r}")

    @property
    def paths_gain(self) -> float:
        """The band gain (1 when the recipe leaves the paths alone)."""
        for c in self.letters:
            kind, what = MODIFICATIONS[c]
            if kind == "paths":
                return PATH_GAINS[what]
        return 1.0

    @property
    def timing(self) -> TimingConfig:
        """The timing change (mode 'none' when there is none)."""
        for c in self.letters:
            kind, what = MODIFICATIONS[c]
            if kind == "timing":
                return TimingConfig(mode=what, amount=TIMING_AMOUNTS[what])
        return TimingConfig()

    @property
    def postures(self) -> tuple:
        """``((preset name, scale), ...)``."""
        return tuple((MODIFICATIONS[c][1], 1.0) for c in self.letters if MODIFICATIONS[c][0] == "posture")

    def describe(self) -> str:
        """One line: the modifications in words."""
        parts = []
        for c in self.letters:
            kind, what = MODIFICATIONS[c]
            words = {"accel": "added acceleration", "constant": "constant speed"}.get(
                what, what.replace("_", " ")
            )
            parts.append(f"{words} paths" if kind == "paths" else words)
        return ", ".join(parts)


#: The paper's intended styles (Fig. 7).
RECIPES: dict[str, Recipe] = {
    r.name: r
    for r in (
        Recipe("afraid", "BFG"),
        Recipe("angry", "CD"),
        Recipe("energetic_sadness", "CH"),
        Recipe("excited", "CD"),
        Recipe("feminine", "FG"),
        Recipe("masculine", "IJ"),
        Recipe("relaxed", "E"),
        Recipe("sad", "BH"),
        Recipe("strong", "CJ"),
        Recipe("tired", "AH"),
        Recipe("weak", "AFG"),
    )
}


@dataclass(frozen=True)
class ModifyConfig:
    """All the modifications of one run, applied in the paper's order.

    Parameters
    ----------
    paths : PathConfig
        Gain 1: paths unchanged.
    feet : bool
        Repair the feet after a path change.
    feet_config : FeetConfig
    timing : TimingConfig
    postures : tuple of (str or PostureChange, float)
        Presets by name (built on the motion's mean key pose) or ready-made
        changes, each with its scale; applied last, in order.
    fade : FadeConfig or None
        Fade-out of the posture change on limbs far from the neutral pose.
    """

    paths: PathConfig = PathConfig()
    feet: bool = True
    feet_config: FeetConfig = FeetConfig()
    timing: TimingConfig = TimingConfig()
    postures: tuple = ()
    fade: FadeConfig | None = FadeConfig()

    def __post_init__(self):
        object.__setattr__(self, "postures", tuple((p, float(s)) for p, s in self.postures))
        for p, _ in self.postures:
            if isinstance(p, str) and p not in POSTURE_PRESETS:
                raise ValueError(f"unknown posture preset {p!r}; choose from {', '.join(POSTURE_PRESETS)}")
            if not isinstance(p, (str, PostureChange)):
                raise TypeError(f"postures must hold preset names or PostureChange objects, got {p!r}")


def recipe_config(name: str, *, base: ModifyConfig = ModifyConfig()) -> ModifyConfig:
    """The configuration of recipe ``name`` (``-`` or ``_`` in the name), on top of ``base``."""
    key = name.strip().lower().replace("-", "_")
    if key not in RECIPES:
        raise ValueError(f"unknown recipe {name!r}; choose from {', '.join(RECIPES)}")
    r = RECIPES[key]
    return dataclasses.replace(
        base,
        paths=dataclasses.replace(base.paths, gain=r.paths_gain),
        timing=r.timing,
        postures=base.postures + r.postures,
    )


def modify(
    motion: Motion,
    *,
    config: ModifyConfig = ModifyConfig(),
    neutral: Motion | None = None,
    body: BodyMap | None = None,
) -> Motion:
    """A new motion with the configured modifications: paths, feet, timing, then posture.

    Parameters
    ----------
    motion : Motion
        A walk on a humanoid skeleton.
    config : ModifyConfig
    neutral : Motion, optional
        The neutral pose (one frame) that posture presets are built on and
        fade-outs measured from; default the motion's mean key pose.
    body : BodyMap, optional
        The joints' roles (default: :func:`~videoloop.mocap.find_body`; give
        one found with a joint map for a skeleton it does not know).

    Returns
    -------
    Motion
        Same skeleton, number of frames and frame time.

    Examples
    --------
    >>> from videoloop.mocap.synth import synthetic_walk
    >>> w = synthetic_walk(n_strides=3).motion
    >>> sad = modify(w, config=recipe_config("sad"))
    >>> sad.n_frames == w.n_frames
    True
    """
    body = body or find_body(motion.skeleton)
    out = motion
    if config.paths.gain != 1.0:
        out = modify_paths(out, config=config.paths)
        if config.feet:
            out = repair_feet(out, motion, config=config.feet_config, body=body)
    out = retime(out, config=config.timing, body=body)
    if config.postures:
        changes = []
        for p, s in config.postures:
            if isinstance(p, str):
                neutral = neutral if neutral is not None else mean_key_pose(motion, body=body)
                p = posture_preset(p, neutral, body=body)
            changes.append((p, s))
        out = _posture_last(
            out, changes, fade=config.fade, body=body, feet=config.feet, feet_config=config.feet_config
        )
    return out.replace(name=motion.name)


def _posture_last(out, changes, *, fade, body, feet: bool, feet_config: FeetConfig | None = None):
    """The posture added last; when it moves the legs, the planted feet are kept where they were.

    A posture change is constant in each joint's parent frame, so as the
    pelvis turns during a step, or as the fade-out varies, a changed leg would
    carry a planted foot along: the feet are repaired against the motion
    before the posture (its support periods, its ankles).
    """
    posed = apply_posture(out, changes, fade=fade, body=body)
    legs = set(body.parts["legs"])
    moved = any(np.linalg.norm(c.rotvecs[j]) * abs(s) > 1e-9 for c, s in changes for j in legs)
    if feet and moved:
        return repair_feet(posed, out, config=feet_config or FeetConfig(), body=body)
    return posed


def interpolate(a: Motion, b: Motion, weight: float) -> Motion:
    """A new motion between two versions of one motion: rotations slerped, positions linear.

    ``weight`` 0 gives ``a``, 1 gives ``b`` (outside 0..1 extrapolates the
    positions and slerps beyond the ends).

    Raises
    ------
    ValueError
        The motions differ in skeleton or number of frames.
    """
    if not a.skeleton.same_as(b.skeleton) or a.n_frames != b.n_frames:
        raise ValueError("a and b must have the same skeleton and number of frames")
    w = float(weight)
    mixed = a.replace(values=(1.0 - w) * a.values + w * b.values)
    qa, qb = local_rotations(a), local_rotations(b)
    q = quat_slerp(qa, qb, np.full(qa.shape[:-1], w))
    return with_local_rotations(mixed, q)


#: Row and column keys of :class:`Variants`.
_PATH_KEYS = ("short", "original", "long")
_TIMING_KEYS = ("constant", "original", "accel")
_FADE = FadeConfig()


@dataclass(frozen=True, eq=False)
class Variants:
    """The off-line versions of a walk that the paper interpolates between at run time (3.5).

    Parameters
    ----------
    motions : dict of (str, str) to Motion
        ``(paths, timing)`` -> motion, ``paths`` in ``('short', 'original',
        'long')`` (feet repaired), ``timing`` in ``('constant', 'original',
        'accel')``.
    short_gain, long_gain : float
        The band gains of the short and long versions.
    """

    motions: dict
    short_gain: float
    long_gain: float

    @property
    def original(self) -> Motion:
        """The unmodified walk."""
        return self.motions[("original", "original")]


def precompute_variants(
    motion: Motion,
    *,
    short_gain: float = PATH_GAINS["short"],
    long_gain: float = PATH_GAINS["long"],
    feet: bool = True,
    constant: float = TIMING_AMOUNTS["constant"],
    accel: float = TIMING_AMOUNTS["accel"],
    bands_hz: tuple = PathConfig().bands_hz,
    body: BodyMap | None = None,
) -> Variants:
    """Short- and long-path versions of a walk (feet repaired), each with three timings: 9 motions.

    The off-line half of the paper's combination; :func:`blend_variants` is
    the run-time half.
    """
    body = body or find_body(motion.skeleton)
    rows = {"original": motion}
    for key, gain in (("short", short_gain), ("long", long_gain)):
        m = modify_paths(motion, config=PathConfig(gain=gain, bands_hz=bands_hz))
        rows[key] = repair_feet(m, motion, body=body) if feet else m
    out = {}
    for pk, m in rows.items():
        out[(pk, "original")] = m
        out[(pk, "constant")] = retime(m, config=TimingConfig(mode="constant", amount=constant), body=body)
        out[(pk, "accel")] = retime(m, config=TimingConfig(mode="accel", amount=accel), body=body)
    return Variants(motions=out, short_gain=float(short_gain), long_gain=float(long_gain))


def _pick(value: float, keys, name: str):
    if not -1.0 <= value <= 1.0:
        raise ValueError(f"{name} must be in -1..1, got {value!r}")
    return (keys[1], keys[0], -value) if value < 0 else (keys[1], keys[2], value)


def blend_variants(
    variants: Variants,
    *,
    paths: float = 0.0,
    timing: float = 0.0,
    postures=(),
    fade: FadeConfig | None = _FADE,
    neutral: Motion | None = None,
    feet: bool = True,
    body: BodyMap | None = None,
) -> Motion:
    """A walk interpolated between precomputed variants, with the posture added last.

    Parameters
    ----------
    variants : Variants
    paths : float
        -1 the short-path version, 0 the original, +1 the long-path version.
    timing : float
        -1 constant speed, 0 the original timing, +1 added acceleration.
    postures : sequence of (str or PostureChange, float)
        As :attr:`ModifyConfig.postures`.
    fade : FadeConfig or None
    neutral : Motion, optional
        Pose the presets are built on (default: the original's mean key pose).
    feet : bool
        Keep planted feet where they were when the posture moves the legs.

    Returns
    -------
    Motion
        Bilinear in ``paths`` and ``timing`` (slerp for rotations).
    """
    p0, p1, wp = _pick(float(paths), _PATH_KEYS, "paths")
    t0, t1, wt = _pick(float(timing), _TIMING_KEYS, "timing")
    mv = variants.motions
    a = interpolate(mv[(p0, t0)], mv[(p0, t1)], wt)
    b = interpolate(mv[(p1, t0)], mv[(p1, t1)], wt)
    out = interpolate(a, b, wp)
    if postures:
        original = variants.original
        body = body or find_body(original.skeleton)
        changes = []
        for p, s in postures:
            if isinstance(p, str):
                neutral = neutral if neutral is not None else mean_key_pose(original, body=body)
                p = posture_preset(p, neutral, body=body)
            changes.append((p, float(s)))
        out = _posture_last(out, changes, fade=fade, body=body, feet=feet)
    return out.replace(name=variants.original.name)


def posture_last(
    motion: Motion,
    postures,
    *,
    original: Motion,
    neutral: Motion | None = None,
    fade: FadeConfig | None = _FADE,
    feet: bool = True,
    body: BodyMap | None = None,
) -> Motion:
    """The posture step on its own: ``postures`` added to ``motion``, last, as :func:`modify` does.

    For a caller that changes the walk in between (the style editor embeds
    its presets after the paths and timing and before the posture).

    Parameters
    ----------
    motion : Motion
        The walk so far (paths, feet and timing changed).
    postures : sequence of (str or PostureChange, float)
        As :attr:`ModifyConfig.postures`.
    original : Motion
        The unmodified walk; presets are built on its mean key pose.
    neutral : Motion, optional
        Pose the presets are built on instead.
    fade : FadeConfig or None
    feet : bool
        Keep planted feet where they were in ``motion`` when the posture moves the legs.

    Returns
    -------
    Motion
    """
    if not postures:
        return motion
    body = body or find_body(original.skeleton)
    changes = []
    for p, s in postures:
        if isinstance(p, str):
            neutral = neutral if neutral is not None else mean_key_pose(original, body=body)
            p = posture_preset(p, neutral, body=body)
        changes.append((p, float(s)))
    return _posture_last(motion, changes, fade=fade, body=body, feet=feet)
