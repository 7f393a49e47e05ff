"""Where the answers live: SQLite (WAL) by default, PostgreSQL for a lab's several servers.

Every write is one transaction committed before the function returns, so a
server that acknowledges an answer has it on disk (SQLite with
``synchronous=FULL``; PostgreSQL's commit). Tables::

    meta(key PRIMARY KEY, value)                      the study's digest and name
    participants(token PRIMARY KEY, clip_order, started_at, finished_at)
    answers(token, clip, question, value, answered_at, PRIMARY KEY (token, clip, question))

An answer given twice (a resubmitted form) replaces the first: each
(participant, clip, question) is stored once.
"""

from __future__ import annotations

import datetime as _dt
import json
import sqlite3
import threading
from pathlib import Path

from ..errors import InputUnreadable

__all__ = ["AnswerStore", "open_store", "DEFAULT_DATABASE", "Participant", "StudyMismatch"]

DEFAULT_DATABASE = "answers.sqlite"

_SCHEMA = (
    "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    "CREATE TABLE IF NOT EXISTS participants (token TEXT PRIMARY KEY, clip_order TEXT NOT NULL, "
    "started_at TEXT NOT NULL, finished_at TEXT)",
    "CREATE TABLE IF NOT EXISTS answers (token TEXT NOT NULL REFERENCES participants(token), "
    "clip TEXT NOT NULL, question TEXT NOT NULL, value DOUBLE PRECISION NOT NULL, answered_at TEXT NOT NULL, "
    "PRIMARY KEY (token, clip, question))",
)


class StudyMismatch(InputUnreadable):
    """The database holds answers to another study (or another version of its questions)."""


def _one_line(err) -> str:
    return " ".join(str(err).split())


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


class Participant:
    """A participant's state: the clip order and which clips are answered."""

    __slots__ = ("token", "order", "answered", "started_at", "finished_at")

    def __init__(self, token, order, answered, started_at, finished_at):
        self.token = token
        self.order = tuple(order)
        self.answered = frozenset(answered)
        self.started_at = started_at
        self.finished_at = finished_at

    @property
    def next_clip(self) -> str | None:
        for c in self.order:
            if c not in self.answered:
                return c
        return None


class AnswerStore:
    """Answers of one study in SQLite or PostgreSQL.

    Parameters
    ----------
    url : str
        A SQLite file path, or ``postgresql://...``.
    study_digest : str
        :meth:`Study.digest`; the store refuses a database holding another.
    study_name : str

    Connections are one per thread (the server's worker threads).
    """

    def __init__(self, url: str, *, study_digest: str, study_name: str = ""):
        self.url = str(url)
        self.postgres = self.url.startswith(("postgresql://", "postgres://"))
        self._local = threading.local()
        self._all: list = []
        self._lock = threading.Lock()
        self._ph = "%s" if self.postgres else "?"
        try:
            self._setup(study_digest, study_name)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------ connections

    def _connect(self):
        if self.postgres:
            import psycopg

            try:
                return psycopg.connect(self.url, connect_timeout=10)
            except psycopg.Error as err:
                raise InputUnreadable(
                    self._safe_url(), f"cannot connect to PostgreSQL ({_one_line(err)})"
                ) from None
        try:
            con = sqlite3.connect(self.url, timeout=30, isolation_level=None, check_same_thread=False)
            con.execute("PRAGMA busy_timeout = 30000")
            con.execute("PRAGMA journal_mode = WAL")
            con.execute("PRAGMA synchronous = FULL")
            con.execute("PRAGMA foreign_keys = ON")
            return con
        except sqlite3.Error as err:
            raise InputUnreadable(self.url, f"cannot open the answers database ({err})") from None

    def _safe_url(self) -> str:
        if "@" in self.url:  # never print a password
            scheme, rest = self.url.split("://", 1)
            return f"{scheme}://...@{rest.rsplit('@', 1)[1]}"
        return self.url

    def _con(self):
        con = getattr(self._local, "con", None)
        if con is not None and self.postgres and (con.closed or con.broken):
            con = None  # the server went away and came back: connect again
        if con is None:
            con = self._connect()
            self._local.con = con
            with self._lock:
                self._all.append(con)
        return con

    def close(self) -> None:
        with self._lock:
            for con in self._all:
                try:
                    con.close()
                except Exception:  # noqa: BLE001 - closing at shutdown
                    pass
            self._all.clear()
        self._local = threading.local()

    def _q(self, sql: str) -> str:
        return sql.replace("?", self._ph)

    def _write(self, fn):
        """Run ``fn(cursor)`` in one committed transaction; retried once on a lost connection."""
        con = self._con()
        if self.postgres:
            with con.transaction():
                with con.cursor() as cur:
                    return fn(cur)
        cur = con.cursor()
        cur.execute("BEGIN IMMEDIATE")
        try:
            out = fn(cur)
        except BaseException:
            cur.execute("ROLLBACK")
            raise
        cur.execute("COMMIT")
        return out

    def _read(self, sql: str, args=()) -> list:
        con = self._con()
        if self.postgres:
            with con.transaction():
                with con.cursor() as cur:
                    cur.execute(self._q(sql), args)
                    return cur.fetchall()
        return con.execute(sql, args).fetchall()

    def _setup(self, digest: str, name: str) -> None:
        def make(cur):
            if self.postgres:  # several servers may start at once on one database: one sets it up
                cur.execute("SELECT pg_advisory_xact_lock(7211804)")
            for stmt in _SCHEMA:
                cur.execute(stmt)
            cur.execute("SELECT value FROM meta WHERE key = 'study_digest'")
            row = cur.fetchone()
            if row is None:
                cur.execute(self._q("INSERT INTO meta (key, value) VALUES (?, ?)"), ("study_digest", digest))
                cur.execute(self._q("INSERT INTO meta (key, value) VALUES (?, ?)"), ("study_name", name))
                return None
            return row[0]

        if self.postgres:
            import psycopg

            try:
                found = self._write(make)
            except psycopg.Error as err:
                raise InputUnreadable(
                    self._safe_url(), f"cannot set up the answers tables ({_one_line(err)})"
                ) from None
        else:
            try:
                found = self._write(make)
            except sqlite3.DatabaseError as err:
                raise InputUnreadable(self.url, f"not an answers database ({err})") from None
        if found is not None and found != digest:
            raise StudyMismatch(
                self._safe_url(),
                "holds answers to a different study or to other questions/clips "
                f"(digest {found}, this study {digest}); give the study its own --database",
            )

    # ------------------------------------------------------------ participants

    def start(self, token: str, order) -> None:
        """Record a new participant with their clip order."""
        sql = self._q("INSERT INTO participants (token, clip_order, started_at) VALUES (?, ?, ?)")
        self._write(lambda cur: cur.execute(sql, (token, json.dumps(list(order)), _now())))

    def participant(self, token: str) -> Participant | None:
        rows = self._read(
            "SELECT clip_order, started_at, finished_at FROM participants WHERE token = ?", (token,)
        )
        if not rows:
            return None
        answered = self._read("SELECT DISTINCT clip FROM answers WHERE token = ?", (token,))
        order, started, finished = rows[0]
        return Participant(token, json.loads(order), [r[0] for r in answered], started, finished)

    def submit(self, token: str, clip: str, values: dict, *, n_clips: int) -> bool:
        """Store one clip's answers (all questions) in one transaction.

        Returns
        -------
        bool
            True when this completed the participant's last clip.
        """
        now = _now()
        upsert = self._q(
            "INSERT INTO answers (token, clip, question, value, answered_at) VALUES (?, ?, ?, ?, ?) "
            "ON CONFLICT (token, clip, question) DO UPDATE SET value = excluded.value, "
            "answered_at = excluded.answered_at"
        )
        count = self._q("SELECT COUNT(DISTINCT clip) FROM answers WHERE token = ?")
        finish = self._q("UPDATE participants SET finished_at = ? WHERE token = ? AND finished_at IS NULL")

        def work(cur):
            for question, value in values.items():
                cur.execute(upsert, (token, clip, question, float(value), now))
            cur.execute(count, (token,))
            done = cur.fetchone()[0] >= n_clips
            if done:
                cur.execute(finish, (now, token))
            return done

        return self._write(work)

    # ------------------------------------------------------------ researcher

    def answers(self) -> list[tuple]:
        """Every answer: ``(token, clip, question, value, answered_at)``, in a stable order."""
        return [
            tuple(r)
            for r in self._read(
                "SELECT token, clip, question, value, answered_at FROM answers ORDER BY token, clip, question"
            )
        ]

    def progress(self) -> dict:
        """Participants started and finished, and answered participants per clip."""
        started = self._read("SELECT COUNT(*), COUNT(finished_at) FROM participants")[0]
        per_clip = self._read("SELECT clip, COUNT(DISTINCT token) FROM answers GROUP BY clip")
        return {"started": int(started[0]), "finished": int(started[1]), "per_clip": dict(per_clip)}


def open_store(url, *, study, folder) -> AnswerStore:
    """The study's store: ``url`` (a path or ``postgresql://``), default ``folder/answers.sqlite``."""
    if url is None:
        url = str(Path(folder) / DEFAULT_DATABASE)
    elif not str(url).startswith(("postgresql://", "postgres://")):
        url = str(Path(url))
    return AnswerStore(url, study_digest=study.digest(), study_name=study.name)
