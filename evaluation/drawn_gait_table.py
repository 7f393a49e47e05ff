"""Drawn animation and the step-or-stride decision (issue 12, items 8 and 9): a table of ``find`` on
the synthetic drawn classes (:mod:`samples.drawn`) and cycle classes (:mod:`samples.cycles`).

For each clip and gait: the loop found (frames), the true answer, the seam
ratio, whether the seam falls between drawings (drawn classes), the cycle in
drawings, and the gait reading. Writes a Markdown table (stdout, or
``--out FILE``).

Run from the project root::

    python -m evaluation.drawn_gait_table
    python -m evaluation.drawn_gait_table --only drawn --out /tmp/drawn.md
    python -m evaluation.drawn_gait_table --only gait --gaits auto,biped,any
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from samples.cycles import CYCLE_CLASSES, make_cycle
from samples.drawn import DRAWN_CLASSES, make_drawn
from videoloop import FindConfig, find_loop
from videoloop.loop import LoopConfig


def _write(folder: Path, frames) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for k, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{k:04d}.png"), cv2.cvtColor(np.asarray(f), cv2.COLOR_RGB2BGR))
    return folder


def drawn_rows(tmp: Path) -> list[dict]:
    rows = []
    for name in DRAWN_CLASSES:
        clip = make_drawn(name)
        t0 = time.perf_counter()
        res = find_loop(_write(tmp / name, clip.frames), FindConfig(fps=clip.fps))
        loop, facts = res.loop, res.period.drawings or {}
        starts = set(clip.drawing_starts.tolist())
        cycles = round(clip.repeat_frames / clip.cycle_frames, 2)
        rows.append(
            {
                "clip": f"drawn `{name}`",
                "true": f"{clip.repeat_frames} ({cycles:g} x {clip.cycle_drawings} drawings)",
                "found": f"{loop.length} ({facts.get('loop_drawings', '-')} drawings)" if loop else "-",
                "seam": f"{loop.seam_ratio:.3f}" if loop else "-",
                "between drawings": "yes"
                if loop and loop.start in starts and loop.stop + 1 in starts
                else "no",
                "reading": f"{facts.get('cycle_drawings', '-')} drawings = {facts.get('cycle_frames', '-')} frames"
                + (f"; {res.cadence.label}" if res.cadence and res.cadence.label else ""),
                "ok": bool(res.good and loop and loop.length == clip.repeat_frames),
                "s": time.perf_counter() - t0,
            }
        )
    return rows


def gait_rows(tmp: Path, gaits: tuple[str, ...]) -> list[dict]:
    rows = []
    for name in CYCLE_CLASSES:
        clip = make_cycle(name)
        folder = _write(tmp / name, clip.frames)
        for gait in gaits:
            t0 = time.perf_counter()
            res = find_loop(folder, FindConfig(fps=clip.fps, loop=LoopConfig(gait=gait)))
            p = res.period
            expect = {
                "auto": clip.period_frames,
                "biped": clip.period_frames * (2 if clip.gait == "any" else 1),
                "any": clip.period_frames / (2 if name == "dark_walk" else 1),
            }[gait]
            rows.append(
                {
                    "clip": f"`{name}` --gait {gait}",
                    "true": f"{expect:g}",
                    "found": f"{p.period_frames} (loop {res.loop.length})"
                    if res.loop
                    else str(p.period_frames),
                    "seam": f"{res.loop.seam_ratio:.3f}" if res.loop else "-",
                    "between drawings": "",
                    "reading": p.choice.split(";")[0][:90],
                    "ok": bool(res.good and abs(p.period_frames - expect) <= 1),
                    "s": time.perf_counter() - t0,
                }
            )
    return rows


def table(rows: list[dict]) -> str:
    cols = ["clip", "true", "found", "seam", "between drawings", "reading", "ok", "s"]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = [r[c] if c != "s" else f"{r[c]:.1f}" for c in cols]
        out.append(
            "| " + " | ".join("yes" if c is True else "NO" if c is False else str(c) for c in cells) + " |"
        )
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("drawn", "gait"))
    ap.add_argument("--gaits", default="auto,biped,any", help="comma-separated gaits for the cycle classes")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        if args.only != "gait":
            rows += drawn_rows(Path(tmp))
        if args.only != "drawn":
            rows += gait_rows(Path(tmp), tuple(g for g in args.gaits.split(",") if g))
    text = table(rows)
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
