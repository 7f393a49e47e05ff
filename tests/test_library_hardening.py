"""The library on inputs nobody planned for: links, FIFOs, crafted entry.json, escapes, full disks.

Each test is a regression test of a bug found by probing the library (issue
13): it failed before the fix.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import click
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from videoloop.cli import main
from videoloop.library import Library

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "library"
LOOP_ID = "walker-on-a-green-screen"
MOCAP_ID = "procedural-walk-bvh"
EXIT_CODES = {0, 2, 3, 4, 5, 6}


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args, color=False):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False, color=color)


def lib_args(lib, *args):
    return ["library", "--library", str(lib), *args]


def make_library(dest: Path, ids=(LOOP_ID, MOCAP_ID)) -> Path:
    """A small library copied from the shipped one (no find needed)."""
    for i in ids:
        shutil.copytree(SHIPPED / "entries" / i, dest / "entries" / i)
    shutil.copytree(SHIPPED / "styles", dest / "styles")
    return dest


def snapshot(folder: Path) -> dict:
    """Every path under ``folder`` with its bytes (files) or kind."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_file():
            out[rel] = p.read_bytes()
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = "special"
    return out


def one_line(text: str) -> bool:
    return len(text.strip().splitlines()) == 1


@pytest.fixture
def lib(tmp_path):
    return make_library(tmp_path / "lib")


def _edit(lib: Path, entry_id: str, change) -> None:
    path = lib / "entries" / entry_id / "entry.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


# ------------------------------------------------------------------ links are never followed out


def test_add_folder_does_not_copy_links(tmp_path):
    """A find folder whose similarity.png links to a private file, and a link to a folder."""
    secret = tmp_path / "private"
    secret.mkdir()
    (secret / "key.txt").write_text("SECRET-KEY")
    loop = tmp_path / "walk.loop"
    shutil.copytree(SHIPPED / "entries" / LOOP_ID, loop)
    (loop / "entry.json").unlink()
    # a find folder has frames/ (the library makes rotoscope/ from it) and a similarity map
    os.rename(loop / "rotoscope", loop / "frames")
    (loop / "frames" / "import_loop.py").unlink()
    (loop / "frames" / "import_loop_maya.py").unlink()
    (loop / "similarity.png").unlink()
    (loop / "similarity.png").symlink_to(secret / "key.txt")
    (loop / "notes").symlink_to(secret, target_is_directory=True)
    lib = tmp_path / "lib"
    res = run(*lib_args(lib, "add", loop, "--subject", "male", "--motion", "walk"))
    assert res.exit_code == 0, res.output
    entry = Library(lib).get(res.stdout.strip())
    published = b"".join(p.read_bytes() for p in entry.folder.rglob("*") if p.is_file())
    assert b"SECRET-KEY" not in published
    assert not (entry.folder / "notes").exists() and not (entry.folder / "similarity.png").exists()
    assert "similarity" not in entry.files
    assert "similarity.png: a link; not copied" in res.stderr and "notes: a link; not copied" in res.stderr


def _private(tmp_path) -> Path:
    """A small private folder outside the library (never the output's own folder: a copy that
    followed a link to it would recurse without end)."""
    private = tmp_path / "private"
    private.mkdir()
    (private / "secret.txt").write_text("SECRET")
    return private


def test_export_does_not_follow_links(lib, tmp_path):
    private = _private(tmp_path)
    entry = lib / "entries" / LOOP_ID
    (entry / "rotoscope" / "extra.png").symlink_to(private / "secret.txt")
    (entry / "linked-dir").symlink_to(private, target_is_directory=True)
    dest = tmp_path / "out"
    res = run(*lib_args(lib, "export", LOOP_ID, dest))
    assert res.exit_code == 0, res.output
    assert not (dest / "rotoscope" / "extra.png").exists() and not (dest / "linked-dir").exists()
    assert all(not p.is_symlink() for p in dest.rglob("*"))
    assert "extra.png: a link; not copied" in res.stderr and "linked-dir: a link" in res.stderr
    assert (dest / "plate.png").read_bytes() == (entry / "plate.png").read_bytes()


