"""The motion library: ids, entries, every ``videoloop library`` command, reindex, concurrency."""

from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import click
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from videoloop.cli import main
from videoloop.library import EntryMeta, Library, add_bvh, check_id, slugify
from videoloop.library.entry import ENTRY_VERSION, entry_from_dict, load_entry

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "walker_green.mp4"
ID_RE = re.compile(r"[a-z0-9]+(-[a-z0-9]+)*")


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    """``videoloop`` as the console script runs it (errors -> one line + exit code)."""
    main(list(args))


def run(*args, env=None):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], env=env, catch_exceptions=False)


def lib_args(lib: Path, *args):
    return ["library", "--library", str(lib), *args]


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("library")


@pytest.fixture(scope="module")
def clip_library(work):
    """One library made by ``library add clip.mp4`` (find + exports), shared by the module."""
    lib = work / "clips"
    res = run(
        *lib_args(
            lib,
            "add",
            SAMPLE,
            "--subject",
            "female",
            "--motion",
            "walk",
            "--tag",
            "Side View",
            "--title",
            "Female walk",
            "--notes",
            "green screen",
        )
    )
    assert res.exit_code == 0, res.output
    return lib


@pytest.fixture(scope="module")
def loop_dir(work):
    """A find folder (``report.json``, ``loop.gif`` ...; no ``frames/``) for the tests that file one."""
    out = work / "walk.loop"
    res = run("find", SAMPLE, "-o", out, "-q")
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture(scope="module")
def bvh_file(work):
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    path = work / "Walk Take 1.bvh"
    write_bvh(synthetic_walk(n_strides=2.0).motion, path)  # stride: 36 frames at 30 fps
    return path


# ------------------------------------------------------------------ ids


def test_slugify_removes_traversal_and_separators():
    assert slugify("../../etc/passwd") == "etc-passwd"
    assert slugify("A/B\\C") == "a-b-c"
    assert slugify(".hidden") == "hidden"
    assert slugify("   ") == ""
    assert slugify("Ünïcode Wälk") == "unicode-walk"
    assert len(slugify("x" * 500)) <= 48


@settings(derandomize=True, max_examples=200)
@given(st.text())
def test_slugify_is_always_a_safe_folder_name(text):
    slug = slugify(text)
    assert slug == "" or ID_RE.fullmatch(slug)
    assert "/" not in slug and ".." not in slug and not slug.startswith(".")


def test_check_id_refuses_unsafe_ids():
    for bad in ["../x", "a/b", ".x", "A", "", "a--b", "-a", "x" * 49]:
        with pytest.raises(ValueError, match="entry_id"):
            check_id(bad)
    assert check_id("walk-2") == "walk-2"


def test_entry_meta_normalises_and_names_bad_fields():
    meta = EntryMeta(subject="Female", motion="Walk", tags=("Slow", "slow", "side view"))
    assert (meta.subject, meta.motion, meta.tags) == ("female", "walk", ("slow", "side-view"))
    with pytest.raises(ValueError, match="subject"):
        EntryMeta(subject="!!", motion="walk")
    with pytest.raises(ValueError, match="tags"):
        EntryMeta(subject="male", motion="walk", tags=("ok", "///"))
    with pytest.raises(TypeError, match="tags"):
        EntryMeta(subject="male", motion="walk", tags="slow")


# ------------------------------------------------------------------ add


