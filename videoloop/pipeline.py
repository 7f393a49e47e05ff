"""``find_loop``: source -> matte -> track -> features -> similarity -> loop.

The clip is read twice at most, and never held at full resolution:

1. a few *pilot* frames spread over the clip (keyframes, each decoded once)
   fit the matte (key colour or background) and estimate the subject's size;
   a short clip with too few keyframes for that is decoded once instead and
   kept at the analysis size;
2. one pass at the analysis resolution (``analysis_size``, the longer side),
   streamed with the decoder a few frames ahead in a thread, mattes each
   frame in a window around the subject's last box (the whole frame when
   anything may lie outside it), finds the subject's box and keeps a small
   premultiplied thumbnail of it (a few KB per frame);
3. after the pass, one crop plan aligns every thumbnail (feet on the ground
   line, centre line fixed) into feature vectors; distances, the diagonal
   filter and loop selection run on those.

Memory grows with the clip's length only through the thumbnails, the
features and the banded distance matrix (``N * max_length`` floats).
Exports re-read just the loop's frames at full resolution, one at a time,
matting each in its crop window (:func:`iter_loop_rgba`).
"""

from __future__ import annotations

import collections
import concurrent.futures
import dataclasses
import os
import threading
import time
from collections.abc import Callable, Iterator

import numpy as np

from .errors import InputUnreadable, NoLoopFound, NoSubjectFound
from .loop import (
    CompoundLoop,
    LoopCandidate,
    LoopConfig,
    PeriodEstimate,
    Selection,
    compound_loop,
    primitive_loops,
    select_loop,
)
from .matte import MatteConfig, fit_matte
from .matte.cleanup import edge_radius
from .similarity import (
    FeatureConfig,
    assemble_features,
    banded_distances,
    default_sigma,
    dense_to_lags,
    distance_matrix,
    filter_diagonals,
    filter_lags,
    thumbnail,
    transition_probabilities,
)
from .source import VideoInfo, open_source, prefetched
from .track import (
    Box,
    CropPlan,
    Track,
    TrackConfig,
    box_from_alpha,
    crop_rgba,
    crop_window,
    make_track,
    plan_crop,
)

__all__ = ["FindConfig", "LoopResult", "find_loop", "iter_loop_rgba", "Progress"]

Progress = Callable[[str, int, int], None]

#: Pixels around the subject's box that spill removal looks at.
_UNSPILL_PAD = 8

#: The streaming pass mattes a window around the last box, grown by this
#: fraction of the box's longer side (at least ``_ROI_MIN_PAD`` pixels) ...
_ROI_PAD_FRAC = 0.2
_ROI_MIN_PAD = 12
#: ... the whole frame every this many frames (a subject entering elsewhere
#: is found within that many) ...
_ROI_FULL_EVERY = 15
#: ... and the whole frame whenever the window would cover more than this
#: fraction of it.
_ROI_MAX_AREA = 0.6

#: A clip with too few keyframes to reach the pilot frames cheaply is
#: decoded once and kept at the analysis size when it fits in this many bytes.
_BUFFER_BYTES = 192 * 1024 * 1024
#: Threads that analyse a kept clip side by side, each given at least
#: ``_MIN_PART`` consecutive frames.
_SCAN_THREADS = 4
_MIN_PART = 30

#: Exports matte the crop window grown by this many pixels (and the edge
#: band's reach), not the whole frame, in this many threads ...
_EXPORT_PAD = 16
_EXPORT_THREADS = 2
#: ... one thread for frames larger than this (above 4K).
_EXPORT_ONE_AT_A_TIME_BYTES = 3 * 3840 * 2160

#: Features larger than this are stored as float16 (distances still in float32).
_FLOAT16_ABOVE_BYTES = 256 * 1024 * 1024


