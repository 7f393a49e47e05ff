"""Tracking the subject and planning one aligned crop for every frame (thesis III.2-III.3).

The subject's box in each frame comes from its alpha. A frame is *usable*
when the subject is there and whole: big enough, and not touching the frame
edge (the thesis' garbage frames); no loop may use the others.

All crops share one size, the largest box plus a margin. Each is placed so
that the feet (box bottom) sit on one ground line and the box's vertical
centre line stays put (``align='feet'``, the thesis), or, for hops and jumps
whose feet leave the floor, so that the floor stays put (``align='floor'``:
the lowest the feet reach within the run).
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
]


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
        A subject smaller than this fraction of the frame is "missing".
    edge_px : int
        A box within this many pixels of the frame edge "touches" it.
    require_inside : bool
        Frames whose subject touches the edge are not usable (False when the
        whole frame is the subject, ``--matte none``).
    """

    alpha_threshold: float = 0.3
    min_area_frac: float = 0.002
    edge_px: int = 1
    require_inside: bool = True

    def __post_init__(self):
        if not 0.0 < self.alpha_threshold < 1.0:
            raise ValueError(f"alpha_threshold must be in (0, 1), got {self.alpha_threshold!r}")
        if not 0.0 <= self.min_area_frac < 1.0:
            raise ValueError(f"min_area_frac must be in [0, 1), got {self.min_area_frac!r}")
        if self.edge_px < 0:
            raise ValueError(f"edge_px must be >= 0, got {self.edge_px!r}")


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
        Why a frame is not usable ('' when it is): 'missing', 'edge', 'small'.
    ground_speed_px : (T,) ndarray of float64
        Horizontal speed of the box centre line in px/frame (smoothed; NaN
        where not usable). Signed: negative is right-to-left.
    frame_size : (int, int)
        ``(width, height)``.
    """

    frames: tuple[int, ...]
    boxes: tuple[Box | None, ...]
    usable: np.ndarray
    reasons: tuple[str, ...]
    ground_speed_px: np.ndarray
    frame_size: tuple[int, int]

    def runs(self) -> list[tuple[int, int]]:
        """Runs of usable frames as inclusive ``(first, last)`` source indices."""
        return [(self.frames[a], self.frames[b]) for a, b in usable_runs(self.usable)]


def usable_runs(usable: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive ``(first, last)`` positions of each run of True.

    >>> usable_runs(np.array([0, 1, 1, 0, 1], bool))
    [(1, 2), (4, 4)]
    """
    u = np.concatenate([[False], np.asarray(usable, bool), [False]])
    edges = np.flatnonzero(np.diff(u.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def make_track(
    frames: Sequence[int],
    boxes: Sequence[Box | None],
    areas: Sequence[int],
    *,
    frame_size: tuple[int, int],
    config: TrackConfig = TrackConfig(),
) -> Track:
    """Decide which frames are usable and measure the ground speed.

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
    """
    width, height = frame_size
    min_area = config.min_area_frac * width * height
    e = config.edge_px
    usable = np.zeros(len(boxes), bool)
    reasons = []
    for k, (box, area) in enumerate(zip(boxes, areas)):
        if box is None:
            reasons.append("missing")
        elif area < min_area:
            reasons.append("small")
        elif config.require_inside and (
            box.top < e or box.left < e or box.bottom > height - e or box.right > width - e
        ):
            reasons.append("edge")
        else:
            usable[k] = True
            reasons.append("")
    centre = np.array([b.center_x if b is not None else np.nan for b in boxes], np.float64)
    speed = np.full(len(boxes), np.nan)
    for a, b in usable_runs(usable):
        if b - a < 2:
            continue
        x = centre[a : b + 1]
        # the centre line wobbles with the limbs: smooth over a few frames first
        win = min(x.size, 9) | 1
        padded = np.pad(x, win // 2, mode="edge")
        smooth = np.convolve(padded, np.ones(win) / win, mode="valid")
        local = np.gradient(smooth) if x.size > 1 else np.zeros(1)
        speed[a : b + 1] = local
    return Track(
        frames=tuple(int(f) for f in frames),
        boxes=tuple(boxes),
        usable=usable,
        reasons=tuple(reasons),
        ground_speed_px=speed,
        frame_size=(int(width), int(height)),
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
        Pixels added around the largest box.
    align : {'feet', 'floor'}
    floor_y : int or None
        With ``align='floor'``, the frame row that the ground line shows.
    """

    width: int
    height: int
    ground_line: int
    margin: int
    align: str = "feet"
    floor_y: int | None = None

    def __post_init__(self):
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"crop size must be positive, got {self.width!r}x{self.height!r}")
        if not 0 < self.ground_line <= self.height:
            raise ValueError(f"ground_line {self.ground_line!r} outside the crop height {self.height!r}")
        if self.align not in ("feet", "floor"):
            raise ValueError(f"align must be 'feet' or 'floor', got {self.align!r}")


def plan_crop(track: Track, *, margin_frac: float = 0.08, align: str = "feet") -> CropPlan:
    """One crop size from the largest usable box plus a margin.

    Parameters
    ----------
    margin_frac : float
        Margin on each side, as a fraction of the largest box height.
    align : {'feet', 'floor'}
    """
    if not 0 <= margin_frac <= 1:
        raise ValueError(f"margin_frac must be in [0, 1], got {margin_frac!r}")
    boxes = [b for b, u in zip(track.boxes, track.usable) if u and b is not None]
    if not boxes:
        boxes = [b for b in track.boxes if b is not None]
    if not boxes:
        raise ValueError("track has no boxes to plan a crop from")
    max_h = max(b.height for b in boxes)
    max_w = max(b.width for b in boxes)
    margin = max(2, int(round(margin_frac * max_h)))
    floor_y = None
    if align == "floor":
        floor_y = max(b.bottom for b in boxes)
        # the highest the box bottom climbs adds to the height needed
        max_h = max(b.height + (floor_y - b.bottom) for b in boxes)
    width = max_w + 2 * margin
    width += width % 2
    height = max_h + 2 * margin
    height += height % 2
    return CropPlan(
        width=width, height=height, ground_line=height - margin, margin=margin, align=align, floor_y=floor_y
    )


def crop_window(box: Box, plan: CropPlan) -> Box:
    """Where the crop of a frame lies in the frame (it may reach outside).

    The box bottom (or the floor) lands on ``plan.ground_line``, the box's
    vertical centre line on the crop's centre column.

    >>> crop_window(Box(10, 40, 50, 60), CropPlan(40, 60, 54, 4))
    Box(top=-4, left=30, bottom=56, right=70)
    """
    bottom_ref = box.bottom if plan.align == "feet" else plan.floor_y
    top = int(bottom_ref) - plan.ground_line
    left = int(round(box.center_x - plan.width / 2.0))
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
