"""Compositing loop sprites into a scene (thesis IV.3, "March of the Chicken-Man").

Each sprite is a loop's aligned RGBA frames placed on a background: its
feet (ground line) and centre line (pivot) at ``at = (x, y)`` in background
pixels at time 0, scaled by ``scale``, started ``offset`` frames into its
cycle, and moving ``travel`` background pixels per output frame. With the
travel measured from the footage (:func:`measured_travel`: how far the
subject's box moved per frame over whole cycles), a walker crosses the scene
at its own ground speed, so its feet do not slide.

Sprites are drawn back to front: the one whose feet are highest in the
picture (furthest away) first. A sprite with ``wrap`` re-enters on the other
side once it has wholly left the scene (its path is a loop of the scene's
width plus its own), so a walker keeps crossing however long the output.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from ..errors import BadOption
from ..inputs import FPS_RANGE
from ._image import resize_rgba
from .background import resolve_background
from .config import ExportConfig
from .gif import write_gif
from .movie import write_movie

__all__ = [
    "Sprite",
    "measured_travel",
    "sprite_position",
    "render_composite",
    "write_composite",
    "check_composite_length",
    "MAX_COMPOSITE_FRAMES",
    "MAX_COMPOSITE_CYCLES",
]

#: Caps on a composite's length, checked before any loop is read or frame drawn (``--duration 1e9``
#: never ended): at most an hour (``ExportConfig.MAX_DURATION_S``, as a movie export), at most this many
#: output frames (an hour at 25 fps is 90 000), at most this many ``--cycles``; ``--fps`` in ``FPS_RANGE``.
MAX_COMPOSITE_FRAMES = 100_000
MAX_COMPOSITE_CYCLES = 10_000


def check_composite_length(
    *,
    duration_s: float | None = None,
    n_frames: int | None = None,
    cycles: int | None = None,
    fps: float | None = None,
) -> None:
    """Refuse a composite longer than the caps above (any of the given lengths).

    Raises
    ------
    BadOption
        Naming the option and its range.

    Examples
    --------
    >>> check_composite_length(duration_s=6, fps=25)
    >>> check_composite_length(duration_s=1e9)
    Traceback (most recent call last):
    ...
    videoloop.errors.BadOption: --duration must be in (0, 3600] seconds, got 1000000000.0
    """
    top = ExportConfig.MAX_DURATION_S
    if duration_s is not None and not (math.isfinite(duration_s) and 0 < duration_s <= top):
        raise BadOption(f"--duration must be in (0, {top:g}] seconds, got {float(duration_s)!r}")
    if n_frames is not None and not 1 <= n_frames <= MAX_COMPOSITE_FRAMES:
        raise BadOption(f"--frames must be in 1..{MAX_COMPOSITE_FRAMES}, got {n_frames!r}")
    if cycles is not None and not 1 <= cycles <= MAX_COMPOSITE_CYCLES:
        raise BadOption(f"--cycles must be in 1..{MAX_COMPOSITE_CYCLES}, got {cycles!r}")
    if fps is not None and not (math.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        raise BadOption(f"--fps must be in {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g}, got {fps!r}")


@dataclasses.dataclass(frozen=True)
class Sprite:
    """One loop placed in a scene.

    Attributes
    ----------
    frames : tuple of (h, w, 4) ndarray of uint8
        The loop, aligned (feet on ``ground_line``, centre on ``pivot_x``).
    fps : float
        The loop's frame rate.
    ground_line, pivot_x : int
    at : (float, float)
        Background pixel ``(x, y)`` of the sprite's feet at time 0.
    scale : float
    offset : int
        Loop frames to skip at the start (desynchronises copies of one loop).
    travel : float
        Background pixels per output frame, + to the right.
    wrap : bool
        Re-enter on the other side after leaving the scene.
    """

    frames: tuple
    fps: float
    ground_line: int
    pivot_x: int
    at: tuple
    scale: float = 1.0
    offset: int = 0
    travel: float = 0.0
    wrap: bool = False

    def __post_init__(self):
        if not self.frames:
            raise ValueError("frames: a sprite needs at least one frame")
        if not self.scale > 0:
            raise ValueError(f"scale: must be positive, got {self.scale!r}")
        if not (self.fps > 0 and math.isfinite(self.fps)):
            raise ValueError(f"fps: must be a positive number, got {self.fps!r}")
        if len(self.at) != 2:
            raise ValueError(f"at: expected (x, y), got {self.at!r}")


def measured_travel(report, *, loop_frames: Sequence[int] | None = None) -> float:
    """The subject's ground speed in source pixels per source frame (signed, + = to the right).

    Measured over whole cycles: for each loop frame ``k`` whose same phase one
    loop later (``k + L``) or earlier (``k - L``) is tracked too, the box
    centre's displacement divided by ``L``; the median of these. Falls back
    to the median of the track's smoothed ``ground_speed_px`` over the loop,
    then to 0 (an in-place loop).
    """
    frames = list(report.loop_frames() if loop_frames is None else loop_frames)
    length = len(frames)
    boxes = report.boxes()
    usable = report.usable()
    rates = []
    for k in frames:
        for other in (k + length, k - length):
            a, b = boxes.get(k), boxes.get(other)
            if a is None or b is None or not usable.get(k) or not usable.get(other):
                continue
            rates.append((b.center_x - a.center_x) / (other - k))
    if rates:
        return float(np.median(rates))
    speeds = [s for k, s in report.ground_speed().items() if k in set(frames) and s is not None]
    return float(np.median(speeds)) if speeds else 0.0


def sprite_position(sprite: Sprite, t: int, *, scene_width: int | None = None) -> tuple[float, float]:
    """Background ``(x, y)`` of the sprite's feet at output frame ``t``.

    With ``sprite.wrap`` and a ``scene_width``, x wraps so that the sprite's
    left edge stays in ``[-sprite width, scene_width)``: it re-enters on the
    other side as soon as it has wholly left.

    Examples
    --------
    >>> s = Sprite(frames=(np.zeros((10, 20, 4), np.uint8),), fps=25, ground_line=9, pivot_x=10,
    ...            at=(90, 50), travel=5, wrap=True)
    >>> sprite_position(s, 0, scene_width=100), sprite_position(s, 4, scene_width=100)
    ((90.0, 50.0), (-10.0, 50.0))
    """
    x = sprite.at[0] + sprite.travel * t
    if sprite.wrap and scene_width is not None:
        width = sprite.frames[0].shape[1] * sprite.scale
        left = x - sprite.pivot_x * sprite.scale
        left = (left + width) % (scene_width + width) - width
        x = left + sprite.pivot_x * sprite.scale
    return (float(x), float(sprite.at[1]))


def _scaled_frames(sprite: Sprite) -> list[np.ndarray]:
    if sprite.scale == 1.0:
        return list(sprite.frames)
    h, w = sprite.frames[0].shape[:2]
    return [
        resize_rgba(f, max(1, round(h * sprite.scale)), max(1, round(w * sprite.scale)))
        for f in sprite.frames
    ]


def _paste(canvas: np.ndarray, rgba: np.ndarray, top: int, left: int) -> None:
    """Alpha-blend ``rgba`` onto ``canvas`` (float32 (H, W, 3)) at (top, left), clipped."""
    H, W = canvas.shape[:2]
    h, w = rgba.shape[:2]
    y0, x0, y1, x1 = max(top, 0), max(left, 0), min(top + h, H), min(left + w, W)
    if y1 <= y0 or x1 <= x0:
        return
    patch = rgba[y0 - top : y1 - top, x0 - left : x1 - left].astype(np.float32)
    a = patch[..., 3:] * (1.0 / 255.0)
    region = canvas[y0:y1, x0:x1]
    region *= 1.0 - a
    region += patch[..., :3] * a


def render_composite(
    background, sprites: Sequence[Sprite], *, n_frames: int, fps: float
) -> Iterator[np.ndarray]:
    """Yield the scene's frames.

    Parameters
    ----------
    background : (H, W, 3) ndarray of uint8 or '#rrggbb' or path
        A colour needs a size: give an image.
    sprites : sequence of Sprite
    n_frames : int
    fps : float
        Output rate; each sprite's loop advances at its own fps.

    Yields
    ------
    (H, W, 3) ndarray of uint8
    """
    bg = resolve_background(background)
    if not isinstance(bg, np.ndarray):
        raise BadOption("--background: compositing needs a background image (it sets the scene's size)")
    if n_frames < 1:
        raise ValueError(f"n_frames: must be >= 1, got {n_frames!r}")
    order = sorted(range(len(sprites)), key=lambda i: sprites[i].at[1])
    scaled = {i: _scaled_frames(sprites[i]) for i in order}
    base = bg.astype(np.float32)
    for t in range(n_frames):
        canvas = base.copy()
        for i in order:
            sp = sprites[i]
            frames = scaled[i]
            k = (int(math.floor(t * sp.fps / fps + 1e-9)) + sp.offset) % len(frames)
            x, y = sprite_position(sp, t, scene_width=bg.shape[1])
            top = int(round(y - sp.ground_line * sp.scale))
            left = int(round(x - sp.pivot_x * sp.scale))
            _paste(canvas, frames[k], top, left)
        yield np.clip(canvas + 0.5, 0, 255).astype(np.uint8)


def write_composite(
    background,
    sprites: Sequence[Sprite],
    dest,
    *,
    fps: float,
    duration_s: float | None = None,
    n_frames: int | None = None,
    max_size: int | None = None,
    force: bool = False,
) -> dict:
    """Render the scene and write it as ``.mp4``/``.webm``/``.mov`` or ``.gif``.

    Its length is ``duration_s`` seconds or ``n_frames`` frames (give one).

    Returns
    -------
    dict
        ``path``, ``frames``, ``width``, ``height``, ``fps``, ``size_bytes``.
    """

    if (duration_s is None) == (n_frames is None):
        raise ValueError("duration_s/n_frames: give one of them")
    if duration_s is not None and not duration_s > 0:
        raise ValueError(f"duration_s: must be positive, got {duration_s!r}")
    if n_frames is not None and n_frames < 1:
        raise ValueError(f"n_frames: must be >= 1, got {n_frames!r}")
    check_composite_length(duration_s=duration_s, fps=fps)
    n = n_frames if n_frames is not None else max(1, round(duration_s * fps))
    if n > MAX_COMPOSITE_FRAMES:  # as asked, or --cycles / --duration at this rate
        raise BadOption(
            f"the composite would be {n} frames, over the {MAX_COMPOSITE_FRAMES} frame cap; "
            "ask for a shorter --duration/--frames/--cycles or a lower --fps"
        )
    dest = Path(dest)

    def rgba_frames():
        for rgb in render_composite(background, sprites, n_frames=n, fps=fps):
            yield np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])

    if dest.suffix.lower() == ".gif":
        info = write_gif(rgba_frames(), dest, fps=fps, background="#000000", max_size=max_size, force=force)
        return {
            "path": str(dest),
            "frames": info.n_frames,
            "width": info.width,
            "height": info.height,
            "fps": fps,
            "size_bytes": info.size_bytes,
        }
    info = write_movie(rgba_frames(), dest, fps=fps, background="#000000", max_size=max_size, force=force)
    return {
        "path": str(dest),
        "frames": info.n_frames,
        "width": info.width,
        "height": info.height,
        "fps": info.fps,
        "size_bytes": info.size_bytes,
    }
