"""Simulated participants for load and crash tests of a running questionnaire server.

Each simulated participant is a thread with its own keep-alive connection and
cookie, doing what a browser does: the consent page, ``POST /start``, then for
each clip its page and ``POST .../answer`` with a value for every question.
An answer is *acknowledged* when the server answered its POST with the 303 to
the next page; only acknowledged answers may be expected in the database.

Loopback only: the target must be ``127.0.0.1``/``localhost``/``::1``. The
run is bounded by the number of participants and a deadline.
"""

from __future__ import annotations

import dataclasses
import http.client
import random
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlencode, urlsplit

__all__ = ["LoadResult", "simulate", "ServerProcess", "percentile"]

_CSRF = re.compile(r'name="csrf" value="([0-9a-f]+)"')
_CLIP = re.compile(r'name="clip" value="([0-9a-f]+)"')
_LOOPBACK = ("127.0.0.1", "localhost", "::1")


@dataclasses.dataclass
class LoadResult:
    """What a simulation saw.

    Attributes
    ----------
    latencies_s : list of float
        Every request's response time.
    answer_latencies_s : list of float
        The answer POSTs' alone (the writes).
    acknowledged : list of (token, clip_key, dict)
        Answers the server acknowledged (303), with the values sent.
    tokens : list of str
        Participants started.
    finished : int
        Participants who reached the thank-you page.
    errors : list of str
        Failed requests (connection refused or reset, an unexpected status).
    elapsed_s : float
    """

    latencies_s: list
    answer_latencies_s: list
    acknowledged: list
    tokens: list
    finished: int
    errors: list
    elapsed_s: float

    def p95_s(self) -> float:
        return percentile(self.latencies_s, 95)


def percentile(values, q: float) -> float:
    """The ``q``-th percentile (linear interpolation); NaN for no values."""
    import numpy as np

    return float(np.percentile(values, q)) if len(values) else float("nan")


class _Browser:
    def __init__(self, host, port, timeout):
        self.conn = http.client.HTTPConnection(host, port, timeout=timeout)
        self.cookie = ""
        self.host = f"{host}:{port}"

    def request(self, method, path, body=None):
        headers = {"Cookie": self.cookie} if self.cookie else {}
        if body is not None:
            headers["Content-Type"] = "application/x-www-form-urlencoded"
            headers["Origin"] = f"http://{self.host}"
        t0 = time.perf_counter()
        self.conn.request(method, path, body=body, headers=headers)
        resp = self.conn.getresponse()
        text = resp.read().decode("utf-8", "replace")
        dt = time.perf_counter() - t0
        for name, value in resp.getheaders():
            if name.lower() == "set-cookie" and value.startswith("vl_csrf="):
                self.cookie = value.split(";", 1)[0]
        return resp.status, resp.getheader("Location"), text, dt


def _values(study, rng) -> dict:
    out = {}
    for q in study.questions:
        lo, hi = q.bounds
        out[q.id] = rng.randint(lo, hi)
    return out


def _participant(study, host, port, rng, result, lock, stop, *, max_clips, timeout, resume_token=None):
    b = _Browser(host, port, timeout)
    token = resume_token
    try:
        status, _, text, dt = b.request("GET", "/")
        with lock:
            result.latencies_s.append(dt)
        csrf = _CSRF.search(text).group(1)
        if token is None:
            status, location, _, dt = b.request("POST", "/start", urlencode({"csrf": csrf, "consent": "yes"}))
            with lock:
                result.latencies_s.append(dt)
            if status != 303:
                raise RuntimeError(f"start: status {status}")
            token = location.rsplit("/", 1)[1]
            with lock:
                result.tokens.append(token)
        answered = 0
        while not stop.is_set() and (max_clips is None or answered < max_clips):
            status, _, text, dt = b.request("GET", f"/p/{token}")
            with lock:
                result.latencies_s.append(dt)
            m = _CLIP.search(text)
            if m is None:
                if 'id="done"' in text:
                    with lock:
                        result.finished += 1
                break
            values = _values(study, rng)
            body = urlencode({"csrf": csrf, "clip": m.group(1)} | {k: str(v) for k, v in values.items()})
            status, _, _, dt = b.request("POST", f"/p/{token}/answer", body)
            with lock:
                result.latencies_s.append(dt)
                result.answer_latencies_s.append(dt)
            if status != 303:
                raise RuntimeError(f"answer: status {status}")
            with lock:
                result.acknowledged.append((token, m.group(1), values))
            answered += 1
    except (OSError, http.client.HTTPException, RuntimeError, AttributeError) as err:
        with lock:
            result.errors.append(f"{type(err).__name__}: {err}")
    finally:
        b.conn.close()


