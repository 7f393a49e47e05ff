"""The analysis pass: matte, box and a small premultiplied thumbnail of every frame.

The clip is streamed at the analysis size with the decoder a few frames
ahead in a thread. Each frame is matted in a window around the subject's
last box, and the whole frame is matted whenever anything may lie outside
it (every ``full_every`` frames, after a frame with no subject, when the
subject reaches the window's edge, when a coarse look at the whole frame
sees something outside), so the boxes are exactly those a whole-frame
matte gives. A short clip with too few keyframes is decoded once for its
pilot frames and kept (:func:`pilot_frames`); its parts are then analysed
in threads (:func:`scan_clip` with ``buffered``).

:class:`ScanConfig` changes only how fast this runs, never what it finds
(``tests/test_scan.py`` checks that), so it is not recorded in reports.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import os
import threading
import time
from collections.abc import Callable

import cv2
import numpy as np

from .matte.temporal import BlinkFilter
from .similarity import thumbnail
from .track import Box, box_from_alpha, torso_x

__all__ = ["ScanConfig", "Scan", "Analyser", "scan_clip", "pilot_frames", "next_window", "Progress"]

Progress = Callable[[str, int, int], None]


@dataclasses.dataclass(frozen=True)
class ScanConfig:
    """How the analysis pass works (speed only: the results never depend on it).

    Attributes
    ----------
    window_pad_frac, window_min_pad : float, int
        The matte's window is the last box grown by this fraction of its
        longer side (at least this many pixels) and by twice its last motion.
    full_every : int
        Matte the whole frame at least every this many frames (a subject
        entering elsewhere is found within that many).
    max_window_area : float
        Matte the whole frame when the window would cover more than this
        fraction of it.
    keep_clip_bytes : int
        A clip with too few keyframes to reach the pilot frames cheaply is
        decoded once and kept at the analysis size when it fits in this many bytes.
    threads, min_part : int
        Threads that analyse a kept clip side by side, each given at least
        ``min_part`` consecutive frames.
    prefetch : int
        Frames the decoder thread runs ahead.
    """

    window_pad_frac: float = 0.2
    window_min_pad: int = 12
    full_every: int = 15
    max_window_area: float = 0.6
    keep_clip_bytes: int = 192 * 1024 * 1024
    threads: int = 4
    min_part: int = 30
    prefetch: int = 8

    def __post_init__(self):
        if self.full_every < 0 or self.window_min_pad < 0 or self.window_pad_frac < 0:
            raise ValueError(f"window settings must be >= 0, got {self!r}")
        if self.threads < 1 or self.min_part < 1 or self.prefetch < 1:
            raise ValueError(f"threads, min_part and prefetch must be >= 1, got {self!r}")


def pilot_frames(src, *, count: int, analysis_size: int, config: ScanConfig, timings: dict):
    """The pilot frames, and the decoded clip when that was the way to them.

    Keyframes near evenly spaced positions cost one keyframe decode each. A
    clip with too few keyframes has to be decoded up to each pilot; when the
    whole clip fits in ``config.keep_clip_bytes`` at the analysis size it is decoded
    once and kept, so the analysis does not decode it a second time.
    """
    k, size = count, analysis_size
    got = src.keyframe_samples(k, max_side=size)
    if len(got) >= src.enough_samples(k):
        return got, None
    a_w, a_h = src.size_for(size)
    if len(src.indices) * a_w * a_h * 3 > config.keep_clip_bytes:
        return src.read_available(src.spread_indices(k), max_side=size), None
    t0 = time.perf_counter()
    buffered = list(src.iter_frames(max_side=size, prefetch=config.prefetch))
    timings["decode_kept"] = time.perf_counter() - t0
    wanted = set(src.spread_indices(k))
    return {i: f for i, f in buffered if i in wanted}, buffered


@dataclasses.dataclass
class Scan:
    """Per analysed frame: its source index, the subject's box (None: none), matted area, thumbnail,
    and the torso's x (:func:`videoloop.track.torso_x`; NaN without a box)."""

    frames: list
    boxes: list
    areas: list
    thumbs: list
    full_frames: int = 0
    torso: list = dataclasses.field(default_factory=list)
    #: a tiny grey copy of each whole frame (held drawings and blends show there)
    glimpses: list = dataclasses.field(default_factory=list)


