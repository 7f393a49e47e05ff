"""The library gallery: a static site, checked as files and in real headless Chromium."""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import zipfile
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import click
import pytest
from click.testing import CliRunner

from videoloop.cli import main

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "walker_green.mp4"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
TITLE = 'Female <walk> & "quotes"'


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


class Tags(HTMLParser):
    """Every start tag as (name, attrs dict), and the page's text."""

    def __init__(self, text: str):
        super().__init__()
        self.tags, self.text = [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)

    def find(self, tag, **attrs):
        return [a for t, a in self.tags if t == tag and all(a.get(k) == v for k, v in attrs.items())]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A library of two loops, a BVH run, a damaged entry and a style preset; its gallery."""
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    root = tmp_path_factory.mktemp("gallery")
    loop = root / "walk.loop"
    assert run("find", SAMPLE, "-o", loop, "-q").exit_code == 0
    bvh = root / "run.bvh"
    write_bvh(synthetic_walk(n_strides=2.0).motion, bvh)
    lib = root / "lib"
    from videoloop.style import learn, save_preset

    neutral = synthetic_walk(n_strides=3.0).motion
    stooped = synthetic_walk(n_strides=3.0, stride_frames=40, lean_deg=20, step_length=24).motion
    save_preset(learn(neutral, stooped, name="stooped"), lib / "styles" / "stooped.json")
    (lib / "styles" / "broken-style.json").write_text("{")
    adds = [
        (loop, "--subject", "female", "--motion", "walk", "--tag", "slow", "--title", TITLE),
        (loop, "--subject", "child", "--motion", "walk", "--tag", "side", "--title", "Child walk"),
        (bvh, "--motion", "run", "--style", "neutral", "--title", "Mocap run"),
    ]
    for args in adds:
        res = run("library", "--library", lib, "add", *args)
        assert res.exit_code == 0, res.output
    broken = lib / "entries" / "broken-one"
    broken.mkdir()
    (broken / "entry.json").write_text('{"id": "broken-one", ')
    res = run("library", "--library", lib, "gallery", "-o", root / "site", "--json")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert [p["id"] for p in info["problems"]] == ["broken-one"]
    assert info["styles"] == ["broken-style", "stooped"]
    return root / "site"


IDS = {"female-walk-quotes", "child-walk", "mocap-run"}


def _local_refs(page: Path):
    """Every src/href of a page, with the file it points to."""
    tags = Tags(page.read_text())
    for _tag, attrs in tags.tags:
        for key in ("src", "href"):
            if key in attrs:
                yield attrs[key], page.parent / unquote(urlsplit(attrs[key]).path)


def test_site_is_self_contained(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) == 1 + len(IDS)
    for page in pages:
        for ref, target in _local_refs(page):
            assert "://" not in ref and not ref.startswith("//"), (page, ref)
            assert target.exists(), (page, ref)
    for text_file in [*pages, *site.glob("assets/*")]:
        text = text_file.read_text()
        assert "http://" not in text and "https://" not in text, text_file
        assert "@import" not in text


def test_index_lists_entries_styles_and_problems(site):
    text = (site / "index.html").read_text()
    tags = Tags(text)
    assert {a["data-id"] for a in tags.find("li") if "data-id" in a} == IDS
    assert "Female &lt;walk&gt; &amp; &quot;quotes&quot;" in text and TITLE not in text  # escaped
    assert "broken-one" in text and "Skipped (damaged) entries" in text
    styles = text[text.index("Style presets") :]
    assert "<strong>stooped</strong>" in styles and "channel maps" in styles
    assert "<strong>broken-style</strong>" in styles and "damaged" in styles
    assert tags.find("meta", name="viewport")


def test_entry_page_files(site):
    entry = json.loads((site / "entries" / "child-walk" / "entry.json").read_text())
    page = (site / "entries" / "child-walk" / "index.html").read_text()
    links = {a["href"] for a in Tags(page).find("a") if "download" in a}
    assert {
        "loop.gif",
        "loop.mp4",
        "child-walk-frames.zip",
        "import_loop.py",
        "import_loop_maya.py",
        "report.json",
        "plate.png",
    } <= links
    for label, value in (
        ("Total frames", "100"),
        ("Best frames", entry["loop"]["best_frames"]),
        ("Range", str(entry["loop"]["range"])),
        ("Frame rate", "25 fps"),
        ("Seconds", f"{entry['loop']['seconds']:.2f} s per cycle"),
        ("Seam ratio", f"{entry['loop']['seam_ratio']:.2f}"),
    ):
        assert f'<th scope="row">{label}</th><td>{value}</td>' in page, label
    with zipfile.ZipFile(site / "entries" / "child-walk" / "child-walk-frames.zip") as zf:
        names = zf.namelist()
    assert sum(n.endswith(".png") for n in names) == 24
    assert "child-walk-frames/loop.json" in names and "child-walk-frames/import_loop.py" in names
    mocap = (site / "entries" / "mocap-run" / "index.html").read_text()
    assert {"run.bvh", "preview.gif"} <= {a["href"] for a in Tags(mocap).find("a") if "download" in a}
    assert '<th scope="row">Cycle</th><td>36 frames' in mocap  # the synthetic walk's stride


# ------------------------------------------------------------------ in Chromium


def chromium_dom(url: str) -> Tags:
    if CHROMIUM is None:
        pytest.skip("chromium is not installed")
    with tempfile.TemporaryDirectory() as profile:
        res = subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                "--disable-extensions",
                f"--user-data-dir={profile}",
                "--virtual-time-budget=2000",
                "--dump-dom",
                url,
            ],
            capture_output=True,
            text=True,
            timeout=90,
        )
    assert res.returncode == 0, res.stderr[-2000:]
    assert "<body" in res.stdout, res.stderr[-2000:]
    return Tags(res.stdout)


def _shown(dom: Tags) -> set:
    return {a["data-id"] for a in dom.find("li") if "data-id" in a and "hidden" not in a}


def test_gallery_in_chromium_shows_and_filters(site):
    index = (site / "index.html").resolve().as_uri()
    dom = chromium_dom(index)
    body = dom.find("body")[0]
    assert _shown(dom) == IDS and body["data-shown-count"] == "3"
    assert body["data-images-broken"] == "0"
    imgs = [a for a in dom.find("img")]
    assert len(imgs) == 3 and all(a.get("data-ok") == "1" for a in imgs)
    assert "3 of 3 entries shown" in "".join(dom.text)
    cases = {
        "motion=walk": {"female-walk-quotes", "child-walk"},
        "subject=child": {"child-walk"},
        "motion=walk&tag=slow": {"female-walk-quotes"},
        "motion=run&subject=child": set(),
    }
    for fragment, want in cases.items():
        dom = chromium_dom(f"{index}#{fragment}")
        assert _shown(dom) == want, fragment
        assert dom.find("body")[0]["data-shown-count"] == str(len(want))
        assert f"{len(want)} of 3 entries shown" in "".join(dom.text)


def test_filter_menus_in_chromium(site, tmp_path):
    """Choosing in the menus (a change event, as a user's click makes) filters and updates the hash."""
    copy = tmp_path / "site"
    shutil.copytree(site, copy)
    (copy / "assets" / "menu-test.js").write_text(
        'window.addEventListener("load", function () {'
        'var s = document.getElementById("f-subject"); s.value = "female";'
        's.dispatchEvent(new Event("change"));'
        'document.body.setAttribute("data-hash", window.location.hash); });'
    )
    page = copy / "index.html"  # a script file: the pages' CSP forbids inline script
    page.write_text(page.read_text().replace("</body>", '<script src="assets/menu-test.js"></script></body>'))
    dom = chromium_dom(page.resolve().as_uri())
    assert _shown(dom) == {"female-walk-quotes"}
    assert dom.find("body")[0]["data-hash"] == "#subject=female"


def test_entry_page_in_chromium(site):
    dom = chromium_dom((site / "index.html").resolve().as_uri())
    href = next(a["href"] for a in dom.find("a") if a.get("href", "").endswith("child-walk/index.html"))
    page = (site / href).resolve()
    dom = chromium_dom(page.as_uri())
    imgs = dom.find("img")
    assert {a["src"] for a in imgs} == {"loop.gif", "plate.png"}
    assert all(a.get("data-ok") == "1" for a in imgs)
    assert dom.find("body")[0]["data-images-broken"] == "0"
    assert dom.find("video", src="loop.mp4")
    text = "".join(dom.text)
    assert "Child walk" in text and "Total frames" in text and "Seam ratio" in text
    back = [
        a["href"]
        for a in dom.find("a")
        if "All entries" in a.get("href", "") or a.get("href") == "../../index.html"
    ]
    assert back and (page.parent / back[0]).resolve() == (site / "index.html").resolve()


def test_broken_image_is_marked(site, tmp_path):
    copy = tmp_path / "site"
    shutil.copytree(site, copy)
    (copy / "entries" / "child-walk" / "loop.gif").unlink()
    dom = chromium_dom((copy / "index.html").resolve().as_uri())
    marks = {a["src"].split("/")[1]: a.get("data-ok") for a in dom.find("img")}
    assert marks == {"female-walk-quotes": "1", "child-walk": "0", "mocap-run": "1"}
    assert dom.find("body")[0]["data-images-broken"] == "1"


def test_entry_removed_during_build_is_skipped(site, tmp_path, monkeypatch):
    """An entry whose files vanish while the gallery is built is skipped, not fatal."""
    from videoloop.library import Library, build_gallery
    from videoloop.library import gallery as gallery_mod

    shutil.copytree(site.parent / "lib", tmp_path / "lib")
    lib = Library(tmp_path / "lib")
    real = gallery_mod._link_or_copy

    def vanishing(src, dst):
        if "child-walk" in src.parts:
            src.unlink(missing_ok=True)  # removed by someone else just now
        real(src, dst)

    monkeypatch.setattr(gallery_mod, "_link_or_copy", vanishing)
    info = build_gallery(lib, tmp_path / "site")
    assert set(info.entries) == IDS - {"child-walk"}
    assert {p.folder.name for p in info.skipped} == {"broken-one", "child-walk"}
    assert not (tmp_path / "site" / "entries" / "child-walk").exists()
    assert "child-walk" in (tmp_path / "site" / "index.html").read_text()  # listed as skipped


def test_frames_as_files_cost_no_bytes_and_work_when_copied(site, tmp_path):
    """--frames-files: no zip; each frame a hard link of the library's file, listed on the entry page
    (a hostile file name escaped and quoted); a copy of the site, the library gone, still has them all."""
    import os

    lib = tmp_path / "lib"
    shutil.copytree(site.parent / "lib", lib)
    frames = lib / "entries" / "child-walk" / "rotoscope"
    odd = 'odd "name" <b>#1?.txt'
    (frames / odd).write_text("odd")
    out = tmp_path / "site"
    res = run("library", "--library", lib, "gallery", "-o", out, "--frames-files", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["zips"] == {"written": 0, "linked": 0}
    assert not list(out.rglob("*.zip"))
    folder = out / "entries" / "child-walk" / "child-walk-frames"
    published = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    want = sorted(p.name for p in frames.iterdir() if p.is_file() and not p.name.startswith("."))
    assert published == want and sum(n.endswith(".png") for n in want) == 24
    assert all(os.path.samefile(folder / n, frames / n) for n in want)  # links: no bytes
    page = (out / "entries" / "child-walk" / "index.html").read_text()
    assert odd not in page and "<b>" not in page
    copy = tmp_path / "copied"
    shutil.copytree(out, copy)
    shutil.rmtree(out)
    shutil.rmtree(lib)
    dom = chromium_dom((copy / "entries" / "child-walk" / "index.html").resolve().as_uri())
    links = [a["href"] for a in dom.find("a") if "download" in a and "child-walk-frames/" in a["href"]]
    assert len(links) == len(want)
    page_dir = copy / "entries" / "child-walk"
    targets = sorted(
        (page_dir / unquote(urlsplit(h).path)).relative_to(page_dir / "child-walk-frames").as_posix()
        for h in links
    )
    assert targets == want
    assert (page_dir / "child-walk-frames" / odd).read_text() == "odd"
    assert all((page_dir / unquote(urlsplit(h).path)).stat().st_nlink == 1 for h in links)
    assert dom.find("details") and dom.find("body")[0]["data-images-broken"] == "0"
