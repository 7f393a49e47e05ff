"""Contact sheets of any clip: frames at an interval or a count over a range, with timestamps.

Like vcsi or ffmpeg's ``tile`` filter, a sheet shows frames of a clip spaced
evenly in time (``every``: one every 0.5 s or every 12 frames; or ``count``
frames spread over the range), each labelled with its timestamp and frame
number, under a header with the clip's facts. It is drawn by the plate
renderer (:mod:`videoloop.export.plate`), so it takes the same styles, paper
sizes and PDF (vector text, lossless pictures).

Times and frames are of the whole clip: frame ``i`` is at ``i / fps`` seconds
(a GIF's own varying delays are summed instead).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..fsutil import check_writable_target
from ..source import open_source
from .plate import PlateConfig, write_plate

__all__ = ["Span", "SheetConfig", "SheetInfo", "parse_span", "sheet_indices", "timestamp", "write_sheet"]


@dataclasses.dataclass(frozen=True)
class Span:
    """A time in seconds (``unit='s'``) or a number of frames (``unit='f'``)."""

    value: float
    unit: str = "s"

    def __post_init__(self):
        if self.unit not in ("s", "f"):
            raise ValueError(f"unit: expected 's' or 'f', got {self.unit!r}")
        if not (math.isfinite(self.value) and self.value >= 0):
            raise ValueError(f"value: expected a number >= 0, got {self.value!r}")
        if self.unit == "f" and self.value != int(self.value):
            raise ValueError(f"value: a number of frames must be whole, got {self.value!r}")

    def frames(self, fps: float) -> float:
        return self.value * fps if self.unit == "s" else self.value


def parse_span(text: str) -> Span:
    """``'0.5s'`` -> 0.5 seconds, ``'12'`` -> 12 frames, ``'1:30'`` -> 90 seconds.

    Examples
    --------
    >>> parse_span('0.5s'), parse_span('12'), parse_span('1:02.5')
    (Span(value=0.5, unit='s'), Span(value=12.0, unit='f'), Span(value=62.5, unit='s'))
    """
    value = str(text).strip().lower()
    try:
        if ":" in value:
            minutes, seconds = value.split(":", 1)
            return Span(int(minutes) * 60 + float(seconds), "s")
        if value.endswith("s"):
            return Span(float(value[:-1]), "s")
        return Span(float(int(value)), "f")
    except ValueError:
        raise ValueError(f"expected seconds (0.5s, 1:30) or frames (12), got {text!r}") from None


@dataclasses.dataclass(frozen=True)
class SheetConfig:
    """Which frames a sheet shows and how it looks.

    Attributes
    ----------
    start, end : Span or None
        First and last time (inclusive) to show; default the whole clip.
    every : Span or None
        Interval between cells (at least one frame).
    count : int or None
        Cells spread evenly over the range instead (default 24 when neither
        ``every`` nor ``count`` is given).
    max_cells : int
        Refuse sheets with more cells than this (a typo like ``--every 1``
        on an hour of footage).
    plate : PlateConfig
        The look (style, cell height, columns, paper); the header goes on top.
    """

    start: Span | None = None
    end: Span | None = None
    every: Span | None = None
    count: int | None = None
    max_cells: int = 400
    plate: PlateConfig = PlateConfig(ground="dark", cell_height=160, caption_position="top")

    def __post_init__(self):
        if self.every is not None and self.count is not None:
            raise ValueError("every/count: give one, not both")
        if self.every is not None and self.every.value <= 0:
            raise ValueError(f"every: must be > 0, got {self.every!r}")
        if self.count is not None and self.count < 1:
            raise ValueError(f"count: must be >= 1, got {self.count!r}")
        if self.max_cells < 1:
            raise ValueError(f"max_cells: must be >= 1, got {self.max_cells!r}")


@dataclasses.dataclass(frozen=True)
class SheetInfo:
    """What :func:`write_sheet` wrote."""

    png: Path
    pdf: Path | None
    frames: tuple
    times_s: tuple
    width: int
    height: int
    cols: int
    rows: int
    page: dict | None

    def as_dict(self) -> dict:
        return {
            "png": str(self.png),
            "pdf": None if self.pdf is None else str(self.pdf),
            "frames": list(self.frames),
            "times_s": [round(t, 4) for t in self.times_s],
            "width": self.width,
            "height": self.height,
            "cols": self.cols,
            "rows": self.rows,
            "page": self.page,
        }


def frame_times(n_frames: int, fps: float, delays_s=None) -> np.ndarray:
    """Start time (s) of every frame: ``i / fps``, or the running sum of a GIF's delays."""
    if delays_s:
        return np.concatenate([[0.0], np.cumsum(np.asarray(delays_s, float))[:-1]])[:n_frames]
    return np.arange(n_frames) / float(fps)