#: :func:`glimpse` shrinks a frame to about this many pixels across.
GLIMPSE_SIDE = 48


def glimpse(frame: np.ndarray) -> np.ndarray:
    """A tiny grey float32 copy of a whole frame, about ``GLIMPSE_SIDE`` px on its longer side."""
    h, w = frame.shape[:2]
    f = GLIMPSE_SIDE / max(h, w)
    size = (max(1, int(round(w * f))), max(1, int(round(h * f))))
    grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    return cv2.resize(grey, size, interpolation=cv2.INTER_AREA).astype(np.float32).reshape(-1)


class Analyser:
    """Matte, box and thumbnail of consecutive frames, one after another.

    The matte looks only at a window around where the subject was (see
    :func:`next_window`). It looks at the whole frame every
    ``config.full_every`` frames, after a frame with no subject, whenever the
    subject reaches the window's edge, and whenever a coarse look at the
    whole frame sees something outside the window: so the alphas are those a
    whole-frame matte gives. A part that blinks out of the matte for a frame
    is filled from the frames around it (:class:`~videoloop.matte.temporal.BlinkFilter`,
    ``model.config.temporal_gap``), so each frame's results come that many
    frames later: :meth:`feed` returns those now complete, :meth:`finish` the rest.
    """

    _TO_BYTES = np.array([1, 1, 1, 255], np.float32)

    def __init__(
        self, model, scale: float, *, alpha_threshold: float, config: ScanConfig, torso_band=(0.2, 0.5)
    ):
        self.model, self.scale, self.config = model, scale, config
        self.threshold = alpha_threshold
        self.torso_band = torso_band
        self.window: Box | None = None
        self.previous: Box | None = None
        self.since_full = 0
        self.full_frames = 0
        cfg = getattr(model, "config", None)
        gap = 0 if model.method == "none" or cfg is None else cfg.temporal_gap
        self._blinks = BlinkFilter(gap, cfg.temporal_colour if cfg is not None else 24.0)

    def feed(self, frame: np.ndarray) -> list:
        """Matte the next frame; returns ``[(box, area, thumbnail, torso_x, glimpse), ...]`` of the
        frames now complete, in order (box and thumbnail None without a subject, torso NaN)."""
        alpha, box, area = self._alpha(frame)
        done = self._blinks.push(frame, alpha, (glimpse(frame), alpha, box, area))
        return [self._result(f, a, *key) for key, f, a in done]

    def finish(self) -> list:
        """The results of the frames still held (the last ``temporal_gap``)."""
        return [self._result(f, a, *key) for key, f, a in self._blinks.flush()]

    def _alpha(self, frame: np.ndarray):
        """The frame's whole-frame alpha (matted in a window when that gives the same), its box and
        area (:func:`~videoloop.track.box_from_alpha`); sets the next window."""
        model = self.model
        h, w = frame.shape[:2]
        window, alpha = self.window, None
        if (
            window is not None
            and self.since_full < self.config.full_every
            and not model.anything_outside(frame, window)
        ):
            alpha = model.alpha_in(frame, window)
            if not model.window_is_clear(alpha, window, (h, w)):
                alpha = None
            else:  # nothing lies outside the window: the whole frame's alpha is this, zero elsewhere
                whole = np.zeros((h, w), np.float32)
                whole[window.top : window.bottom, window.left : window.right] = alpha
                alpha = whole
        if alpha is None:
            self.since_full = 0
            alpha = model.alpha(frame)
            self.full_frames += 1
            box, area = box_from_alpha(alpha, threshold=self.threshold)
        elif self.threshold >= 0:  # the zeros outside the window are not subject: its box is the frame's
            box, area = box_from_alpha(
                alpha[window.top : window.bottom, window.left : window.right], threshold=self.threshold
            )
            if box is not None:
                box = Box(
                    box.top + window.top,
                    box.left + window.left,
                    box.bottom + window.top,
                    box.right + window.left,
                )
        else:
            box, area = box_from_alpha(alpha, threshold=self.threshold)
        self.since_full += 1
        self.window = next_window(box, self.previous, (h, w), config=self.config)
        self.previous = box
        return alpha, box, area

    def _result(self, frame: np.ndarray, alpha: np.ndarray, glance: np.ndarray, raw=None, box=None, area=0):
        """One frame's results from its filled `alpha`; `box` and `area` are those of the `raw`
        alpha it was pushed with (found again unless the filter returned that one unchanged)."""
        if alpha is not raw:
            box, area = box_from_alpha(alpha, threshold=self.threshold)
        if box is None:
            return None, area, None, float("nan"), glance
        torso = torso_x(alpha, box, threshold=self.threshold, band=self.torso_band)
        sub_alpha = alpha[box.top : box.bottom, box.left : box.right]
        colour = self.model.premultiplied(frame[box.top : box.bottom, box.left : box.right], sub_alpha)
        t = thumbnail(
            colour, sub_alpha, Box(0, 0, box.height, box.width), scale=self.scale, premultiplied=True
        )
        thumb = np.clip(t * self._TO_BYTES + 0.5, 0, 255).astype(np.uint8)
        return box, area, thumb, torso, glance


