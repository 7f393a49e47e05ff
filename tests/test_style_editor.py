"""The style editor: its API, and the page in real headless Chromium (Playwright, /usr/bin/chromium)."""

from __future__ import annotations

import json
import shutil
import urllib.error
import urllib.request

import numpy as np
import pytest

from videoloop.mocap import read_bvh
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.proportional import ProportionalPreset, learn_proportional, save_proportional
from videoloop.style.proportional.editor import EditorSession, serve_editor

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _made(walk, name, hip_drop, bend):
    p = learn_proportional(walk, walk, name=name)
    styled = {f: p.neutral[f].copy() for f in p.neutral}
    rot = {f: np.zeros_like(r) for f, r in p.rotations.items()}
    for f in styled:
        styled[f][:, 1] -= hip_drop
        rot[f][:, 1] = [bend, 0.0, 0.0]
    return ProportionalPreset(name, p.neutral, styled, rot, p.phases, p.timing, p.source, p.conceptual)


@pytest.fixture(scope="module")
def editor(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("editor")
    walk = synthetic_walk(n_strides=4, stride_frames=36).motion
    lib = tmp / "lib"
    save_proportional(_made(walk, "droop", 0.04, 20.0), lib / "styles" / "droop.json")
    save_proportional(_made(walk, "<b>bold</b>", -0.01, -8.0), lib / "styles" / "bold.json")
    (lib / "styles" / "broken.json").write_text("{not json")
    from videoloop.style import learn, save_preset

    lean = synthetic_walk(n_strides=4, stride_frames=36, lean_deg=10.0).motion
    save_preset(learn(walk, lean, name="lean"), lib / "styles" / "lean.json")  # a keyframe preset
    session = EditorSession(walk, lib, tmp / "out.bvh")
    server = serve_editor(session)
    yield session, server
    server.shutdown()
    server.server_close()


def _wait(page, expression, timeout_s=60.0):
    """Poll a JS expression until truthy (the page's CSP forbids the eval wait_for_function uses)."""
    import time

    end = time.monotonic() + timeout_s
    while not page.evaluate(expression):
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {expression}")
        page.wait_for_timeout(50)


def _call(url, *, token=None, body=None, host=None):
    req = urllib.request.Request(url, data=None if body is None else json.dumps(body).encode())
    if token:
        req.add_header("X-Videoloop-Token", token)
    if host:
        req.add_header("Host", host)
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as err:
        return err.code, err.read()


def test_api_needs_the_token_and_the_local_host(editor):
    session, server = editor
    base = server.url.split("/?")[0]
    assert server.server_address[0] == "127.0.0.1"
    assert _call(base + "/")[0] == 403
    assert _call(base + "/api/state")[0] == 403
    assert _call(base + "/api/preview", token="wrong", body={})[0] == 403
    assert _call(server.url, host="evil.example:80")[0] == 403
    status, body = _call(base + "/api/state", token=session.token)
    state = json.loads(body)
    assert status == 200
    names = {p["name"]: p for p in state["presets"]}
    assert names["droop"]["enabled"] and names["broken"]["enabled"] is False
    assert _call(base + "/api/preview", token=session.token, body={"weights": {"nope": 1}})[0] == 400
    assert _call(base + "/api/preview", token=session.token, body={"weights": {"droop": "x"}})[0] == 400


def test_weights_change_the_preview_and_the_file(editor, tmp_path):
    session, _ = editor
    zero, one = session.styled({}), session.styled({"droop": 1.0})
    assert np.array_equal(zero.values, session.motion.values)
    assert np.abs(one.values - zero.values).max() > 1.0
    both = session.styled({"droop": 1.0, "lean": 1.0})  # keyframe first, then proportional
    assert {e["name"]: e["method"] for e in session.entries}["lean"] == "keyframe"
    assert np.abs(both.values[: one.n_frames] - one.values[: both.n_frames]).max() > 1.0


@pytest.mark.skipif(
    not shutil.which(CHROMIUM) and not __import__("os").path.exists(CHROMIUM), reason="no chromium"
)
def test_page_in_headless_chromium(editor, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    session, server = editor
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            page = browser.new_page()
            page.goto(server.url)
            _wait(page, "+document.getElementById('view').dataset.version >= 1")
            sliders = page.locator("input[type=range][data-name]")
            assert sliders.count() == 4
            # names from files are shown as text, not markup
            assert page.locator("#presets b").count() == 0
            assert "<b>bold</b>" in page.locator("#presets").inner_text()
            assert page.locator("input[data-name='broken']").is_disabled()
            page.click("#play")  # pause, then hold one frame
            page.evaluate(
                "f => { const e = document.getElementById('frame'); e.value = f; e.dispatchEvent(new Event('input')); }",
                20,
            )
            before = page.evaluate("document.getElementById('view').toDataURL()")
            page.click("#write")
            _wait(page, "document.getElementById('status').dataset.writes === '1'")
            neutral_file = read_bvh(session.output)
            assert np.allclose(neutral_file.values, session.motion.values, atol=1e-4)
            v = page.evaluate("document.getElementById('view').dataset.version")
            page.locator("input[data-name='droop']").fill("1")
            _wait(page, f"+document.getElementById('view').dataset.version > {v}")
            page.evaluate(
                "f => { const e = document.getElementById('frame'); e.value = f; e.dispatchEvent(new Event('input')); }",
                20,
            )
            after = page.evaluate("document.getElementById('view').toDataURL()")
            assert after != before  # the pose drawn changed
            page.click("#write")
            _wait(page, "document.getElementById('status').dataset.writes === '2'")
            styled_file = read_bvh(session.output)
            expected = session.styled({"droop": 1.0})
            assert styled_file.n_frames == expected.n_frames
            assert np.allclose(styled_file.values, expected.values, atol=1e-4)
            assert not np.allclose(styled_file.values[: neutral_file.n_frames], neutral_file.values, atol=0.1)
            page.screenshot(path=str(tmp_path / "editor.png"))
        finally:
            browser.close()


def test_procedural_settings_are_checked_and_match_modify(editor):
    from videoloop.style.modify import ModifyConfig, PathConfig, blend_variants, modify, recipe_config

    session, server = editor
    base = server.url.split("/?")[0]
    for bad in (
        {"paths": 9},
        {"paths": "long"},
        {"timing": "fast"},
        {"amount": -1},
        {"postures": {"<x>": 1}},
        {"postures": {"head_down": True}},
        {"gain": 1},
        [],
    ):
        status, _ = _call(base + "/api/preview", token=session.token, body={"weights": {}, "procedural": bad})
        assert status == 400, bad
    walk = session.motion
    assert np.array_equal(
        session.styled({}, {"paths": 1.0, "timing": "accel", "amount": 0}).values, walk.values
    )
    for name in ("tired", "afraid", "angry", "relaxed"):  # very short paths (exact), the rest precomputed
        r = json.loads(_call(base + "/api/state", token=session.token)[1])["procedural"]["recipes"]
        r = next(x for x in r if x["name"] == name)
        got = session.styled({}, {k: r[k] for k in ("paths", "timing", "amount", "postures")})
        assert np.abs(got.values - modify(walk, config=recipe_config(name)).values).max() < 1e-9, name
    # between the precomputed versions: the paper's run-time interpolation
    got = session.styled({}, {"paths": 0.8, "timing": "constant", "amount": 0.5})
    want = blend_variants(session.variants(), paths=-0.4, timing=-0.5)
    assert np.abs(got.values - want.values).max() < 1e-9
    exact = modify(walk, config=ModifyConfig(paths=PathConfig(gain=0.8)))
    assert np.abs(got.values - exact.values).max() > 1e-3  # (it is an interpolation, not the exact gain)
    # presets go after the paths and timing, the posture last
    both = session.styled({"droop": 1.0}, {"paths": 1.5, "postures": {"head_down": 1.0}})
    assert np.abs(both.values - session.styled({"droop": 1.0}).values[: both.n_frames]).max() > 1.0


@pytest.mark.skipif(
    not shutil.which(CHROMIUM) and not __import__("os").path.exists(CHROMIUM), reason="no chromium"
)
def test_procedural_sliders_in_headless_chromium(editor, tmp_path):
    from videoloop.style.modify import ModifyConfig, PathConfig, modify, recipe_config

    sync_api = pytest.importorskip("playwright.sync_api")
    session, server = editor
    walk = session.motion
    hold = "f => { const e = document.getElementById('frame'); e.value = f; e.dispatchEvent(new Event('input')); }"
    picture = "document.getElementById('view').toDataURL()"
    version = "+document.getElementById('view').dataset.version"
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": 1150, "height": 900})
            page.goto(server.url)
            _wait(page, f"{version} >= 1")
            assert page.locator("input[data-posture]").count() == 8
            assert page.locator("#recipe option").count() == 12  # custom + the 11 recipes
            page.click("#play")
            page.evaluate(hold, 20)
            before = page.evaluate(picture)
            v = page.evaluate(version)
            page.locator("#paths").fill("1.5")
            _wait(page, f"{version} > {v}")
            page.evaluate(hold, 20)
            longer = page.evaluate(picture)
            assert longer != before  # the pose drawn changed
            page.click("#write")
            _wait(page, "document.getElementById('status').dataset.writes === '1'")
            want = modify(walk, config=ModifyConfig(paths=PathConfig(gain=1.5)))
            got = read_bvh(session.output)
            assert got.n_frames == want.n_frames
            assert np.abs(got.values - want.values).max() < 1e-6
            assert np.abs(got.values - walk.values).max() > 0.5
            v = page.evaluate(version)
            page.select_option("#recipe", "sad")
            _wait(page, f"{version} > {v}")
            assert page.locator("#paths").input_value() == "0.5"
            assert page.locator("input[data-posture='head_down']").input_value() == "1"
            assert "head down" in page.locator("#recipe-note").inner_text()
            page.evaluate(hold, 20)
            assert page.evaluate(picture) not in (before, longer)
            page.click("#write")
            _wait(page, "document.getElementById('status').dataset.writes === '2'")
            got = read_bvh(session.output)
            want = modify(walk, config=recipe_config("sad"))
            assert np.abs(got.values - want.values).max() < 1e-6
            # the 3D view: another picture of the same pose, turned by dragging
            page.evaluate(hold, 20)
            side = page.evaluate(picture)
            page.select_option("#camera", "3d")
            page.evaluate(hold, 20)
            turned = page.evaluate(picture)
            assert turned != side
            box = page.locator("#view").bounding_box()
            page.mouse.move(box["x"] + 300, box["y"] + 200)
            page.mouse.down()
            page.mouse.move(box["x"] + 420, box["y"] + 260, steps=5)
            page.mouse.up()
            page.evaluate(hold, 20)
            assert page.evaluate(picture) not in (side, turned)
            page.screenshot(path=str(tmp_path / "editor_procedural.png"))
            import os

            if os.environ.get("VIDEOLOOP_SCREENSHOT"):
                shutil.copy(tmp_path / "editor_procedural.png", os.environ["VIDEOLOOP_SCREENSHOT"])
        finally:
            browser.close()