def test_add_clip_runs_find_and_the_exports(clip_library):
    import av

    entry = load_entry(clip_library / "entries" / "female-walk")
    d = entry.data
    assert d["version"] == ENTRY_VERSION and d["kind"] == "loop"
    assert (d["subject"], d["motion"], d["tags"], d["notes"]) == (
        "female",
        "walk",
        ["side-view"],
        "green screen",
    )
    assert d["source"]["total_frames"] == 100 and d["source"]["fps"] == 25.0
    # the sample's true period is 24 frames: the loop is a whole stride
    assert d["loop"]["length"] == 24 and d["loop"]["good"]
    assert d["loop"]["best_frames"] == f"{d['loop']['stop']}-{d['loop']['start']}"
    assert d["report"]["period"]["frames"] == 24
    for role in ("report", "gif", "plate", "movie", "frames", "blender_script", "maya_script", "similarity"):
        assert (entry.folder / d["files"][role]).exists(), role
    frames = sorted((entry.folder / d["files"]["frames"]).glob("loop.*.png"))
    assert len(frames) == 24
    with av.open(str(entry.folder / d["files"]["movie"])) as movie:
        n = sum(1 for _ in movie.decode(video=0))
    assert n == 24 * 5  # whole cycles filling at least 4 s at 25 fps
    report = json.loads((entry.folder / "report.json").read_text())
    assert report["loop"]["start"] == d["loop"]["start"]
    # nothing but the entry (and the lock) is left in the library
    assert sorted(p.name for p in (clip_library / "entries").iterdir()) == ["female-walk"]
    index = json.loads((clip_library / "index.json").read_text())
    assert [e["id"] for e in index["entries"]] == ["female-walk"]


def test_add_loop_folder_and_id_clashes(loop_dir, tmp_path):
    lib = tmp_path / "lib"
    ids = []
    for _ in range(2):
        res = run(
            *lib_args(
                lib, "add", loop_dir, "--subject", "child", "--motion", "walk", "--title", "../../Child Walk!"
            )
        )
        assert res.exit_code == 0, res.output
        ids.append(res.stdout.strip())
    assert ids == ["child-walk", "child-walk-2"]
    for i in ids:
        e = load_entry(lib / "entries" / i)
        assert e.title == "../../Child Walk!" and e.subject == "child"
        assert (e.folder / e.files["plate"]).is_file()
    # the original is untouched: find wrote no frames/ (the entries' were made from the clip) and no plate
    assert not (loop_dir / "frames").exists() and not (loop_dir / "plate.png").exists()
    assert not (tmp_path / "Child Walk!").exists()


def test_add_refuses_a_poor_loop_and_files_nothing(loop_dir, tmp_path):
    poor = tmp_path / "poor.loop"
    shutil.copytree(loop_dir, poor)
    report = json.loads((poor / "report.json").read_text())
    report["loop"]["good"] = False
    (poor / "report.json").write_text(json.dumps(report))
    lib = tmp_path / "lib"
    res = run(*lib_args(lib, "add", poor, "--subject", "male", "--motion", "walk"))
    assert res.exit_code == 3
    assert "no good loop" in res.output
    assert Library(lib).scan().entries == ()
    assert not (lib / "entries").exists() or list((lib / "entries").iterdir()) == []


def test_add_needs_subject_for_clips(loop_dir, tmp_path):
    res = run(*lib_args(tmp_path / "lib", "add", loop_dir, "--motion", "walk"))
    assert res.exit_code == 2 and "--subject" in res.output


def test_add_bvh_records_its_facts(bvh_file, tmp_path):
    from videoloop.mocap import read_bvh

    lib = tmp_path / "lib"
    (lib / "styles").mkdir(parents=True)
    (lib / "styles" / "neutral.json").write_text(json.dumps({"name": "neutral"}))  # not a valid preset
    res = run(*lib_args(lib, "add", bvh_file, "--motion", "walk", "--style", "neutral", "--actor", "Ann"))
    assert res.exit_code == 0, res.output
    entry = Library(lib).get(res.stdout.strip())
    motion = read_bvh(bvh_file)
    src = entry.data["source"]
    assert entry.kind == "mocap" and entry.data["style"] == "neutral" and entry.data["actor"] == "Ann"
    assert (src["total_frames"], src["fps"], src["joints"]) == (
        motion.n_frames,
        motion.fps,
        motion.skeleton.n_joints,
    )
    assert src["joint_names"] == list(motion.skeleton.names)
    assert entry.data["mocap"]["style_preset"] == "styles/neutral.json"
    stored = entry.folder / entry.files["bvh"]
    assert stored.read_bytes() == bvh_file.read_bytes() and stored.name == "walk-take-1.bvh"
    cycle = entry.data["mocap"]["cycle"]
    assert cycle["length"] == 36 and cycle["good"]  # the designed stride
    preview = entry.data["mocap"]["preview"]
    assert preview["figure"] == "shaded" and preview["frames"] == [cycle["start"], cycle["stop"], 1]
    from videoloop.export import inspect_gif

    assert inspect_gif(entry.folder / entry.files["gif"]).n_frames == preview["n_frames"] > 10
    res = run(*lib_args(lib, "list"))
    assert res.exit_code == 0 and re.search(r"style neutral +damaged", res.stdout)


