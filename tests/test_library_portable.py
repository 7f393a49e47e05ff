"""A portable library (issue 20): entries that survive a move, a copy, a clone and another mount point.

Each test failed before entries recorded their sources relative to the
library (the shipped library named the absolute path of the checkout it was
built in).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from videoloop.cli import main
from videoloop.library import Library

ROOT = Path(__file__).resolve().parent.parent
LOOPS = ("walker-on-a-green-screen", "walker-in-a-room-no-screen")


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


def lib_args(lib, *args):
    return ["library", "--library", str(lib), *args]


def _inside(path, folder) -> bool:
    return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))


def _gif_frames(path) -> int:
    from videoloop.export import inspect_gif

    return inspect_gif(path).n_frames


# ------------------------------------------------------------------ a clone anywhere


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    """The repository cloned (``git clone``) to a new temporary path."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a git checkout")
    dest = tmp_path_factory.mktemp("elsewhere") / "deeper" / "videoloop-clone"
    res = subprocess.run(["git", "clone", "-q", str(ROOT), str(dest)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return dest


def test_a_clone_finds_the_shipped_librarys_sources_in_itself(clone, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # another working directory
    res = run(*lib_args(clone / "library", "list", "--json"))
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["problems"] == []
    loops = [e for e in data["entries"] if e["kind"] == "loop"]
    assert sorted(e["id"] for e in loops) == sorted(LOOPS)
    for e in loops:
        assert e["sources"] and all(s["state"] == "found" for s in e["sources"]), e["sources"]
        assert all(_inside(s["path"], clone / "samples") for s in e["sources"]), e["sources"]
    text = run(*lib_args(clone / "library", "list")).stdout
    assert "missing" not in text and "changed" not in text


@pytest.mark.parametrize("entry_id", LOOPS)
def test_a_clone_reexports_an_entry_of_the_shipped_library(clone, tmp_path, monkeypatch, entry_id):
    """``library export`` then ``videoloop export``, from another directory: read from the clone's samples."""
    monkeypatch.chdir(tmp_path)
    res = run(*lib_args(clone / "library", "export", entry_id, "copy"))
    assert res.exit_code == 0, res.output
    report = json.loads((tmp_path / "copy" / "report.json").read_text())
    assert _inside(report["source"]["path"], clone / "samples")
    if entry_id == "walker-in-a-room-no-screen":
        assert _inside(report["params"]["background_path"], clone / "samples")
    res = run("export", "copy", "--gif", "--plate", "-o", "again")
    assert res.exit_code == 0, res.output
    entry = json.loads((clone / "library" / "entries" / entry_id / "entry.json").read_text())
    assert _gif_frames(tmp_path / "again" / "loop.gif") == entry["loop"]["length"] == 24
    assert (tmp_path / "again" / "plate.png").stat().st_size > 10_000


@pytest.mark.parametrize("entry_id", LOOPS)
def test_export_reads_an_entry_folder_of_a_clone_directly(clone, tmp_path, monkeypatch, entry_id):
    """The entry's own report.json names its clip (and a clean plate) from beside the entry folder."""
    monkeypatch.chdir(tmp_path)
    entry = clone / "library" / "entries" / entry_id
    source = json.loads((entry / "report.json").read_text())["source"]
    assert not Path(source["path"]).is_absolute()  # never the path of the machine that built it
    assert _inside(entry.parent / source["relative_path"], clone / "samples")
    res = run("export", entry, "--gif", "-o", "direct")
    assert res.exit_code == 0, res.output
    assert _gif_frames(tmp_path / "direct" / "loop.gif") == 24


# ------------------------------------------------------------------ no machine path committed


# (each pattern is split in two literals so that this file does not match itself)
_MACHINE = [
    r"/" r"home/[^/\s\"']+/",
    r"/" r"Users/[^/\s\"']+/",
    r"(?<![\w.~-])/" r"root/",
    r"/" r"tmp/(?:pytest-of-|tmp[a-z0-9_]{4,})",
    r"/" r"work/main/",
    r"[A-Za-z]:\\\\" r"Users\\\\",
]


def _committed_files(root: Path) -> list[Path]:
    if shutil.which("git") and (root / ".git").exists():
        out = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True, check=True).stdout
        return [root / p for p in out.decode().split("\0") if p]
    return [p for p in root.rglob("*") if p.is_file() and not any(q.startswith(".") for q in p.parts)]


def machine_paths(root: Path) -> list[str]:
    """Text files under ``root`` naming an absolute path of a build machine (a home, /tmp, the checkout)."""
    prefixes = {str(root) + "/", os.path.realpath(root) + "/"}
    if len(root.parent.parts) >= 3:  # the folder holding the checkout, unless as general as /tmp
        prefixes.add(str(root.parent) + "/")
    pattern = re.compile("|".join([*_MACHINE, *(re.escape(p) for p in prefixes)]).encode())
    hits = []
    for path in _committed_files(root):
        try:
            data = path.read_bytes()
        except OSError:
            continue
        if b"\0" in data[:8192]:
            continue  # binary
        for m in pattern.finditer(data):
            line = data.count(b"\n", 0, m.start()) + 1
            hits.append(f"{path.relative_to(root)}:{line}: {m.group().decode(errors='replace')}")
    return hits


def test_no_committed_file_names_a_machine_path():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a git checkout (to know which files are committed)")
    hits = machine_paths(ROOT)
    assert hits == [], "\n".join(hits[:20])


def test_the_machine_path_check_can_fail(tmp_path):
    (tmp_path / "entry.json").write_text(json.dumps({"path": str(tmp_path / "samples" / "x.mp4")}))
    (tmp_path / "ok.json").write_text(json.dumps({"library_path": "../samples/x.mp4"}))
    hits = machine_paths(tmp_path)
    assert len(hits) == 1 and hits[0].startswith("entry.json:1:")


# ------------------------------------------------------------------ a copied library, another mount point


def _stable(res) -> dict:
    """``list --json`` without what names where the library itself is."""
    data = json.loads(res.stdout)
    data.pop("library")
    for e in data["entries"]:
        e["sources"] = [{k: v for k, v in s.items() if k != "path"} for s in e["sources"]]
    return data


def _pages(site: Path) -> dict:
    out = {}
    for p in sorted(site.rglob("*")):
        if p.is_file():
            data = p.read_bytes()
            if p.name == "index.html":
                data = re.sub(rb"built [0-9-]+ [0-9:]+ UTC", b"built", data)
            out[p.relative_to(site).as_posix()] = data
    return out


@pytest.fixture
def project(tmp_path):
    """A folder holding a library and, beside it, the clips its entries were made from."""
    proj = tmp_path / "a" / "project"
    shutil.copytree(ROOT / "library", proj / "library", ignore=shutil.ignore_patterns(".lock", "site"))
    shutil.copytree(ROOT / "samples", proj / "samples", ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    return proj


def test_a_copied_library_lists_exports_and_builds_its_gallery_unchanged(project, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    lib = project / "library"
    listed = run(*lib_args(lib, "list", "--json"))
    assert run(*lib_args(lib, "gallery", "-o", tmp_path / "site1")).exit_code == 0
    moved = tmp_path / "b" / "c" / "project"
    shutil.copytree(project, moved)
    shutil.rmtree(project)  # nothing left at the old place
    other = tmp_path / "d"
    other.mkdir()
    monkeypatch.chdir(other)
    lib2 = moved / "library"
    again = run(*lib_args(lib2, "list", "--json"))
    assert again.exit_code == 0 and _stable(again) == _stable(listed)
    assert all(s["state"] == "found" for e in json.loads(again.stdout)["entries"] for s in e["sources"])
    assert run(*lib_args(lib2, "gallery", "-o", tmp_path / "site2")).exit_code == 0
    assert _pages(tmp_path / "site2") == _pages(tmp_path / "site1")
    for entry_id in LOOPS:
        assert run(*lib_args(lib2, "export", entry_id, other / entry_id)).exit_code == 0
        res = run("export", other / entry_id, "--gif", "-o", other / f"{entry_id}-gif")
        assert res.exit_code == 0, res.output
        report = json.loads((other / entry_id / "report.json").read_text())
        assert _inside(report["source"]["path"], moved / "samples")


_MOUNTED = """
set -e
mount --bind "$SRC" "$MNT"
cd "$ELSEWHERE"
"$PY" -c 'from videoloop.cli import main; main()' library --library "$MNT/project/library" list --json > "$OUT/list.json"
"$PY" -c 'from videoloop.cli import main; main()' library --library "$MNT/project/library" \
    export walker-in-a-room-no-screen "$OUT/copy" -q
"$PY" -c 'from videoloop.cli import main; main()' export "$OUT/copy" --gif -o "$OUT/gif" -q
"""


def test_a_library_read_through_another_mount_point(project, tmp_path):
    """A second process sees the library at another mount point (a bind mount in a private namespace)."""
    if shutil.which("unshare") is None or os.geteuid() != 0:
        pytest.skip("needs root and unshare for a bind mount")
    if subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode != 0:
        pytest.skip("cannot make a mount namespace here")
    mnt, out, elsewhere = tmp_path / "mnt", tmp_path / "out", tmp_path / "elsewhere"
    for d in (mnt, out, elsewhere):
        d.mkdir()
    env = {
        **os.environ,
        "SRC": str(project.parent),
        "MNT": str(mnt),
        "OUT": str(out),
        "ELSEWHERE": str(elsewhere),
        "PY": sys.executable,
    }
    res = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", _MOUNTED],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    if res.returncode != 0 and not (out / "list.json").exists():
        pytest.skip(f"bind mounts not available here: {res.stderr[-200:]}")
    assert res.returncode == 0, res.stderr
    data = json.loads((out / "list.json").read_text())
    states = {e["id"]: [s["state"] for s in e["sources"]] for e in data["entries"]}
    assert states["walker-in-a-room-no-screen"] == ["found", "found"]
    assert states["walker-on-a-green-screen"] == ["found"]
    assert _gif_frames(out / "gif" / "loop.gif") == 24
    # inside the namespace the clip was under the mount point; outside it that path does not exist
    report = json.loads((out / "copy" / "report.json").read_text())
    assert report["source"]["path"].startswith(str(mnt))


# ------------------------------------------------------------------ missing sources, relink


@pytest.fixture
def bare(tmp_path):
    """The shipped library copied alone: its clips are not beside it."""
    lib = tmp_path / "lib"
    shutil.copytree(ROOT / "library", lib, ignore=shutil.ignore_patterns(".lock", "site"))
    return lib


def test_list_and_show_mark_missing_sources(bare):
    res = run(*lib_args(bare, "list"))
    assert res.exit_code == 0
    lines = {ln.split()[0]: ln for ln in res.stdout.splitlines() if not ln.startswith("style ")}
    assert "[source missing: ../samples/walker_green.mp4]" in lines["walker-on-a-green-screen"]
    assert (
        "[clean plate missing: ../samples/walker_textured_plate.png]" in lines["walker-in-a-room-no-screen"]
    )
    assert "missing" not in lines["procedural-walk-bvh"]
    data = json.loads(run(*lib_args(bare, "list", "--json")).stdout)
    states = {e["id"]: [s["state"] for s in e["sources"]] for e in data["entries"]}
    assert states == {
        "procedural-walk-bvh": [],
        "procedural-walk-stooped-bvh": [],
        "walker-in-a-room-no-screen": ["missing", "missing"],
        "walker-on-a-green-screen": ["missing"],
    }
    shown = run(*lib_args(bare, "show", "walker-on-a-green-screen")).stdout
    assert "missing: ../samples/walker_green.mp4" in shown


def test_a_changed_source_is_marked(bare, tmp_path):
    (tmp_path / "samples").mkdir()
    (tmp_path / "samples" / "walker_green.mp4").write_bytes(b"not the clip")
    res = run(*lib_args(bare, "list"))
    assert "[source changed: ../samples/walker_green.mp4]" in res.stdout


def _moved_samples(tmp_path) -> Path:
    """The samples moved and renamed, with decoys of the same size."""
    moved = tmp_path / "footage" / "2026"
    moved.mkdir(parents=True)
    shutil.copyfile(ROOT / "samples" / "walker_green.mp4", moved / "green-take-1.mp4")
    shutil.copyfile(ROOT / "samples" / "walker_textured.mp4", moved / "room.mp4")
    shutil.copyfile(ROOT / "samples" / "walker_textured_plate.png", moved / "plate.png")
    decoy = bytearray((ROOT / "samples" / "walker_green.mp4").read_bytes())
    decoy[0] ^= 0xFF
    (tmp_path / "footage" / "walker_green.mp4").write_bytes(bytes(decoy))  # same name and size, not it
    return moved


def test_relink_finds_moved_sources_by_fingerprint(bare, tmp_path, monkeypatch):
    _moved_samples(tmp_path)
    before = {p: p.read_bytes() for p in bare.rglob("*.json")}
    res = run("library", "relink", bare, "--search", tmp_path / "footage", "--dry-run", "--json")
    assert res.exit_code == 0, res.output
    plan = json.loads(res.stdout)
    assert plan["dry_run"] and len(plan["relinked"]) == 3 and plan["missing"] == []
    assert {p: p.read_bytes() for p in bare.rglob("*.json")} == before  # a dry run changes nothing
    res = run("library", "relink", bare, "--search", tmp_path / "footage")
    assert res.exit_code == 0, res.output
    assert (
        "relinked walker-on-a-green-screen source: ../samples/walker_green.mp4 -> ../footage/2026/green-take-1.mp4"
        in res.stdout
    )
    green = json.loads((bare / "entries" / "walker-on-a-green-screen" / "entry.json").read_text())
    assert (
        green["source"]["library_path"] == "../footage/2026/green-take-1.mp4"
        and "path" not in green["source"]
    )
    room = json.loads((bare / "entries" / "walker-in-a-room-no-screen" / "entry.json").read_text())
    assert room["background"]["library_path"] == "../footage/2026/plate.png"
    report = json.loads((bare / "entries" / "walker-in-a-room-no-screen" / "report.json").read_text())
    assert report["source"]["path"] == "../../footage/2026/room.mp4"
    assert report["params"]["background_path"] == "../../footage/2026/plate.png"
    assert "missing" not in run(*lib_args(bare, "list")).stdout
    index = json.loads((bare / "index.json").read_text())
    assert len(index["entries"]) == 4
    # the relinked entries export again, from another directory
    monkeypatch.chdir(tmp_path)
    assert run(*lib_args(bare, "export", "walker-in-a-room-no-screen", "copy")).exit_code == 0
    res = run("export", "copy", "--gif", "-o", "gif")
    assert res.exit_code == 0, res.output
    assert _gif_frames(tmp_path / "gif" / "loop.gif") == 24
    # nothing left to do: all in place
    res = run("library", "relink", bare, "--search", tmp_path / "footage", "--json")
    assert json.loads(res.stdout)["relinked"] == [] and json.loads(res.stdout)["ok"] == 3


def test_relink_outside_the_librarys_folder_records_an_absolute_path(tmp_path):
    lib = tmp_path / "deep" / "libs" / "lib"
    shutil.copytree(ROOT / "library", lib, ignore=shutil.ignore_patterns(".lock", "site"))
    _moved_samples(tmp_path)
    res = run("library", "relink", lib, "--search", tmp_path / "footage")
    assert res.exit_code == 0, res.output
    green = json.loads((lib / "entries" / "walker-on-a-green-screen" / "entry.json").read_text())
    assert green["source"]["path"] == str(tmp_path / "footage" / "2026" / "green-take-1.mp4")
    assert "library_path" not in green["source"]


def test_relink_says_what_it_cannot_find(bare, tmp_path):
    (tmp_path / "empty").mkdir()
    res = run("library", "relink", bare, "--search", tmp_path / "empty")
    assert res.exit_code == 4
    assert len(res.stderr.strip().splitlines()) == 2  # the summary and the one-line error
    assert "not found in the searched folders: walker-in-a-room-no-screen (source)" in res.stderr
    assert run("library", "relink", bare, "--search", tmp_path / "nope").exit_code == 2


_HOLD = textwrap.dedent("""
    import sys
    from videoloop.library import Library
    with Library(sys.argv[1]).lock():
        print("locked", flush=True)
        sys.stdin.readline()  # until the test says
""")


def _waiting_on_a_lock(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/wchan").read_text().strip() in (
            "locks_lock_inode_wait",
            "flock_lock_inode_wait",
        )
    except OSError:
        return False


def test_relink_waits_for_the_librarys_lock(bare, tmp_path):
    """Another writer holds the lock: relink blocks on it (seen in /proc) and writes nothing until it is free."""
    if not Path(f"/proc/{os.getpid()}/wchan").exists():
        pytest.skip("needs /proc/PID/wchan to see a process wait on a lock")
    _moved_samples(tmp_path)
    entry = bare / "entries" / "walker-on-a-green-screen" / "entry.json"
    before = entry.read_bytes()
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(bare)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    relinker = None
    try:
        assert holder.stdout.readline().strip() == "locked"
        relinker = subprocess.Popen(
            [sys.executable, "-c", "from videoloop.cli import main; main()"]
            + ["library", "relink", str(bare), "--search", str(tmp_path / "footage"), "-q"],
            cwd=ROOT,
        )
        deadline = time.time() + 60
        while not _waiting_on_a_lock(relinker.pid):
            assert relinker.poll() is None, "relink finished while another process held the lock"
            assert time.time() < deadline, "relink never waited for the lock"
            time.sleep(0.05)
        assert entry.read_bytes() == before  # it found the clips, and waits to write them
        holder.stdin.write("go\n")
        holder.stdin.flush()
        assert relinker.wait(timeout=60) == 0
        assert entry.read_bytes() != before
        assert json.loads(entry.read_text())["source"]["library_path"] == "../footage/2026/green-take-1.mp4"
    finally:
        for proc in (holder, relinker):
            if proc is not None and proc.poll() is None:
                proc.kill()
            if proc is not None:
                proc.wait()
        holder.stdin.close()
        holder.stdout.close()


# ------------------------------------------------------------------ how locations are recorded


@pytest.mark.parametrize(
    "clip, want",
    [
        ("proj/library/clips/a.mp4", {"library_path": "clips/a.mp4"}),
        ("proj/samples/a.mp4", {"library_path": "../samples/a.mp4"}),
        ("proj/samples/seq/%04d.png", {"library_path": "../samples/seq/%04d.png"}),
        ("elsewhere/a.mp4", "absolute"),
        ("proj", "absolute"),
    ],
)
def test_record_location(tmp_path, clip, want):
    from videoloop.library.sources import record_location

    root = tmp_path / "proj" / "library"
    root.mkdir(parents=True)
    got = record_location(tmp_path / clip, root)
    if want == "absolute":
        assert got == {"path": os.path.realpath(tmp_path / clip)}
    else:
        assert got == want


def test_record_location_through_a_link_to_the_library(tmp_path):
    from videoloop.library.sources import record_location

    (tmp_path / "proj" / "library").mkdir(parents=True)
    (tmp_path / "alias").symlink_to(tmp_path / "proj", target_is_directory=True)
    assert record_location(tmp_path / "proj" / "samples" / "a.mp4", tmp_path / "alias" / "library") == {
        "library_path": "../samples/a.mp4"
    }


def test_add_records_a_clip_beside_the_library_relatively(project, tmp_path, monkeypatch):
    """``library add`` of a find folder whose clip lies beside the library: no absolute path filed."""
    loop = tmp_path / "walk.loop"
    shutil.copytree(project / "library" / "entries" / "walker-on-a-green-screen", loop)
    (loop / "entry.json").unlink()
    os.rename(loop / "rotoscope", loop / "frames")
    report = json.loads((loop / "report.json").read_text())
    report["source"]["path"] = str(project / "samples" / "walker_green.mp4")  # as find writes it
    report["source"]["relative_path"] = None
    (loop / "report.json").write_text(json.dumps(report))
    monkeypatch.chdir(tmp_path)
    lib = project / "library"
    res = run(*lib_args(lib, "add", loop, "--subject", "male", "--motion", "walk", "--title", "Again"))
    assert res.exit_code == 0, res.output
    folder = lib / "entries" / "again"
    for name in ("entry.json", "report.json"):
        assert str(tmp_path) not in (folder / name).read_text(), name
    assert (
        json.loads((folder / "entry.json").read_text())["source"]["library_path"]
        == "../samples/walker_green.mp4"
    )
    assert Library(lib).source_status(Library(lib).get("again"))[0].ok
