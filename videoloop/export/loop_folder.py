"""The folder ``videoloop find`` writes: ``report.json``, ``similarity.png``, ``loop.gif`` (and ``frames/``).

``frames/`` (the loop's full-resolution RGBA crops) is written on request
(``frames=True``: ``find --frames``, the library, batch runs). Without it
the GIF preview is made from frames decoded and matted at about the
preview's own size (:func:`videoloop.reread.iter_loop_rgba` ``crop_side``),
a fifth of the full-resolution matte's cost; with it, from the full-size
crops as they are written.

Everything is written into a temporary sibling and moved into place when
complete (:func:`videoloop.fsutil.atomic_dir`).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import time
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputUnreadable
from ..fsutil import atomic_dir
from ..report import GifFacts, LoopReport, Report, relative_source, write_report
from ..reread import iter_loop_rgba
from ._image import capped_size, resize_rgba
from .frames import write_frames
from .gif import write_gif
from .similarity_map import render_similarity_map

__all__ = ["write_loop_folder", "write_loop_frames", "PREVIEW_BACKGROUND", "PREVIEW_MAX_SIZE"]

PREVIEW_BACKGROUND = "#d9d9d4"
PREVIEW_MAX_SIZE = 360


def _write_png(path: Path, rgb: np.ndarray) -> None:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"could not encode {path.name}")
    path.write_bytes(buf.tobytes())


def write_loop_folder(
    result, dest, *, frames: bool = False, force: bool = False, progress=None, after=None
) -> Report:
    """Write the find folder for a result.

    Parameters
    ----------
    result : LoopResult or MocapLoopResult
        Anything with ``to_report()``, ``loop``, ``good`` and ``loop_frames()``.
    dest : str or Path
        The folder to create (e.g. ``clip.loop``).
    frames : bool
        Also write ``frames/``, the loop's full-resolution RGBA crops (a good
        loop only). The GIF is then made from them; without them, from crops
        matted at the preview's size.
    force : bool
        Replace an existing folder (only once the new one is complete).
    progress : callable(stage, done, total), optional
    after : callable(LoopReport, folder), optional
        Runs inside the temporary folder before it is moved into place (for
        further exports that must land atomically with the rest).

    Returns
    -------
    Report
        The report as written.
    """
    dest = Path(dest)
    t0 = time.perf_counter()
    report = result.to_report(files={"report": "report.json", "similarity": "similarity.png"})
    # the clip and the clean plate are never what --force replaces
    inputs = (report.source.path, report.params.get("background_path"))
    with atomic_dir(dest, force=force, inputs=inputs) as tmp:
        files = dict(report.files)
        rel = relative_source(report.source.path, dest)
        if rel is not None:
            report = report.replace(source=dataclasses.replace(report.source, relative_path=rel))
        # the heat map is drawn in a thread while the loop's frames are read (their first ones
        # wait on the decoder's seek)
        with concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="videoloop-map") as pool:
            heat_map = pool.submit(lambda: _write_png(tmp / "similarity.png", render_similarity_map(result)))
            if result.loop is not None and result.good:
                report = _write_gif_and_frames(result, report, files, tmp, frames, progress)
            heat_map.result()
        # the heat map, the GIF and the loop's frames (when asked for)
        timings = {**report.timings_s, "export": round(time.perf_counter() - t0, 4)}
        report = report.replace(timings_s=timings)
        write_report(report, tmp / "report.json")
        if after is not None:
            after(LoopReport(path=tmp / "report.json", report=report), tmp)
    return report


def _write_gif_and_frames(result, report: Report, files: dict, tmp: Path, frames: bool, progress) -> Report:
    """``loop.gif`` (and ``frames/``) of a good loop into `tmp`; the report with their facts."""

    files["gif"] = "loop.gif"
    if frames:
        files["frames"] = "frames/"
    report = report.replace(files=dict(files))
    loaded = LoopReport(path=tmp / "report.json", report=report)
    crop = report.crop
    h, w = capped_size(crop.height, crop.width, PREVIEW_MAX_SIZE)
    # the model find fitted, so that the frames need not fit it again
    model = getattr(result, "matte", None) if report.source.kind != "bvh" else None
    if frames:
        previews = []

        def frames_and_previews():
            for _, rgba in iter_loop_rgba(loaded, model=model, progress=progress):
                previews.append(resize_rgba(rgba, h, w))
                yield rgba

        write_frames(
            frames_and_previews(),
            tmp / "frames",
            name="loop",
            fps=report.fps,
            ground_line=crop.ground_line,
            pivot_x=crop.width // 2,
            source_frames=result.loop_frames(),
        )
    else:
        # decoded and matted at about the preview's size: the GIF streams from them
        previews = (
            resize_rgba(rgba, h, w)
            for _, rgba in iter_loop_rgba(loaded, model=model, progress=progress, crop_side=PREVIEW_MAX_SIZE)
        )
    gif = write_gif(
        previews,
        tmp / "loop.gif",
        fps=report.fps,
        background=PREVIEW_BACKGROUND,
        n_frames=len(loaded.loop_frames()),
    )
    report = report.replace(gif=GifFacts(gif.size_bytes, gif.width, gif.height, round(gif.duration_s, 4)))
    return report


def write_loop_frames(loaded: LoopReport, dest, *, source=None, model=None, progress=None) -> Path:
    """Write a loop folder's ``frames/`` afterwards, from its report (the loop re-read from the clip).

    For a folder ``find`` wrote without them (the library files a loop with its frames).

    Parameters
    ----------
    loaded : LoopReport
        A good loop's report (:func:`videoloop.report.load_report`).
    dest : str or Path
        The folder to create (``FOLDER/frames``); it must not exist.
    source : str or Path, optional
        Where the clip is, if not where the report says.

    Returns
    -------
    Path

    Raises
    ------
    InputUnreadable
        The report has no good loop, or its clip is missing or changed.
    """
    report = loaded.report
    if report.loop is None or not report.loop.good:
        raise InputUnreadable(loaded.path, "has no good loop, so no frames/ to make")
    frames = loaded.loop_frames()
    return write_frames(
        (rgba for _, rgba in iter_loop_rgba(loaded, source=source, model=model, progress=progress)),
        dest,
        name="loop",
        fps=report.fps,
        ground_line=report.crop.ground_line,
        pivot_x=report.crop.width // 2,
        source_frames=frames,
    )