def scan_clip(
    src,
    model,
    scale: float,
    *,
    analysis_size: int,
    alpha_threshold: float,
    config: ScanConfig,
    progress: Progress | None = None,
    timings: dict | None = None,
    buffered: list | None = None,
    torso_band=(0.2, 0.5),
) -> Scan:
    """The analysis pass: matte, box and a small premultiplied thumbnail per frame.

    Streams the clip, decoding ahead in a thread; or, given the clip already
    decoded (`buffered`), analyses contiguous parts of it in parallel.
    """
    timings = {} if timings is None else timings
    scan = Scan([], [], [], [])
    total = len(src.indices) if buffered is None else len(buffered)
    t1 = time.perf_counter()
    if buffered is not None:
        _scan_buffered(buffered, model, scale, alpha_threshold, config, progress, scan, torso_band)
        timings["decode_wait"] = 0.0
        timings["matte_track_thumbnails"] = time.perf_counter() - t1
        return scan
    busy = 0.0
    analyse = Analyser(model, scale, alpha_threshold=alpha_threshold, config=config, torso_band=torso_band)

    def add(results):
        for index, (box, area, thumb, torso, glance) in zip(pending, results):
            scan.frames.append(index)
            scan.boxes.append(box)
            scan.areas.append(area)
            scan.thumbs.append(thumb)
            scan.torso.append(torso)
            scan.glimpses.append(glance)
        del pending[: len(results)]

    pending: list = []  # source indices of the frames fed and not yet complete
    for index, frame in src.iter_frames(max_side=analysis_size, prefetch=config.prefetch):
        tm = time.perf_counter()
        pending.append(index)
        add(analyse.feed(frame))
        busy += time.perf_counter() - tm
        if progress is not None and (len(scan.frames) % 25 == 0 or len(scan.frames) == total) and scan.frames:
            progress("analysing", len(scan.frames), total)
    tm = time.perf_counter()
    add(analyse.finish())
    busy += time.perf_counter() - tm
    if progress is not None and scan.frames:
        progress("analysing", len(scan.frames), total)
    scan.full_frames = analyse.full_frames
    timings["decode_wait"] = time.perf_counter() - t1 - busy
    timings["matte_track_thumbnails"] = busy
    return scan


