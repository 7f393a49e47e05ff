"""The floor of the whole command: what ``videoloop find`` must do before it analyses anything (issue 15).

``python -m benchmarks.floor CLIP [CLIP ...] [--repeats 3] [--json OUT]`` times, back to back in
each repeat:

- ``ffmpeg``: ``ffmpeg -i CLIP -f null -`` (the issue's baseline, decode only);
- ``libraries``: ``python -c "import numpy, cv2, av, PIL.Image"`` (the interpreter and the
  libraries ``find`` cannot do without);
- ``pilots``: reading the matte's pilot frames at the analysis size, as ``find`` reads them
  (a clip with too few keyframes is decoded whole here and kept);
- ``pass decode``: every frame decoded and scaled to the analysis size, with the deblocking
  filter exactly when ``find`` used it, and nothing else done with them (nothing for a
  clip the pilots' phase decoded and kept);
- ``export decode``: the loop's frames (and the temporal fill's neighbours) decoded again from
  their keyframe, at the GIF preview's scale, with the filter, as the default folder reads them;
- ``command``: the real ``videoloop find CLIP -o DIR -q``.

The first four are phases the command runs one after the other, each already using both
cores (the decoder's frame threads) or unable to use them (imports), so their sum is a
floor for the command as designed: decoding once for the analysis and once for the
preview. The table then says what the target ratio leaves for everything else (matting,
tracking, features, loop selection, the preview's matte, the GIF, the report) and how much
of what that takes today would have to go. Prints median (min-max) over the repeats.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .run import _cli_find, _ffmpeg_decode, _fmt, _timed, stats

#: The issue's targets: the whole command within this many times ffmpeg's decode ...
SHORT_TARGET, LONG_TARGET = 2.0, 1.5
#: ... the short one for clips up to this long (s).
SHORT_CLIP_S = 15.0
#: The phases summed into the floor, in the order the command runs them.
FLOOR_PARTS = ("libraries", "pilots", "pass decode", "export decode")


@dataclass(frozen=True)
class FloorBudget:
    """What a target leaves once the floor is paid (all in seconds of wall time, or ratios).

    Attributes
    ----------
    floor_s : float
        Sum of the floor's phases.
    floor_ratio : float
        ``floor_s / ffmpeg_s``.
    command_ratio : float
        The command against ffmpeg.
    target : float
        The target ratio for this clip's length.
    rest_s : float
        What the command spends beyond the floor today.
    allowed_s : float
        What the target leaves beyond the floor (negative: the floor alone misses it).
    cut : float
        Fraction of ``rest_s`` that would have to go to meet the target (above 1: impossible
        even with the rest at zero).
    """

    floor_s: float
    floor_ratio: float
    command_ratio: float
    target: float
    rest_s: float
    allowed_s: float
    cut: float


def floor_budget(parts: dict[str, float], ffmpeg_s: float, command_s: float, clip_s: float) -> FloorBudget:
    """The floor and the target's budget from one set of timings.

    Parameters
    ----------
    parts : dict
        Seconds of each of :data:`FLOOR_PARTS`.
    ffmpeg_s, command_s : float
        ffmpeg's decode-only and the whole command, in the same run.
    clip_s : float
        The clip's length, which picks the target.

    Returns
    -------
    FloorBudget

    Examples
    --------
    >>> b = floor_budget({"libraries": 0.3, "pilots": 0.1, "pass decode": 1.0, "export decode": 0.2},
    ...                  ffmpeg_s=1.0, command_s=4.0, clip_s=10)
    >>> round(b.floor_ratio, 2), b.target, round(b.rest_s, 2), round(b.allowed_s, 2), round(b.cut, 2)
    (1.6, 2.0, 2.4, 0.4, 0.83)
    """
    floor_s = sum(parts[k] for k in FLOOR_PARTS)
    target = SHORT_TARGET if clip_s <= SHORT_CLIP_S else LONG_TARGET
    rest = command_s - floor_s
    allowed = target * ffmpeg_s - floor_s
    cut = 1.0 - allowed / rest if rest > 0 else (0.0 if allowed >= 0 else float("inf"))
    return FloorBudget(floor_s, floor_s / ffmpeg_s, command_s / ffmpeg_s, target, rest, allowed, cut)


def _libraries() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import numpy, cv2, av, PIL.Image"], check=True)
    return time.perf_counter() - t0


def _phases(path: Path, result) -> dict:
    """Zero-argument callables timing each floor phase the way ``find`` (``result``) ran it."""
    from videoloop.export.loop_folder import PREVIEW_MAX_SIZE
    from videoloop.matte.temporal import with_context
    from videoloop.report import LoopReport
    from videoloop.reread import _scaled_windows
    from videoloop.scan import pilot_frames
    from videoloop.source import open_source

    config = result.config
    size = config.analysis_size
    kept = "decode_kept" in result.timings_s  # decoded once in the pilot phase and kept

    def pilots():  # as find reads them: a clip with few keyframes is decoded whole here, and kept
        with open_source(path, fps=config.fps, start=config.start, end=config.end) as src:
            pilot_frames(src, count=config.pilot_frames, analysis_size=size, config=config.scan, timings={})

    def pass_decode():
        if kept:  # the pilot phase's decode was the pass's
            return
        with open_source(path, fps=config.fps, start=config.start, end=config.end) as src:
            src.deblock = result.deblocked
            for _ in src.iter_frames(max_side=size, prefetch=config.scan.prefetch):
                pass

    report = LoopReport(path=path.with_suffix(".report.json"), report=result.to_report())

    def export_decode():
        plan, boxes, pivots = report.crop_plan(), report.boxes(), report.pivots()
        gap = 0 if result.matte.method == "none" else result.matte.config.temporal_gap
        with_nb = with_context(report.loop_frames(), {i for i, b in boxes.items() if b is not None}, gap)
        with open_source(path, fps=config.fps) as src:
            max_side, _ = _scaled_windows(src, plan, boxes, pivots, PREVIEW_MAX_SIZE)
            for _ in src.iter_selected([i for i, _ in with_nb], max_side=max_side):
                pass

    return {"pilots": pilots, "pass decode": pass_decode, "export decode": export_decode}


def measure(path: Path, repeats: int) -> dict:
    """Every phase's wall times, the command's and ffmpeg's, over `repeats` rounds, and the budget."""
    from videoloop.pipeline import FindConfig, find_loop

    result = find_loop(str(path), FindConfig())
    if result.loop is None or not result.good:
        raise SystemExit(f"{path}: find gives no good loop, so the default folder has no preview to time")
    phases = _phases(path, result)
    times: dict[str, list[float]] = {k: [] for k in ("ffmpeg", *FLOOR_PARTS, "command")}
    for _ in range(repeats):
        times["ffmpeg"].append(_ffmpeg_decode(path)[0])
        times["libraries"].append(_libraries())
        for name, fn in phases.items():
            times[name].append(_timed(fn))
        times["command"].append(_cli_find(path)["wall_s"])
    clip_s = len(result.frames) / result.info.fps
    budgets = [
        floor_budget({k: times[k][r] for k in FLOOR_PARTS}, times["ffmpeg"][r], times["command"][r], clip_s)
        for r in range(repeats)
    ]
    return {
        "clip": str(path),
        "frames": len(result.frames),
        "loop_frames": int(result.loop.length),
        "deblocked": bool(result.deblocked),
        "seconds": {k: stats(v) for k, v in times.items()},
        "budget": {f: stats([getattr(b, f) for b in budgets]) for f in FloorBudget.__dataclass_fields__},
    }


def print_row(row: dict) -> None:
    s, b = row["seconds"], row["budget"]
    print(
        f"{Path(row['clip']).name}: {row['frames']} frames, loop {row['loop_frames']}, "
        f"deblocked {row['deblocked']}; wall s, median (min-max, n)"
    )
    for name in ("ffmpeg", *FLOOR_PARTS, "command"):
        print(f"  {name:<15} {_fmt(s[name], ' s')}")
    target = b["target"]["median"]
    print(f"  floor / ffmpeg  {_fmt(b['floor_ratio'])}   command / ffmpeg {_fmt(b['command_ratio'])}")
    print(
        f"  target {target:g}x leaves {_fmt(b['allowed_s'], ' s')} beyond the floor, where the command "
        f"spends {_fmt(b['rest_s'], ' s')}: cut {_fmt(b['cut'], '')} of it"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.floor", description=__doc__.splitlines()[0])
    ap.add_argument("clips", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, help="also write the rows here")
    a = ap.parse_args(argv)
    rows = []
    for clip in a.clips:
        row = measure(clip, a.repeats)
        print_row(row)
        rows.append(row)
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "median_of": "repeats"}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