@dataclasses.dataclass(frozen=True)
class FindConfig:
    """Everything that shapes a ``find`` run (recorded in the report's ``params``).

    Attributes
    ----------
    matte : MatteConfig
    track : TrackConfig
    features : FeatureConfig
    loop : LoopConfig
    fps : float, optional
        Override the clip's frame rate (image sequences need it).
    start, end : int, optional
        First and last frame (inclusive, 0-based) to analyse.
    analysis_size : int
        Longer side, in pixels, at which frames are matted and tracked.
    margin_frac : float
        Crop margin around the largest box, as a fraction of its height.
    align : {'feet', 'floor'}
        Crop alignment: box bottom on the ground line (thesis), or the floor
        fixed (for hops and jumps).
    filter_m : int
        Diagonal filter half-width m (2m taps); 0 disables it.
    sigma : float, optional
        Transition-probability sigma; default a small multiple of the mean D'.
    dense_limit : int
        Clips with more usable frames than this use the banded distances.
    pilot_frames : int
        Frames sampled to fit the matte.
    background_path : str, optional
        The clean plate's path, for the report (the plate itself is in
        ``matte.background``).
    compound_length : int, optional
        Also build a compound loop (several primitive loops played as one)
        of this many frames; exports then use its play order.
    """

    matte: MatteConfig = MatteConfig()
    track: TrackConfig = TrackConfig()
    features: FeatureConfig = FeatureConfig()
    loop: LoopConfig = LoopConfig()
    fps: float | None = None
    start: int | None = None
    end: int | None = None
    analysis_size: int = 400
    margin_frac: float = 0.08
    align: str = "feet"
    filter_m: int = 2
    sigma: float | None = None
    dense_limit: int = 1500
    pilot_frames: int = 40
    background_path: str | None = None
    compound_length: int | None = None

    def __post_init__(self):
        if not 64 <= self.analysis_size <= 8192:
            raise ValueError(f"analysis_size must be in 64..8192, got {self.analysis_size!r}")
        if not 0 <= self.filter_m <= 8:
            raise ValueError(f"filter_m must be in 0..8, got {self.filter_m!r}")
        if self.align not in ("feet", "floor"):
            raise ValueError(f"align must be 'feet' or 'floor', got {self.align!r}")
        if self.sigma is not None and not self.sigma > 0:
            raise ValueError(f"sigma must be positive, got {self.sigma!r}")
        if self.compound_length is not None and self.compound_length < 2:
            raise ValueError(f"compound_length must be >= 2, got {self.compound_length!r}")
        if self.pilot_frames < 3:
            raise ValueError(f"pilot_frames must be >= 3, got {self.pilot_frames!r}")

    def params(self) -> dict:
        """JSON-able record of the settings (the plate by path only)."""
        matte = {
            f.name: getattr(self.matte, f.name)
            for f in dataclasses.fields(self.matte)
            if f.name != "background"
        }
        return {
            "matte": _jsonable(matte),
            "track": dataclasses.asdict(self.track),
            "features": dataclasses.asdict(self.features),
            "loop": dataclasses.asdict(self.loop),
            "fps": self.fps,
            "start": self.start,
            "end": self.end,
            "analysis_size": self.analysis_size,
            "margin_frac": self.margin_frac,
            "align": self.align,
            "filter_m": self.filter_m,
            "sigma": self.sigma,
            "dense_limit": self.dense_limit,
            "pilot_frames": self.pilot_frames,
            "background_path": self.background_path,
            "compound_length": self.compound_length,
        }


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


