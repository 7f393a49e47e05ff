"""Profile ``find_loop`` on a benchmark clip: ``python -m benchmarks.profile_find [--height 1080] [--seconds 10]``.

Prints the top functions by own time and by cumulative time (cProfile), and
the pipeline's own stage timings. ``--clip PATH`` profiles any clip instead.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys

from .clips import ClipSpec, ensure_clip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.profile_find", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--seconds", type=float, default=10)
    ap.add_argument("--mode", default="in_place", choices=["in_place", "cross"])
    ap.add_argument("--clip", help="profile this clip instead of a generated one")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--out", help="also save the raw profile here (for snakeviz / pstats)")
    a = ap.parse_args(argv)
    path = a.clip or str(
        ensure_clip(ClipSpec(a.height, a.seconds, a.mode), log=lambda m: print(m, file=sys.stderr))
    )

    from videoloop.pipeline import FindConfig, find_loop

    prof = cProfile.Profile()
    prof.enable()
    res = find_loop(path, FindConfig())
    prof.disable()
    if a.out:
        prof.dump_stats(a.out)
    print(f"clip {path}: {res.decoded_frames} frames, loop {res.loop}")
    print("stage timings (s):", res.timings_s)
    for key in ("tottime", "cumulative"):
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats(key).print_stats(a.top)
        text = buf.getvalue()
        print(f"\n=== top {a.top} by {key} ===")
        print(text[text.find("ncalls") :])
    return 0


if __name__ == "__main__":
    sys.exit(main())
