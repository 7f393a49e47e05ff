"""The folder ``videoloop find`` writes: ``report.json``, ``similarity.png``, ``loop.gif``, ``frames/``.

Everything is written into a temporary sibling and moved into place when
complete (:func:`videoloop.fsutil.atomic_dir`).
"""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np

from ..fsutil import atomic_dir
from ..report import LoopReport, mocap_report_dict, relative_source, report_dict, write_report
from ._image import capped_size, resize_rgba
from .frames import write_frames
from .gif import write_gif
from .similarity_map import render_similarity_map

__all__ = ["write_loop_folder", "PREVIEW_BACKGROUND", "PREVIEW_MAX_SIZE"]

PREVIEW_BACKGROUND = "#d9d9d4"
PREVIEW_MAX_SIZE = 360


def _write_png(path: Path, rgb: np.ndarray) -> None:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"could not encode {path.name}")
    path.write_bytes(buf.tobytes())


def write_loop_folder(result, dest, *, force: bool = False, progress=None, after=None) -> dict:
    """Write the find folder for a :class:`~videoloop.pipeline.LoopResult`.

    Parameters
    ----------
    result : LoopResult or MocapLoopResult
    dest : str or Path
        The folder to create (e.g. ``clip.loop``).
    force : bool
        Replace an existing folder (only once the new one is complete).
    progress : callable(stage, done, total), optional
    after : callable(report, folder), optional
        Runs inside the temporary folder before it is moved into place (for
        further exports that must land atomically with the rest).

    Returns
    -------
    dict
        The report as written.
    """
    from ..pipeline import iter_loop_rgba

    dest = Path(dest)
    t0 = time.perf_counter()
    with atomic_dir(dest, force=force) as tmp:
        files = {"report": "report.json", "similarity": "similarity.png"}
        mocap = not hasattr(result, "track")
        report = mocap_report_dict(result, files=files) if mocap else report_dict(result, files=files)
        report["timings_s"] = dict(report.get("timings_s") or {})
        rel = relative_source(report["source"]["path"], dest)
        if rel is not None:
            report["source"]["relative_path"] = rel
        _write_png(tmp / "similarity.png", render_similarity_map(result))
        if result.loop is not None and result.good:
            files["gif"] = "loop.gif"
            files["frames"] = "frames/"
            write_report(report, tmp / "report.json")
            loaded = LoopReport(path=tmp / "report.json", data=report)
            previews = []
            crop = loaded.crop_plan()
            h, w = capped_size(crop.height, crop.width, PREVIEW_MAX_SIZE)
            model = None if mocap else result.matte

            def frames_and_previews():
                for _, rgba in iter_loop_rgba(loaded, model=model, progress=progress):
                    previews.append(resize_rgba(rgba, h, w))
                    yield rgba

            write_frames(
                frames_and_previews(),
                tmp / "frames",
                name="loop",
                fps=loaded.fps,
                ground_line=crop.ground_line,
                pivot_x=crop.width // 2,
                source_frames=result.loop_frames(),
            )
            gif = write_gif(previews, tmp / "loop.gif", fps=loaded.fps, background=PREVIEW_BACKGROUND)
            report["gif"] = {
                "size_bytes": gif.size_bytes,
                "width": gif.width,
                "height": gif.height,
                "duration_s": round(gif.duration_s, 4),
            }
        # the heat map, the loop's frames and the GIF
        report["timings_s"]["export"] = round(time.perf_counter() - t0, 4)
        write_report(report, tmp / "report.json")
        if after is not None:
            after(LoopReport(path=tmp / "report.json", data=report), tmp)
    return report
