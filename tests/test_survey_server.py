"""The questionnaire server over HTTP: the participant flow, its safety, the admin pages."""

from __future__ import annotations

import http.client
import re
import sqlite3
from urllib.parse import urlencode, urlsplit

import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from videoloop.survey import load_study  # noqa: E402
from videoloop.survey.example import make_example_study  # noqa: E402
from videoloop.survey.loadsim import ServerProcess  # noqa: E402

HTML_NAME = '<img src=x onerror="alert(1)"> & <b>walks</b>'


def make_study(root, *, name=HTML_NAME):
    return make_example_study(root, name=name)


_OPEN: list = []


@pytest.fixture(autouse=True)
def _close_clients():
    yield
    while _OPEN:
        _OPEN.pop().conn.close()


class Client:
    """A browser-like HTTP client on one keep-alive connection (cookies kept; closed after each test)."""

    def __init__(self, url):
        _OPEN.append(self)
        p = urlsplit(url)
        self.host, self.port = p.hostname, p.port
        self.conn = http.client.HTTPConnection(self.host, self.port, timeout=30)
        self.cookies = {}

    def request(self, method, path, form=None, headers=None, raw_body=None):
        h = dict(headers or {})
        if self.cookies:
            h.setdefault("Cookie", "; ".join(f"{k}={v}" for k, v in self.cookies.items()))
        body = raw_body
        if form is not None:
            body = urlencode(form)
            h.setdefault("Content-Type", "application/x-www-form-urlencoded")
        self.conn.request(method, path, body=body, headers=h)
        r = self.conn.getresponse()
        text = r.read().decode("utf-8", "replace")
        for k, v in r.getheaders():
            if k.lower() == "set-cookie":
                name, _, rest = v.partition("=")
                self.cookies[name] = rest.split(";", 1)[0]
        return r.status, dict((k.lower(), v) for k, v in r.getheaders()), text

    def csrf(self):
        status, _, text = self.request("GET", "/")
        assert status == 200
        return re.search(r'name="csrf" value="([0-9a-f]+)"', text).group(1)

    def start(self):
        csrf = self.csrf()
        status, headers, _ = self.request("POST", "/start", {"csrf": csrf, "consent": "yes"})
        assert status == 303, status
        return csrf, headers["location"].rsplit("/", 1)[1]

    def current_clip(self, token):
        status, _, text = self.request("GET", f"/p/{token}")
        m = re.search(r'name="clip" value="([0-9a-f]+)"', text)
        return status, (m.group(1) if m else None), text


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    study_dir = make_study(tmp_path_factory.mktemp("survey_server"))
    server = ServerProcess(study_dir)
    yield study_dir, server
    server.stop()


def _db_counts(study_dir):
    con = sqlite3.connect(study_dir / "answers.sqlite")
    try:
        return (
            con.execute("SELECT COUNT(*) FROM participants").fetchone()[0],
            con.execute("SELECT COUNT(*) FROM answers").fetchone()[0],
        )
    finally:
        con.close()


def _values(study, **override):
    v = {q.id: "0" for q in study.questions if q.kind == "bipolar"}
    v |= {q.id: "1" for q in study.questions if q.kind == "choice"}
    return v | override


def test_binds_loopback_by_default(served):
    _, server = served
    assert urlsplit(server.url).hostname == "127.0.0.1"
    assert "token=" in server.admin_url


def test_participant_completes_resumes_and_answers_are_committed(served):
    study_dir, server = served
    study = load_study(study_dir)
    c = Client(server.url)
    csrf, token = c.start()
    seen = []
    status, key, text = c.current_clip(token)
    assert status == 200 and "Video 1 of 3" in text
    form = {"csrf": csrf, "clip": key} | _values(study, **{"sad-happy": "-2"})
    status, headers, _ = c.request("POST", f"/p/{token}/answer", form)
    assert status == 303 and headers["location"] == f"/p/{token}"
    seen.append(key)
    # acknowledged -> already in the database, read by another connection
    con = sqlite3.connect(study_dir / "answers.sqlite")
    clip_id = study.clip_by_key(key).id
    row = con.execute(
        "SELECT value FROM answers WHERE token = ? AND clip = ? AND question = 'sad-happy'", (token, clip_id)
    ).fetchone()
    con.close()
    assert row == (-2.0,)
    # resume from another browser with the token alone
    other = Client(server.url)
    other_csrf = other.csrf()
    status, key2, text = other.current_clip(token)
    assert status == 200 and "Video 2 of 3" in text and key2 != key
    for _ in range(2):
        status, key, _ = other.current_clip(token)
        status, _, _ = other.request(
            "POST", f"/p/{token}/answer", {"csrf": other_csrf, "clip": key} | _values(study)
        )
        assert status == 303
        seen.append(key)
    status, key, text = other.current_clip(token)
    assert key is None and 'id="done"' in text
    assert sorted(seen) == sorted(c.key for c in study.clips)


