"""Every synthetic footage class through x264 at three presets and three rates, and ``find`` on each.

``python -m evaluation.encodes [--classes jumping_jack,inplace_black] [--reencode]`` encodes each
class of :mod:`samples.footage` (all but ``photographs``, which has no matte) with
:func:`samples.make_samples.write_h264` at presets veryfast, medium and slow and crf 18, 23
and 28, runs :func:`videoloop.find_loop` with its defaults, and prints one line per encode: the
loop's length, whether it is good, the matte, the seam, and whether it is *right* (a whole
number of true cycles to within a frame, and good), then how many were right.

x264's output differs from one encode to the next on this machine, so the encodes are kept in
``~/.cache/videoloop-eval/encodes`` (``$VIDEOLOOP_EVAL_CACHE``) and reused: an A/B of a change
runs both sides on the same files. ``--reencode`` makes them afresh.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

PRESETS = ("veryfast", "medium", "slow")
RATES = (18, 23, 28)


def cache_dir() -> Path:
    root = os.environ.get("VIDEOLOOP_EVAL_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "videoloop-eval" / "encodes"


def is_right(length: int | None, good: bool, period: float) -> bool:
    """Whether a loop is a whole number of true cycles, to within a frame, and good.

    >>> is_right(26, True, 26.0), is_right(13, True, 26.0), is_right(48, True, 24.0), is_right(20, False, 20.0)
    (True, False, True, False)
    """
    if not length or not good:
        return False
    k = round(length / period)
    return k >= 1 and abs(length - k * period) <= 1.0


def main(argv=None) -> int:
    from samples.footage import FOOTAGE_CLASSES, make_footage
    from samples.make_samples import write_h264
    from videoloop.fsutil import atomic_file
    from videoloop.pipeline import FindConfig, find_loop

    ap = argparse.ArgumentParser(prog="python -m evaluation.encodes", description=__doc__.splitlines()[0])
    ap.add_argument("--classes", help="comma-separated footage classes (default: all but photographs)")
    ap.add_argument("--reencode", action="store_true", help="encode afresh instead of reusing the cache")
    a = ap.parse_args(argv)
    names = a.classes.split(",") if a.classes else [c for c in FOOTAGE_CLASSES if c != "photographs"]
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    right = total = 0
    for name in names:
        clip = make_footage(name)
        for preset in PRESETS:
            for crf in RATES:
                path = folder / f"{name}_{preset}_{crf}.mp4"
                if a.reencode or not path.exists():
                    with atomic_file(path, force=True) as tmp:
                        write_h264(tmp, clip.frames, fps=int(round(clip.fps)), crf=crf, preset=preset)
                res = find_loop(str(path), FindConfig())
                length = res.loop.length if res.loop is not None else None
                ok = is_right(length, res.good, clip.period_frames)
                seam = f"{res.loop.seam_ratio:.2f}" if res.loop is not None else "-"
                print(
                    f"{name:14s} {preset:8s} {crf:3d}  loop {str(length):>4s}  good {str(res.good):5s}  "
                    f"{res.matte.method:10s} seam {seam:>5s}  {'right' if ok else 'WRONG'}  {res.selection.verdict}",
                    flush=True,
                )
                right += ok
                total += 1
    print(f"right: {right} of {total}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
