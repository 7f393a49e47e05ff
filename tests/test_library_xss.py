"""Stored XSS through the gallery, checked in real headless Chromium (issue 13, security item 1).

A library whose every text and number field (of entries, of a style
preset, and an entry folder's name) holds a script payload is turned into a
gallery; each page is loaded in Chromium with a probe script (a file of the
site, so the page's CSP allows it) that records any alert, confirm or prompt
and every CSP violation. No payload may run: no alert, no ``data-xss``
attribute set by a payload, no element with an ``on*`` handler, no script
but the site's own; the payloads are shown as text. The pages' CSP forbids
inline script, and a control page without it shows the probe would see an
injected script run.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from videoloop.cli import main

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "library"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
LOOP_ID = "walker-on-a-green-screen"
MOCAP_ID = "procedural-walk-bvh"

_MARK = "document.documentElement.setAttribute('data-xss','{}')"
PAYLOADS = [
    f'<img src=x onerror="{_MARK.format("img")};alert(1)">',
    f"<script>{_MARK.format('script')};alert(2)</script>",
    f'"><svg onload="{_MARK.format("svg")}">',
    f"' autofocus onfocus=\"{_MARK.format('focus')}\" x='",
    f"javascript:{_MARK.format('js')}",
    "</title></style><script>alert(3)</script>",
    f'<iframe srcdoc="<script>parent.{_MARK.format("iframe")}</script>"></iframe>',
    f'<a href="javascript:{_MARK.format("href")}" id=clickme>x</a>',
]

PROBE_JS = """
(function () {
  var root = document.documentElement;
  function note(name, value) {
    root.setAttribute(name, (root.getAttribute(name) || "") + value + ";");
  }
  ["alert", "confirm", "prompt"].forEach(function (k) {
    window[k] = function () { note("data-dialogs", k); };
  });
  document.addEventListener("securitypolicyviolation", function (e) {
    note("data-csp-violations", e.effectiveDirective);
  });
  window.addEventListener("load", function () {
    var a = document.getElementById("clickme");
    if (a) { a.click(); }
    root.setAttribute("data-probe", "loaded");
  });
})();
"""


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


class Dom(HTMLParser):
    def __init__(self, text: str):
        super().__init__()
        self.tags, self.text = [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def _payload(k: int) -> str:
    return PAYLOADS[k % len(PAYLOADS)]


def _fill_text(obj: dict, keys, start: int) -> int:
    for key in keys:
        obj[key] = _payload(start)
        start += 1
    return start


def _fill_numbers(obj: dict, start: int) -> int:
    for key, value in list(obj.items()):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            obj[key] = _payload(start)
            start += 1
    return start


def _entry(lib: Path, source_id: str, new_id: str, change) -> None:
    folder = lib / "entries" / new_id
    shutil.copytree(SHIPPED / "entries" / source_id, folder)
    data = json.loads((folder / "entry.json").read_text())
    data["id"] = new_id
    change(data)
    (folder / "entry.json").write_text(json.dumps(data))


@pytest.fixture(scope="module")
def xss_site(tmp_path_factory):
    """A gallery built by the CLI from a library with a payload in every field."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed")
    root = tmp_path_factory.mktemp("xss")
    lib = root / "lib"

    def loop_text(d):  # every free-text field of a loop (their types are right: they are shown)
        k = _fill_text(d, ("title", "notes", "actor", "created", "tool"), 0)
        k = _fill_text(d["source"], ("name", "kind"), k)
        _fill_text(d["loop"], ("best_frames", "summary", "kind"), k)

    def loop_numbers(d):  # every number field: refused when read, the reason shown escaped
        _fill_numbers(d["loop"], _fill_numbers(d["source"], 0))

    def mocap_text(d):
        k = _fill_text(d, ("title", "notes", "actor", "created"), 3)
        k = _fill_text(d["source"], ("name",), k)
        _fill_text(d["mocap"]["cycle"], ("best_frames", "method"), k)

    def mocap_numbers(d):
        k = _fill_numbers(d["source"], 1)
        k = _fill_numbers(d["mocap"]["cycle"], k)
        _fill_numbers(d["mocap"]["preview"], k)

    def slugs(d):  # subject, motion, style and tags are slugs: refused
        d.update(subject=_payload(0), motion=_payload(1), style=_payload(2), tags=[_payload(3)])

    _entry(lib, LOOP_ID, "loop-text", loop_text)
    _entry(lib, LOOP_ID, "loop-numbers", loop_numbers)
    _entry(lib, MOCAP_ID, "mocap-text", mocap_text)
    _entry(lib, MOCAP_ID, "mocap-numbers", mocap_numbers)
    _entry(lib, MOCAP_ID, "slugs", slugs)
    odd = lib / "entries" / '<img src=x onerror="alert(9)">'
    odd.mkdir()
    (odd / "entry.json").write_text(json.dumps({"title": _payload(0)}))
    styles = lib / "styles"
    styles.mkdir()
    preset = json.loads((SHIPPED / "styles" / "stooped.json").read_text())
    preset["name"] = _payload(0)
    for k, side in enumerate(("neutral", "styled")):
        preset["source"][side]["name"] = _payload(k + 1)
    preset["source"]["licence"] = _payload(4)
    (styles / "payload.json").write_text(json.dumps(preset))
    (styles / "broken.json").write_text(json.dumps({"format": _payload(5)}))
    res = run("library", "--library", lib, "gallery", "-o", root / "site", "--json")
    assert res.exit_code == 0, res.output
    (root / "site" / "assets" / "probe.js").write_text(PROBE_JS)
    (root / "info.json").write_text(res.stdout)
    return root / "site"