def test_gallery_zip_does_not_follow_links(lib, tmp_path):
    import zipfile

    private = _private(tmp_path)
    (lib / "entries" / LOOP_ID / "rotoscope" / "zz.png").symlink_to(private / "secret.txt")
    (lib / "entries" / LOOP_ID / "rotoscope" / "sub").symlink_to(private, target_is_directory=True)
    site = tmp_path / "site"
    res = run(*lib_args(lib, "gallery", "-o", site))
    assert res.exit_code == 0, res.output
    with zipfile.ZipFile(site / "entries" / LOOP_ID / f"{LOOP_ID}-frames.zip") as zf:
        names = zf.namelist()
        data = b"".join(zf.read(n) for n in names)
    assert sum(n.endswith(".png") for n in names) == 24 and b"SECRET" not in data
    assert "zz.png: a link; left out of the zip" in res.stderr and "sub: a link" in res.stderr
    assert all(not p.is_symlink() for p in site.rglob("*"))


def test_listed_file_that_is_a_link_inside_the_entry_is_refused(lib):
    entry = lib / "entries" / LOOP_ID
    (entry / "alias.png").symlink_to("plate.png")  # inside, but still a link
    _edit(lib, LOOP_ID, lambda d: d["files"].update(alias="alias.png"))
    res = run(*lib_args(lib, "list", "--json"))
    problems = json.loads(res.stdout)["problems"]
    assert [p["id"] for p in problems] == [LOOP_ID] and "is a link" in problems[0]["reason"]


def test_entry_folder_that_is_a_link_is_refused(lib, tmp_path):
    outside = tmp_path / "outside-entry"
    shutil.copytree(lib / "entries" / MOCAP_ID, outside)
    data = json.loads((outside / "entry.json").read_text())
    data["id"] = "linked"
    (outside / "entry.json").write_text(json.dumps(data))
    (lib / "entries" / "linked").symlink_to(outside, target_is_directory=True)
    res = run(*lib_args(lib, "list", "--json"))
    problems = {p["id"]: p["reason"] for p in json.loads(res.stdout)["problems"]}
    assert "link" in problems["linked"]
    assert run(*lib_args(lib, "show", "linked")).exit_code == 4


# ------------------------------------------------------------------ javascript: asset names


@pytest.mark.parametrize("name", ["javascript:alert(1)", "data:text", "a b.png", "-x.png", "x/../y.png"])
def test_asset_names_are_plain_file_names(lib, name):
    entry = lib / "entries" / LOOP_ID
    target = entry / name
    if "/" not in name:
        target.write_bytes(b"x")
    _edit(lib, LOOP_ID, lambda d: d["files"].update(gif=name))
    res = run(*lib_args(lib, "list", "--json"))
    problems = json.loads(res.stdout)["problems"]
    assert [p["id"] for p in problems] == [LOOP_ID] and "unsafe path" in problems[0]["reason"]


def test_no_javascript_link_on_the_entry_page(lib, tmp_path):
    (lib / "entries" / LOOP_ID / "javascript:alert(1)").write_bytes(b"x")
    _edit(lib, LOOP_ID, lambda d: d["files"].update(gif="javascript:alert(1)"))
    res = run(*lib_args(lib, "gallery", "-o", tmp_path / "site"))
    assert res.exit_code == 0
    from html.parser import HTMLParser

    refs = []

    class Refs(HTMLParser):
        def handle_starttag(self, tag, attrs):
            refs.extend(v for k, v in attrs if k in ("href", "src") and v)

    for page in (tmp_path / "site").rglob("*.html"):
        Refs().feed(page.read_text())
    assert refs and not [r for r in refs if ":" in r.split("/")[0]]  # no scheme: only files of the site
    assert LOOP_ID not in {r.split("/")[1] for r in refs if r.startswith("entries/")}  # refused, not shown


# ------------------------------------------------------------------ types checked on reading


