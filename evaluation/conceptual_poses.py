"""The four-pose conceptual model (Romeo et al., Table 1) on the shared takes (issue 16).

For every Bandai Namco walk (../shared/data/mocap/bandai-namco-1) and the two
CMU walks, the features :func:`videoloop.style.proportional.classify_walk`
reads (the lower trunk's lean and the spine's forward bend, degrees) and the
pose A-D it gives; then the confusion of emotion -> pose, with the pose the
paper's Table 1 associates with the emotion where it names one:

======================  ==========================================
Bandai style            the paper's emotion (pose)
======================  ==========================================
sad                     sadness (A)
angry                   anger (A)
not-confident           worry / fear (A)
happy                   happiness, joy (B)
proud                   pride (B)
feminine                sensuality (D)
chimpira (a thug)       arrogance (D)
======================  ==========================================

The other styles (active, childish, giant, masculinity, musical, old,
tired, normal) are not in the table; their poses are listed as found.

Run::

    python evaluation/conceptual_poses.py
    python evaluation/conceptual_poses.py --json
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from videoloop.mocap import read_bvh  # noqa: E402
from videoloop.style.proportional.conceptual import ConceptualConfig, calibrate, classify_walk  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "mocap"
BANDAI = DATA / "bandai-namco-1"
CMU = DATA / "cmu"
#: Bandai style -> the pose the paper's Table 1 gives its emotion.
PAPER = {
    "sad": "A",
    "angry": "A",
    "not-confident": "A",
    "happy": "B",
    "proud": "B",
    "feminine": "D",
    "chimpira": "D",
}


def paper_examples() -> list:
    """``(ConceptualPose, paper's pose)`` of every Bandai take of an emotion Table 1 names."""
    out = []
    for f in sorted(BANDAI.glob("dataset-1_walk_*.bvh")):
        style = f.stem.replace("dataset-1_walk_", "").rsplit("_", 1)[0]
        if style in PAPER:
            out.append((classify_walk(read_bvh(f)), PAPER[style]))
    return out


def classify_takes() -> list[dict]:
    """One row per take: name, style, features, pose, the paper's pose (or None)."""
    rows = []
    files = sorted(BANDAI.glob("dataset-1_walk_*.bvh")) + sorted(CMU.glob("*.bvh"))
    for f in files:
        c = classify_walk(read_bvh(f))
        take = f.stem.replace("dataset-1_walk_", "")
        style = take.rsplit("_", 1)[0] if f.parent == BANDAI else "cmu (walk)"
        rows.append(
            {
                "take": take,
                "style": style,
                "trunk_lean_deg": round(c.trunk_lean_deg, 1),
                "spine_bend_deg": round(c.spine_bend_deg, 1),
                "pose": c.pose,
                "paper": PAPER.get(style),
            }
        )
    return rows


def confusion(rows) -> dict:
    """style -> Counter of poses."""
    out: dict[str, Counter] = {}
    for r in rows:
        out.setdefault(r["style"], Counter())[r["pose"]] += 1
    return out


def _table(rows) -> str:
    lines = ["| take | trunk lean ° | spine bend ° | pose | paper |", "|---|---:|---:|:-:|:-:|"]
    for r in rows:
        mark = "" if r["paper"] is None else (" ✓" if r["paper"] == r["pose"] else " ✗")
        lines.append(
            f"| {r['take']} | {r['trunk_lean_deg']:+.1f} | {r['spine_bend_deg']:+.1f} | {r['pose']}{mark} "
            f"| {r['paper'] or ''} |"
        )
    lines += ["", "| style (emotion) | A | B | C | D | paper |", "|---|:-:|:-:|:-:|:-:|:-:|"]
    conf = confusion(rows)
    for style, counts in conf.items():
        cells = " | ".join(str(counts.get(p, 0) or "") for p in "ABCD")
        lines.append(f"| {style} | {cells} | {PAPER.get(style, '')} |")
    named = [r for r in rows if r["paper"] is not None]
    hits = sum(r["pose"] == r["paper"] for r in named)
    lines += ["", f"the paper's examples: {hits} of {len(named)} takes in the paper's pose"]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not BANDAI.exists():
        print(f"no Bandai Namco walks in {BANDAI}", file=sys.stderr)
        return 2
    rows = classify_takes()
    cal = calibrate(paper_examples())
    if args.json:
        print(
            json.dumps(
                {"takes": rows, "calibrated": cal.__dict__, "config": ConceptualConfig().__dict__}, indent=1
            )
        )
    else:
        print(_table(rows))
        print(f"calibrated on the paper's examples: {cal}; in use: {ConceptualConfig()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
