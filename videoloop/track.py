"""Tracking the subject and planning one aligned crop for every frame (thesis III.2-III.3).

The subject's box in each frame comes from its alpha. A frame is *usable*
when the subject is there and whole: big enough, not touching the frame
edge (the thesis' garbage frames), and not an *outlier* (a box far larger or
smaller than its neighbours'); no loop may use the others. A side that the
subject touches in nearly every frame is the framing cutting it (feet below
the bottom edge, arms out to the sides), not the subject leaving: such a
*cut side* does not make frames unusable, and the crop is clipped there.

Where the cut changes (the subject entering or leaving through a cut side,
far less of it in view from that side than usual) frames are not usable
either.

All crops share one size, the largest usable box plus a margin. Each is
placed so that the feet (box bottom) sit on one ground line (``align='feet'``,
the thesis), or, for hops and jumps whose feet leave the floor, so that the
floor stays put (``align='floor'``). Horizontally the crop follows a steady
*pivot* on the torso (:func:`torso_x`: the column-mass median of the
silhouette's hip-to-shoulder band), smoothed over the run (a constant ground
speed for a walker crossing the frame, :func:`pivot_path`), not the box
centre, which swings as the legs scissor; the torso's residual sway around
the pivot is reported.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "Box",
    "TrackConfig",
    "Track",
    "CropPlan",
    "box_from_alpha",
    "make_track",
    "plan_crop",
    "crop_window",
    "crop_rgba",
    "usable_runs",
    "torso_x",
    "pivot_path",
    "head_x",
    "sway_px",
    "SIDES",
    "Cadence",
    "drawn_cadence",
    "held_and_blended",
]

#: The frame's sides, in the order :attr:`Track.cut_sides` lists them.
SIDES = ("top", "bottom", "left", "right")


@dataclasses.dataclass(frozen=True)
class Box:
    """A rectangle in pixel coordinates; ``bottom`` and ``right`` are exclusive."""

    top: int
    left: int
    bottom: int
    right: int

    @property
    def height(self) -> int:
        return self.bottom - self.top

    @property
    def width(self) -> int:
        return self.right - self.left

    @property
    def center_x(self) -> float:
        return (self.left + self.right) / 2.0

    def scaled(self, factor: float) -> Box:
        """The box in a frame ``factor`` times larger (outward rounding)."""
        return Box(
            math.floor(self.top * factor),
            math.floor(self.left * factor),
            math.ceil(self.bottom * factor),
            math.ceil(self.right * factor),
        )

    def as_list(self) -> list[int]:
        return [self.top, self.left, self.bottom, self.right]

    @classmethod
    def from_list(cls, values: Sequence[int]) -> Box:
        top, left, bottom, right = (int(v) for v in values)
        if bottom <= top or right <= left:
            raise ValueError(f"box {list(values)!r} is empty or inverted")
        return cls(top, left, bottom, right)


@dataclasses.dataclass(frozen=True)
class TrackConfig:
    """How boxes become usable frames.

    Attributes
    ----------
    alpha_threshold : float
        Alpha above this counts as subject for the box.
    min_area_frac : float
        A subject smaller than this fraction of the frame is "small" (a
        25-px-tall walker in a 320x240 frame covers about 0.0025) ...
    rel_min_area : float
        ... and so is one smaller than this fraction of its median area
        over the clip (partly out of view, or the matte lost a part).
    edge_px : int
        A box within this many pixels of the frame edge "touches" it.
    require_inside : bool
        Frames whose subject touches the edge are not usable (False when the
        whole frame is the subject, ``--matte none``).
    cut_frac : float
        A side touched in at least this fraction of the frames that have a
        box is a framing cut: touching it does not make a frame unusable.
    cut_frac_in_place : float
        The same for a subject that stays in place (its box centre moves
        less than half its median width): arms out to the sides reach them
        in part of every cycle.
    cut_runs_in_place, cut_recurring_frac : int, float
        ... and so is a side that subject touches in at least this many
        separate runs of frames, covering at least this fraction of them
        however short each run: a limb that reaches it once a cycle (a
        jumping jack's hands near the top, the matte's edge spread onto it
        by compression). Entering or leaving touches a side in one run.
    fills_frame_frac : float
        Cut at the top and the bottom, or on three sides, is a matte of
        everything rather than a framing; on three sides only when the
        subject's median area is at least this fraction of the frame (a
        jumping jack's hands reach both sides and the top, its body covers a
        fifth of the frame).
    cut_depth_frac : float
        Where the cut changes: a frame whose subject touches a cut side but
        reaches less than this fraction of its usual depth into the frame
        from that side (the box's extent measured from the side: its height
        above a bottom cut, its right edge from a left cut) is entering or
        leaving through it, and is not usable ('cut').
    outlier_ratio : float
        A box whose width or height is more than this many times the median
        of its neighbours' (or whose height is less than its inverse) is an
        outlier: not usable, and never sizes the crop.
    outlier_window : int
        Neighbours on each side compared for outliers.
    torso_band : (float, float)
        The hip-to-shoulder band, as fractions of the box height from its
        top, whose column-mass median is the torso's x (:func:`torso_x`).
    margin_frac : float
        Crop margin around the largest box, as a fraction of its height
        (:func:`plan_crop`).
    align : {'feet', 'floor'}
        Crop alignment: box bottom on the ground line (thesis), or the floor
        fixed (for hops and jumps).
    """

    alpha_threshold: float = 0.3
    min_area_frac: float = 0.0005
    rel_min_area: float = 0.35
    edge_px: int = 1
    require_inside: bool = True
    cut_frac: float = 0.85
    cut_frac_in_place: float = 0.2
    cut_runs_in_place: int = 3
    cut_recurring_frac: float = 0.05
    fills_frame_frac: float = 0.5
    cut_depth_frac: float = 0.8
    outlier_ratio: float = 1.8
    outlier_window: int = 6
    torso_band: tuple[float, float] = (0.2, 0.5)
    margin_frac: float = 0.08
    align: str = "feet"

    def __post_init__(self):
        if not 0 <= self.margin_frac <= 1:
            raise ValueError(f"margin_frac must be in [0, 1], got {self.margin_frac!r}")
        if self.align not in ("feet", "floor"):
            raise ValueError(f"align must be 'feet' or 'floor', got {self.align!r}")
        if not 0.0 < self.alpha_threshold < 1.0:
            raise ValueError(f"alpha_threshold must be in (0, 1), got {self.alpha_threshold!r}")
        if not 0.0 <= self.min_area_frac < 1.0:
            raise ValueError(f"min_area_frac must be in [0, 1), got {self.min_area_frac!r}")
        if self.edge_px < 0:
            raise ValueError(f"edge_px must be >= 0, got {self.edge_px!r}")
        if not 0.5 <= self.cut_frac <= 1.0:
            raise ValueError(f"cut_frac must be in [0.5, 1], got {self.cut_frac!r}")
        if not 0.0 < self.cut_depth_frac < 1.0:
            raise ValueError(f"cut_depth_frac must be in (0, 1), got {self.cut_depth_frac!r}")
        if not 0.0 < self.cut_frac_in_place <= 1.0:
            raise ValueError(f"cut_frac_in_place must be in (0, 1], got {self.cut_frac_in_place!r}")
        if self.cut_runs_in_place < 2:
            raise ValueError(f"cut_runs_in_place must be >= 2, got {self.cut_runs_in_place!r}")
        if not 0.0 < self.cut_recurring_frac <= 1.0:
            raise ValueError(f"cut_recurring_frac must be in (0, 1], got {self.cut_recurring_frac!r}")
        if not 0.0 < self.fills_frame_frac <= 1.0:
            raise ValueError(f"fills_frame_frac must be in (0, 1], got {self.fills_frame_frac!r}")
        if not 0.0 <= self.rel_min_area < 1.0:
            raise ValueError(f"rel_min_area must be in [0, 1), got {self.rel_min_area!r}")
        if not self.outlier_ratio > 1.0:
            raise ValueError(f"outlier_ratio must be > 1, got {self.outlier_ratio!r}")
        if not 1 <= self.outlier_window <= 50:
            raise ValueError(f"outlier_window must be in 1..50, got {self.outlier_window!r}")
        lo, hi = self.torso_band
        if not 0.0 <= lo < hi <= 1.0:
            raise ValueError(f"torso_band must be 0 <= low < high <= 1, got {self.torso_band!r}")
        object.__setattr__(self, "torso_band", (float(lo), float(hi)))


def box_from_alpha(alpha: np.ndarray, *, threshold: float = 0.3) -> tuple[Box | None, int]:
    """The box around ``alpha > threshold`` and the number of such pixels.

    Parameters
    ----------
    alpha : (H, W) ndarray of float32

    Returns
    -------
    box : Box or None
        None when no pixel passes.
    area : int

    Examples
    --------
    >>> a = np.zeros((10, 10), np.float32); a[2:5, 3:7] = 1
    >>> box_from_alpha(a)
    (Box(top=2, left=3, bottom=5, right=7), 12)
    """
    mask = alpha > threshold
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None, 0
    cols = np.flatnonzero(mask.any(axis=0))
    area = int(np.count_nonzero(mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]))
    return Box(int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1), area


@dataclasses.dataclass(frozen=True)
class Track:
    """The subject over the clip, in full-resolution pixels.

    Attributes
    ----------
    frames : tuple of int
        Source frame index of each entry.
    boxes : tuple of (Box or None)
    usable : (T,) ndarray of bool
    reasons : tuple of str
        Why a frame is not usable ('' when it is): 'missing', 'small',
        'edge' (touching a side that is not a framing cut: entering or
        leaving there), 'cut' (entering or leaving through a cut side: far
        less of it in view from that side than usual), 'outlier'.
    ground_speed_px : (T,) ndarray of float64
        Horizontal speed of the pivot in px/frame (smoothed; NaN where not
        usable). Signed: negative is right-to-left.
    frame_size : (int, int)
        ``(width, height)``.
    cut_sides : tuple of str
        Sides (of :data:`SIDES`) that cut the subject in nearly every frame.
    torso : (T,) ndarray of float64 or None
        The torso's x per frame (:func:`torso_x`; NaN without a box), when
        the alphas were measured.
    pivot : (T,) ndarray of float64 or None
        The x each crop is centred on (:func:`pivot_path`); None: the box
        centres.
    """

    frames: tuple[int, ...]
    boxes: tuple[Box | None, ...]
    usable: np.ndarray
    reasons: tuple[str, ...]
    ground_speed_px: np.ndarray
    frame_size: tuple[int, int]
    cut_sides: tuple[str, ...] = ()
    torso: np.ndarray | None = None
    pivot: np.ndarray | None = None

    def runs(self) -> list[tuple[int, int]]:
        """Runs of usable frames as inclusive ``(first, last)`` source indices."""
        return [(self.frames[a], self.frames[b]) for a, b in usable_runs(self.usable)]

    def pivot_at(self, k: int) -> float | None:
        """The crop centre's x for entry `k` (None: centre on the box)."""
        if self.pivot is None or not math.isfinite(self.pivot[k]):
            return None
        return float(self.pivot[k])

    def sway_px(self, frames=None) -> float:
        """Residual sway: how far the torso strays from the pivot, peak to peak, over usable frames.

        Parameters
        ----------
        frames : iterable of int, optional
            Only these source frames (a loop's); default all.

        0.0 without torso measurements.
        """
        if self.torso is None or self.pivot is None:
            return 0.0
        keep = self.usable.copy()
        if frames is not None:
            keep &= np.isin(np.asarray(self.frames), np.fromiter(frames, dtype=np.int64))
        d = (self.torso - self.pivot)[keep]
        d = d[np.isfinite(d)]
        return float(np.ptp(d)) if d.size else 0.0

    def scaled(self, factor: float, frame_size: tuple[int, int]) -> Track:
        """The same track in a frame `factor` times larger (boxes clipped to `frame_size`)."""
        w, h = frame_size

        def box(b):
            if b is None:
                return None
            s = b.scaled(factor)
            return Box(max(0, s.top), max(0, s.left), min(h, s.bottom), min(w, s.right))

        return dataclasses.replace(
            self,
            boxes=tuple(box(b) for b in self.boxes),
            ground_speed_px=self.ground_speed_px * factor,
            frame_size=(int(w), int(h)),
            torso=None if self.torso is None else self.torso * factor,
            pivot=None if self.pivot is None else self.pivot * factor,
        )