@dataclasses.dataclass(frozen=True)
class LoopResult:
    """What ``find_loop`` found.

    Attributes
    ----------
    info : VideoInfo
    decoded_frames : int
        Frames actually decoded in the analysed range.
    loop : LoopCandidate or None
        The best loop (None when no candidate fits the limits).
    good : bool
        Whether its seam ratio is within ``max_seam``.
    selection : Selection
    track : Track
        Full-resolution boxes, usable frames, ground speed.
    crop : CropPlan
        Full-resolution crop.
    matte : MatteModel
    frames : (N,) ndarray of int
        Source index of each analysed frame (row of the distance matrices).
    dp : (N, N) ndarray of float32 or None
        Filtered distances, dense (short clips only).
    dp_lags : (N, L + 1) ndarray of float32
        Filtered distances in lag form.
    sigma : float
    timings_s : dict
        Seconds per stage: ``pilot_and_fit``, ``decode_kept`` (a short clip
        decoded once for its pilots and kept), ``decode_wait`` (the analysis
        waiting on the decoder), ``matte_track_thumbnails``, ``features``,
        ``distances``, ``selection`` and ``total``.
    config : FindConfig
    pilot_frames : tuple of int
        The frames the matte was fitted on (exports refit it from them).
    compound : CompoundLoop or None
        With ``config.compound_length``: the compound loop.
    """

    info: VideoInfo
    decoded_frames: int
    loop: LoopCandidate | None
    good: bool
    selection: Selection
    track: Track
    crop: CropPlan
    matte: object
    frames: np.ndarray
    dp: np.ndarray | None
    dp_lags: np.ndarray
    sigma: float
    timings_s: dict
    config: FindConfig
    pilot_frames: tuple[int, ...] = ()
    compound: CompoundLoop | None = None

    @property
    def period(self) -> PeriodEstimate | None:
        return self.selection.period

    def loop_frames(self) -> list[int]:
        """Source indices of the loop, in play order (the compound loop's when there is one)."""
        if self.compound is not None:
            return list(self.compound.frames)
        if self.loop is None:
            return []
        return list(range(self.loop.start, self.loop.stop + 1))

    def probabilities(self) -> np.ndarray | None:
        """Transition probabilities P from D' (dense clips only)."""
        if self.dp is None:
            return None
        return transition_probabilities(self.dp, sigma=self.sigma)


def _scale_box(box: Box | None, factor: float, size: tuple[int, int]) -> Box | None:
    if box is None:
        return None
    b = box.scaled(factor)
    w, h = size
    return Box(max(0, b.top), max(0, b.left), min(h, b.bottom), min(w, b.right))