def test_add_bvh_of_any_skeleton(tmp_path):
    """A skeleton that is not a walker: filed, no cycle, a stick-figure preview."""
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import turning_joint

    path = tmp_path / "arm.bvh"
    write_bvh(turning_joint(n_frames=40), path)
    lib = Library(tmp_path / "lib")
    entry = add_bvh(lib, path, EntryMeta(subject="other", motion="wave"))
    assert entry.data["mocap"]["cycle"] is None
    assert entry.data["mocap"]["preview"]["figure"] == "stick"
    assert entry.data["source"]["joints"] == 4 and entry.data["source"]["total_frames"] == 40


def test_add_bad_bvh_is_exit_4(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n")
    res = run(*lib_args(tmp_path / "lib", "add", bad, "--motion", "walk"))
    assert res.exit_code == 4
    assert Library(tmp_path / "lib").scan().entries == ()


# ------------------------------------------------------------------ list / show / remove / export


@pytest.fixture(scope="module")
def mixed_template(loop_dir, bvh_file, work):
    lib = work / "mixed"
    for subject, tag in (("female", "slow"), ("child", "fast")):
        res = run(*lib_args(lib, "add", loop_dir, "--subject", subject, "--motion", "walk", "--tag", tag))
        assert res.exit_code == 0, res.output
    res = run(*lib_args(lib, "add", bvh_file, "--motion", "run", "--title", "Run"))
    assert res.exit_code == 0, res.output
    return lib


@pytest.fixture
def mixed_library(mixed_template, tmp_path):
    """A fresh copy, for each test, of a library with two loops and a BVH clip."""
    lib = tmp_path / "mixed"
    shutil.copytree(mixed_template, lib)
    return lib


def _ids(res):
    return sorted(e["id"] for e in json.loads(res.stdout)["entries"])


def test_list_filters(mixed_library):
    lib = mixed_library
    assert _ids(run(*lib_args(lib, "list", "--json"))) == [
        "child-walk-walker-green",
        "female-walk-walker-green",
        "run",
    ]
    assert _ids(run(*lib_args(lib, "list", "--json", "--motion", "walk"))) == [
        "child-walk-walker-green",
        "female-walk-walker-green",
    ]
    assert _ids(run(*lib_args(lib, "list", "--json", "--subject", "child"))) == ["child-walk-walker-green"]
    assert _ids(run(*lib_args(lib, "list", "--json", "--tag", "slow"))) == ["female-walk-walker-green"]
    assert _ids(run(*lib_args(lib, "list", "--json", "--kind", "mocap"))) == ["run"]
    text = run(*lib_args(lib, "list", "--subject", "female")).stdout
    assert "female-walk-walker-green" in text and "child-walk-walker-green" not in text


def test_damaged_entries_are_reported_and_skipped(mixed_library):
    lib = mixed_library
    (lib / "entries" / "child-walk-walker-green" / "entry.json").write_text("{ not json")
    (lib / "entries" / "run" / "entry.json").write_text(json.dumps({"schema": "videoloop.library.entry"}))
    female = lib / "entries" / "female-walk-walker-green"
    for role, rel, why in (
        ("report", "/etc/hostname", "unsafe path"),
        ("report", "../run/entry.json", "unsafe path"),
        ("secret", "link.txt", "leads outside"),
    ):
        data = json.loads((female / "entry.json").read_text())
        data["files"][role] = rel
        (female / "link.txt").unlink(missing_ok=True)
        (female / "link.txt").symlink_to("/etc/hostname")
        with pytest.raises(ValueError, match=why):
            entry_from_dict(data, female)
    (female / "link.txt").unlink()
    res = run(*lib_args(lib, "list", "--json"))
    assert res.exit_code == 0
    data = json.loads(res.stdout)
    assert [e["id"] for e in data["entries"]] == ["female-walk-walker-green"]
    assert sorted(p["id"] for p in data["problems"]) == ["child-walk-walker-green", "run"]
    res = run(*lib_args(lib, "list"))
    assert res.exit_code == 0 and "skipped damaged entry child-walk-walker-green" in res.stderr
    res = run(*lib_args(lib, "show", "child-walk-walker-green"))
    assert res.exit_code == 4 and "damaged" in res.stderr
    res = run(*lib_args(lib, "reindex", "--json"))
    assert res.exit_code == 0 and len(json.loads(res.stdout)["problems"]) == 2


def test_show(mixed_library):
    res = run(*lib_args(mixed_library, "show", "female-walk-walker-green"))
    assert res.exit_code == 0
    assert "Total frames:" in res.stdout and "100" in res.stdout and "Seam ratio:" in res.stdout
    data = json.loads(run(*lib_args(mixed_library, "show", "female-walk-walker-green", "--json")).stdout)
    assert data["id"] == "female-walk-walker-green" and data["loop"]["length"] == 24
    for bad in ("nope", "../entries/run", ".."):
        res = run(*lib_args(mixed_library, "show", bad))
        assert res.exit_code == 4, bad


def test_remove(mixed_library):
    lib = mixed_library
    res = run(*lib_args(lib, "remove", "run"))
    assert res.exit_code == 0
    assert not (lib / "entries" / "run").exists()
    assert [p.name for p in (lib / "entries").iterdir() if p.name.startswith(".")] == []
    index = json.loads((lib / "index.json").read_text())
    assert sorted(e["id"] for e in index["entries"]) == [
        "child-walk-walker-green",
        "female-walk-walker-green",
    ]
    assert run(*lib_args(lib, "remove", "run")).exit_code == 4
    assert run(*lib_args(lib, "remove", "../mixed")).exit_code == 4
    assert lib.is_dir()


def test_export(mixed_library, tmp_path):
    dest = tmp_path / "out" / "walk"
    res = run(*lib_args(mixed_library, "export", "female-walk-walker-green", dest))
    assert res.exit_code == 0, res.output
    src = mixed_library / "entries" / "female-walk-walker-green"
    names = sorted(p.relative_to(src).as_posix() for p in src.rglob("*"))
    assert sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*")) == names
    assert (dest / "plate.png").read_bytes() == (src / "plate.png").read_bytes()
    assert run(*lib_args(mixed_library, "export", "female-walk-walker-green", dest)).exit_code == 6
    assert run(*lib_args(mixed_library, "export", "female-walk-walker-green", dest, "--force")).exit_code == 0


def test_library_from_environment(mixed_library, tmp_path):
    res = run("library", "list", "--json", env={"VIDEOLOOP_LIBRARY": str(mixed_library)})
    assert len(json.loads(res.stdout)["entries"]) == 3
    res = run(
        "library",
        "--library",
        str(tmp_path / "empty"),
        "list",
        "--json",
        env={"VIDEOLOOP_LIBRARY": str(mixed_library)},
    )
    assert json.loads(res.stdout)["entries"] == []


# ------------------------------------------------------------------ reindex, killed and concurrent adds


def test_reindex_cleans_what_a_killed_add_left(mixed_library):
    lib = Library(mixed_library)
    # a real process building an entry in a staging folder, killed with SIGKILL
    code = textwrap.dedent(f"""
        import sys, time
        from videoloop.library import Library
        with Library({str(mixed_library)!r}).staging() as st:
            (st / "entry").mkdir()
            (st / "entry" / "half.png").write_bytes(b"x" * 1000)
            print(st.name, flush=True)
            time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    killed = proc.stdout.readline().strip()
    live_ctx = lib.staging()
    live = live_ctx.__enter__()  # an add still running in this process
    try:
        assert (mixed_library / "entries" / killed).is_dir()
        # list ignores both while they exist
        assert _ids(run(*lib_args(mixed_library, "list", "--json"))) == [
            "child-walk-walker-green",
            "female-walk-walker-green",
            "run",
        ]
        still = subprocess.run(
            [sys.executable, "-c", "from videoloop.cli import main; main()"]
            + lib_args(mixed_library, "reindex", "--json"),
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert killed not in json.loads(still.stdout)["removed"]  # its owner is alive: kept
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        (mixed_library / "entries" / ".run.tmp-abc123").mkdir()  # an atomic_dir temporary
        (mixed_library / "index.json").unlink()
        res = run(*lib_args(mixed_library, "reindex", "--json"))
        assert res.exit_code == 0
        out = json.loads(res.stdout)
        assert sorted(out["removed"]) == sorted([killed, ".run.tmp-abc123"])
        assert not (mixed_library / "entries" / killed).exists()
        assert live.is_dir()  # the live staging folder is kept
        index = json.loads((mixed_library / "index.json").read_text())
        assert sorted(e["id"] for e in index["entries"]) == [
            "child-walk-walker-green",
            "female-walk-walker-green",
            "run",
        ]
    finally:
        live_ctx.__exit__(None, None, None)
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stdout.close()
    assert not live.exists()


# Each add waits 0.3 s between choosing its id and filing the entry, so that
# concurrent adds are sure to overlap there; only the lock keeps them apart.
_SLOW_ADD = textwrap.dedent("""
    import sys, time
    from videoloop.library import store
    _free_id = store.Library._free_id
    def slow_free_id(self, wanted):
        got = _free_id(self, wanted)
        time.sleep(0.3)
        return got
    store.Library._free_id = slow_free_id
    from videoloop.cli import main
    main(sys.argv[1:])
""")


def test_concurrent_adds_all_succeed(loop_dir, tmp_path):
    lib = tmp_path / "shared"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _SLOW_ADD]
            + lib_args(
                lib, "add", loop_dir, "--subject", "male", "--motion", "walk", "--title", "Same title", "-q"
            ),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        for _ in range(3)
    ]
    reindexer = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom videoloop.library import Library\n"
            "lib = Library(sys.argv[1])\nend = time.time() + 4\n"
            "while time.time() < end:\n    lib.reindex(); time.sleep(0.05)\n",
            str(lib),
        ],
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    outs = [p.communicate(timeout=120) for p in procs]
    reindexer.communicate(timeout=60)
    for p, (_out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    assert reindexer.returncode == 0
    scan = Library(lib).scan()
    assert sorted(e.id for e in scan.entries) == ["same-title", "same-title-2", "same-title-3"]
    assert scan.problems == ()
    for e in scan.entries:
        assert len(list((e.folder / e.files["frames"]).glob("loop.*.png"))) == 24
    index = json.loads((lib / "index.json").read_text())
    assert sorted(e["id"] for e in index["entries"]) == ["same-title", "same-title-2", "same-title-3"]
    assert [p.name for p in (lib / "entries").iterdir() if p.name.startswith(".")] == []


def test_sigterm_during_add_leaves_the_library_as_it_was(mixed_library):
    """A real ``videoloop library add clip.mp4`` terminated while it works: exit 143, nothing filed."""
    before = sorted(p.name for p in (mixed_library / "entries").iterdir())
    proc = subprocess.Popen(
        [sys.executable, "-c", "from videoloop.cli import main; main()"]
        + lib_args(mixed_library, "add", SAMPLE, "--subject", "male", "--motion", "walk", "-q"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    deadline = time.time() + 60
    staging = []
    while time.time() < deadline and not staging and proc.poll() is None:
        staging = [p for p in (mixed_library / "entries").iterdir() if p.name.startswith(".staging-")]
        time.sleep(0.02)
    assert staging, "the add never started staging"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert sorted(p.name for p in (mixed_library / "entries").iterdir()) == before
    assert len(Library(mixed_library).scan().entries) == 3
