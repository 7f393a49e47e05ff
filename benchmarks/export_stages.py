"""CPU time of each stage of the loop folder's export, per output frame (one thread, no pool).

``python -m benchmarks.export_stages FOLDER [--repeats 3]`` re-reads the loop
of an existing find folder (``FOLDER/report.json``) exactly as
``write_loop_folder`` does, but runs every stage in turn in the main thread
and charges the process's CPU time (``time.process_time``: it counts the
threads FFmpeg decodes in, OpenCV's and the GIF's own two) to it: decode at full
resolution, matte of the crop window, spill removal and crop, PNG encoding
(``frames.py``'s settings, and the alternatives measured), the preview
resize, and the GIF; and the same for ``find``'s default folder (no
``frames/``: the GIF from crops decoded and matted at about its own size,
``preview path``, and its seek: decoding from the keyframe before the
loop, once). CPU time, unlike wall time, is little changed by other
jobs on a shared machine. Prints ms per frame: min / median / max over
repeats of the per-frame mean.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np


def _stages(folder: Path) -> dict[str, float]:
    from videoloop.export._image import capped_size, resize_rgba
    from videoloop.export.frames import _PNG_PARAMS
    from videoloop.export.gif import write_gif
    from videoloop.export.loop_folder import PREVIEW_BACKGROUND, PREVIEW_MAX_SIZE
    from videoloop.report import load_report
    from videoloop.reread import RereadConfig, _export_crop, refit_matte
    from videoloop.source import open_source
    from videoloop.track import crop_window

    report = load_report(folder / "report.json")
    t = {}
    c0 = time.process_time()
    model = refit_matte(report, report.source.path)
    t["refit_matte (once)"] = time.process_time() - c0
    plan, boxes, pivots = report.crop_plan(), report.boxes(), report.pivots()
    wanted = list(report.loop_frames())
    cfg = RereadConfig()
    h, w = capped_size(report.report.crop.height, report.report.crop.width, PREVIEW_MAX_SIZE)
    acc = dict.fromkeys(
        [
            "decode",
            "matte+unspill+crop",
            "png (frames.py)",
            "png level 1",
            "png parallel-safe copy",
            "preview",
        ],
        0.0,
    )
    previews, n = [], 0
    with open_source(report.source.path, fps=report.source.fps) as src:
        it = src.iter_selected(wanted)
        while True:
            c0 = time.process_time()
            try:
                index, frame = next(it)
            except StopIteration:
                break
            c1 = time.process_time()
            rgba = _export_crop(model, frame, crop_window(boxes[index], plan, pivots.get(index)), cfg)
            c2 = time.process_time()
            bgra = cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGRA)
            ok, buf = cv2.imencode(".png", bgra, _PNG_PARAMS)
            c3 = time.process_time()
            ok, buf1 = cv2.imencode(".png", bgra, [cv2.IMWRITE_PNG_COMPRESSION, 1, *_PNG_PARAMS[2:]])
            c4 = time.process_time()
            np.ascontiguousarray(rgba).copy()
            c5 = time.process_time()
            previews.append(resize_rgba(rgba, h, w))
            c6 = time.process_time()
            acc["decode"] += c1 - c0
            acc["matte+unspill+crop"] += c2 - c1
            acc["png (frames.py)"] += c3 - c2
            acc["png level 1"] += c4 - c3
            acc["png parallel-safe copy"] += c5 - c4
            acc["preview"] += c6 - c5
            n += 1
    t.update({k: v / n for k, v in acc.items()})
    with tempfile.TemporaryDirectory() as tmp:
        c0 = time.process_time()
        write_gif(previews, Path(tmp) / "loop.gif", fps=report.report.fps, background=PREVIEW_BACKGROUND)
        t["gif (per frame)"] = (time.process_time() - c0) / n
    # find's default (no frames/): the GIF from crops decoded and matted at about its own size
    from videoloop.reread import _scaled_windows

    acc = dict.fromkeys(
        ["preview path: decode", "preview path: matte+unspill+crop", "preview path: resize"], 0.0
    )
    previews = []
    seek = None
    with open_source(report.source.path, fps=report.source.fps) as src:
        max_side, window_of = _scaled_windows(src, plan, boxes, pivots, PREVIEW_MAX_SIZE)
        it = src.iter_selected(wanted, max_side=max_side)
        while True:
            c0 = time.process_time()
            try:
                index, frame = next(it)
            except StopIteration:
                break
            c1 = time.process_time()
            if seek is None:
                # the first frame costs the seek: decoding from the keyframe before it
                seek = c1 - c0
                c0 = c1  # the seek has its own row
            rgba = _export_crop(model, frame, window_of(index), cfg)
            c2 = time.process_time()
            previews.append(resize_rgba(rgba, h, w))
            c3 = time.process_time()
            acc["preview path: decode"] += c1 - c0
            acc["preview path: matte+unspill+crop"] += c2 - c1
            acc["preview path: resize"] += c3 - c2
    t.update({k: v / n for k, v in acc.items()})
    t["preview path: seek (once)"] = seek or 0.0
    with tempfile.TemporaryDirectory() as tmp:
        # as the folder writes it (frames streamed, their count given)
        c0 = time.process_time()
        write_gif(
            iter(previews),
            Path(tmp) / "loop.gif",
            fps=report.report.fps,
            background=PREVIEW_BACKGROUND,
            n_frames=len(previews),
        )
        t["preview path: gif"] = (time.process_time() - c0) / n
    t["frames"] = n
    t["crop"] = f"{report.report.crop.width}x{report.report.crop.height}"
    return t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    runs = [_stages(args.folder) for _ in range(args.repeats)]
    first = runs[0]
    print(f"{args.folder}: {first['frames']} frames, crop {first['crop']}; CPU ms per frame, min/median/max")
    for key in first:
        if key in ("frames", "crop"):
            continue
        xs = [1000 * r[key] for r in runs]  # ms (per frame, or once for the "(once)" rows)
        print(f"  {key:24s} {min(xs):7.1f} {statistics.median(xs):7.1f} {max(xs):7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
