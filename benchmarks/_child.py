"""One measured job in a fresh process (the parent reads its peak RSS).

``python -m benchmarks._child find CLIP`` or
``python -m benchmarks._child moviepy CLIP --window S --threshold T --min-span S``
prints one JSON line: the finder's own wall time (imports excluded), the RSS
after imports, and what it found.
"""

from __future__ import annotations

import argparse
import json
import time


def _rss_bytes() -> int:
    import os

    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _find(path: str) -> dict:
    from videoloop.pipeline import FindConfig, find_loop

    rss0 = _rss_bytes()
    t0 = time.perf_counter()
    res = find_loop(path, FindConfig())
    dt = time.perf_counter() - t0
    loop = res.loop
    return {"seconds": dt, "rss_after_import": rss0, "fps": res.info.fps,
            "best": None if loop is None else {"start": loop.start, "stop": loop.stop, "length": loop.length,
                                               "seam_ratio": loop.seam_ratio},
            "timings_s": res.timings_s}


def _moviepy(path: str, window: float, threshold: float, min_span: float) -> dict:
    from moviepy import VideoFileClip
    from moviepy.video.tools.cuts import FramesMatches

    rss0 = _rss_bytes()
    t0 = time.perf_counter()
    clip = VideoFileClip(path, audio=False)
    matches = FramesMatches.from_clip(clip, distance_threshold=threshold, max_duration=window, logger=None)
    dt = time.perf_counter() - t0
    fps = clip.fps
    clip.close()
    long_enough = matches.filter(lambda m: m.time_span >= min_span)
    best = None
    if len(long_enough):
        m = long_enough.best()
        best = {"start": round(m.start_time * fps), "stop": round(m.end_time * fps),
                "length": round(m.time_span * fps), "distance": float(m.max_distance)}
    return {"seconds": dt, "rss_after_import": rss0, "fps": fps, "n_matches": len(matches),
            "n_long_matches": len(long_enough), "best": best}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("job", choices=["find", "moviepy"])
    ap.add_argument("clip")
    ap.add_argument("--window", type=float, default=4.0)
    ap.add_argument("--threshold", type=float, default=10.0)
    ap.add_argument("--min-span", type=float, default=0.25)
    a = ap.parse_args()
    out = _find(a.clip) if a.job == "find" else _moviepy(a.clip, a.window, a.threshold, a.min_span)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