def _scan_buffered(
    buffered: list,
    model,
    scale: float,
    alpha_threshold: float,
    config: ScanConfig,
    progress,
    scan: Scan,
    torso_band=(0.2, 0.5),
) -> None:
    """:func:`scan_clip` of decoded frames: one :class:`Analyser` per contiguous part, in threads.

    OpenCV and numpy release the GIL, so the parts run side by side; each
    part starts with a whole-frame matte. Frees the frames as it goes.
    """
    n = len(buffered)
    workers = max(1, min(config.threads, os.cpu_count() or 1, n // config.min_part))
    bounds = np.linspace(0, n, workers + 1).round().astype(int)
    results: list = [None] * n
    done = [0]
    lock = threading.Lock()
    stop = threading.Event()

    # a part's first and last frames are filled from the frames just outside it too:
    # each part mattes that many frames more on either side, and keeps those frames
    gap = 0 if model.method == "none" else model.config.temporal_gap
    edges = {int(k) for b in bounds[1:-1] for k in range(b - gap, b + gap)}

    def part(lo: int, hi: int) -> int:
        analyse = Analyser(
            model, scale, alpha_threshold=alpha_threshold, config=config, torso_band=torso_band
        )
        first, last = max(0, lo - gap), min(n, hi + gap)
        k_out = first
        for k in range(first, last):
            if stop.is_set():
                break
            got = analyse.feed(buffered[k][1])
            if k not in edges:
                buffered[k] = (buffered[k][0], None)
            for res in got:
                if lo <= k_out < hi:
                    results[k_out] = res
                    with lock:
                        done[0] += 1
                k_out += 1
        if not stop.is_set():
            for res in analyse.finish():
                if lo <= k_out < hi:
                    results[k_out] = res
                    with lock:
                        done[0] += 1
                k_out += 1
        return analyse.full_frames

    with concurrent.futures.ThreadPoolExecutor(workers, thread_name_prefix="videoloop-matte") as pool:
        futures = [pool.submit(part, int(lo), int(hi)) for lo, hi in zip(bounds[:-1], bounds[1:])]
        try:
            pending = set(futures)
            while pending:
                _, pending = concurrent.futures.wait(pending, timeout=0.2)
                if progress is not None:
                    progress("analysing", done[0], n)
        except BaseException:  # Ctrl-C: the parts stop at their next frame
            stop.set()
            raise
        scan.full_frames = sum(f.result() for f in futures)
    for (index, _), (box, area, thumb, torso, glance) in zip(buffered, results):
        scan.frames.append(index)
        scan.boxes.append(box)
        scan.areas.append(area)
        scan.thumbs.append(thumb)
        scan.torso.append(torso)
        scan.glimpses.append(glance)
    buffered.clear()


def next_window(
    box: Box | None, previous: Box | None, shape: tuple[int, int], *, config: ScanConfig
) -> Box | None:
    """Where to matte the next frame: around `box`, grown by a margin and the last motion.

    None (the whole frame) when there is no subject, or when the window
    would cover most of the frame anyway.
    """
    if box is None:
        return None
    h, w = shape
    pad = max(config.window_min_pad, int(config.window_pad_frac * max(box.height, box.width)))
    moved = (
        (0, 0, 0, 0)
        if previous is None
        else (
            abs(box.top - previous.top),
            abs(box.left - previous.left),
            abs(box.bottom - previous.bottom),
            abs(box.right - previous.right),
        )
    )
    win = Box(
        max(0, box.top - pad - 2 * moved[0]),
        max(0, box.left - pad - 2 * moved[1]),
        min(h, box.bottom + pad + 2 * moved[2]),
        min(w, box.right + pad + 2 * moved[3]),
    )
    if win.height * win.width > config.max_window_area * h * w:
        return None
    return win