@pytest.mark.parametrize(
    "path, value",
    [
        (("loop", "seconds"), "<img src=x onerror=alert(1)>"),
        (("loop", "length"), "24"),
        (("loop", "length"), 24.5),
        (("loop", "seam_ratio"), True),
        (("source", "total_frames"), "<b>100</b>"),
        (("source", "fps"), None),  # null is allowed
        (("subject",), "<script>"),
        (("tags",), ["ok", "<b>"]),
        (("loop",), "not an object"),
    ],
)
def test_entry_types_are_checked_when_read(lib, path, value):
    def change(d):
        obj = d
        for key in path[:-1]:
            obj = obj[key]
        obj[path[-1]] = value

    _edit(lib, LOOP_ID, change)
    res = run(*lib_args(lib, "list", "--json"))
    assert res.exit_code == 0
    problems = json.loads(res.stdout)["problems"]
    if value is None:
        assert problems == []
        return
    assert [p["id"] for p in problems] == [LOOP_ID]
    assert ".".join(path) in problems[0]["reason"] or path[-1] in problems[0]["reason"]


def test_mocap_cycle_length_as_text_is_refused(lib):
    _edit(lib, MOCAP_ID, lambda d: d["mocap"]["cycle"].update(length="<img src=x onerror=alert(1)>"))
    problems = json.loads(run(*lib_args(lib, "list", "--json")).stdout)["problems"]
    assert [p["id"] for p in problems] == [MOCAP_ID] and "mocap.cycle.length" in problems[0]["reason"]


def test_card_escapes_every_value_even_unchecked():
    """Defence in depth: the page code escapes what it shows even for an entry nobody validated."""
    from videoloop.library.entry import Entry
    from videoloop.library.gallery import _card, _entry_html, facts_rows

    payload = '<img src=x onerror="alert(1)">'
    data = json.loads((SHIPPED / "entries" / MOCAP_ID / "entry.json").read_text())
    data["mocap"]["cycle"].update(length=payload, start=payload, stop=payload, seconds=payload)
    data["source"].update(total_frames=payload, fps=payload, joints=payload, name=payload)
    data.update(subject=payload, motion=payload, style=payload, title=payload, notes=payload)
    entry = Entry(folder=SHIPPED / "entries" / MOCAP_ID, data=data)
    html = _card(entry, {"gif": "preview.gif"})
    assert "<img src=x" not in html and "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;" in html
    loop = json.loads((SHIPPED / "entries" / LOOP_ID / "entry.json").read_text())
    loop["loop"].update(length=payload, seconds=payload)
    html = _card(Entry(folder=SHIPPED / "entries" / LOOP_ID, data=loop), {})
    assert "<img src=x" not in html
    assert facts_rows(entry)  # text values, escaped where shown
    page = _entry_html(entry, {}, SHIPPED)
    assert "<img src=x" not in page


# ------------------------------------------------------------------ terminal escapes


ESCAPES = "\x1b]0;pwned\x07\x1b[31mRED\x1b[0m\rOVER\x08\u202eevil"


def test_list_and_show_escape_terminal_control_sequences(lib):
    _edit(lib, LOOP_ID, lambda d: d.update(title=f"Walk {ESCAPES}", notes=ESCAPES, actor=ESCAPES))
    for args in (("list",), ("show", LOOP_ID)):
        res = run(*lib_args(lib, *args), color=True)  # color=True: click strips nothing itself
        assert res.exit_code == 0, res.output
        for ch in "\x1b\x07\r\x08\u202e":
            assert ch not in res.stdout, (args, repr(ch))
        assert "\\x1b]0;pwned\\x07" in res.stdout and "\\u202eevil" in res.stdout
    bad = lib / "entries" / "x\x1b[2Jy"
    bad.mkdir()
    res = run(*lib_args(lib, "list"), color=True)
    assert "\x1b" not in res.stderr and "x\\x1b[2Jy" in res.stderr