def find_loop(source, config: FindConfig = FindConfig(), *, progress: Progress | None = None) -> LoopResult:
    """Find the best seamless cycle in a clip.

    Parameters
    ----------
    source : str or Path
        A video, GIF, image folder or pattern (see :func:`videoloop.source.open_source`).
    config : FindConfig
    progress : callable(stage, done, total), optional
        Called as frames are analysed.

    Returns
    -------
    LoopResult
        Also when the best loop is not good (``result.good`` is False).

    Raises
    ------
    InputUnreadable
        Not a video, corrupt, no frames.
    NoSubjectFound
        Nothing matted, or the subject never whole and in view.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    with open_source(source, fps=config.fps, start=config.start, end=config.end) as src:
        info = src.info
        a_w, a_h = src.size_for(config.analysis_size)
        model, pilot_idx, scale, buffered = _fit_on_pilot(src, config, timings)
        timings["pilot_and_fit"] = time.perf_counter() - t0 - timings.get("decode_kept", 0.0)
        scan = _scan(src, model, scale, config, progress, timings, buffered)
    if not scan.frames:
        raise InputUnreadable(info.path, "no frame could be decoded")
    decoded = len(scan.frames)

    t2 = time.perf_counter()
    track_cfg = config.track
    if model.method == "none":  # the whole frame is the subject: it always touches the edge
        track_cfg = dataclasses.replace(track_cfg, require_inside=False)
    track_a = make_track(scan.frames, scan.boxes, scan.areas, frame_size=(a_w, a_h), config=track_cfg)
    _require_subject(track_a, decoded)
    to_full = info.width / a_w
    track = Track(
        frames=track_a.frames,
        boxes=tuple(_scale_box(b, to_full, (info.width, info.height)) for b in track_a.boxes),
        usable=track_a.usable,
        reasons=track_a.reasons,
        ground_speed_px=track_a.ground_speed_px * to_full,
        frame_size=(info.width, info.height),
    )
    crop = plan_crop(track, margin_frac=config.margin_frac, align=config.align)
    features = _features(scan.thumbs, track_a, scale, config)
    timings["features"] = time.perf_counter() - t2

    t3 = time.perf_counter()
    _, hi = config.loop.length_limits(info.fps, decoded)
    dp, dp_lags = _filtered_distances(features, track.usable, max_lag=max(2, hi + 1), config=config)
    sigma = (
        config.sigma
        if config.sigma is not None
        else (default_sigma(dp) if dp is not None else default_sigma(dp_lags[:, 1:]))
    )
    timings["distances"] = time.perf_counter() - t3

    t4 = time.perf_counter()
    # rows are consecutive source frames from the first analysed one
    sel = _offset_selection(select_loop(dp_lags, fps=info.fps, config=config.loop), scan.frames[0])
    if info.kind == "gif" and not sel.good:
        sel = _whole_gif_loop(features, track.usable, scan.frames, sel, config) or sel
    compound = None
    if config.compound_length is not None:
        compound = _compound(dp_lags, sel, scan.frames[0], config)
    timings["selection"] = time.perf_counter() - t4
    timings["total"] = time.perf_counter() - t0
    return LoopResult(
        info=info,
        decoded_frames=decoded,
        loop=sel.best,
        good=sel.good if compound is None else bool(compound.worst_seam_ratio <= config.loop.max_seam),
        selection=sel,
        compound=compound,
        track=track,
        crop=crop,
        matte=model,
        frames=np.asarray(scan.frames),
        dp=dp,
        dp_lags=dp_lags,
        sigma=float(sigma),
        timings_s={k: round(v, 4) for k, v in timings.items()},
        config=config,
        pilot_frames=tuple(int(i) for i in pilot_idx),
    )


def _fit_on_pilot(src, config: FindConfig, timings: dict | None = None):
    """Fit the matte on pilot frames; pick the feature scale from their largest subject.

    Returns the model, the pilot indices, the feature scale, and the whole
    clip at the analysis size when reaching the pilots meant decoding all of
    it anyway (see :func:`_pilot_frames`), else None.
    """
    a_w, a_h = src.size_for(config.analysis_size)
    got, buffered = _pilot_frames(src, config, {} if timings is None else timings)
    if not got:
        raise InputUnreadable(src.info.path, "no frame could be decoded")
    pilot_idx = sorted(got)
    pilot = np.stack([got[i] for i in pilot_idx])
    # the plate stays at its own size: the matte checks its aspect and uses it
    # sharp at export's full resolution
    model = fit_matte(pilot, config.matte)
    boxes = [box_from_alpha(a, threshold=config.track.alpha_threshold)[0] for a in model.alpha_batch(pilot)]
    sizes = [(b.width, b.height) for b in boxes if b is not None]
    grow = 1 + 2 * config.margin_frac
    est = max(max(s[0] for s in sizes), max(s[1] for s in sizes)) * grow if sizes else max(a_w, a_h)
    # never upscale: tiny frames give tiny features
    return model, pilot_idx, min(1.0, config.features.size / max(est, 1.0)), buffered


def _pilot_frames(src, config: FindConfig, timings: dict):
    """The pilot frames, and the decoded clip when that was the way to them.

    Keyframes near evenly spaced positions cost one keyframe decode each. A
    clip with too few keyframes has to be decoded up to each pilot; when the
    whole clip fits in ``_BUFFER_BYTES`` at the analysis size it is decoded
    once and kept, so the analysis does not decode it a second time.
    """
    k, size = config.pilot_frames, config.analysis_size
    got = src.keyframe_samples(k, max_side=size)
    if len(got) >= src.enough_samples(k):
        return got, None
    a_w, a_h = src.size_for(size)
    if len(src.indices) * a_w * a_h * 3 > _BUFFER_BYTES:
        return src.read_available(src.spread_indices(k), max_side=size), None
    t0 = time.perf_counter()
    buffered = list(src.iter_frames(max_side=size, prefetch=8))
    timings["decode_kept"] = time.perf_counter() - t0
    wanted = set(src.spread_indices(k))
    return {i: f for i, f in buffered if i in wanted}, buffered


@dataclasses.dataclass
class _Scan:
    frames: list
    boxes: list
    areas: list
    thumbs: list
    full_frames: int = 0


class _Analyser:
    """Matte, box and thumbnail of consecutive frames, one after another.

    The matte looks only at a window around where the subject was (see
    :func:`_next_window`). It looks at the whole frame every
    ``_ROI_FULL_EVERY`` frames, after a frame with no subject, whenever the
    subject reaches the window's edge, and whenever a coarse look at the
    whole frame sees something outside the window: so the boxes are those a
    whole-frame matte gives.
    """

    _TO_BYTES = np.array([1, 1, 1, 255], np.float32)

    def __init__(self, model, scale: float, config: FindConfig):
        self.model, self.scale = model, scale
        self.threshold = config.track.alpha_threshold
        self.window: Box | None = None
        self.previous: Box | None = None
        self.since_full = 0
        self.full_frames = 0

    def __call__(self, frame: np.ndarray):
        """``(box, area, thumbnail)`` of the next frame; box and thumbnail None without a subject."""
        model = self.model
        h, w = frame.shape[:2]
        window, alpha = self.window, None
        if (
            window is not None
            and self.since_full < _ROI_FULL_EVERY
            and not model.anything_outside(frame, window)
        ):
            alpha = model.alpha_in(frame, window)
            if not model.window_is_clear(alpha, window, (h, w)):
                alpha = None
        if alpha is None:
            window, self.since_full = Box(0, 0, h, w), 0
            alpha = model.alpha(frame)
            self.full_frames += 1
        self.since_full += 1
        sub_box, area = box_from_alpha(alpha, threshold=self.threshold)
        box = thumb = None
        if sub_box is not None:
            box = Box(
                sub_box.top + window.top,
                sub_box.left + window.left,
                sub_box.bottom + window.top,
                sub_box.right + window.left,
            )
            inner = (slice(sub_box.top, sub_box.bottom), slice(sub_box.left, sub_box.right))
            sub_alpha = alpha[inner]
            colour = model.premultiplied(frame[box.top : box.bottom, box.left : box.right], sub_alpha)
            t = thumbnail(
                colour, sub_alpha, Box(0, 0, box.height, box.width), scale=self.scale, premultiplied=True
            )
            thumb = np.clip(t * self._TO_BYTES + 0.5, 0, 255).astype(np.uint8)
        self.window = _next_window(box, self.previous, (h, w))
        self.previous = box
        return box, area, thumb


def _scan(src, model, scale: float, config: FindConfig, progress, timings, buffered=None) -> _Scan:
    """The analysis pass: matte, box and a small premultiplied thumbnail per frame.

    Streams the clip, decoding ahead in a thread; or, given the clip already
    decoded (`buffered`), analyses contiguous parts of it in parallel.
    """
    scan = _Scan([], [], [], [])
    total = len(src.indices) if buffered is None else len(buffered)
    t1 = time.perf_counter()
    if buffered is not None:
        _scan_buffered(buffered, model, scale, config, progress, scan)
        timings["decode_wait"] = 0.0
        timings["matte_track_thumbnails"] = time.perf_counter() - t1
        return scan
    busy = 0.0
    analyse = _Analyser(model, scale, config)
    for index, frame in src.iter_frames(max_side=config.analysis_size, prefetch=8):
        tm = time.perf_counter()
        box, area, thumb = analyse(frame)
        busy += time.perf_counter() - tm
        scan.frames.append(index)
        scan.boxes.append(box)
        scan.areas.append(area)
        scan.thumbs.append(thumb)
        if progress is not None and (len(scan.frames) % 25 == 0 or len(scan.frames) == total):
            progress("analysing", len(scan.frames), total)
    scan.full_frames = analyse.full_frames
    timings["decode_wait"] = time.perf_counter() - t1 - busy
    timings["matte_track_thumbnails"] = busy
    return scan


def _scan_buffered(buffered: list, model, scale: float, config: FindConfig, progress, scan: _Scan) -> None:
    """:func:`_scan` of decoded frames: one :class:`_Analyser` per contiguous part, in threads.

    OpenCV and numpy release the GIL, so the parts run side by side; each
    part starts with a whole-frame matte. Frees the frames as it goes.
    """
    n = len(buffered)
    workers = max(1, min(_SCAN_THREADS, os.cpu_count() or 1, n // _MIN_PART))
    bounds = np.linspace(0, n, workers + 1).round().astype(int)
    results: list = [None] * n
    done = [0]
    lock = threading.Lock()
    stop = threading.Event()

    def part(lo: int, hi: int) -> int:
        analyse = _Analyser(model, scale, config)
        for k in range(lo, hi):
            if stop.is_set():
                break
            results[k] = analyse(buffered[k][1])
            buffered[k] = (buffered[k][0], None)
            with lock:
                done[0] += 1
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
    for (index, _), (box, area, thumb) in zip(buffered, results):
        scan.frames.append(index)
        scan.boxes.append(box)
        scan.areas.append(area)
        scan.thumbs.append(thumb)
    buffered.clear()


def _next_window(box: Box | None, previous: Box | None, shape: tuple[int, int]) -> Box | None:
    """Where to matte the next frame: around `box`, grown by a margin and the last motion.

    None (the whole frame) when there is no subject, or when the window
    would cover most of the frame anyway.
    """
    if box is None:
        return None
    h, w = shape
    pad = max(_ROI_MIN_PAD, int(_ROI_PAD_FRAC * max(box.height, box.width)))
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
    if win.height * win.width > _ROI_MAX_AREA * h * w:
        return None
    return win


def _require_subject(track: Track, decoded: int) -> None:
    if track.usable.any():
        return
    if all(r in ("missing", "small") for r in track.reasons):
        raise NoSubjectFound(decoded, "no subject found")
    raise NoSubjectFound(decoded, "the subject is never whole and in view (it always touches the frame edge)")


def _features(thumbs: list, track_a: Track, scale: float, config: FindConfig) -> np.ndarray:
    """Every thumbnail placed on one aligned canvas (feet on the ground line), flattened.

    Empties ``thumbs`` as it goes.
    """
    plan_a = plan_crop(track_a, margin_frac=config.margin_frac, align=config.align)
    canvas = (max(1, int(round(plan_a.width * scale))), max(1, int(round(plan_a.height * scale))))
    placements = []
    for box in track_a.boxes:
        if box is None:
            placements.append((0, 0))
            continue
        win = crop_window(box, plan_a)
        placements.append(
            (int(round((box.top - win.top) * scale)), int(round((box.left - win.left) * scale)))
        )
    to_unit = np.array([1, 1, 1, 1 / 255.0], np.float32)

    def patches():
        # each thumbnail is freed once placed, so thumbnails and features never
        # both sit in memory in full
        for k in range(len(thumbs)):
            t, thumbs[k] = thumbs[k], None
            yield None if t is None else t.astype(np.float32) * to_unit

    d = canvas[0] * canvas[1] * (3 if config.features.colour else 1)
    # long clips: float16 halves the memory; distances are computed in float32 blocks
    dtype = np.float16 if len(thumbs) * d * 4 > _FLOAT16_ABOVE_BYTES else np.float32
    return assemble_features(
        patches(), placements, canvas_size=canvas, config=config.features, n=len(thumbs), dtype=dtype
    )


def _filtered_distances(features, usable, *, max_lag: int, config: FindConfig):
    """D' dense (short clips, for the heat map too) or banded, and always in lag form."""
    if len(features) <= config.dense_limit:
        dp = filter_diagonals(distance_matrix(features, valid=usable), m=config.filter_m)
        return dp, dense_to_lags(dp, max_lag=max_lag)
    return None, filter_lags(banded_distances(features, max_lag=max_lag, valid=usable), m=config.filter_m)


