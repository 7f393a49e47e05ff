"""One measured job in a fresh process (the parent reads its peak RSS).

``python -m benchmarks._child find CLIP``,
``python -m benchmarks._child moviepy CLIP --window S --threshold T --min-span S``,
``python -m benchmarks._child cli find CLIP -o DIR --force -q`` (the real
command line, in-process) or ``python -m benchmarks._child import`` print one
JSON line: the job's own wall time (imports excluded), the RSS after imports,
what it found, and ``peak_rss_bytes``, this process's ``VmHWM``.

Children of the job (moviepy's ffmpeg reader) are not included in the peak.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def _rss_bytes() -> int:
    import os

    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _vmhwm_bytes() -> int:
    """Peak RSS of this process image (``VmHWM``; unlike ``ru_maxrss`` it does
    not count the parent's memory that a fork copied before ``exec``)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


def _cli(args: list[str]) -> dict:
    from videoloop.cli import main as cli_main

    rss0 = _rss_bytes()
    t0 = time.perf_counter()
    code = 0
    try:
        cli_main(args)
    except SystemExit as err:
        code = err.code if isinstance(err.code, int) else (0 if err.code is None else 1)
    return {"seconds": time.perf_counter() - t0, "rss_after_import": rss0, "exit": code}


def _find(path: str) -> dict:
    from videoloop.pipeline import FindConfig, find_loop

    rss0 = _rss_bytes()
    t0 = time.perf_counter()
    res = find_loop(path, FindConfig())
    dt = time.perf_counter() - t0
    loop = res.loop
    return {
        "seconds": dt,
        "rss_after_import": rss0,
        "fps": res.info.fps,
        "best": None
        if loop is None
        else {"start": loop.start, "stop": loop.stop, "length": loop.length, "seam_ratio": loop.seam_ratio},
        "timings_s": res.timings_s,
    }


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
        best = {
            "start": round(m.start_time * fps),
            "stop": round(m.end_time * fps),
            "length": round(m.time_span * fps),
            "distance": float(m.max_distance),
        }
    return {
        "seconds": dt,
        "rss_after_import": rss0,
        "fps": fps,
        "n_matches": len(matches),
        "n_long_matches": len(long_enough),
        "best": best,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("job", choices=["find", "moviepy", "cli", "import"])
    ap.add_argument("clip", nargs="?")
    ap.add_argument("--window", type=float, default=4.0)
    ap.add_argument("--threshold", type=float, default=10.0)
    ap.add_argument("--min-span", type=float, default=0.25)
    a, rest = ap.parse_known_args()
    if a.job == "cli":  # everything after 'cli' goes to the videoloop command line
        out = _cli(sys.argv[sys.argv.index("cli") + 1 :])
    elif a.job == "import":
        import videoloop.cli  # noqa: F401
        import videoloop.export  # noqa: F401
        import videoloop.pipeline  # noqa: F401

        out = {"seconds": 0.0}
    elif a.job == "find":
        out = _find(a.clip)
    else:
        out = _moviepy(a.clip, a.window, a.threshold, a.min_span)
    out["peak_rss_bytes"] = _vmhwm_bytes()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