def test_list_columns_stay_aligned_with_long_ids(tmp_path):
    lib = make_library(tmp_path / "lib")
    long_id = "a-very-long-procedural-walk-title-for-the-bvh-xy"  # 48 characters, the maximum
    shutil.copytree(lib / "entries" / MOCAP_ID, lib / "entries" / long_id)
    _edit(lib, long_id, lambda d: d.update(id=long_id, subject="animal"))
    res = run(*lib_args(lib, "list"))
    lines = [ln for ln in res.stdout.splitlines() if not ln.startswith("style ")]
    assert len(lines) == 3
    for word in ("loop|mocap", "other|animal|female", r"\d+ frames|BVH"):
        cols = {re.search(rf"\s({word})", ln).start(1) for ln in lines}
        assert len(cols) == 1, (word, res.stdout)


# ------------------------------------------------------------------ outputs that would replace the library


@pytest.mark.parametrize("where", ["lib", "parent", "inside-entries", "inside-styles", "dotdot", "link"])
@pytest.mark.parametrize("command", ["export", "gallery"])
def test_outputs_may_not_overlap_the_library(tmp_path, where, command):
    lib = make_library(tmp_path / "work" / "lib")
    (tmp_path / "work" / "other.txt").write_text("keep me")
    (tmp_path / "alias").symlink_to(lib, target_is_directory=True)
    dest = {
        "lib": lib,
        "parent": tmp_path / "work",
        "inside-entries": lib / "entries" / "new",
        "inside-styles": lib / "styles" / "x",
        "dotdot": lib / "entries" / "..",
        "link": tmp_path / "alias",
    }[where]
    before = snapshot(tmp_path / "work")
    if command == "export":
        res = run(*lib_args(lib, "export", LOOP_ID, dest, "--force"))
    else:
        res = run(*lib_args(lib, "gallery", "-o", dest, "--force"))
    assert res.exit_code == 6, res.output
    assert one_line(res.stderr) and "library" in res.stderr
    assert snapshot(tmp_path / "work") == before


def test_gallery_default_site_inside_the_library_is_allowed(lib):
    assert run(*lib_args(lib, "gallery")).exit_code == 0
    assert run(*lib_args(lib, "gallery", "--force")).exit_code == 0
    assert (lib / "site" / "index.html").is_file()


# ------------------------------------------------------------------ a full disk


def test_disk_full_during_gallery_is_an_error_not_damage(lib, tmp_path, monkeypatch):
    """ENOSPC while the site is written: exit 6 and one line, the earlier site untouched."""
    import errno

    from videoloop.library import gallery as gallery_mod

    site = tmp_path / "site"
    assert run(*lib_args(lib, "gallery", "-o", site)).exit_code == 0
    before = snapshot(site)
    real = gallery_mod._link_or_copy

    def full(src, dst):
        if src.name == "plate.png":
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        real(src, dst)

    monkeypatch.setattr(gallery_mod, "_link_or_copy", full)
    res = run(*lib_args(lib, "gallery", "-o", site, "--force"))
    assert res.exit_code == 6, res.output
    assert one_line(res.stderr) and "disk full" in res.stderr and "damaged" not in res.stderr
    assert snapshot(site) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


_FULL_DISK = """
set -e
mount -t tmpfs -o size={size}k tmpfs "$DISK"
"$PY" -c 'from videoloop.cli import main; main()' library --library "$LIB" gallery -o "$DISK/site" -q
(cd "$DISK/site" && find . -type f | sort | xargs sha256sum) > "$OUT/before"
set +e
"$PY" -c 'from videoloop.cli import main; main()' library --library "$LIB" gallery -o "$DISK/site" --force \
    2> "$OUT/stderr"
echo $? > "$OUT/code"
(cd "$DISK/site" && find . -type f | sort | xargs sha256sum) > "$OUT/after"
ls -A "$DISK" > "$OUT/left"
"""