def _whole_gif_loop(features, usable, frames, sel: Selection, config: FindConfig) -> Selection | None:
    """A GIF is made to loop: when no loop inside it is good, try the whole clip as the cycle.

    Its seam is the jump from the last frame back to the first, compared with
    the ordinary steps between consecutive frames: a GIF that already is one
    seamless cycle, such as Muybridge's 11-frame gallop, scores about 1.0.
    """
    n = len(frames)
    if n < 3 or not np.all(usable) or frames[-1] - frames[0] != n - 1 or n > config.dense_limit:
        return None
    d = distance_matrix(features)
    i = np.arange(n)
    # unfiltered: a filter window across the seam would dilute the jump with
    # the ordinary steps around it
    steps = d[i, (i + 1) % n]
    typical = float(np.median(steps[:-1]))
    if not typical > 0:
        return None
    seam = float(steps[-1])
    ratio = seam / typical
    cand = LoopCandidate(int(frames[0]), int(frames[-1]), n, seam, ratio, "the whole clip (a GIF that loops)")
    if ratio > config.loop.max_seam:
        return None
    period = sel.period
    if period is not None:
        period = dataclasses.replace(
            period,
            choice=period.choice
            + (
                f"; no loop inside the clip is good ({sel.verdict}), but the GIF loops as a whole: "
                f"its last-to-first jump is {ratio:.2f} ordinary steps"
            ),
        )
    return dataclasses.replace(
        sel,
        best=cand,
        good=True,
        period=period,
        alternatives=tuple(c for c in (sel.best, *sel.alternatives) if c is not None)[
            : config.loop.alternatives
        ],
        verdict="",
    )