def test_each_participant_gets_a_random_order(served):
    _, server = served
    firsts = set()
    for _ in range(24):
        c = Client(server.url)
        _, token = c.start()
        firsts.add(c.current_clip(token)[1])
    assert len(firsts) == 3  # each of the 3 clips came first for someone (chance of failing: ~1e-4)


def test_admin_pages_need_the_token(served):
    study_dir, server = served
    token = server.admin_url.split("token=", 1)[1]
    c = Client(server.url)
    for path in ("/admin", "/admin/report", "/admin/answers.csv", "/admin?token=wrong" + "x" * 20):
        status, _, text = c.request("GET", path)
        assert status == 401, path
        assert "participants started" not in text and "participant,clip" not in text
    status, _, _ = c.request("GET", "/admin", headers={"Authorization": "Bearer " + "y" * len(token)})
    assert status == 401
    status, _, text = c.request("GET", "/admin", headers={"Authorization": f"Bearer {token}"})
    assert status == 200 and "participants started" in text
    status, headers, _ = c.request("GET", f"/admin?token={token}")
    assert status == 303 and headers["location"] == "/admin" and "vl_admin" in c.cookies
    status, _, text = c.request("GET", "/admin")
    started = int(re.search(r'id="started">(\d+)<', text).group(1))
    assert started == _db_counts(study_dir)[0]
    status, headers, text = c.request("GET", "/admin/answers.csv")
    assert status == 200 and headers["content-type"].startswith("text/csv")
    assert text.startswith("participant,clip,intended")
    status, _, text = c.request("GET", "/admin/report")
    assert status == 200 and "Confusion matrix" in text and "data:image/png;base64," in text


def test_forged_cross_site_posts_are_refused_and_change_nothing(served):
    study_dir, server = served
    study = load_study(study_dir)
    c = Client(server.url)
    csrf, token = c.start()
    _, key, _ = c.current_clip(token)
    before = _db_counts(study_dir)
    answer = {"clip": key} | _values(study)
    evil = Client(server.url)  # another site's page: no cookie of ours, no token
    cases = [
        (evil, "/start", {"consent": "yes"}, {}),
        (evil, f"/p/{token}/answer", answer, {"Origin": "http://evil.example"}),
        (evil, f"/p/{token}/answer", answer | {"csrf": csrf}, {}),  # a stolen form token without the cookie
        # even a browser that still sent our cookie: a foreign Origin or Sec-Fetch-Site is refused
        (c, "/start", {"consent": "yes", "csrf": csrf}, {"Origin": "http://evil.example"}),
        (c, f"/p/{token}/answer", answer | {"csrf": csrf}, {"Origin": "null"}),
        (c, f"/p/{token}/answer", answer | {"csrf": csrf}, {"Sec-Fetch-Site": "cross-site"}),
        (c, f"/p/{token}/answer", answer | {"csrf": "0" * 64}, {}),
    ]
    for client, path, form, headers in cases:
        status, _, _ = client.request("POST", path, form, headers=headers)
        assert status == 403, (path, headers)
    status, _, _ = c.request("POST", f"/p/{token}/answer", {"csrf": csrf} | answer, raw_body=None)
    assert status == 303  # the same request from our own page is accepted
    assert _db_counts(study_dir)[0] == before[0]
    assert _db_counts(study_dir)[1] == before[1] + len(study.questions)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"sad-happy": "3"}, "off the scale"),
        ({"sad-happy": "-3"}, "off the scale"),
        ({"weak-strong": "1.5"}, "whole number"),
        ({"weak-strong": "abc"}, "not a number"),
        ({"weak-strong": "inf"}, "whole number"),
        ({"weak-strong": "-Infinity"}, "whole number"),
        ({"characteristic": "3"}, "off the scale"),
        ({"sad-happy": ""}, "not answered"),
        ({"clip": "deadbeef0000"}, "Unknown clip"),
        ({"clip": "../../etc/passwd"}, "Unknown clip"),
    ],
)
def test_invalid_answers_are_refused_and_change_nothing(served, change, message):
    study_dir, server = served
    study = load_study(study_dir)
    c = Client(server.url)
    csrf, token = c.start()
    _, key, _ = c.current_clip(token)
    before = _db_counts(study_dir)
    status, _, text = c.request(
        "POST", f"/p/{token}/answer", {"csrf": csrf, "clip": key} | _values(study) | change
    )
    assert status == 400 and message in text
    assert _db_counts(study_dir) == before
    assert c.current_clip(token)[1] == key  # still on the same clip