def sheet_indices(n_frames: int, fps: float, config: SheetConfig, *, delays_s=None) -> list[int]:
    """The frames a sheet shows (ascending, distinct).

    Examples
    --------
    >>> sheet_indices(100, 25, SheetConfig(every=Span(0.5)))
    [0, 12, 25, 37, 50, 62, 75, 87]
    >>> sheet_indices(100, 25, SheetConfig(count=3, start=Span(10, 'f'), end=Span(2.0)))
    [10, 30, 50]

    Raises
    ------
    ValueError
        An empty range, or more cells than ``config.max_cells``.
    """
    times = frame_times(n_frames, fps, delays_s)
    duration = float(times[-1]) + (delays_s[-1] if delays_s else 1.0 / fps)

    def to_time(span):
        return span.value if span.unit == "s" else float(times[min(int(span.value), n_frames - 1)])

    t0 = 0.0 if config.start is None else to_time(config.start)
    t1 = float(times[-1]) if config.end is None else min(to_time(config.end), float(times[-1]))
    if config.start is not None and config.start.unit == "s" and t0 >= duration:
        raise ValueError(f"start: {t0:g} s is past the clip's end ({duration:.3g} s)")
    if t1 < t0:
        raise ValueError(f"start/end: the range {t0:g}..{t1:g} s is empty")
    if config.every is not None:
        step = config.every.value if config.every.unit == "s" else config.every.value / fps
        n = math.floor((t1 - t0) / step + 1e-9) + 1
        wanted = t0 + step * np.arange(n)
    else:
        n = config.count or 24
        wanted = np.linspace(t0, t1, n) if n > 1 else np.array([t0])
    if len(wanted) > config.max_cells:
        raise ValueError(
            f"every/count: {len(wanted)} cells is more than {config.max_cells}; choose a longer interval"
        )
    # the frame showing each wanted time: the last one starting at or before it
    idx = np.searchsorted(times, wanted + 1e-9, side="right") - 1
    return sorted({int(i) for i in np.clip(idx, 0, n_frames - 1)})


def timestamp(seconds: float) -> str:
    """``h:mm:ss.ss`` or ``m:ss.ss``.

    Examples
    --------
    >>> timestamp(62.5), timestamp(3725.25)
    ('1:02.50', '1:02:05.25')
    """
    hours, rest = divmod(max(0.0, seconds), 3600)
    minutes, secs = divmod(rest, 60)
    if hours >= 1:
        return f"{int(hours)}:{int(minutes):02d}:{secs:05.2f}"
    return f"{int(minutes)}:{secs:05.2f}"


def _header(name: str, info, indices, times, config: SheetConfig) -> list[str]:
    size_mb = ""
    path = Path(str(info.path))
    if path.is_file():
        size_mb = f", {path.stat().st_size / 1e6:.1f} MB"
    if config.every is not None:
        unit = "s" if config.every.unit == "s" else " frames"
        how = f"every {config.every.value:g}{unit}"
    else:
        how = f"{len(indices)} spread evenly"
    return [
        name,
        f"{info.width}x{info.height}, {info.fps:.4g} fps, {info.n_frames} frames, "
        f"{timestamp(info.duration_s)}{size_mb}",
        f"{timestamp(times[0])} - {timestamp(times[-1])} (frames {indices[0]}-{indices[-1]}), {how}: "
        f"{len(indices)} shown",
    ]


def write_sheet(
    path,
    dest_png,
    dest_pdf=None,
    *,
    config: SheetConfig = SheetConfig(),
    fps=None,
    force=False,
    progress=None,
) -> SheetInfo:
    """Read a clip's chosen frames and write a contact sheet (PNG, and PDF when asked).

    Parameters
    ----------
    path : str or Path
        Any source :func:`videoloop.source.open_source` reads.
    dest_png : str or Path
    dest_pdf : str or Path, optional
    config : SheetConfig
    fps : float, optional
        Frame rate of an image sequence.
    force : bool
    progress : callable(stage, done, total), optional

    Returns
    -------
    SheetInfo

    Raises
    ------
    InputUnreadable
        The clip cannot be read.
    OutputRefused
        A destination exists without ``force``.
    ValueError
        A range or interval that selects nothing or too much.
    """

    for dest in (dest_png, dest_pdf):
        if dest is not None:
            check_writable_target(Path(dest), force=force)
    with open_source(path, fps=fps) as src:
        info = src.info
        indices = sheet_indices(info.n_frames, info.fps, config, delays_s=info.frame_delays_s)
        times = frame_times(info.n_frames, info.fps, info.frame_delays_s)[indices].tolist()
        frames = []
        for done, (_, rgb) in enumerate(src.iter_selected(indices), start=1):
            frames.append(np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)]))
            if progress is not None:
                progress("reading frames", done, len(indices))
    name = Path(str(path).rstrip("/")).name
    labels = [(timestamp(t), f"frame {i}") for t, i in zip(times, indices)]
    plate = write_plate(
        frames,
        dest_png,
        dest_pdf,
        caption=_header(name, info, indices, times, config),
        config=config.plate,
        cell_labels=labels,
        force=force,
    )
    return SheetInfo(
        Path(dest_png),
        None if dest_pdf is None else Path(dest_pdf),
        tuple(indices),
        tuple(times),
        plate.width,
        plate.height,
        plate.cols,
        plate.rows,
        plate.page,
    )