def _compound(dp_lags, sel: Selection, first: int, config: FindConfig) -> CompoundLoop:
    lo, hi = sel.length_limits
    prims = [
        dataclasses.replace(c, start=c.start + first, stop=c.stop + first)
        for c in primitive_loops(dp_lags, min_length=lo, max_length=hi)
    ]
    compound = compound_loop(prims, length=config.compound_length)
    if compound is None:
        raise NoLoopFound(
            None,
            config.loop.max_seam,
            f"no compound loop of {config.compound_length} frames can be built from the "
            f"cheapest primitive loops",
        )
    return compound


def _offset_selection(sel: Selection, first: int) -> Selection:
    if first == 0:
        return sel

    def move(c: LoopCandidate | None):
        if c is None:
            return None
        return dataclasses.replace(c, start=c.start + first, stop=c.stop + first)

    return dataclasses.replace(
        sel, best=move(sel.best), alternatives=tuple(move(c) for c in sel.alternatives)
    )


def iter_loop_rgba(
    report, *, frames=None, source=None, model=None, progress: Progress | None = None
) -> Iterator[tuple[int, np.ndarray]]:
    """Re-read a loop's frames at full resolution as aligned RGBA crops.

    Parameters
    ----------
    report : LoopReport
        From :func:`videoloop.report.load_report` (or ``LoopReport(path=..., data=report_dict(result))``).
    frames : sequence of int, optional
        Source frames to yield, in order; default the loop's.
    source : str or Path, optional
        Read from here instead of the report's source path (a moved clip).
    model : MatteModel, optional
        The fitted matte; by default it is fitted again, exactly as ``find``
        did, on the report's pilot frames.

    Yields
    ------
    index : int
    rgba : (crop.height, crop.width, 4) ndarray of uint8
        Subject colours (spill removed) and alpha; transparent elsewhere.

    Raises
    ------
    InputUnreadable
        The source is missing or differs from the one the report was made from.
    """
    from .report import check_source

    path = check_source(report, source)
    if report.source.get("kind") == "bvh":
        from .mocap.find import iter_mocap_rgba

        yield from iter_mocap_rgba(path, report.loop_frames() if frames is None else frames)
        return
    if model is None:
        model = refit_matte(report, path)
    plan = report.crop_plan()
    wanted = list(report.loop_frames() if frames is None else frames)
    boxes = report.boxes()
    for index in wanted:
        if boxes.get(index) is None:
            raise InputUnreadable(report.path, f"frame {index} has no subject box in the report")

    def crops():
        # each run of the loop is decoded in one pass, a frame at a time, and
        # the frames are matted by a few threads side by side (OpenCV and
        # numpy release the GIL): at most a few full-resolution frames are
        # in memory at once, and one or two above 4K
        with open_source(path, fps=report.source.get("fps")) as src:
            big = 3 * src.info.width * src.info.height > _EXPORT_ONE_AT_A_TIME_BYTES
            workers = 1 if big else max(1, min(_EXPORT_THREADS, os.cpu_count() or 1))
            yield from _matted_crops(src, wanted, boxes, plan, model, workers)

    # all that runs a frame or two ahead of the caller (who is usually
    # encoding the previous frame)
    for done, item in enumerate(prefetched(crops(), 2), start=1):
        yield item
        if progress is not None:
            progress("reading loop frames", done, len(wanted))