def test_real_full_disk_during_gallery(lib, tmp_path):
    """On a real tmpfs that holds one site but not two (a private mount namespace; skipped where
    mounting is not allowed): exit 6, the good site is kept as it was, no temporaries left."""
    if shutil.which("unshare") is None or os.geteuid() != 0:
        pytest.skip("needs root and unshare to mount a small tmpfs")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("cannot make a mount namespace here")
    (lib / "entries" / MOCAP_ID).rename(tmp_path / "gone")  # one entry: a smaller site
    site_kb = sum(p.stat().st_size for p in (lib / "entries").rglob("*") if p.is_file()) // 1024
    disk, out = tmp_path / "disk", tmp_path / "out"
    disk.mkdir()
    out.mkdir()
    env = {**os.environ, "DISK": str(disk), "LIB": str(lib), "OUT": str(out), "PY": sys.executable}
    res = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", _FULL_DISK.format(size=int(site_kb * 1.5))],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    if res.returncode != 0 or not (out / "code").exists():
        pytest.skip(f"tmpfs not available here: {res.stderr[-300:]}")
    stderr = (out / "stderr").read_text()
    assert (out / "code").read_text().strip() == "6", stderr
    assert one_line(stderr) and "disk full" in stderr and "damaged" not in stderr
    assert (out / "after").read_text() == (out / "before").read_text() != ""
    assert (out / "left").read_text().split() == ["site"]


# ------------------------------------------------------------------ deep JSON and special files


DEEP = "[" * 100_000 + "]" * 100_000


@pytest.mark.parametrize("where", ["entry", "preset"])
def test_deeply_nested_json_is_a_one_line_problem(lib, tmp_path, where):
    if where == "entry":
        (lib / "entries" / LOOP_ID / "entry.json").write_text(DEEP)
    else:
        (lib / "styles" / "deep.json").write_text(DEEP)
    res = run(*lib_args(lib, "list"))
    assert res.exit_code == 0, res.output
    assert "too deeply" in res.stdout + res.stderr
    res = run(*lib_args(lib, "gallery", "-o", tmp_path / "site", "--json"))
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    if where == "entry":
        assert [p["id"] for p in info["problems"]] == [LOOP_ID]
        res = run(*lib_args(lib, "show", LOOP_ID))
        assert res.exit_code == 4 and one_line(res.stderr) and "too deeply" in res.stderr
        res = run(*lib_args(lib, "export", LOOP_ID, tmp_path / "out"))
        assert res.exit_code == 4 and one_line(res.stderr)
    else:
        assert "too deeply" in (tmp_path / "site" / "index.html").read_text()


_FIFO_RUN = textwrap.dedent("""
    import sys
    from videoloop.cli import main
    main(sys.argv[1:])
""")


@pytest.mark.parametrize("where", ["entry.json", "preset", "listed-report", "frames-file"])
def test_a_fifo_is_refused_never_read(lib, tmp_path, where):
    """A FIFO where a file is expected: list, show, gallery and export answer at once (no writer)."""
    entry = lib / "entries" / LOOP_ID
    if where == "entry.json":
        (entry / "entry.json").unlink()
        os.mkfifo(entry / "entry.json")
    elif where == "preset":
        os.mkfifo(lib / "styles" / "fifo.json")
    elif where == "listed-report":
        (entry / "report.json").unlink()
        os.mkfifo(entry / "report.json")
    else:
        os.mkfifo(entry / "rotoscope" / "zz.png")
    commands = [
        ["list"],
        ["show", LOOP_ID],
        ["gallery", "-o", str(tmp_path / "site")],
        ["export", LOOP_ID, str(tmp_path / "out")],
    ]
    for args in commands:
        res = subprocess.run(
            [sys.executable, "-c", _FIFO_RUN, *lib_args(lib, *args)],
            capture_output=True,
            text=True,
            timeout=60,  # a blocked read would hang here
            cwd=ROOT,
        )
        assert res.returncode in (0, 4), (args, res.stderr)
        assert "Traceback" not in res.stderr
        if res.returncode:
            assert one_line(res.stderr), res.stderr
        if where != "frames-file" and where != "preset" and args[0] in ("list", "gallery"):
            assert "FIFO" in res.stderr, (args, res.stderr)
    if where == "preset":
        assert (
            "FIFO"
            in subprocess.run(
                [sys.executable, "-c", _FIFO_RUN, *lib_args(lib, "list")],
                capture_output=True,
                text=True,
                timeout=60,
            ).stdout
        )
    if where == "frames-file":
        assert not (tmp_path / "out" / "rotoscope" / "zz.png").exists()


# ------------------------------------------------------------------ fuzzing entry.json through the CLI