def test_entries_with_payloads_where_numbers_or_slugs_belong_are_refused(xss_site):
    info = json.loads((xss_site.parent / "info.json").read_text())
    assert sorted(info["entries"]) == ["loop-text", "mocap-text"]
    refused = sorted(p["id"] for p in info["problems"])
    assert refused == sorted(["loop-numbers", "mocap-numbers", "slugs", '<img src=x onerror="alert(9)">'])


def _with_probe(page: Path, site: Path) -> Path:
    """A copy of the page with the probe loaded first (a site file: the CSP allows it)."""
    depth = len(page.relative_to(site).parts) - 1
    text = page.read_text()
    head = text.index("<head>") + len("<head>")
    probed = page.with_name("probed-" + page.name)
    probed.write_text(text[:head] + f'\n<script src="{"../" * depth}assets/probe.js"></script>' + text[head:])
    return probed


def chromium_dom(url: str) -> Dom:
    with tempfile.TemporaryDirectory() as profile:
        res = subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--disable-extensions",
                f"--user-data-dir={profile}",
                "--virtual-time-budget=3000",
                "--dump-dom",
                url,
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert res.returncode == 0, res.stderr[-2000:]
    assert "<body" in res.stdout, res.stderr[-2000:]
    return Dom(res.stdout)


def _inert(dom: Dom) -> None:
    html = dict(dom.tags[0][1]) if dom.tags and dom.tags[0][0] == "html" else {}
    assert html.get("data-probe") == "loaded"  # the probe ran: scripts do run on this page
    assert "data-xss" not in html, html
    assert "data-dialogs" not in html, html  # no alert, confirm or prompt
    for tag, attrs in dom.tags:
        assert "data-xss" not in attrs, (tag, attrs)
        assert not [a for a in attrs if a.startswith("on")], (tag, attrs)
        assert tag not in ("iframe", "svg", "object", "embed"), (tag, attrs)
        if tag == "script":
            assert attrs.get("src", "").endswith(("assets/gallery.js", "assets/probe.js")), attrs
        for key in ("href", "src"):
            assert ":" not in attrs.get(key, "").split("/")[0], (tag, attrs)


def test_no_payload_runs_on_the_index(xss_site):
    dom = chromium_dom(_with_probe(xss_site / "index.html", xss_site).as_uri())
    _inert(dom)
    text = "".join(dom.text)
    assert _payload(0) in text and _payload(1) in text  # shown, as text
    assert "Skipped (damaged) entries" in text and "should be a finite number" in text
    assert dom.tags[0][1].get("data-csp-violations") is None  # nothing even tried to run


@pytest.mark.parametrize("entry_id", ["loop-text", "mocap-text"])
def test_no_payload_runs_on_an_entry_page(xss_site, entry_id):
    page = xss_site / "entries" / entry_id / "index.html"
    dom = chromium_dom(_with_probe(page, xss_site).as_uri())
    _inert(dom)
    text = "".join(dom.text)
    assert _payload(0) in text or _payload(3) in text
    assert any(t == "th" for t, _ in dom.tags)  # the facts table is there


def _csp(page: Path) -> str:
    dom = Dom(page.read_text())
    metas = [a for t, a in dom.tags if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert len(metas) == 1
    return metas[0]["content"]


def test_every_page_has_a_csp_that_forbids_inline_script(xss_site):
    pages = [p for p in xss_site.rglob("index.html")]
    assert len(pages) >= 3
    for page in pages:
        policy = {d.split()[0]: d.split()[1:] for d in _csp(page).split(";") if d.strip()}
        assert policy["script-src"] == ["'self'"], policy
        assert policy["default-src"] == ["'none'"] and policy["object-src"] == ["'none'"]
        assert "'unsafe-inline'" not in _csp(page) and "'unsafe-eval'" not in _csp(page)
        text = page.read_text()
        assert "<script>" not in text
        assert not [a for _, attrs in Dom(text).tags for a in attrs if a.startswith("on")]


_INJECTED = (
    f'<script>{_MARK.format("inline")}</script><img src="missing.png" onerror="{_MARK.format("handler")}">'
)


@pytest.mark.parametrize("with_csp", [True, False])
def test_the_csp_blocks_an_injected_script_in_chromium(xss_site, with_csp):
    """Real markup injected into a page: with the page's CSP nothing runs and Chromium reports
    the violations; without it (the control) the same markup runs, so the check can fail."""
    page = xss_site / "index.html"
    text = page.read_text().replace("<main>", "<main>" + _INJECTED, 1)
    if not with_csp:
        meta = text.index('<meta http-equiv="Content-Security-Policy"')
        text = text[:meta] + text[text.index(">", meta) + 1 :]
    injected = xss_site / f"injected-{with_csp}.html"
    injected.write_text(text)
    dom = chromium_dom(_with_probe(injected, xss_site).as_uri())
    html = dom.tags[0][1]
    assert html.get("data-probe") == "loaded"
    if with_csp:
        assert "data-xss" not in html
        assert "script-src-elem" in html.get("data-csp-violations", "")
        assert "script-src-attr" in html.get("data-csp-violations", "")
    else:
        assert html.get("data-xss")  # the injected markup ran
