"""The matte stage's options: :class:`MatteConfig` and key-colour parsing."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

__all__ = [
    "MatteConfig",
    "parse_key",
    "METHODS",
    "KEY_NAMES",
    "DEFAULT_TOLERANCES",
    "CORRECTIONS",
]

METHODS = ("auto", "chroma", "difference", "backdrop", "mog2", "none")
#: Per-frame corrections of the background methods: on, off, or on when the pilots show the need.
CORRECTIONS = ("auto", "on", "off")
KEY_NAMES = ("auto", "green", "blue")
#: :attr:`MatteConfig.temporal_gap` is at most this many frames.
MAX_TEMPORAL_GAP = 3
#: A given key's channels must spread at least this much (0..255): grey cannot be keyed.
MIN_KEY_CHROMA = 16

#: ``(inner, outer)`` used when :attr:`MatteConfig.inner` / ``outer`` are None.
#: Chroma: distance from the key in the brightness-free chroma plane, as a
#: fraction of the key's own chroma (0 = the key, 1 = grey). Difference:
#: colour difference from the background in units of the footage's noise
#: (robust standard deviation per channel), shadows discounted.
DEFAULT_TOLERANCES = {
    "chroma": (0.30, 0.55),
    "difference": (3.0, 7.0),
    "backdrop": (3.0, 7.0),
    "mog2": (0.25, 0.75),
}


def parse_key(spec) -> str | tuple[int, int, int]:
    """Normalise a key colour given as a name, ``'#rrggbb'`` or an RGB triple.

    Parameters
    ----------
    spec : {'auto', 'green', 'blue'} or str or (r, g, b)
        A name, a hex colour (``'#1fb83a'`` or ``'#1b3'``) or three ints in
        0..255.

    Returns
    -------
    str or (int, int, int)
        ``'auto'``, ``'green'``, ``'blue'``, or an RGB tuple.

    Raises
    ------
    ValueError
        When `spec` is none of these; the message names ``key``.

    Examples
    --------
    >>> parse_key('#1FB83A')
    (31, 184, 58)
    >>> parse_key('Green')
    'green'
    >>> parse_key((0, 0, 255))
    (0, 0, 255)
    """
    if isinstance(spec, str):
        text = spec.strip().lower()
        if text in KEY_NAMES:
            return text
        hexpart = text[1:] if text.startswith("#") else None
        if hexpart is not None and len(hexpart) == 3:
            hexpart = "".join(c * 2 for c in hexpart)
        if hexpart is not None and len(hexpart) == 6:
            try:
                return tuple(int(hexpart[i : i + 2], 16) for i in (0, 2, 4))  # type: ignore[return-value]
            except ValueError:
                pass
        raise ValueError(f"key: expected 'auto', 'green', 'blue' or '#rrggbb', got {spec!r}")
    try:
        values = tuple(spec)
    except TypeError:
        raise ValueError(f"key: expected a name, '#rrggbb' or (r, g, b), got {spec!r}") from None
    if len(values) != 3 or not all(
        isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 0 <= v <= 255 for v in values
    ):
        raise ValueError(f"key: expected three ints in 0..255, got {spec!r}")
    return tuple(int(v) for v in values)  # type: ignore[return-value]


def _check_frac(name: str, value, low: float, high: float) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        raise ValueError(f"{name}: expected a number in [{low}, {high}], got {value!r}")


@dataclasses.dataclass(frozen=True)
class MatteConfig:
    """How to separate the subject from its background.

    Parameters
    ----------
    method : {'auto', 'chroma', 'difference', 'backdrop', 'mog2', 'none'}
        ``'chroma'`` keys out a coloured screen; ``'difference'`` compares
        each frame with a background (a clean plate, or the temporal median
        of the samples); ``'backdrop'`` keys a plain dark or light
        unsaturated backdrop (works when the subject never leaves its
        spot); ``'mog2'`` is OpenCV's MOG2 background subtractor, learnt on
        the samples (two passes) and then applied without learning (KNN is
        left out: its apply changes its model even without learning, so a
        frame would not matte the same twice); ``'none'`` makes every pixel subject. ``'auto'`` picks
        chroma when the frame borders are a uniform saturated colour
        (matching `key` when one is given), difference whenever a
        `background` plate is given, and otherwise scores each candidate
        on the samples (:func:`~videoloop.matte.score.score_alphas`) and
        takes the best, or ``'none'`` when none is plausible.
    key : {'auto', 'green', 'blue'} or str or (r, g, b)
        Chroma key colour. ``'auto'`` estimates it from the frame borders
        over time; ``'green'`` / ``'blue'`` estimate it among border pixels
        of that hue (falling back to pure green / blue); ``'#rrggbb'`` or an
        RGB triple is used as given (hex strings are stored as a tuple).
    background : (H, W, 3) ndarray of uint8, optional
        Clean plate for the difference matte (the scene without the
        subject), at any resolution with the footage's aspect ratio. None
        estimates the background as the per-pixel temporal median of the
        samples. Ignored by the chroma matte.
    background_name : str
        Where the plate came from (a path), for messages and the report.
    inner, outer : float, optional
        Soft-alpha tolerances: a pixel whose distance from the background
        is at most `inner` gets alpha 0, at least `outer` alpha 1, linear
        in between. Units depend on the method (see
        :data:`DEFAULT_TOLERANCES`, used when None).
    despill : bool
        Whether :meth:`MatteModel.unspill` removes the key colour's spill
        from the subject (chroma only).
    min_area_frac : float
        Connected pieces of subject smaller than this fraction of the frame
        area are discarded as specks (the large pieces are all kept: a
        hand or a foot cut off from the body by a thin gap stays).
    max_hole_frac : float
        Holes inside the subject smaller than this fraction of the frame
        area are filled.
    enclosed_frac : float
        Holes enclosed by the silhouette smaller than this fraction of the
        subject's area are filled when their colour matches the body's
        around them (the background showing through where the subject's
        colour matches it); a gap of another colour stays.
    close_frac : float
        Notches and gaps across a limb narrower than about twice this
        fraction of the subject's height are filled when their colour matches
        the body's around them.
    margin_frac : float
        Width of the frame's fringe, as a fraction of its height (top and
        bottom) and width (left and right), where the screen may end: parts
        of the fringe that are not background in nearly every sample (and
        whatever static non-background touches them) are discarded. A
        subject that only passes through the fringe is kept.
    edge_frac : float
        Width of the soft edge along the subject's outline, as a fraction of
        the frame's shorter side. There alpha is the pixel's mixing ratio of
        the nearby subject and background colours (so a dark subject's edge
        is soft even though its chroma is the screen's); further out it is
        0, further in 1.
    exposure : {'auto', 'on', 'off'}
        Difference and backdrop mattes: divide each frame by its gain
        against the background (exposure flicker, white-balance drift);
        ``'auto'``: when a sample's gain is more than 4% off.
    jitter : {'auto', 'on', 'off'}
        Difference matte: move the background with each frame's global
        shift (phase correlation; a shaking tripod); ``'auto'``: when the
        samples move by more than half a pixel.
    shadow_floor : float
        Difference matte: the darkest a shadow can make the background, as a
        ratio of brightness; a pixel with the background's chromaticity and
        a brightness ratio in ``[shadow_floor, 1]`` is shadow (background).
    temporal_gap : int
        Temporal consistency over consecutive frames (the analysis pass and
        every export): a part of the subject lost from the matte for up to
        this many frames, seen in the frames on both sides once they are
        moved onto it (the body's motion, then optical flow between the
        silhouettes), and of the colour it has there, is restored
        (:mod:`videoloop.matte.temporal`). 0 turns it off.
    temporal_colour : float
        The largest channel difference (0..255) between a restored pixel and
        the subject's colour there in the frames around it.
    ringing_frac : float, optional
        Difference and backdrop mattes: a pixel whose difference from the
        background is at most this fraction of the largest within
        ``RINGING_PX`` pixels of it is background. Compression rings beside
        a strong edge of the subject (skin against a black stage), by a
        fraction of the edge's own contrast, and the ringing otherwise shows
        as dark or light blotches round the limbs. 0 turns it off. None
        (auto, :meth:`for_source`): ``RINGING_FRAC`` for a compressed source
        and 0 for a lossless one (PNG or TIFF frames, FFV1...: no ringing, and
        the rule would cost faint parts beside strong ones, such as dark
        clothes on a dark wall beside the hands), decided by ``find`` and
        again by every export from the same source; 0 where no source is
        known (:func:`~videoloop.matte.fit_matte` on arrays).

    Raises
    ------
    ValueError
        For a bad value, naming the field.

    Examples
    --------
    >>> MatteConfig(method='chroma', key='#00ff00').key
    (0, 255, 0)
    >>> MatteConfig(inner=0.6, outer=0.5)
    Traceback (most recent call last):
    ...
    ValueError: outer: must be greater than inner (0.6), got 0.5
    """

    method: str = "auto"
    key: str | tuple[int, int, int] = "auto"
    background: np.ndarray | None = dataclasses.field(default=None, compare=False, repr=False)
    background_name: str = "background plate"
    inner: float | None = None
    outer: float | None = None
    despill: bool = True
    min_area_frac: float = 0.0003
    max_hole_frac: float = 0.0002
    enclosed_frac: float = 0.1
    close_frac: float = 0.05
    margin_frac: float = 0.02
    edge_frac: float = 0.006
    shadow_floor: float = 0.5
    exposure: str = "auto"
    jitter: str = "auto"
    temporal_gap: int = 1
    temporal_colour: float = 24.0
    ringing_frac: float | None = None

    #: :attr:`ringing_frac` for a compressed source ...
    RINGING_FRAC: ClassVar[float] = 0.1
    #: ... and the reach (px, at the resolution the matte works at) of its comparison.
    RINGING_PX: ClassVar[int] = 4

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {self.method!r}")
        object.__setattr__(self, "key", parse_key(self.key))
        if isinstance(self.key, tuple) and max(self.key) - min(self.key) < MIN_KEY_CHROMA:
            raise ValueError(f"key: {self.key!r} is grey; a key colour needs a hue")
        if self.background is not None:
            bg = self.background
            if not isinstance(bg, np.ndarray) or bg.dtype != np.uint8 or bg.ndim != 3 or bg.shape[2] != 3:
                raise ValueError(
                    "background: expected an (H, W, 3) uint8 RGB array, got "
                    + (
                        f"{bg.dtype} array of shape {bg.shape}"
                        if isinstance(bg, np.ndarray)
                        else repr(type(bg))
                    )
                )
            if min(bg.shape[:2]) < 2:
                raise ValueError(f"background: image too small, shape {bg.shape}")
            bg = np.array(bg, copy=True)
            bg.flags.writeable = False
            object.__setattr__(self, "background", bg)
        if not isinstance(self.background_name, str):
            raise ValueError(f"background_name: expected a str, got {self.background_name!r}")
        for name in ("inner", "outer"):
            value = getattr(self, name)
            if value is not None:
                _check_frac(name, value, 0.0, 1e6)
        if self.inner is not None and self.outer is not None and not self.outer > self.inner:
            raise ValueError(f"outer: must be greater than inner ({self.inner}), got {self.outer}")
        if not isinstance(self.despill, bool):
            raise ValueError(f"despill: expected a bool, got {self.despill!r}")
        _check_frac("min_area_frac", self.min_area_frac, 0.0, 0.5)
        _check_frac("max_hole_frac", self.max_hole_frac, 0.0, 0.5)
        _check_frac("enclosed_frac", self.enclosed_frac, 0.0, 1.0)
        _check_frac("close_frac", self.close_frac, 0.0, 0.2)
        _check_frac("margin_frac", self.margin_frac, 0.0, 0.25)
        _check_frac("edge_frac", self.edge_frac, 0.0, 0.1)
        _check_frac("shadow_floor", self.shadow_floor, 0.0, 1.0)
        if (
            isinstance(self.temporal_gap, bool)
            or not isinstance(self.temporal_gap, (int, np.integer))
            or not 0 <= self.temporal_gap <= MAX_TEMPORAL_GAP
        ):
            raise ValueError(
                f"temporal_gap: expected an int in 0..{MAX_TEMPORAL_GAP}, got {self.temporal_gap!r}"
            )
        object.__setattr__(self, "temporal_gap", int(self.temporal_gap))
        _check_frac("temporal_colour", self.temporal_colour, 0.0, 255.0)
        if self.ringing_frac is not None:
            _check_frac("ringing_frac", self.ringing_frac, 0.0, 0.5)
        for name in ("exposure", "jitter"):
            if getattr(self, name) not in CORRECTIONS:
                raise ValueError(f"{name}: expected one of {CORRECTIONS}, got {getattr(self, name)!r}")

    def for_source(self, lossless: bool) -> MatteConfig:
        """This config with :attr:`ringing_frac` decided for a source (an explicit value is kept).

        >>> MatteConfig().for_source(lossless=False).ringing_frac, MatteConfig().for_source(True).ringing_frac
        (0.1, 0.0)
        """
        if self.ringing_frac is not None:
            return self
        return dataclasses.replace(self, ringing_frac=0.0 if lossless else self.RINGING_FRAC)

    def tolerances(self, method: str) -> tuple[float, float]:
        """``(inner, outer)`` for a resolved `method`, defaults filled in.

        Raises
        ------
        ValueError
            When only one of the pair is given and it is on the wrong side
            of the method's default for the other.
        """
        d_inner, d_outer = DEFAULT_TOLERANCES[method]
        inner = d_inner if self.inner is None else float(self.inner)
        outer = d_outer if self.outer is None else float(self.outer)
        if not outer > inner:
            raise ValueError(
                f"inner/outer: for the {method} matte outer ({outer}) must exceed inner ({inner})"
            )
        return inner, outer