_BASE = json.loads((SHIPPED / "entries" / LOOP_ID / "entry.json").read_text())
_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.floats(allow_nan=False)
    | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)
_KEYS = st.sampled_from(
    [
        ("title",),
        ("subject",),
        ("tags",),
        ("id",),
        ("kind",),
        ("version",),
        ("files",),
        ("files", "gif"),
        ("files", "plate"),
        ("source",),
        ("source", "fps"),
        ("source", "library_path"),
        ("source", "size_bytes"),
        ("loop",),
        ("loop", "length"),
        ("loop", "seconds"),
        ("background",),
        ("created",),
        ("notes",),
    ]
)


def _mutate(data, path, value, drop):
    obj = data
    for key in path[:-1]:
        obj = obj.get(key) if isinstance(obj, dict) else None
        if not isinstance(obj, dict):
            return
    if drop:
        obj.pop(path[-1], None)
    else:
        obj[path[-1]] = value


@pytest.fixture(scope="module")
def fuzz_library(tmp_path_factory):
    return make_library(tmp_path_factory.mktemp("fuzz") / "lib", ids=(LOOP_ID,))


@settings(
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    edits=st.lists(st.tuples(_KEYS, _json, st.booleans()), min_size=1, max_size=3),
    raw=st.one_of(st.none(), st.binary(max_size=40), st.just(DEEP)),
)
def test_fuzz_entry_json_through_the_cli(fuzz_library, tmp_path_factory, edits, raw):
    """Any entry.json: every command gives a documented exit code, errors in one line on stderr,
    warnings one line each, no traceback, and the library's files untouched."""
    path = fuzz_library / "entries" / LOOP_ID / "entry.json"
    if raw is not None:
        path.write_bytes(raw if isinstance(raw, bytes) else raw.encode())
    else:
        data = json.loads(json.dumps(_BASE))
        for key, value, drop in edits:
            _mutate(data, key, value, drop)
        path.write_text(json.dumps(data))
    before = snapshot(fuzz_library)
    out = tmp_path_factory.mktemp("out")
    for args in (
        ["list"],
        ["list", "--json"],
        ["show", LOOP_ID],
        ["gallery", "-o", out / "site"],
        ["export", LOOP_ID, out / "copy"],
    ):
        res = run(*lib_args(fuzz_library, *args))
        assert res.exit_code in EXIT_CODES, (args, res.output)
        lines = res.stderr.splitlines()
        assert all(ln.startswith(("videoloop: ", "wrote ", "no entries")) for ln in lines), (args, lines)
        if res.exit_code:
            assert len(lines) == 1, (args, lines)
        if args[-1] == "--json":
            json.loads(res.stdout)
    assert snapshot(fuzz_library) == before


@pytest.mark.parametrize("content", [DEEP, "[1, 2]", '{"source": {"fps": NaN}}'])
def test_export_with_a_damaged_report_copies_it_as_it_is(lib, tmp_path, content):
    report = lib / "entries" / LOOP_ID / "report.json"
    report.write_text(content)
    res = run(*lib_args(lib, "export", LOOP_ID, tmp_path / "out"))
    assert res.exit_code == 0, res.output
    assert (tmp_path / "out" / "report.json").read_text() == content
    assert "copied as it is" in res.stderr and one_line(res.stderr.split("wrote")[0])


def test_relink_with_a_damaged_report_is_one_line_and_changes_nothing(lib, tmp_path):
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copyfile(ROOT / "samples" / "walker_green.mp4", moved / "clip.mp4")
    (lib / "entries" / LOOP_ID / "report.json").write_text(DEEP)
    before = snapshot(lib)
    res = run("library", "relink", lib, "--search", moved)
    assert res.exit_code == 4, res.output
    assert "Traceback" not in res.output and "not relinked" in res.stderr
    assert [ln for ln in res.stderr.splitlines() if ln.startswith("videoloop:")] == res.stderr.splitlines()[
        -1:
    ]
    after = snapshot(lib)
    after.pop("index.json", None)  # rebuilt under the lock
    after.pop(".lock", None)
    assert after == before
