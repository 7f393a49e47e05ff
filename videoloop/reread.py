"""Re-reading a found loop's frames at full resolution as aligned, matted RGBA crops.

Every export goes through :func:`iter_loop_rgba`: it checks the source is the
report's (moved clips are found by fingerprint), fits the matte again exactly
as ``find`` did (same settings, same pilot frames, same resolution), decodes
each run of the loop in one pass, and mattes each frame in its crop window
(grown by what edge refinement reaches across), which gives exactly the
whole-frame matte's pixels. BVH reports are drawn by the mocap renderer.
"""

from __future__ import annotations

import collections
import concurrent.futures
import dataclasses
import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .errors import InputUnreadable
from .matte import MatteConfig, fit_matte
from .matte.cleanup import edge_radius
from .matte.temporal import fill_rgba, with_context
from .report import check_source
from .scan import Progress, ScanConfig
from .source import load_plate, open_source, prefetched
from .track import Box, crop_rgba, crop_window

__all__ = ["RereadConfig", "iter_loop_rgba", "refit_matte"]


@dataclasses.dataclass(frozen=True)
class RereadConfig:
    """How exports read and matte the loop's frames (speed only; the pixels never depend on it).

    Attributes
    ----------
    pad : int
        The matte looks at the crop window grown by this many pixels (and by
        the edge band's reach) rather than the whole frame.
    threads : int
        Threads matting frames beside the decoder ...
    one_at_a_time_bytes : int
        ... one thread for frames larger than this (above 4K).
    unspill_pad : int
        Pixels around the crop that spill removal looks at.
    max_window_area : float
        Matte the whole frame when the grown window would cover more than
        this fraction of it (the analysis pass's rule).
    """

    pad: int = 16
    threads: int = 2
    one_at_a_time_bytes: int = 3 * 3840 * 2160
    unspill_pad: int = 8
    max_window_area: float = ScanConfig.max_window_area


def iter_loop_rgba(
    report,
    *,
    frames=None,
    source=None,
    model=None,
    progress: Progress | None = None,
    config: RereadConfig = RereadConfig(),
    crop_side: int | None = None,
) -> Iterator[tuple[int, np.ndarray]]:
    """Re-read a loop's frames at full resolution (or smaller) as aligned RGBA crops.

    Parameters
    ----------
    report : LoopReport
        From :func:`videoloop.report.load_report` (or ``LoopReport(path=..., report=result.to_report())``).
    frames : sequence of int, optional
        Source frames to yield, in order; default the loop's.
    source : str or Path, optional
        Read from here instead of the report's source path (a moved clip).
    model : MatteModel, optional
        The fitted matte; by default it is fitted again, exactly as ``find``
        did, on the report's pilot frames.
    crop_side : int, optional
        Smaller crops, for previews: their longer side about this many pixels
        (never more than at full resolution). The frames are decoded at that
        scale by the decoder's own scaler and matted there, the crop windows
        scaled to match: a 1080p loop's crops at 360 px cost a fifth of the
        full-resolution matte. Ignored for BVH reports (drawn, not matted).

    Yields
    ------
    index : int
    rgba : (crop.height, crop.width, 4) ndarray of uint8
        Subject colours (spill removed) and alpha; transparent elsewhere.
        With ``crop_side``, ``(round(crop.height * s), round(crop.width * s), 4)``
        for the decoded frames' scale ``s``.

    Raises
    ------
    InputUnreadable
        The source is missing or differs from the one the report was made from.
    """
    path = check_source(report, source)
    if report.source.kind == "bvh":
        # imported here: the mocap package pulls in scipy (0.5 s of start-up
        # measured with -X importtime), which a video's export never needs
        from .mocap.find import iter_mocap_rgba
        from .mocap.skeletons import parse_joint_map

        roles = report.report.params.get("joint_map")
        joint_map = None if roles is None else parse_joint_map(roles, source=str(report.path))
        yield from iter_mocap_rgba(
            path, report.loop_frames() if frames is None else frames, joint_map=joint_map
        )
        return
    if model is None:
        model = refit_matte(report, path)
    plan = report.crop_plan()
    wanted = list(report.loop_frames() if frames is None else frames)
    boxes = report.boxes()
    pivots = report.pivots()  # the steady torso pivot each crop is centred on
    for index in wanted:
        if boxes.get(index) is None:
            raise InputUnreadable(report.path, f"frame {index} has no subject box in the report")

    def crops():
        # each run of the loop is decoded in one pass, a frame at a time, and
        # the frames are matted by a few threads side by side (OpenCV and
        # numpy release the GIL): at most a few full-resolution frames are
        # in memory at once, and one or two above 4K
        with open_source(path, fps=report.source.fps) as src:
            big = 3 * src.info.width * src.info.height > config.one_at_a_time_bytes
            workers = 1 if big else max(1, min(config.threads, os.cpu_count() or 1))
            max_side, window_of = _scaled_windows(src, plan, boxes, pivots, crop_side)
            # a part that blinks out of the matte for a frame is filled from the frames around
            # it, as in find's analysis pass: the frames just outside each run are read too
            gap = 0 if model.method == "none" else model.config.temporal_gap
            with_nb = with_context(wanted, {i for i, b in boxes.items() if b is not None}, gap)
            items = _matted_crops(src, [i for i, _ in with_nb], window_of, model, workers, config, max_side)
            # the decoder's thread only decodes (and hands frames to the matte): the temporal
            # fill runs in a thread of its own, so that neither waits on the other
            yield from fill_rgba(
                prefetched(items, 2), with_nb, gap=gap, colour_tol=model.config.temporal_colour
            )

    # all that runs a frame or two ahead of the caller (who is usually
    # encoding the previous frame)
    for done, item in enumerate(prefetched(crops(), 2), start=1):
        yield item
        if progress is not None:
            progress("reading loop frames", done, len(wanted))