def test_missing_question_and_unknown_participant(served):
    study_dir, server = served
    study = load_study(study_dir)
    c = Client(server.url)
    csrf, token = c.start()
    _, key, _ = c.current_clip(token)
    values = _values(study)
    del values["masculine-feminine"]
    status, _, text = c.request("POST", f"/p/{token}/answer", {"csrf": csrf, "clip": key} | values)
    assert status == 400 and "masculine-feminine: not answered" in text
    for bad in ("x" * 20, "short", "..%2F..%2Fetc"):
        assert c.request("GET", f"/p/{bad}")[0] == 404
        assert c.request("POST", f"/p/{bad}/answer", {"csrf": csrf, "clip": key} | values)[0] in (403, 404)
    status, _, _ = c.request("POST", "/start", {"csrf": csrf})  # no consent ticked
    assert status == 400


@pytest.mark.parametrize(
    "path",
    [
        "/media/../../etc/passwd",
        "/media/..%2F..%2Fetc%2Fpasswd",
        "/media/%2e%2e/%2e%2e/etc/passwd",
        "/media/../study.json",
        "/media/../.admin_token",
        "/media/....//....//etc/passwd",
        "/media//etc/passwd",
        "/static/../study.json",
        "/static/..%2Fstudy.json",
        "/study.json",
        "/.admin_token",
        "/answers.sqlite",
        "/media/answers.sqlite",
    ],
)
def test_paths_cannot_escape_the_study_folder(served, path):
    _, server = served
    status, _, text = Client(server.url).request("GET", path)
    assert 400 <= status < 500
    assert "root:" not in text and "schema" not in text and "SQLite" not in text


def test_media_are_served_by_key(served):
    study_dir, server = served
    study = load_study(study_dir)
    c = Client(server.url)
    for clip in study.clips:
        for kind, mime in (("mp4", "video/mp4"), ("webm", "video/webm")):
            status, headers, _ = c.request("GET", "/" + clip.media[kind])
            assert status == 200 and headers["content-type"] == mime
    # byte ranges (browsers seek with them)
    status, headers, _ = c.request("GET", "/" + study.clips[0].media["mp4"], headers={"Range": "bytes=0-99"})
    assert status == 206 and headers["content-length"] == "100"


def test_html_is_escaped_everywhere(served):
    study_dir, server = served
    token = server.admin_url.split("token=", 1)[1]
    c = Client(server.url)
    escaped = "&lt;img src=x onerror=&#34;alert(1)&#34;&gt; &amp; &lt;b&gt;walks&lt;/b&gt;"
    for path, headers in (("/", {}), ("/admin", {"Authorization": f"Bearer {token}"})):
        status, h, text = c.request("GET", path, headers=headers)
        assert status == 200 and HTML_NAME not in text and escaped in text
        assert "script-src 'self'" in h["content-security-policy"] and h["x-frame-options"] == "DENY"
    csrf, ptoken = c.start()
    _, key, _ = c.current_clip(ptoken)
    status, _, text = c.request(
        "POST", f"/p/{ptoken}/answer", {"csrf": csrf, "clip": key, "sad-happy": "<script>x</script>"}
    )
    assert status == 400 and "<script>x</script>" not in text and "&lt;script&gt;x&lt;/script&gt;" in text


def test_changed_questions_are_refused_on_the_same_database(tmp_path):
    import json

    from videoloop.survey import make_app
    from videoloop.survey.store import StudyMismatch

    study_dir = make_study(tmp_path, name="versioned")
    app = make_app(study_dir)  # creates the database, recording the study's digest
    app.state.survey.store.close()
    path = study_dir / "study.json"
    data = json.loads(path.read_text())
    data["study_version"] = 2
    data["consent"] = "New wording."
    path.write_text(json.dumps(data))
    app = make_app(study_dir)  # wording and version may change: answers still mean the same
    app.state.survey.store.close()
    data["questions"][0]["steps"] = 7
    path.write_text(json.dumps(data))
    with pytest.raises(StudyMismatch, match="different study or to other questions"):
        make_app(study_dir)
