"""Measured proposals for ``find``: ``python -m benchmarks.experiments [--height 1080] [--seconds 10]``.

Each experiment swaps one internal of the pipeline *in this process only*
(monkeypatching; no videoloop file is changed) and times ``find_loop``
against the unmodified pipeline on the same clip, checking that the loop
found stays the same. They are evidence for changes the pipeline's owner
may make, not features:

- ``yuv_area``: scale in swscale as yuv420p -> yuv420p (AREA) and only then
  convert to rgb24, instead of scaling and converting in one rgb24 step;
- ``analysis_size=N``: match and track at another size than the default
  400 (a FindConfig setting, no patch).

(``keyframe_pilots``, measured in the first session, is now how the
pipeline picks its pilots, so it is no longer an experiment.)
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from contextlib import ExitStack, contextmanager

from .clips import ClipSpec, ensure_clip


# ----------------------------------------------------------------- patches
@contextmanager
def _patched(obj, name, value):
    old = getattr(obj, name)
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


def _to_rgb_yuv_area(self, frame, size):
    if (frame.width, frame.height) == size:
        return frame.to_ndarray(format="rgb24")
    small = frame.reformat(format="yuv420p", width=size[0], height=size[1], interpolation="AREA")
    return small.to_ndarray(format="rgb24")


@contextmanager
def experiment(name: str):
    """Apply one experiment (or several, joined by '+') for the duration of the block."""
    import videoloop.source as source

    with ExitStack() as stack:
        for part in filter(None, name.split("+")):
            if part == "baseline" or part.startswith("analysis_size="):
                continue
            if part == "yuv_area":
                stack.enter_context(_patched(source._VideoSource, "_to_rgb", _to_rgb_yuv_area))
            else:
                raise ValueError(f"unknown experiment {part!r}")
        yield


def conversions(path: str, *, size=(640, 360), n: int = 90, repeats: int = 3) -> list[dict]:
    """ms per frame of ways to get an RGB frame at the analysis size from decoded frames.

    Frames are decoded once and kept (decode time excluded); each way is timed
    ``repeats`` times over the same frames, and compared, pixel by pixel,
    with full-size rgb24 + ``cv2.INTER_AREA`` (the reference).
    """
    import av
    import cv2
    import numpy as np

    frames = []
    with av.open(path) as c:
        s = c.streams.video[0]
        s.thread_type = "AUTO"
        for f in c.decode(s):
            frames.append(f)
            if len(frames) >= n:
                break
    w, h = size
    ways = {
        "sws rgb24 AREA (videoloop today)": lambda f: f.to_ndarray(
            format="rgb24", width=w, height=h, interpolation="AREA"
        ),
        "sws yuv420p AREA, then sws rgb24": lambda f: f.reformat(
            format="yuv420p", width=w, height=h, interpolation="AREA"
        ).to_ndarray(format="rgb24"),
        "sws yuv420p AREA, then cv2 I420->RGB": lambda f: cv2.cvtColor(
            f.to_ndarray(format="yuv420p", width=w, height=h, interpolation="AREA"), cv2.COLOR_YUV2RGB_I420
        ),
        "sws rgb24 full, then cv2.resize AREA": lambda f: cv2.resize(
            f.to_ndarray(format="rgb24"), (w, h), interpolation=cv2.INTER_AREA
        ),
        "sws rgb24 FAST_BILINEAR": lambda f: f.to_ndarray(
            format="rgb24", width=w, height=h, interpolation="FAST_BILINEAR"
        ),
        "sws rgb24 full size (no scaling)": lambda f: f.to_ndarray(format="rgb24"),
    }
    ref = [
        cv2.resize(f.to_ndarray(format="rgb24"), (w, h), interpolation=cv2.INTER_AREA).astype(np.int16)
        for f in frames[:10]
    ]
    rows = []
    for name, fn in ways.items():
        fn(frames[0])
        per = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for f in frames:
                fn(f)
            per.append((time.perf_counter() - t0) / len(frames) * 1e3)
        row = {"way": name, "ms_per_frame": per}
        if "full size" not in name:
            d = np.stack([np.abs(fn(f).astype(np.int16) - r) for f, r in zip(frames[:10], ref)])
            row.update(mean_abs_diff=float(d.mean()), max_abs_diff=int(d.max()))
        rows.append(row)
    return rows


NAMES = ("baseline", "yuv_area", "analysis_size=480", "analysis_size=320", "yuv_area+analysis_size=320")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.experiments", description=__doc__.splitlines()[0])
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--seconds", type=float, default=10)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", help="write the figures as JSON here")
    ap.add_argument(
        "--conversions",
        action="store_true",
        help="only time the ways to convert decoded frames to RGB at the analysis size",
    )
    a = ap.parse_args(argv)
    if a.conversions:
        spec = ClipSpec(a.height, a.seconds)
        path = str(ensure_clip(spec, log=lambda m: print(m, file=sys.stderr)))
        rows = conversions(path)
        print(
            f"{spec.label}: decoded frame -> RGB 640x360, ms/frame (median, min of {len(rows[0]['ms_per_frame'])}),"
            " vs full rgb24 + cv2 AREA"
        )
        for r in rows:
            diff = (
                f"mean |diff| {r['mean_abs_diff']:.2f}, max {r['max_abs_diff']}"
                if "mean_abs_diff" in r
                else ""
            )
            print(
                f"  {r['way']:<40} {statistics.median(r['ms_per_frame']):6.2f} {min(r['ms_per_frame']):6.2f}  {diff}"
            )
        if a.out:
            with open(a.out, "w") as fh:
                json.dump({"clip": spec.label, "conversions": rows}, fh, indent=1)
        return 0
    from videoloop.pipeline import FindConfig, find_loop

    from .run import _decode, is_true_cycle

    spec = ClipSpec(a.height, a.seconds)
    path = str(ensure_clip(spec, log=lambda m: print(m, file=sys.stderr)))
    times: dict[str, list[float]] = {}
    decode, info = [], {}
    names = []
    for n in NAMES:
        try:
            with experiment(n):
                pass
            names.append(n)
        except LookupError as err:
            print(f"  skipping {n}: {err}", file=sys.stderr)
    find_loop(path, FindConfig())  # warm-up (imports, caches, BLAS threads), not timed
    for r in range(a.repeats):
        decode.append(_timed(lambda: _decode(path, None)))
        order = names if r % 2 == 0 else names[::-1]  # alternate the order against drift
        for n in order:
            cfg = FindConfig()
            for part in n.split("+"):
                if part.startswith("analysis_size="):
                    cfg = FindConfig(analysis_size=int(part.split("=")[1]))
            with experiment(n):
                t0 = time.perf_counter()
                res = find_loop(path, cfg)
                times.setdefault(n, []).append(time.perf_counter() - t0)
            info[n] = {
                "timings_s": res.timings_s,
                "loop": None if res.loop is None else [res.loop.start, res.loop.stop, res.loop.length],
                "pilots": len(res.pilot_frames),
                "true_cycle": is_true_cycle(None if res.loop is None else res.loop.length),
            }
    base = times["baseline"]
    print(f"{spec.label}: decode-only {statistics.median(decode):.2f} s (n={len(decode)})")
    print(
        f"  {'experiment':<36} {'find s (median, min)':>20} {'vs baseline':>11} {'vs decode':>9}"
        "  loop, pilots, stage timings"
    )
    out = {"clip": spec.label, "decode_s": decode, "experiments": {}}
    for n in names:
        rel = statistics.median(t / b for t, b in zip(times[n], base))
        dec = statistics.median(t / d for t, d in zip(times[n], decode))
        print(
            f"  {n:<36} {statistics.median(times[n]):>7.2f} (min {min(times[n]):5.2f}) {rel:>10.2f}x {dec:>8.2f}x  "
            f"{info[n]['loop']} {'ok' if info[n]['true_cycle'] else 'WRONG'}, {info[n]['pilots']}, {info[n]['timings_s']}"
        )
        out["experiments"][n] = {
            "find_s": times[n],
            "ratio_to_baseline": rel,
            "ratio_to_decode": dec,
            **info[n],
        }
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    sys.exit(main())
