"""The gallery's Styles part: library presets of both methods, built-in recipes and postures (headless Chromium)."""

from __future__ import annotations

import json
import shutil

import pytest
from click.testing import CliRunner

from videoloop.cli import cli
from videoloop.mocap.synth import synthetic_walk
from videoloop.style import learn, save_preset
from videoloop.style.modify import POSTURE_PRESETS, RECIPES
from videoloop.style.proportional import ProportionalPreset, learn_proportional, save_proportional

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"]
EVIL = '<img src=x onerror="document.title=1">&"'


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    root = tmp_path_factory.mktemp("gallery_styles")
    lib = root / "lib"
    walk = synthetic_walk(n_strides=4, stride_frames=36).motion
    lean = synthetic_walk(n_strides=4, stride_frames=36, lean_deg=10.0).motion
    save_preset(learn(walk, lean, name="lean"), lib / "styles" / "lean.json")
    p = learn_proportional(walk, lean, name=EVIL)
    src = dict(p.source, licence="<b>CC</b> & co")
    p = ProportionalPreset(p.name, p.neutral, p.styled, p.rotations, p.phases, p.timing, src, p.conceptual)
    save_proportional(p, lib / "styles" / "evil.json")
    (lib / "styles" / "broken.json").write_text("{")
    r = CliRunner().invoke(
        cli, ["library", "--library", str(lib), "gallery", "-o", str(root / "site"), "--json"]
    )
    assert r.exit_code == 0, r.output
    assert sorted(json.loads(r.stdout)["styles"]) == sorted([EVIL, "broken", "lean"])
    return root / "site"


def test_styles_part_is_escaped_text(site):
    html = (site / "index.html").read_text()
    part = html[html.index('<section class="styles"') :]
    assert EVIL not in part and "<b>CC</b>" not in part  # escaped, never markup
    assert "&lt;img src=x onerror=&quot;document.title=1&quot;&gt;&amp;&quot;" in part
    assert "<script>" not in html and "onerror=" not in html.replace("onerror=&quot;", "")


@pytest.mark.skipif(
    not shutil.which(CHROMIUM) and not __import__("os").path.exists(CHROMIUM), reason="no chromium"
)
def test_styles_shown_in_headless_chromium(site, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 1600})
            errors = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.goto((site / "index.html").resolve().as_uri())
            page.wait_for_load_state("load")
            section = page.locator("section.styles")
            assert section.is_visible()
            text = section.inner_text()
            assert page.title() != "1"  # the name's onerror never ran
            assert section.locator("img, b").count() == 0
            items = section.locator("ul.style-presets li")
            assert items.count() == 3
            by_method = {
                items.nth(i).get_attribute("data-method"): items.nth(i).inner_text() for i in range(3)
            }
            assert by_method["proportional"].startswith(EVIL)
            assert "proportional: 5 key poses, 20 variables" in by_method["proportional"]
            assert "licence: <b>CC</b> & co" in by_method["proportional"]
            assert "keyframe: " in by_method["keyframe"] and "channel maps" in by_method["keyframe"]
            assert "damaged" in by_method[""]
            rows = section.locator("table.recipes tr")
            assert rows.count() == len(RECIPES)
            sad = section.locator("tr[data-recipe='sad']").inner_text()
            assert "B H" in sad and "short paths, head down" in sad
            assert section.locator("table.postures tr").count() == len(POSTURE_PRESETS)
            for name, what in POSTURE_PRESETS.items():
                assert what in text, name
            assert not [e for e in errors if "Content Security Policy" in e], errors
            section.scroll_into_view_if_needed()
            page.screenshot(path=str(tmp_path / "styles.png"), full_page=True)
            import os

            if os.environ.get("VIDEOLOOP_SCREENSHOT"):
                shutil.copy(tmp_path / "styles.png", os.environ["VIDEOLOOP_SCREENSHOT"])
        finally:
            browser.close()