def _matted_crops(src, wanted, boxes, plan, model, workers: int):
    """``(index, rgba)`` of each wanted frame, matted by `workers` threads, in order."""
    with concurrent.futures.ThreadPoolExecutor(workers, thread_name_prefix="videoloop-export") as pool:
        pending: collections.deque = collections.deque()
        for index, frame in src.iter_selected(wanted):
            pending.append((index, pool.submit(_export_crop, model, frame, crop_window(boxes[index], plan))))
            if len(pending) > workers:
                index, job = pending.popleft()
                yield index, job.result()
        while pending:
            index, job = pending.popleft()
            yield index, job.result()


def _export_crop(model, frame: np.ndarray, window: Box) -> np.ndarray:
    """``crop_rgba`` of `window` (which may reach past the frame): matted and spill-free.

    The matte looks at the window grown by ``_EXPORT_PAD`` pixels and by what
    edge refinement reaches across, unless that is most of the frame or the
    subject reaches its edge; then at the whole frame.
    """
    h, w = frame.shape[:2]
    grow = _EXPORT_PAD + 2 * edge_radius((h, w), model.config.edge_frac) + 3
    region = Box(
        max(0, window.top - grow),
        max(0, window.left - grow),
        min(h, window.bottom + grow),
        min(w, window.right + grow),
    )
    alpha = None
    if region.height > 0 and region.width > 0 and region.height * region.width <= _ROI_MAX_AREA * h * w:
        alpha = model.alpha_in(frame, region)
        if not model.window_is_clear(alpha, region, (h, w)):
            alpha = None
    if alpha is None:
        region, alpha = Box(0, 0, h, w), model.alpha(frame)
    sub = frame[region.top : region.bottom, region.left : region.right]
    moved = Box(
        window.top - region.top,
        window.left - region.left,
        window.bottom - region.top,
        window.right - region.left,
    )
    return _unspilled_crop(model, sub, alpha, moved)