def simulate(
    base_url: str,
    study,
    *,
    participants: int = 50,
    seed: int = 0,
    deadline_s: float = 60.0,
    max_clips: int | None = None,
    timeout_s: float = 20.0,
    resume_tokens=None,
    on_progress=None,
) -> LoadResult:
    """Run ``participants`` simulated participants at once against ``base_url``.

    Parameters
    ----------
    base_url : str
        ``http://127.0.0.1:PORT`` (loopback only).
    study : Study
        The study served (for its questions).
    deadline_s : float
        Participants still answering then stop after their current request.
    max_clips : int, optional
        Stop each participant after this many answered clips.
    resume_tokens : sequence of str, optional
        Resume these participants (instead of starting new ones).
    on_progress : callable, optional
        Called with the result every 50 ms while the run goes on (e.g. to kill the server).

    Returns
    -------
    LoadResult
    """
    parts = urlsplit(base_url)
    if parts.hostname not in _LOOPBACK:
        raise ValueError(f"base_url: the load simulation only targets loopback, got {base_url!r}")
    result = LoadResult([], [], [], [], 0, [], 0.0)
    lock, stop = threading.Lock(), threading.Event()
    tokens = list(resume_tokens) if resume_tokens is not None else [None] * participants
    threads = [
        threading.Thread(
            target=_participant,
            args=(study, parts.hostname, parts.port, random.Random(seed * 100003 + k), result, lock, stop),
            kwargs={"max_clips": max_clips, "timeout": timeout_s, "resume_token": tok},
            daemon=True,
        )
        for k, tok in enumerate(tokens)
    ]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        if time.perf_counter() - t0 > deadline_s:
            stop.set()
        if on_progress is not None:
            on_progress(result)
        time.sleep(0.05)
    for t in threads:
        t.join(timeout_s)
    result.elapsed_s = time.perf_counter() - t0
    return result


class ServerProcess:
    """``videoloop survey serve STUDY --port 0`` in a child process; ``url`` once it listens."""

    def __init__(self, study_dir, *, database=None, timeout_s: float = 60.0):
        cmd = [sys.executable, "-m", "videoloop", "survey", "serve", str(study_dir), "--port", "0"]
        if database:
            cmd += ["--database", str(database)]
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=Path(study_dir).parent
        )
        self.url = self.admin_url = None
        deadline = time.monotonic() + timeout_s
        while self.url is None or self.admin_url is None:
            line = self.proc.stdout.readline()
            if not line:
                err = self.proc.stderr.read()
                raise RuntimeError(f"the server did not start: {err.strip()}")
            if line.startswith("participants:"):
                self.url = line.split(None, 1)[1].strip().rstrip("/")
            elif line.startswith("admin:"):
                self.admin_url = line.split(None, 1)[1].strip()
            if time.monotonic() > deadline:
                self.kill()
                raise RuntimeError("the server did not start in time")
        self._wait_listening(deadline)

    def _wait_listening(self, deadline):
        parts = urlsplit(self.url)
        while time.monotonic() < deadline:
            try:
                conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=2)
                conn.request("GET", "/favicon.ico")
                conn.getresponse().read()
                conn.close()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("the server did not answer in time")

    def kill(self) -> None:
        """SIGKILL (no clean shutdown)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(30)
        self._close_pipes()

    def stop(self) -> int:
        """SIGTERM and wait; the exit code."""
        if self.proc.poll() is None:
            self.proc.terminate()
        code = self.proc.wait(30)
        self._close_pipes()
        return code

    def _close_pipes(self):
        for pipe in (self.proc.stdout, self.proc.stderr):
            if pipe:
                pipe.close()
