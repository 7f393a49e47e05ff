"""A participant completes a study in real headless Chromium, on a desktop and on a phone.

Playwright drives the system Chromium (``/usr/bin/chromium``); nothing is downloaded. Screenshots go
to the test's temporary folder, or to ``$VIDEOLOOP_SURVEY_SHOTS`` when set (to look at them).
"""

from __future__ import annotations

import os
import shutil
import sqlite3
from pathlib import Path

import pytest

pytest.importorskip("starlette")
sync_api = pytest.importorskip("playwright.sync_api")

from videoloop.survey import load_study, paper_scales, sliders  # noqa: E402
from videoloop.survey.example import make_example_study  # noqa: E402
from videoloop.survey.loadsim import ServerProcess  # noqa: E402
from videoloop.survey.study import forced_choice  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="chromium is not installed")


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    root = tmp_path_factory.mktemp("survey_browser")
    questions = paper_scales() + sliders(["happy"]) + (forced_choice(("style1", "neutral")),)
    study_dir = make_example_study(
        root, name="Walks <i>&</i> you", n_clips=2, questions=questions, size=(320, 240)
    )
    server = ServerProcess(study_dir)
    yield study_dir, server
    server.stop()


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _shot(page, tmp_path, name):
    path = tmp_path / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    dest = os.environ.get("VIDEOLOOP_SURVEY_SHOTS")
    if dest:
        Path(dest).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(dest) / path.name)
    return path


def _wait(page, expression, timeout_s=20.0):
    """Poll ``expression`` with page.evaluate (wait_for_function evals, which the page's CSP forbids)."""
    import time

    deadline = time.monotonic() + timeout_s
    while not page.evaluate(expression):
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {expression}")
        time.sleep(0.05)


def _answer_clip(page, choices, *, tap):
    click = (lambda loc: loc.tap()) if tap else (lambda loc: loc.click())
    _wait(page, "document.getElementById('stimulus').readyState >= 2")
    # the video plays (H.264 or VP9), and replay starts it again
    _wait(page, "document.getElementById('stimulus').currentTime > 0.1")
    click(page.locator("#replay"))
    assert page.evaluate("document.getElementById('stimulus').currentTime") < 0.5
    _wait(page, "!document.getElementById('stimulus').paused")
    for qid, value in choices.items():
        if not qid.endswith("-slider"):
            click(page.locator(f'input[name="{qid}"][value="{value}"]').locator(".."))
    # an untouched slider blocks going on, with a hint
    click(page.locator("#next"))
    assert page.locator("#hint").is_visible()
    assert page.locator(".progress-text").is_visible() and "/answer" not in page.url
    for qid, value in choices.items():
        if qid.endswith("-slider"):
            page.locator(f'input[type=range][data-name="{qid}"]').focus()
            for _ in range(value - 50):
                page.keyboard.press("ArrowRight")
    key = page.locator('input[name="clip"]').get_attribute("value")
    with page.expect_navigation():
        click(page.locator("#next"))
    return key


def _complete(browser, server, tmp_path, *, name, viewport, mobile, stop_after=None, context=None):
    ctx = context or browser.new_context(viewport=viewport, is_mobile=mobile, has_touch=mobile)
    page = ctx.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(server.url + "/")
    _shot(page, tmp_path, f"{name}-consent")
    # starting without consent is blocked by the browser (required checkbox)
    page.locator("#start").click()
    assert "/p/" not in page.url
    page.locator("#consent").check()
    page.locator("#start").click()
    page.wait_for_url("**/p/*")
    token = page.url.rsplit("/", 1)[1]
    given = {}
    for k in range(2):
        assert page.locator(".progress-text").inner_text() == f"Video {k + 1} of 2"
        if k == 0:
            _shot(page, tmp_path, f"{name}-clip")
            width = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
            assert width[0] <= width[1], f"the page scrolls sideways: {width}"
        choices = {"sad-happy": -2 + k, "weak-strong": 2, "happy-slider": 60 + 10 * k, "characteristic": k}
        key = _answer_clip(page, choices, tap=mobile)
        given[key] = choices
        if stop_after == k + 1:
            ctx.close()
            return token, given, errors
    assert page.locator("#done").is_visible()
    ctx.close()
    return token, given, errors


def _stored(study_dir, token):
    con = sqlite3.connect(study_dir / "answers.sqlite")
    try:
        return {
            (c, q): v
            for c, q, v in con.execute("SELECT clip, question, value FROM answers WHERE token = ?", (token,))
        }
    finally:
        con.close()


def _expect(study, given):
    out = {}
    for key, choices in given.items():
        clip = study.clip_by_key(key).id
        for q in study.questions:
            out[(clip, q.id)] = float(choices.get(q.id, 0))
    return out


@pytest.mark.parametrize(
    "name, viewport, mobile",
    [("desktop", {"width": 1280, "height": 900}, False), ("phone", {"width": 390, "height": 844}, True)],
)
def test_participant_completes_the_study(served, browser, tmp_path, name, viewport, mobile):
    study_dir, server = served
    token, given, errors = _complete(browser, server, tmp_path, name=name, viewport=viewport, mobile=mobile)
    assert errors == []
    assert _stored(study_dir, token) == _expect(load_study(study_dir), given)


def test_participant_stops_and_comes_back(served, browser, tmp_path):
    study_dir, server = served
    token, given, _ = _complete(
        browser,
        server,
        tmp_path,
        name="resume",
        viewport={"width": 390, "height": 844},
        mobile=True,
        stop_after=1,
    )
    ctx = browser.new_context(viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True)
    page = ctx.new_page()
    page.goto(f"{server.url}/p/{token}")
    assert page.locator(".progress-text").inner_text() == "Video 2 of 2"
    first = next(iter(given))
    assert page.locator('input[name="clip"]').get_attribute("value") != first
    choices = {"sad-happy": 1, "weak-strong": -1, "happy-slider": 55, "characteristic": 1}
    given[_answer_clip(page, choices, tap=True)] = choices
    assert page.locator("#done").is_visible()
    ctx.close()
    assert _stored(study_dir, token) == _expect(load_study(study_dir), given)


def test_report_page_renders(served, browser, tmp_path):
    from videoloop.survey import analyse, open_store, write_report
    from videoloop.survey.analysis import AnalysisConfig

    study_dir, _ = served
    study = load_study(study_dir)
    store = open_store(None, study=study, folder=study_dir)
    answers = store.answers()
    store.close()
    out = write_report(study, analyse(study, answers, config=AnalysisConfig(n_boot=200)), tmp_path / "report")
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    page.goto((out / "index.html").as_uri())
    assert page.locator("#confusion img").evaluate("i => i.naturalWidth") > 100
    assert "&" in page.locator("h1").inner_text() and "<i>" in page.locator("h1").inner_text()
    _shot(page, tmp_path, "report")
    page.close()
