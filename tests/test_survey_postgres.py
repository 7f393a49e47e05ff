"""The answers in a real PostgreSQL: the store, and the server under load with a SIGKILL.

Uses ``$VIDEOLOOP_TEST_POSTGRES`` (a URL to a database this user may create databases from),
else ``postgresql:///postgres`` over the local socket; skipped when no server is reachable.
``.ci/run`` installs and starts one. Each test works in a fresh database, dropped afterwards.
"""

from __future__ import annotations

import os
import secrets

import pytest

psycopg = pytest.importorskip("psycopg")
pytest.importorskip("starlette")

from videoloop.survey import load_study  # noqa: E402
from videoloop.survey.example import make_example_study  # noqa: E402
from videoloop.survey.loadsim import ServerProcess, simulate  # noqa: E402
from videoloop.survey.store import AnswerStore, StudyMismatch  # noqa: E402

ADMIN_URL = os.environ.get("VIDEOLOOP_TEST_POSTGRES", "postgresql:///postgres")


def _admin():
    try:
        return psycopg.connect(ADMIN_URL, autocommit=True, connect_timeout=3)
    except psycopg.Error as err:
        pytest.skip(f"no PostgreSQL reachable at {ADMIN_URL} ({str(err).strip().splitlines()[0]})")


@pytest.fixture
def database():
    name = f"vl_survey_{secrets.token_hex(4)}"
    with _admin() as con:
        con.execute(f"CREATE DATABASE {name}")
    base, _, _ = ADMIN_URL.rpartition("/")
    query = ""
    if "?" in ADMIN_URL:
        query = "?" + ADMIN_URL.split("?", 1)[1]
    yield f"{base}/{name}{query}"
    with _admin() as con:
        con.execute(f"DROP DATABASE IF EXISTS {name} WITH (FORCE)")


def _rows(url):
    with psycopg.connect(url) as con:
        return con.execute("SELECT token, clip, question, value FROM answers").fetchall()


def test_store_in_postgres(database):
    store = AnswerStore(database, study_digest="d1", study_name="s")
    assert store.postgres
    store.start("t" * 20, ["a", "b"])
    assert store.submit("t" * 20, "a", {"q": 1.0, "r": 2.0}, n_clips=2) is False
    assert store.submit("t" * 20, "a", {"q": -1.0, "r": 2.0}, n_clips=2) is False
    assert store.submit("t" * 20, "b", {"q": 0.0, "r": 0.0}, n_clips=2) is True
    assert store.progress() == {"started": 1, "finished": 1, "per_clip": {"a": 1, "b": 1}}
    assert [a[:4] for a in store.answers()] == [
        ("t" * 20, "a", "q", -1.0),
        ("t" * 20, "a", "r", 2.0),
        ("t" * 20, "b", "q", 0.0),
        ("t" * 20, "b", "r", 0.0),
    ]
    store.close()
    with pytest.raises(StudyMismatch):
        AnswerStore(database, study_digest="other")


def test_server_on_postgres_under_load_and_sigkill(database, tmp_path):
    study_dir = make_example_study(tmp_path, name="pg")
    study = load_study(study_dir)
    server = ServerProcess(study_dir, database=database)
    killed = []

    def kill_midway(result):
        if not killed and len(result.acknowledged) >= 40:
            server.kill()
            killed.append(True)

    try:
        result = simulate(server.url, study, participants=30, seed=5, deadline_s=60, on_progress=kill_midway)
    finally:
        server.kill()
    assert killed and 40 <= len(result.acknowledged) < 90
    stored = {(t, c, q): v for t, c, q, v in _rows(database)}
    for token, key, values in result.acknowledged:
        for q, v in values.items():
            assert stored[(token, study.clip_by_key(key).id, q)] == float(v)
    again = ServerProcess(study_dir, database=database)
    try:
        resumed = simulate(again.url, study, seed=6, deadline_s=60, resume_tokens=result.tokens)
    finally:
        again.stop()
    assert resumed.errors == [] and resumed.finished == len(result.tokens)
    rows = _rows(database)
    assert len({(t, c, q) for t, c, q, _ in rows}) == len(rows)
    done = {t for t, c, q, _ in rows}
    assert set(result.tokens) <= done


def test_report_and_export_read_postgres(database, tmp_path):
    import csv
    import json

    from videoloop.cli import main
    from videoloop.survey import open_store

    study_dir = make_example_study(tmp_path, name="pg-report")
    study = load_study(study_dir)
    store = open_store(database, study=study, folder=study_dir)
    for p in range(5):
        store.start(f"participant-{p:010d}", [c.id for c in study.clips])
        for k, c in enumerate(study.clips):
            store.submit(
                f"participant-{p:010d}",
                c.id,
                {q.id: float((p + k) % 3 - 1) for q in study.questions},
                n_clips=3,
            )
    store.close()
    out = tmp_path / "rep"
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "survey",
                "report",
                str(study_dir),
                "--database",
                database,
                "-o",
                str(out),
                "--bootstrap",
                "50",
                "-q",
            ]
        )
    assert exc.value.code == 0
    assert json.loads((out / "report.json").read_text())["answers"] == 5 * 3 * len(study.questions)
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "survey",
                "export",
                str(study_dir),
                "--database",
                database,
                "--csv",
                str(tmp_path / "a.csv"),
                "-q",
            ]
        )
    assert exc.value.code == 0
    assert len(list(csv.DictReader((tmp_path / "a.csv").read_text().splitlines()))) == 5 * 3 * len(
        study.questions
    )


def test_two_servers_on_one_database(database, tmp_path):
    """A lab's setup: two servers of the same study folder behind one address, one database."""
    import threading

    study_dir = make_example_study(tmp_path, name="two")
    study = load_study(study_dir)
    servers = [None, None]

    def start(k):
        servers[k] = ServerProcess(study_dir, database=database)

    threads = [threading.Thread(target=start, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    try:
        assert all(servers), "both servers start at once on the empty database"
        first = simulate(servers[0].url, study, participants=10, seed=7, max_clips=1)
        rest = simulate(servers[1].url, study, seed=8, resume_tokens=first.tokens)  # continue on the other
    finally:
        for s in servers:
            if s is not None:
                s.stop()
    assert first.errors == [] and rest.errors == [] and rest.finished == 10
    with psycopg.connect(database) as con:
        per = con.execute("SELECT token, COUNT(DISTINCT clip) FROM answers GROUP BY token").fetchall()
    assert sorted(n for _, n in per) == [3] * 10
