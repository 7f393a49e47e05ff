"""CPU per frame of the ways to get a clip's frames at the analysis size (issue 15, item 1).

``python -m benchmarks.decode_paths CLIP [--size 400] [--frames 150] [--repeats 3]`` decodes
the first frames of a clip with PyAV and charges each way of turning a decoded
frame into an ``(h, w, 3)`` uint8 RGB array at the analysis size its process CPU
time (user + sys, all threads), against decoding alone:

- ``decode only``: the frames are decoded and dropped (the floor; what ``ffmpeg -f null`` does);
- ``swscale rgb24 at analysis size``: ``frame.to_ndarray(format='rgb24', width=, height=,
  interpolation='AREA')``, the decoder library's own scaler in C (what ``videoloop.source`` does);
- ``reformat to analysis size``: the same through ``frame.reformat(w, h, 'rgb24')``;
- ``full-size rgb24, then cv2.resize``: the whole frame converted, then scaled down by
  OpenCV's ``INTER_AREA`` (what a pipeline that resizes arrays itself would do);
- ``decode with slice threads``: ``thread_type='SLICE'`` instead of ``'AUTO'`` (frame threads).

CPU time is little changed by other jobs on a shared machine; wall time is printed too.
Prints min / median / max of the per-frame means over repeats.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time

import cv2


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _run(path: str, n: int, convert, thread_type: str = "AUTO") -> tuple[float, float, int]:
    import av

    c0, t0, k = _cpu(), time.perf_counter(), 0
    with av.open(path) as container:
        stream = container.streams.video[0]
        stream.thread_type = thread_type
        for frame in container.decode(stream):
            convert(frame)
            k += 1
            if k >= n:
                break
    return (_cpu() - c0) / k, (time.perf_counter() - t0) / k, k


def main(argv=None) -> int:
    from videoloop.source import _scaled_size, open_source

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("clip")
    ap.add_argument("--size", type=int, default=400, help="analysis size (longer side), px")
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    with open_source(a.clip) as src:
        w, h = src.info.width, src.info.height
    size = _scaled_size(w, h, a.size)
    ways = {
        "decode only": (lambda f: None, "AUTO"),
        "swscale rgb24 at analysis size": (
            lambda f: f.to_ndarray(format="rgb24", width=size[0], height=size[1], interpolation="AREA"),
            "AUTO",
        ),
        "reformat to analysis size": (
            lambda f: f.reformat(size[0], size[1], "rgb24", interpolation="AREA").to_ndarray(),
            "AUTO",
        ),
        "full-size rgb24, then cv2.resize": (
            lambda f: cv2.resize(f.to_ndarray(format="rgb24"), size, interpolation=cv2.INTER_AREA),
            "AUTO",
        ),
        "decode with slice threads": (lambda f: None, "SLICE"),
    }
    got: dict = {k: ([], []) for k in ways}
    for _ in range(a.repeats):
        for name, (convert, threads) in ways.items():
            cpu, wall, _ = _run(a.clip, a.frames, convert, threads)
            got[name][0].append(cpu)
            got[name][1].append(wall)
    print(
        f"{a.clip}: {w}x{h} -> {size[0]}x{size[1]}, {a.frames} frames x {a.repeats}; "
        f"load average {os.getloadavg()[0]:.1f}; ms per frame, min / median / max"
    )
    for name, (cpu, wall) in got.items():
        c = [1000 * x for x in cpu]
        t = [1000 * x for x in wall]
        print(
            f"  {name:34s} CPU {min(c):6.2f} {statistics.median(c):6.2f} {max(c):6.2f}"
            f"   wall {min(t):6.2f} {statistics.median(t):6.2f} {max(t):6.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