def usable_runs(usable: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive ``(first, last)`` positions of each run of True.

    >>> usable_runs(np.array([0, 1, 1, 0, 1], bool))
    [(1, 2), (4, 4)]
    """
    u = np.concatenate([[False], np.asarray(usable, bool), [False]])
    edges = np.flatnonzero(np.diff(u.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def torso_x(alpha: np.ndarray, box: Box, *, threshold: float = 0.3, band=(0.2, 0.5)) -> float:
    """The torso's x: the column-mass median of the silhouette's hip-to-shoulder band.

    The limbs swing around the torso, so the box centre swings with them;
    the median column of the band's subject pixels stays on the body.

    Parameters
    ----------
    alpha : (H, W) ndarray of float32
        The frame's alpha (or a window of it that `box` is in).
    box : Box
        The subject's box, in `alpha`'s coordinates.
    threshold : float
    band : (float, float)
        Rows of the band as fractions of the box height from its top.

    Returns
    -------
    float
        In `alpha`'s column coordinates (pixel centres at ``k + 0.5``);
        the box centre when the band is empty.

    Examples
    --------
    >>> a = np.zeros((20, 20), np.float32)
    >>> a[2:18, 4:8] = 1; a[8, 8:18] = 1        # a body and an arm out to the right
    >>> torso_x(a, Box(2, 4, 18, 18)), Box(2, 4, 18, 18).center_x
    (7.0, 11.0)
    """
    h = box.height
    top = box.top + int(math.floor(band[0] * h))
    bottom = max(top + 1, box.top + int(math.ceil(band[1] * h)))
    mass = np.count_nonzero(alpha[top:bottom, box.left : box.right] > threshold, axis=0).astype(np.float64)
    total = mass.sum()
    if total <= 0:
        return box.center_x
    cum = np.cumsum(mass)
    k = int(np.searchsorted(cum, total / 2.0))
    before = cum[k - 1] if k > 0 else 0.0
    frac = (total / 2.0 - before) / mass[k] if mass[k] > 0 else 0.5
    return float(box.left + k + frac)


def head_x(alpha: np.ndarray, box: Box, *, threshold: float = 0.3, band: float = 0.1) -> float:
    """The head's x: the mean column of the subject in the top `band` of its box (for sway figures)."""
    bottom = box.top + max(1, int(round(band * box.height)))
    cols = np.nonzero(alpha[box.top : bottom, box.left : box.right] > threshold)[1]
    return float(box.left + cols.mean() + 0.5) if cols.size else box.center_x


def sway_px(xs, *, detrend: bool = True) -> float:
    """Peak-to-peak sway of positions over frames, around their straight-line trend.

    Parameters
    ----------
    xs : (T,) array_like of float
        NaN entries are ignored.
    detrend : bool
        Subtract the least-squares line first (a walker crossing the frame
        moves; its sway is what is left).

    Examples
    --------
    >>> sway_px([0.0, 10.0, 20.0, 31.0, 40.0])
    1.1
    """
    x = np.asarray(xs, np.float64)
    t = np.flatnonzero(np.isfinite(x))
    if t.size < 2:
        return 0.0
    y = x[t]
    if detrend:
        y = y - np.polyval(np.polyfit(t, y, 1), t)
    return round(float(np.ptp(y)), 3)


#: :func:`pivot_path` fits a line when the torso strays from it by at most
#: this fraction of the median box height (robust sigma) ...
_LINE_RESIDUAL_FRAC = 0.06
#: ... and else smooths it over this many frames.
_SMOOTH_FRAMES = 15


def pivot_path(torso: np.ndarray, usable: np.ndarray, heights: np.ndarray) -> np.ndarray:
    """The smoothed x each crop is centred on, per run of usable frames.

    A walker crossing at a steady pace, or walking in place, has a torso
    that follows a straight line (constant ground speed) with a small sway:
    the pivot is that line, fitted robustly (Theil-Sen). A path that bends
    more than the sway allows (stops, turns) is smoothed over
    ``_SMOOTH_FRAMES`` frames instead. Outside the runs the pivot is the
    torso itself.

    Parameters
    ----------
    torso : (T,) ndarray of float
        :func:`torso_x` per frame, NaN without a box.
    usable : (T,) ndarray of bool
    heights : (T,) ndarray of float
        Box heights (NaN without a box).

    Returns
    -------
    (T,) ndarray of float64
    """
    torso = np.asarray(torso, np.float64)
    pivot = torso.copy()
    for a, b in usable_runs(usable):
        x = torso[a : b + 1]
        t = np.arange(x.size, dtype=np.float64)
        if x.size < 3 or not np.all(np.isfinite(x)):
            continue
        slope, icpt = _theil_sen(t, x)
        line = icpt + slope * t
        spread = 1.4826 * np.median(np.abs(x - line))
        scale = float(np.nanmedian(heights[a : b + 1]))
        if spread <= _LINE_RESIDUAL_FRAC * scale:
            pivot[a : b + 1] = line
            continue
        win = min(x.size, _SMOOTH_FRAMES) | 1
        padded = np.pad(x, win // 2, mode="edge")
        pivot[a : b + 1] = np.convolve(padded, np.ones(win) / win, mode="valid")
    return pivot


#: Theil-Sen looks at most this many evenly spaced points of a run: its pairs
#: grow with the square of the points (a 100 000-frame run would need 5e9).
_THEIL_SEN_POINTS = 400


def _theil_sen(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """The Theil-Sen line through ``(t, x)``: the median pairwise slope; intercept
    ``median(x) - slope * median(t)`` (as ``scipy.stats.theilslopes``, without
    importing scipy, a second of start-up). Long runs are subsampled evenly.

    >>> t = np.arange(10.0)
    >>> _theil_sen(t, 2.0 * t + 1.0)
    (2.0, 1.0)
    >>> x = 2.0 * t + 1.0; x[3] = 50.0  # an outlier leaves the slope alone
    >>> _theil_sen(t, x)[0]
    2.0
    """
    if t.size > _THEIL_SEN_POINTS:
        keep = np.linspace(0, t.size - 1, _THEIL_SEN_POINTS).round().astype(int)
        t, x = t[keep], x[keep]
    i, j = np.triu_indices(t.size, k=1)
    dt = t[j] - t[i]
    ok = dt != 0
    slope = float(np.median((x[j] - x[i])[ok] / dt[ok]))
    return slope, float(np.median(x) - slope * np.median(t))


def _touches(box: Box, width: int, height: int, e: int) -> tuple[bool, bool, bool, bool]:
    return (box.top < e, box.bottom > height - e, box.left < e, box.right > width - e)


def _runs(touch: np.ndarray) -> np.ndarray:
    """``(4,)`` int: how many separate runs of consecutive rows of `touch` ``(N, 4)`` are True, per side.

    >>> _runs(np.array([[1, 0, 0, 0], [1, 0, 1, 0], [0, 0, 0, 0], [1, 0, 1, 0]], bool))
    array([2, 0, 2, 0])
    """
    t = np.asarray(touch, np.int8)
    return (np.diff(np.vstack([np.zeros((1, t.shape[1]), np.int8), t]), axis=0) == 1).sum(axis=0)


def _in_place(boxes: Sequence[Box | None]) -> bool:
    """Whether the box centre stays within half the median box width over the clip."""
    present = [b for b in boxes if b is not None]
    if len(present) < 3:
        return False
    centres = np.array([b.center_x for b in present])
    lo, hi = np.percentile(centres, [5, 95])
    return bool(hi - lo < 0.5 * float(np.median([b.width for b in present])))


def _cut_changes(boxes, touch, cut, width: int, height: int, depth_frac: float) -> np.ndarray:
    """Frames entering or leaving through a cut side: touching it, far less deep into the frame than usual.

    The depth from a side is the box's extent measured from it (from the
    bottom: ``height - top``); its usual value is the median over the
    frames that touch that side.

    >>> boxes = [Box(60, 100, 240, 140)] * 8 + [Box(200, 100, 240, 140)]  # the last sinks below the edge
    >>> touch = np.array([[False, True, False, False]] * 9)
    >>> _cut_changes(boxes, touch, np.array([False, True, False, False]), 320, 240, 0.8).nonzero()[0]
    array([8])
    """
    n = len(boxes)
    out = np.zeros(n, bool)
    if not cut.any():
        return out
    depth = np.array(
        [
            (b.bottom, height - b.top, b.right, width - b.left) if b is not None else (np.nan,) * 4
            for b in boxes
        ],
        np.float64,
    ).reshape(n, 4)
    for side in np.flatnonzero(cut):
        on = touch[:, side]
        if on.any():
            usual = float(np.median(depth[on, side]))
            out |= on & (depth[:, side] < depth_frac * usual)
    return out


def _outliers(boxes: Sequence[Box | None], ratio: float, window: int) -> np.ndarray:
    """Boxes far wider, far taller or far shorter than the median of their neighbours'."""
    n = len(boxes)
    dims = np.array([(b.width, b.height) if b is not None else (np.nan, np.nan) for b in boxes], np.float64)
    out = np.zeros(n, bool)
    for k in range(n):
        if boxes[k] is None:
            continue
        near = np.r_[dims[max(0, k - window) : k], dims[k + 1 : k + 1 + window]]
        near = near[np.isfinite(near[:, 0])]
        if len(near) < 2:
            continue
        med = np.median(near, axis=0)
        r = dims[k] / np.maximum(med, 1.0)
        # legs together make a box narrow for a frame or two: only a wide
        # box, or a short or tall one, is an outlier
        out[k] = bool(r[0] > ratio or r[1] > ratio or r[1] < 1.0 / ratio)
    return out


def make_track(
    frames: Sequence[int],
    boxes: Sequence[Box | None],
    areas: Sequence[int],
    *,
    frame_size: tuple[int, int],
    config: TrackConfig = TrackConfig(),
    torso: Sequence[float] | None = None,
) -> Track:
    """Decide which frames are usable, find the cut sides, the pivot and the ground speed.

    Parameters
    ----------
    frames : sequence of int
        Source frame indices.
    boxes : sequence of Box or None
        The subject's box per frame, in the coordinates of ``frame_size``.
    areas : sequence of int
        Subject pixel count per frame, same coordinates.
    frame_size : (int, int)
        ``(width, height)`` of those coordinates.
    config : TrackConfig
    torso : sequence of float, optional
        :func:`torso_x` per frame (NaN without a box); without it the crops
        centre on the box (the thesis).
    """
    width, height = frame_size
    present_areas = [a for b, a in zip(boxes, areas) if b is not None]
    min_area = max(
        config.min_area_frac * width * height,
        config.rel_min_area * (float(np.median(present_areas)) if present_areas else 0.0),
    )
    e = config.edge_px
    touch = np.array(
        [_touches(b, width, height, e) if b is not None else (False,) * 4 for b in boxes], bool
    ).reshape(-1, 4)
    present = np.array([b is not None for b in boxes], bool)
    cut = np.zeros(4, bool)
    if config.require_inside and present.sum() >= 3:
        frac = touch[present].mean(axis=0)
        cut = frac >= config.cut_frac
        if _in_place(boxes):
            runs = _runs(touch[present])
            recurring = (runs >= config.cut_runs_in_place) & (frac >= config.cut_recurring_frac)
            cut |= (frac >= config.cut_frac_in_place) | recurring
        # cut at the top and the bottom, or on three sides with most of the frame covered, it
        # fills the frame: that is a matte of everything, not a framing
        fills = (
            bool(present_areas)
            and float(np.median(present_areas)) >= config.fills_frame_frac * width * height
        )
        if (cut[0] and cut[1]) or (cut.sum() >= 3 and fills):
            cut[:] = False
    cutting = _cut_changes(boxes, touch, cut, width, height, config.cut_depth_frac)
    outlier = _outliers(boxes, config.outlier_ratio, config.outlier_window)
    usable = np.zeros(len(boxes), bool)
    reasons = []
    for k, (box, area) in enumerate(zip(boxes, areas)):
        if box is None:
            reasons.append("missing")
        elif area < min_area:
            reasons.append("small")
        elif config.require_inside and np.any(touch[k] & ~cut):
            reasons.append("edge")
        elif cutting[k]:
            reasons.append("cut")
        elif outlier[k]:
            reasons.append("outlier")
        else:
            usable[k] = True
            reasons.append("")
    centre = np.array([b.center_x if b is not None else np.nan for b in boxes], np.float64)
    heights = np.array([b.height if b is not None else np.nan for b in boxes], np.float64)
    torso_arr = pivot = None
    if torso is not None:
        torso_arr = np.asarray(torso, np.float64).reshape(-1)
        if torso_arr.shape != centre.shape:
            raise ValueError(f"torso: expected {centre.size} values, got {torso_arr.size}")
        torso_arr = np.where(present & ~np.isfinite(torso_arr), centre, torso_arr)
        pivot = pivot_path(torso_arr, usable, heights)
    ref = centre if pivot is None else pivot
    speed = np.full(len(boxes), np.nan)
    for a, b in usable_runs(usable):
        if b - a < 2:
            continue
        x = ref[a : b + 1]
        # the centre line wobbles with the limbs: smooth over a few frames first
        win = min(x.size, 9) | 1
        padded = np.pad(x, win // 2, mode="edge")
        smooth = np.convolve(padded, np.ones(win) / win, mode="valid")
        speed[a : b + 1] = np.gradient(smooth)
    return Track(
        frames=tuple(int(f) for f in frames),
        boxes=tuple(boxes),
        usable=usable,
        reasons=tuple(reasons),
        ground_speed_px=speed,
        frame_size=(int(width), int(height)),
        cut_sides=tuple(s for s, c in zip(SIDES, cut) if c),
        torso=torso_arr,
        pivot=pivot,
    )


@dataclasses.dataclass(frozen=True)
class CropPlan:
    """One crop size for all frames and where the ground line sits in it.

    Attributes
    ----------
    width, height : int
        Crop size in full-resolution pixels.
    ground_line : int
        Row of the crop where the feet (box bottom) are placed.
    margin : int
        Pixels added around the largest box (none on a cut side).
    align : {'feet', 'floor'}
    floor_y : int or None
        With ``align='floor'``, the frame row that the ground line shows.
    cut_sides : tuple of str
        The track's cut sides: the crop has no margin there.
    """

    width: int
    height: int
    ground_line: int
    margin: int
    align: str = "feet"
    floor_y: int | None = None
    cut_sides: tuple[str, ...] = ()

    def __post_init__(self):
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"crop size must be positive, got {self.width!r}x{self.height!r}")
        if not 0 < self.ground_line <= self.height:
            raise ValueError(f"ground_line {self.ground_line!r} outside the crop height {self.height!r}")
        if self.align not in ("feet", "floor"):
            raise ValueError(f"align must be 'feet' or 'floor', got {self.align!r}")
        object.__setattr__(self, "cut_sides", tuple(self.cut_sides))
        if any(s not in SIDES for s in self.cut_sides):
            raise ValueError(f"cut_sides must be among {SIDES}, got {self.cut_sides!r}")


def plan_crop(track: Track, *, margin_frac: float = 0.08, align: str = "feet") -> CropPlan:
    """One crop size from the largest usable box plus a margin.

    Outlier and other unusable boxes never size it. The crop is centred on
    the track's pivot (the box centre without one), so it is wide enough for
    the box's farther side from the pivot; on a cut side there is no margin,
    and the crop is never larger than the frame.

    Parameters
    ----------
    margin_frac : float
        Margin on each side, as a fraction of the largest box height.
    align : {'feet', 'floor'}
    """
    if not 0 <= margin_frac <= 1:
        raise ValueError(f"margin_frac must be in [0, 1], got {margin_frac!r}")
    keep = [k for k, (b, u) in enumerate(zip(track.boxes, track.usable)) if u and b is not None]
    if not keep:
        keep = [k for k, b in enumerate(track.boxes) if b is not None]
    if not keep:
        raise ValueError("track has no boxes to plan a crop from")
    boxes = [track.boxes[k] for k in keep]
    cut = set(track.cut_sides)
    fw, fh = track.frame_size
    max_h = max(b.height for b in boxes)
    margin = max(2, int(round(margin_frac * max_h)))
    floor_y = None
    if align == "floor":
        floor_y = max(b.bottom for b in boxes)
        # the highest the box bottom climbs adds to the height needed
        max_h = max(b.height + (floor_y - b.bottom) for b in boxes)
    centres = [track.pivot_at(k) for k in keep]
    centres = [b.center_x if c is None else c for b, c in zip(boxes, centres)]
    left_need = max(c - b.left for b, c in zip(boxes, centres)) + (0 if "left" in cut else margin)
    right_need = max(b.right - c for b, c in zip(boxes, centres)) + (0 if "right" in cut else margin)
    width = int(math.ceil(2 * max(left_need, right_need)))
    width = min(width + width % 2, fw + fw % 2)
    below = 0 if "bottom" in cut else margin
    height = max_h + below + (0 if "top" in cut else margin)
    height = min(height + height % 2, fh + fh % 2)
    ground_line = max(1, min(height, height - below))
    return CropPlan(
        width=width,
        height=height,
        ground_line=ground_line,
        margin=margin,
        align=align,
        floor_y=floor_y,
        cut_sides=tuple(track.cut_sides),
    )


def crop_window(box: Box, plan: CropPlan, pivot: float | None = None) -> Box:
    """Where the crop of a frame lies in the frame (it may reach outside).

    The box bottom (or the floor) lands on ``plan.ground_line``; the crop's
    centre column is on `pivot` (the track's :meth:`Track.pivot_at`), or on
    the box's vertical centre line without one.

    >>> crop_window(Box(10, 40, 50, 60), CropPlan(40, 60, 54, 4))
    Box(top=-4, left=30, bottom=56, right=70)
    >>> crop_window(Box(10, 40, 50, 60), CropPlan(40, 60, 54, 4), pivot=47.0)
    Box(top=-4, left=27, bottom=56, right=67)
    """
    bottom_ref = box.bottom if plan.align == "feet" else plan.floor_y
    top = int(bottom_ref) - plan.ground_line
    centre = box.center_x if pivot is None else float(pivot)
    left = int(round(centre - plan.width / 2.0))
    return Box(top, left, top + plan.height, left + plan.width)


def crop_rgba(frame: np.ndarray, alpha: np.ndarray, window: Box) -> np.ndarray:
    """Cut ``window`` out of a frame as RGBA, transparent where it leaves the frame.

    Parameters
    ----------
    frame : (H, W, 3) ndarray of uint8
    alpha : (H, W) ndarray of float32
    window : Box

    Returns
    -------
    (window.height, window.width, 4) ndarray of uint8
    """
    h, w = frame.shape[:2]
    out = np.zeros((window.height, window.width, 4), np.uint8)
    top, left = max(window.top, 0), max(window.left, 0)
    bottom, right = min(window.bottom, h), min(window.right, w)
    if bottom <= top or right <= left:
        return out
    dst = out[top - window.top : bottom - window.top, left - window.left : right - window.left]
    dst[..., :3] = frame[top:bottom, left:right]
    dst[..., 3] = np.clip(alpha[top:bottom, left:right] * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return out


@dataclasses.dataclass(frozen=True)
class Cadence:
    """Held drawings and blended in-betweens: how a drawn animation was timed.

    Attributes
    ----------
    held : int
        Frames that repeat the one before (a drawing held).
    blended : int
        Frames that are a mix of their neighbours (in-betweens made by a
        frame-rate conversion).
    drawings : int
        Distinct drawings: the other frames.
    frames_per_drawing : float
    drawn_on : int or None
        2 for "on twos", 3 for "on threes" (at 24 fps drawings; a clip at
        another rate is scaled to 24), None for live footage (no holds).
    label : str
        ``'drawn on twos (...)'``, or ``''`` for live footage.
    """

    held: int
    blended: int
    drawings: int
    frames_per_drawing: float
    drawn_on: int | None
    label: str

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: A frame is held when its step from the previous is below this fraction of
#: the clip's typical (75th percentile) step ...
_HELD_FRAC = 0.05
#: ... and a blend when it lies this close (relative to their distance) to the
#: segment between its neighbours, inside it.
_BLEND_RESIDUAL = 0.35
#: Footage is drawn when at least this fraction of its frames are held.
_MIN_HELD = 0.2


def held_and_blended(features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which frames repeat the one before (held) and which mix their two neighbours (blended).

    The one rule behind :func:`drawn_cadence`'s label and the drawings that
    :func:`videoloop.loop.drawings.split_drawings` analyses.

    Parameters
    ----------
    features : (T, d) ndarray of float
        One vector per consecutive frame.

    Returns
    -------
    held, blended : (T,) ndarray of bool
        A frame is held when its step from the one before is under ``_HELD_FRAC``
        of a typical step (every frame held when all are the same); blended when
        it lies between its neighbours, on the segment joining them, neither end
        held.
    """
    f = np.asarray(features, np.float32)
    n = len(f)
    held = np.zeros(n, bool)
    blended = np.zeros(n, bool)
    if n < 3:
        return held, blended
    step = np.linalg.norm(f[1:] - f[:-1], axis=1)
    typical = float(np.percentile(step, 75))
    if not typical > 0:
        held[1:] = True
        return held, blended
    held[1:] = step < _HELD_FRAC * typical
    # a blend lies on the segment between its neighbours (a mix of the two)
    seg = f[2:] - f[:-2]
    rel = f[1:-1] - f[:-2]
    span2 = np.einsum("ij,ij->i", seg, seg)
    t = np.einsum("ij,ij->i", rel, seg) / np.maximum(span2, 1e-12)
    off = np.linalg.norm(rel - t[:, None] * seg, axis=1)
    span = np.sqrt(span2)
    blended[1:-1] = (
        (~held[1:-1])
        & ~held[2:]
        & (span > _HELD_FRAC * typical)
        & (t > 0.1)
        & (t < 0.9)
        & (off < _BLEND_RESIDUAL * span)
    )
    return held, blended


def drawn_cadence(features: np.ndarray, fps: float) -> Cadence:
    """Find held frames and blended in-betweens in per-frame feature vectors.

    Parameters
    ----------
    features : (T, d) ndarray of float
        One vector per consecutive frame (aligned, matted thumbnails).
    fps : float

    Returns
    -------
    Cadence

    Examples
    --------
    >>> f = np.repeat(np.arange(12, dtype=np.float32), 2)[:, None] * np.ones((1, 4), np.float32)
    >>> drawn_cadence(f, 24.0).label
    'drawn on twos (2.0 frames per drawing at 24 fps)'
    """
    f = np.asarray(features, np.float32)
    n = len(f)
    if n < 4:
        return Cadence(0, 0, n, 1.0, None, "")
    held, blended = held_and_blended(f)
    if held[1:].all():  # every frame the same: a still, not a drawing held
        return Cadence(n - 1, 0, 1, float(n), None, "")
    n_held, n_blend = int(held.sum()), int(blended.sum())
    if n_held < _MIN_HELD * n:
        return Cadence(n_held, n_blend, n, 1.0, None, "")
    drawings = max(1, n - n_held - n_blend)
    per = n / drawings
    on = int(round(per * min(1.0, 24.0 / fps)))
    names = {2: "twos", 3: "threes", 4: "fours"}
    label = f"drawn on {names.get(on, f'{on}s')} ({per:.1f} frames per drawing at {fps:g} fps"
    label += f", {n_blend} blended in-betweens)" if n_blend else ")"
    return Cadence(
        n_held, n_blend, drawings, round(per, 3), on if on >= 2 else None, label if on >= 2 else ""
    )
