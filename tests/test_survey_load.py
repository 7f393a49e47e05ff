"""Load and crash: 50 simulated participants at once on loopback; a SIGKILL under load loses nothing acknowledged.

Bounded: 50 participants x 3 clips, a 60 s deadline (a few seconds on this machine).
``benchmarks/survey_load.py`` runs a bigger load and prints its latencies.
"""

from __future__ import annotations

import sqlite3
import sys

import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from videoloop.survey import load_study  # noqa: E402
from videoloop.survey.example import make_example_study  # noqa: E402
from videoloop.survey.loadsim import ServerProcess, simulate  # noqa: E402

N = 50


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    return make_example_study(tmp_path_factory.mktemp("survey_load"), name="load")


def _stored(db):
    con = sqlite3.connect(db)
    try:
        return con.execute("SELECT token, clip, question, value FROM answers").fetchall()
    finally:
        con.close()


def _check_acknowledged(study, acknowledged, rows):
    stored = {(t, c, q): v for t, c, q, v in rows}
    assert len(stored) == len(rows)  # once each (the primary key)
    for token, key, values in acknowledged:
        clip = study.clip_by_key(key).id
        for q, v in values.items():
            assert stored.get((token, clip, q)) == float(v), (token, clip, q)


def test_fifty_concurrent_participants(study_dir, tmp_path):
    study = load_study(study_dir)
    db = tmp_path / "load.sqlite"
    server = ServerProcess(study_dir, database=db)
    try:
        result = simulate(server.url, study, participants=N, seed=1, deadline_s=60)
    finally:
        assert server.stop() in (0, 143)
    p95 = result.p95_s()
    print(
        f"\nsurvey load: {N} participants, {len(result.latencies_s)} requests in {result.elapsed_s:.2f} s, "
        f"p95 {1000 * p95:.0f} ms",
        file=sys.stderr,
    )
    assert result.errors == []
    assert len(result.tokens) == N and result.finished == N
    assert len(result.acknowledged) == N * len(study.clips)
    rows = _stored(db)
    assert len(rows) == N * len(study.clips) * len(study.questions)
    _check_acknowledged(study, result.acknowledged, rows)
    assert p95 < 10.0  # a sanity bound for a shared 2-core machine; the benchmark measures it properly


def test_sigkill_under_load_loses_nothing_acknowledged(study_dir, tmp_path):
    study = load_study(study_dir)
    db = tmp_path / "crash.sqlite"
    server = ServerProcess(study_dir, database=db)
    killed = []

    def kill_midway(result):
        if not killed and len(result.acknowledged) >= N:  # about a third of all answers
            server.kill()
            killed.append(len(result.acknowledged))

    try:
        result = simulate(server.url, study, participants=N, seed=2, deadline_s=60, on_progress=kill_midway)
    finally:
        server.kill()
    assert killed, "the server was never killed"
    assert result.errors, "participants were still answering when the server died"
    total = N * len(study.clips)
    assert N <= len(result.acknowledged) < total
    _check_acknowledged(study, result.acknowledged, _stored(db))

    # restart on the same database: the participants come back with their tokens and finish
    again = ServerProcess(study_dir, database=db)
    try:
        resumed = simulate(again.url, study, seed=3, deadline_s=60, resume_tokens=result.tokens)
    finally:
        again.stop()
    assert resumed.errors == []
    assert resumed.finished == len(result.tokens)
    rows = _stored(db)
    _check_acknowledged(study, result.acknowledged + resumed.acknowledged, rows)
    con = sqlite3.connect(db)
    per = con.execute("SELECT token, COUNT(DISTINCT clip) FROM answers GROUP BY token").fetchall()
    finished = {r[0] for r in con.execute("SELECT token FROM participants WHERE finished_at IS NOT NULL")}
    con.close()
    started = set(result.tokens)
    assert started <= {t for t, n in per if n == len(study.clips)}
    assert started <= finished
