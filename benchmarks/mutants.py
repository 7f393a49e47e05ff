"""Mutation spot-check: hand-made mutants of the stages, and whether the suite kills each.

``python -m benchmarks.mutants [--tree DIR] [--only NAME]`` copies nothing
and changes nothing in the checkout it is run from unless ``--tree`` is that
checkout: give it a separate worktree (``git worktree add /tmp/mut HEAD``).
For each mutant it replaces one piece of code, runs the tests that cover the
module, records killed (a test failed) or survived, and puts the file back.
A mutant whose text is no longer in the file is reported as "stale".

Each mutant is a real mistake a change could make: an off-by-one in the
seam, the wrong side of a threshold, a dropped offset, a check removed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path


@dataclasses.dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]


LOOP_TESTS = ("tests/test_loop.py", "tests/test_loop_selection.py", "tests/test_similarity.py")
REPORT_TESTS = ("tests/test_report.py", "tests/test_export_cli.py")
TRACK_TESTS = ("tests/test_track_footage.py", "tests/test_loop.py", "tests/test_find_cli.py")

MUTANTS = [
    Mutant(
        "two cycles win at any gain",
        "videoloop/loop/selection.py",
        "two.seam_ratio < config.two_cycle_gain * best.seam_ratio",
        "two.seam_ratio < 10 * best.seam_ratio",
        LOOP_TESTS,
    ),
    Mutant(
        "the seam threshold is strict the wrong way",
        "videoloop/loop/selection.py",
        "if best.seam_ratio > config.max_seam:",
        "if best.seam_ratio > 0.5 * config.max_seam:",
        LOOP_TESTS,
    ),
    Mutant(
        "the half cycle is never offered",
        "videoloop/loop/selection.py",
        "    if period.step_frames:\n        pool[",
        "    if False:\n        pool[",
        LOOP_TESTS,
    ),
    Mutant(
        "the stride is the step",
        "videoloop/loop/period.py",
        "stride = _near(minima, 2 * first, tolerance) or 2 * first",
        "stride = first",
        LOOP_TESTS,
    ),
    Mutant(
        "minima need no prominence",
        "videoloop/loop/period.py",
        "if min(left, right) - v >= min_prominence:",
        "if True:",
        LOOP_TESTS,
    ),
    Mutant(
        "the stillness rule is off",
        "videoloop/loop/selection.py",
        "    elif not moves:\n        verdict =",
        "    elif False:\n        verdict =",
        LOOP_TESTS,
    ),
    Mutant(
        "the --start offset is dropped",
        "videoloop/pipeline.py",
        "return dataclasses.replace(c, start=c.start + first, stop=c.stop + first)",
        "return c",
        ("tests/test_trim_offset.py",),
    ),
    Mutant(
        "compound loops skip the scheduling",
        "videoloop/loop/compound.py",
        "ahead = [c for c in rest if c.stop >= pos]",
        "ahead = list(rest)",
        LOOP_TESTS,
    ),
    Mutant(
        "a report's loop may lie outside the clip",
        "videoloop/report/schema.py",
        "if not start <= stop < total_frames:",
        "if not start <= stop:",
        REPORT_TESTS,
    ),
    Mutant(
        "track columns of unequal length pass",
        "videoloop/report/schema.py",
        "            if len(v) != n:\n",
        "            if False:\n",
        REPORT_TESTS,
    ),
    Mutant(
        "version 1 tracks are read as columns",
        "videoloop/report/schema.py",
        "if version == 1:  # one dict per frame",
        "if version == 0:  # one dict per frame",
        REPORT_TESTS,
    ),
    Mutant(
        "the fingerprint is not checked",
        "videoloop/report/sources.py",
        'if got["sha256_head_tail"] != src.sha256_head_tail or got["size_bytes"] != src.size_bytes:',
        "if False:",
        REPORT_TESTS,
    ),
    Mutant(
        "the crop margin is ignored",
        "videoloop/track.py",
        "margin = max(2, int(round(margin_frac * max_h)))",
        "margin = 2",
        TRACK_TESTS,
    ),
    Mutant(
        "a box touching the edge is usable",
        "videoloop/track.py",
        'reasons.append("edge")',
        'reasons.append("")',
        TRACK_TESTS,
    ),
    Mutant(
        "the diagonal filter is off",
        "videoloop/similarity/distance.py",
        "def binomial_weights(m: int) -> np.ndarray:",
        "def binomial_weights(m: int) -> np.ndarray:\n    m = 0",
        LOOP_TESTS,
    ),
]


def run(tree: Path, only: str | None) -> list[dict]:
    rows = []
    for m in MUTANTS:
        if only and only not in m.name:
            continue
        path = tree / m.file
        original = path.read_text()
        if m.old not in original:
            rows.append({"mutant": m.name, "file": m.file, "result": "stale"})
            print(f"stale     {m.name}", flush=True)
            continue
        # the mutated module's own doctests run too, as they do in the suite
        tests = [t for t in m.tests if (tree / t).exists()] + [m.file]
        path.write_text(original.replace(m.old, m.new, 1))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                cwd=tree,
                capture_output=True,
                text=True,
                env={**_env(), "PYTHONPATH": str(tree)},
            )
        finally:
            path.write_text(original)
        result = "killed" if proc.returncode != 0 else "survived"
        rows.append(
            {
                "mutant": m.name,
                "file": m.file,
                "result": result,
                "tests": tests,
                "seconds": round(time.perf_counter() - t0, 1),
            }
        )
        print(f"{result:<9} {m.name}  ({m.file}; {', '.join(tests)})", flush=True)
    return rows


def _env() -> dict:
    import os

    return dict(os.environ)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=Path.cwd(), help="a worktree to mutate (not your checkout)")
    ap.add_argument("--only", help="run the mutants whose name contains this")
    ap.add_argument("--json", type=Path, help="write the rows here")
    a = ap.parse_args()
    rows = run(a.tree.resolve(), a.only)
    killed = sum(r["result"] == "killed" for r in rows)
    tried = sum(r["result"] != "stale" for r in rows)
    print(f"{killed} of {tried} mutants killed")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
