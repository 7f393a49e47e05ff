"""Does skipping the codec's deblocking filter change what ``find`` finds?

``python -m evaluation.deblock [--clips NAME ...]``

Skipping H.264's in-loop deblocking filter (``FindConfig.deblock=False``,
``skip_loop_filter=all``) saves decoding work, but the decoder's reference
frames then differ from the encoder's, so the error grows until the next
keyframe (drift). This runs ``find_loop`` both ways on H.264 clips and prints
what each found: the matte, the loop, its seam, how far the frames differ at
the analysis size, how much the boxes moved (mean and worst IoU), and the
CPU time. Clips: the shared real H.264 clips where present, the benchmark
walkers, and the synthetic footage classes of ``samples.footage`` encoded
with libx264 at crf 23 and the encoder's default keyframe interval (250
frames: one keyframe, the worst case for drift).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "video"
REAL = {
    "frostofree": SHARED / "greenscreen" / "frostofree_greenscreen.mp4",
    "cockatoo": SHARED / "classic" / "cockatoo.mp4",
}
SYNTHETIC = ("outdoor_small", "shaky", "blink", "inplace_black", "inplace_white", "feet_cut", "jumping_jack")


def _encode(frames: np.ndarray, fps: float, path: Path) -> Path:
    import av

    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=int(round(fps)))
        stream.width, stream.height = frames.shape[2] // 2 * 2, frames.shape[1] // 2 * 2
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "23", "preset": "medium"}
        for f in frames:
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(f[: stream.height, : stream.width]))
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


def _clip(name: str, tmp: Path) -> Path | None:
    if name in REAL:
        return REAL[name] if REAL[name].exists() else None
    if name.startswith("walker"):
        from benchmarks.clips import ClipSpec, ensure_clip

        mode = "cross" if name.endswith("cross") else "in_place"
        return Path(ensure_clip(ClipSpec(720, 10, mode)))
    from samples.footage import make_footage

    clip = make_footage(name)
    return _encode(clip.frames, clip.fps, tmp / f"{name}.mp4")


def _iou(a, b) -> float:
    if a is None or b is None:
        return 1.0 if a is b else 0.0
    top, left = max(a.top, b.top), max(a.left, b.left)
    bottom, right = min(a.bottom, b.bottom), min(a.right, b.right)
    inter = max(0, bottom - top) * max(0, right - left)
    union = a.height * a.width + b.height * b.width - inter
    return inter / union if union else 1.0


def _frame_gap(path: Path) -> tuple[float, float]:
    from videoloop.source import open_source

    got = {}
    for deblock in (True, False):
        with open_source(path) as src:
            src.deblock = deblock
            got[deblock] = dict(src.iter_frames(max_side=400))
    d = [np.abs(got[True][i].astype(np.int16) - got[False][i]).mean() for i in got[True]]
    return float(np.mean(d)), float(np.max(d))


def main(argv=None) -> int:
    from videoloop.pipeline import FindConfig, find_loop
    from videoloop.scan import ScanConfig

    ap = argparse.ArgumentParser(prog="python -m evaluation.deblock", description=__doc__.splitlines()[0])
    ap.add_argument("--clips", nargs="*", default=[*REAL, "walker", "walker_cross", *SYNTHETIC])
    a = ap.parse_args(argv)
    print(
        "clip           matte       loop (deblocked)      loop (skipped)        frames |d| mean/worst  "
        "box IoU mean/min  CPU s deblocked/skipped"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.clips:
            path = _clip(name, Path(tmp))
            if path is None:
                print(f"{name:14s} skipped (not present)")
                continue
            res, cpu = {}, {}
            for deblock in (True, False):
                t = time.process_time()
                # streamed (never kept from the pilots' decode, which always deblocks), so that
                # False skips the filter for the whole analysis pass whatever the clip
                res[deblock] = find_loop(
                    path, FindConfig(deblock=deblock, scan=ScanConfig(keep_clip_bytes=0))
                )
                cpu[deblock] = time.process_time() - t

            def loop(r):
                b = r.loop
                return "none" if b is None else f"{b.start}+{b.length} seam {b.seam_ratio:.2f}"

            ious = [_iou(x, y) for x, y in zip(res[True].track.boxes, res[False].track.boxes)]
            mean_d, worst_d = _frame_gap(path)
            methods = {r.matte.method for r in res.values()}
            print(
                f"{name:14s} {'/'.join(sorted(methods)):11s} {loop(res[True]):21s} {loop(res[False]):21s} "
                f"{mean_d:5.2f}/{worst_d:5.2f}            {np.mean(ious):.3f}/{np.min(ious):.3f}      "
                f"{cpu[True]:.1f}/{cpu[False]:.1f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