def _unspilled_crop(model, frame: np.ndarray, alpha: np.ndarray, window: Box) -> np.ndarray:
    """``crop_rgba`` of the spill-free colours, removing spill only inside the window."""
    h, w = frame.shape[:2]
    top, left = max(0, window.top - _UNSPILL_PAD), max(0, window.left - _UNSPILL_PAD)
    bottom, right = min(h, window.bottom + _UNSPILL_PAD), min(w, window.right + _UNSPILL_PAD)
    if bottom <= top or right <= left:
        return crop_rgba(frame, alpha, window)
    colour = model.unspill(frame[top:bottom, left:right], alpha[top:bottom, left:right])
    moved = Box(window.top - top, window.left - left, window.bottom - top, window.right - left)
    return crop_rgba(colour, alpha[top:bottom, left:right], moved)


def refit_matte(report, path):
    """Fit the matte again as ``find`` did: same settings, same pilot frames, same resolution."""
    from .source import load_plate

    params = report.data["params"]
    m = dict(params.get("matte", {}))
    pilot = report.data["matte"].get("pilot_frames")
    if not pilot:
        raise InputUnreadable(report.path, "the report does not list the matte's pilot frames")
    plate = None
    if params.get("background_path"):
        plate = load_plate(params["background_path"])
    try:
        if isinstance(m.get("key"), list):
            m["key"] = tuple(m["key"])
        cfg = MatteConfig(
            **{k: v for k, v in m.items() if k in {f.name for f in dataclasses.fields(MatteConfig)}},
            background=plate,
        )
        size = int(params["analysis_size"])
    except (TypeError, ValueError, KeyError) as err:
        raise InputUnreadable(report.path, f"the report's matte settings are damaged ({err})") from err
    with open_source(path, fps=report.source.get("fps")) as src:
        samples = src.read_frames([int(i) for i in pilot], max_side=size)
    return fit_matte(samples, cfg)


def thesis_line(total_frames: int, loop: LoopCandidate) -> str:
    """The thesis' summary: ``Total frames: 131, best frames: 88-55, range: 33``.

    The thesis names a loop by its transition, from the last frame back to the
    first, and its range as their difference.

    >>> thesis_line(131, LoopCandidate(55, 88, 34, 1.0, 0.9))
    'Total frames: 131, best frames: 88-55, range: 33'
    """
    return f"Total frames: {total_frames}, best frames: {loop.stop}-{loop.start}, range: {loop.stop - loop.start}"
