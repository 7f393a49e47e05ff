"""How much of a style's posture the characteristic mapping transfers (issue 5).

For each style of the Bandai Namco walks (../shared/data/mocap/bandai-namco-1):
learn from ``normal_001`` and ``<style>_001``, embed into ``normal_001`` over
all its frames, and compare the result with ``<style>_002``, a take the
preset never saw.

- **Posture** of a walk: the mean, over the middle 60 % of its frames, of
  every joint's position relative to the hips in the body's own frame (heading
  removed: rotated about the vertical so that the walking direction over
  those frames is fixed).
- **Gap** between two walks: the mean distance between their joints' mean
  positions, cm.
- **Closed**: ``gap(normal_001, style_002) - gap(embedded, style_002)``.
- **Ceiling**: ``gap(normal_001, style_002) - gap(style_001, style_002)``:
  what the take learned from closes itself (takes differ, so it is < the gap).
- **Ratio**: closed / ceiling. The issue asks >= 0.5 for old, tired, sad, active.
- **Durations**: median step duration (frames, from the gait analysis) of
  the neutral, the embedded walk and both style takes.

Run::

    python evaluation/style_transfer.py            # table
    python evaluation/style_transfer.py --json     # machine-readable
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from videoloop.mocap import read_bvh  # noqa: E402
from videoloop.mocap.gait import analyse_gait  # noqa: E402
from videoloop.mocap.pose import mean_posture, posture_gap  # noqa: E402
from videoloop.style import embed, learn  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"
STYLES = (
    "active",
    "angry",
    "childish",
    "chimpira",
    "feminine",
    "giant",
    "happy",
    "masculinity",
    "musical",
    "not-confident",
    "old",
    "proud",
    "sad",
    "tired",
)
HEADLINE = ("old", "tired", "sad", "active")


def posture(motion) -> np.ndarray:
    """``(J_body, 3)`` mean joint positions relative to the hips in the walking frame, middle 60 %."""
    return mean_posture(motion, middle=0.6)


def gap(p: np.ndarray, q: np.ndarray) -> float:
    """Mean distance between corresponding joints' mean positions."""
    return posture_gap(p, q)


def evaluate(data: Path, styles, *, filter_strength: float, strength: float) -> list[dict]:
    neutral = read_bvh(data / "dataset-1_walk_normal_001.bvh")
    pn = posture(neutral)
    step_n = analyse_gait(neutral).step_frames
    rows = []
    for style in styles:
        s1 = read_bvh(data / f"dataset-1_walk_{style}_001.bvh")
        s2 = read_bvh(data / f"dataset-1_walk_{style}_002.bvh")
        preset = learn(neutral, s1, name=style, smoothing=filter_strength)
        out = embed(neutral, preset, 0, neutral.n_frames, strength=strength)
        p1, p2, pe = posture(s1), posture(s2), posture(out)
        g0, ge, gc = gap(pn, p2), gap(pe, p2), gap(p1, p2)
        closed, ceiling = g0 - ge, g0 - gc
        rows.append(
            {
                "style": style,
                "gap_neutral_cm": round(g0, 2),
                "gap_embedded_cm": round(ge, 2),
                "gap_take1_cm": round(gc, 2),
                "self_closure": round(1 - gap(pe, p1) / gap(pn, p1), 3),
                "closed_cm": round(closed, 2),
                "ceiling_cm": round(ceiling, 2),
                "ratio": round(closed / ceiling, 3) if ceiling > 1e-9 else None,
                "timing_ratio": round(preset.timing_ratio, 3),
                "pairs": preset.source["pairs"],
                "frames": {"neutral": neutral.n_frames, "embedded": out.n_frames},
                "step_frames": {
                    "neutral": step_n,
                    "embedded": analyse_gait(out).step_frames,
                    "take1": analyse_gait(s1).step_frames,
                    "take2": analyse_gait(s2).step_frames,
                },
            }
        )
    return rows


def _table(rows) -> str:
    head = (
        f"{'style':<14}{'gap n1':>8}{'gap emb':>8}{'gap s1':>8}{'closed':>8}{'ceiling':>8}{'ratio':>7}"
        f"  {'self':>5}  {'timing':>6}{'pairs':>6}   step frames n1 / emb / s1 / s2"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        sf = r["step_frames"]
        ratio = "  n/a" if r["ratio"] is None else f"{r['ratio']:7.2f}"
        mark = " *" if r["style"] in HEADLINE else ""
        lines.append(
            f"{r['style'] + mark:<14}{r['gap_neutral_cm']:8.2f}{r['gap_embedded_cm']:8.2f}{r['gap_take1_cm']:8.2f}"
            f"{r['closed_cm']:8.2f}{r['ceiling_cm']:8.2f}{ratio}  {r['self_closure']:5.2f}"
            f"  {r['timing_ratio']:6.3f}{r['pairs']:6d}"
            f"   {sf['neutral']:.0f} / {sf['embedded']:.0f} / {sf['take1']:.0f} / {sf['take2']:.0f}"
        )
    lines.append("gaps in cm; ratio = closed / ceiling; * = the issue's headline styles (need >= 0.5);")
    lines.append(
        "self = 1 - gap(embedded, s1) / gap(n1, s1): how much of the take learned from is reproduced"
    )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=DATA, help="folder of the Bandai Namco BVH files")
    ap.add_argument("--styles", nargs="*", default=list(STYLES))
    ap.add_argument(
        "--filter",
        type=float,
        default=0.5,
        dest="filter_strength",
        help="mean-filter strength used to learn (0 none .. 1 complete average)",
    )
    ap.add_argument("--strength", type=float, default=1.0, help="embedding strength")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not (args.data / "dataset-1_walk_normal_001.bvh").exists():
        print(f"no Bandai Namco walks in {args.data}", file=sys.stderr)
        return 2
    t0 = time.time()
    rows = evaluate(args.data, args.styles, filter_strength=args.filter_strength, strength=args.strength)
    if args.json:
        print(json.dumps({"filter": args.filter_strength, "strength": args.strength, "rows": rows}, indent=1))
    else:
        print(_table(rows))
        print(
            f"({time.time() - t0:.1f} s; learn filter {args.filter_strength}, embed strength {args.strength})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