def _scaled_windows(src, plan, boxes, pivots, crop_side: int | None):
    """``(max_side, window_of)``: the decode size and each frame's crop window at that size.

    Without ``crop_side`` (or when it is not smaller than the crop): full
    resolution (``max_side`` None) and the plan's own windows. Otherwise the
    frames are decoded with the longer side ``max_side`` and each full-size
    window is scaled to them, all of one size ``round(plan.height * fy) x
    round(plan.width * fx)``.
    """
    full = lambda index: crop_window(boxes[index], plan, (pivots or {}).get(index))  # noqa: E731
    longest = max(plan.height, plan.width)
    if crop_side is None or crop_side >= longest:
        return None, full
    w, h = src.info.width, src.info.height
    max_side = max(16, math.ceil(max(w, h) * crop_side / longest))
    a_w, a_h = src.size_for(max_side)
    fx, fy = a_w / w, a_h / h
    ch, cw = max(1, round(plan.height * fy)), max(1, round(plan.width * fx))

    def scaled(index: int) -> Box:
        win = full(index)
        top, left = int(round(win.top * fy)), int(round(win.left * fx))
        return Box(top, left, top + ch, left + cw)

    return max_side, scaled


def _matted_crops(src, wanted, window_of, model, workers: int, config: RereadConfig, max_side=None):
    """``(index, rgba)`` of each wanted frame (decoded with `max_side`), matted by `workers` threads, in order."""
    with concurrent.futures.ThreadPoolExecutor(workers, thread_name_prefix="videoloop-export") as pool:
        pending: collections.deque = collections.deque()
        for index, frame in src.iter_selected(wanted, max_side=max_side):
            pending.append((index, pool.submit(_export_crop, model, frame, window_of(index), config)))
            if len(pending) > workers:
                index, job = pending.popleft()
                yield index, job.result()
        while pending:
            index, job = pending.popleft()
            yield index, job.result()


def _export_crop(model, frame: np.ndarray, window: Box, config: RereadConfig) -> np.ndarray:
    """``crop_rgba`` of `window` (which may reach past the frame): matted and spill-free.

    The matte looks at the window grown by ``config.pad`` pixels and by what
    edge refinement reaches across, unless that is most of the frame or the
    subject reaches its edge; then at the whole frame.
    """
    h, w = frame.shape[:2]
    grow = config.pad + 2 * edge_radius((h, w), model.config.edge_frac) + 3
    region = Box(
        max(0, window.top - grow),
        max(0, window.left - grow),
        min(h, window.bottom + grow),
        min(w, window.right + grow),
    )
    alpha = None
    if (
        region.height > 0
        and region.width > 0
        and region.height * region.width <= config.max_window_area * h * w
    ):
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
    return _unspilled_crop(model, sub, alpha, moved, config.unspill_pad)


def _unspilled_crop(model, frame: np.ndarray, alpha: np.ndarray, window: Box, pad: int) -> np.ndarray:
    """``crop_rgba`` of the spill-free colours, removing spill only inside the window."""
    h, w = frame.shape[:2]
    top, left = max(0, window.top - pad), max(0, window.left - pad)
    bottom, right = min(h, window.bottom + pad), min(w, window.right + pad)
    if bottom <= top or right <= left:
        return crop_rgba(frame, alpha, window)
    colour = model.unspill(frame[top:bottom, left:right], alpha[top:bottom, left:right])
    moved = Box(window.top - top, window.left - left, window.bottom - top, window.right - left)
    return crop_rgba(colour, alpha[top:bottom, left:right], moved)


def refit_matte(report, path):
    """Fit the matte again as ``find`` did: same settings, same pilot frames, same resolution."""
    params = report.report.params
    m = dict(params.get("matte", {}))
    pilot = report.report.matte.pilot_frames
    if not pilot:
        raise InputUnreadable(report.path, "the report does not list the matte's pilot frames")
    plate = None
    if params.get("background_path"):
        # a relative plate path (a library entry's) is seen from beside the loop folder, as the clip's is
        plate_path = Path(params["background_path"])
        if not plate_path.is_absolute():
            plate_path = report.folder.parent / plate_path
        plate = load_plate(plate_path)
    # a report from before temporal consistency was analysed without it: export it the same way
    m.setdefault("temporal_gap", 0)
    # and one from before the ringing gate without it
    m.setdefault("ringing_frac", 0.0)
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
    with open_source(path, fps=report.source.fps) as src:
        samples = src.read_frames([int(i) for i in pilot], max_side=size)
        cfg = cfg.for_source(src.lossless)  # as find decided it: by the source
    return fit_matte(samples, cfg)
