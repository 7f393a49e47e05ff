"""Load on the survey server: many simulated participants at once, on loopback.

    python -m benchmarks.survey_load                       # 200 participants x 6 clips, SQLite
    python -m benchmarks.survey_load --participants 500 --clips 8
    python -m benchmarks.survey_load --database postgresql:///survey_bench   # an existing, empty database
    python -m benchmarks.survey_load --json out.json

Prints the latency of every request and of the answer POSTs alone (p50 / p95 /
p99 / max), the throughput, and checks that every acknowledged answer is stored
exactly once. Bounded: the participants given, a deadline (``--deadline``).
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import sys
import tempfile
from pathlib import Path

from videoloop.survey import load_study
from videoloop.survey.example import make_example_study
from videoloop.survey.loadsim import ServerProcess, percentile, simulate


def _stored(database, db_path):
    if database and database.startswith("postgres"):
        import psycopg

        with psycopg.connect(database) as con:
            return con.execute("SELECT token, clip, question, value FROM answers").fetchall()
    con = sqlite3.connect(db_path)
    try:
        return con.execute("SELECT token, clip, question, value FROM answers").fetchall()
    finally:
        con.close()


def run(participants: int, clips: int, database: str | None, deadline_s: float, seed: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        study_dir = make_example_study(Path(tmp), name="bench", n_clips=clips)
        study = load_study(study_dir)
        server = ServerProcess(study_dir, database=database)
        try:
            result = simulate(server.url, study, participants=participants, seed=seed, deadline_s=deadline_s)
        finally:
            server.stop()
        rows = _stored(database, study_dir / "answers.sqlite")
    stored = {(t, c, q): v for t, c, q, v in rows}
    missing = sum(
        1
        for token, key, values in result.acknowledged
        for q, v in values.items()
        if stored.get((token, study.clip_by_key(key).id, q)) != float(v)
    )

    def summary(values):
        return {f"p{q}": round(1000 * percentile(values, q), 1) for q in (50, 95, 99)} | {
            "max": round(1000 * max(values), 1) if values else None
        }

    return {
        "participants": participants,
        "clips": clips,
        "questions": len(study.questions),
        "database": "postgresql" if database and database.startswith("postgres") else "sqlite",
        "requests": len(result.latencies_s),
        "elapsed_s": round(result.elapsed_s, 2),
        "requests_per_s": round(len(result.latencies_s) / result.elapsed_s, 1),
        "all_ms": summary(result.latencies_s),
        "answer_post_ms": summary(result.answer_latencies_s),
        "acknowledged_clip_answers": len(result.acknowledged),
        "finished": result.finished,
        "stored_rows": len(rows),
        "acknowledged_missing": missing,
        "stored_twice": len(rows) - len(stored),
        "errors": result.errors[:5],
        "n_errors": len(result.errors),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--participants", type=int, default=200)
    ap.add_argument("--clips", type=int, default=6)
    ap.add_argument("--database", default=None)
    ap.add_argument("--deadline", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    out = run(args.participants, args.clips, args.database, args.deadline, args.seed)
    a, w = out["all_ms"], out["answer_post_ms"]
    print(
        f"{out['participants']} participants x {out['clips']} clips ({out['database']}): "
        f"{out['requests']} requests in {out['elapsed_s']} s ({out['requests_per_s']}/s)\n"
        f"  all requests  p50 {a['p50']} ms  p95 {a['p95']} ms  p99 {a['p99']} ms  max {a['max']} ms\n"
        f"  answer POSTs  p50 {w['p50']} ms  p95 {w['p95']} ms  p99 {w['p99']} ms  max {w['max']} ms\n"
        f"  acknowledged {out['acknowledged_clip_answers']} clip answers, finished {out['finished']}, "
        f"stored rows {out['stored_rows']}, missing {out['acknowledged_missing']}, "
        f"twice {out['stored_twice']}, errors {out['n_errors']}"
    )
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    ok = out["acknowledged_missing"] == 0 and out["stored_twice"] == 0 and out["n_errors"] == 0
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
