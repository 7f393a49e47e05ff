"""videoloop batch on a LocalCluster of 2 worker processes: a 31-clip archive lands once,
failures are recorded, a rerun does nothing, a SIGKILLed worker and a Ctrl-C'd client
both leave a consistent library that the rerun completes."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from samples.make_samples import write_h264  # noqa: E402
from samples.synthetic import WalkerSpec, render_background, render_nonperiodic, render_walker  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SIZE = {"width": 96, "height": 64}
N_GOOD_VIDEOS = 12
N_GOOD = N_GOOD_VIDEOS + 2  # and an image sequence and a BVH


def _walker(seed: int, period: int = 16) -> np.ndarray:
    spec = WalkerSpec(**SIZE, n_frames=48, period_frames=period, mode="in_place", seed=seed)
    return render_walker(spec).frames


def make_archive(root: Path) -> dict:
    """A footage archive of 30 clips; returns the expected (status, exit code) by relative path.

    12 good walker videos in 3 folders, a good image-sequence folder, a good
    BVH walk, 12 green or blue screens without anybody (exit 5), 3
    non-periodic blob clips (no good loop, exit 3), 1 corrupt file (exit 4);
    and things the walk must not take: a hidden file, a text file, a find
    folder (report.json and PNG frames).
    """
    import cv2

    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    expect = {}
    for sub in ("a", "b", "c", "empty", "noise", "broken"):
        (root / sub).mkdir()
    for k in range(N_GOOD_VIDEOS):
        rel = f"{'abc'[k % 3]}/walker-{k:02d}.mp4"
        write_h264(root / rel, _walker(k), fps=24)
        expect[rel] = ("added", 0)
    seq = root / "sequences" / "take-1"
    seq.mkdir(parents=True)
    for i, frame in enumerate(_walker(99)):
        cv2.imwrite(str(seq / f"{i:04d}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    expect["sequences/take-1"] = ("added", 0)
    write_bvh(synthetic_walk(n_strides=3, stride_frames=24).motion, root / "mocap" / "walk.bvh")
    expect["mocap/walk.bvh"] = ("added", 0)
    rng = np.random.default_rng(0)
    for k in range(12):
        plate = render_background(WalkerSpec(**SIZE, background=("green", "blue")[k % 2], seed=k))
        frames = [np.clip(plate + rng.normal(0, 2, plate.shape), 0, 255).astype(np.uint8) for _ in range(16)]
        write_h264(root / "empty" / f"screen-{k:02d}.mp4", frames, fps=24)
        expect[f"empty/screen-{k:02d}.mp4"] = ("failed", 5)
    for k in range(3):
        write_h264(root / "noise" / f"blobs-{k}.mp4", render_nonperiodic(96, 64, 48, k), fps=24)
        expect[f"noise/blobs-{k}.mp4"] = ("no-loop", 3)
    (root / "broken" / "corrupt.mp4").write_bytes(rng.bytes(5000))
    expect["broken/corrupt.mp4"] = ("failed", 4)
    (root / "a" / ".hidden.mp4").write_bytes(b"not footage")
    (root / "a" / "notes.txt").write_text("not footage")
    (root / "old.loop" / "frames").mkdir(parents=True)
    (root / "old.loop" / "report.json").write_text("{}")
    for i in range(3):
        cv2.imwrite(str(root / "old.loop" / "frames" / f"loop.{i:04d}.png"), np.zeros((8, 8, 3), np.uint8))
    return expect


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    root = tmp_path_factory.mktemp("footage")
    return root, make_archive(root)


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        memory_limit="1GiB",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as c:
        yield c


def _config(cluster, **kw):
    from videoloop.batch import BatchConfig

    return BatchConfig(scheduler=cluster.scheduler_address, tags=("synthetic",), **kw)


def _entries(lib: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((lib / "entries").glob("*/entry.json"))]


def _state(lib: Path) -> list[dict]:
    return [json.loads(line) for line in (lib / "batch" / "state.jsonl").read_text().splitlines() if line]


def _check_consistent(lib: Path) -> None:
    """No entry twice (by source), no half-written entry, every state 'added' has its entry."""
    entries = _entries(lib)
    sources = [
        (e["source"].get("size_bytes"), e["source"].get("sha256_head_tail") or e["source"].get("sha256"))
        for e in entries
    ]
    assert len(sources) == len(set(sources)), "an entry was added twice"
    hidden = [p.name for p in (lib / "entries").iterdir() if p.name.startswith(".") and p.name != ".lock"]
    assert hidden == [], f"half-written entries left: {hidden}"
    ids = {e["id"] for e in entries}
    for rec in _state(lib):
        if rec["status"] == "added":
            assert rec["entry"] in ids


def _kill_a_busy_worker(cluster, killed: list):
    """An on_event hook: once 3 clips are added, SIGKILL a worker process that is running a task."""
    from distributed import Client

    client = Client(cluster, set_as_default=False)

    def hook(event):
        if killed or event.kind != "clip" or event.counts.added < 3:
            return
        for _ in range(500):
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                killed.append((pid, client.processing().get(busy[0])))
                os.kill(pid, signal.SIGKILL)
                return
            time.sleep(0.01)

    return client, hook


def _full_run(archive, cluster, lib):
    """The whole archive, with one worker SIGKILLed while it runs a clip."""
    from videoloop.batch import run_batch

    root, expect = archive
    events, killed = [], []
    client, kill = _kill_a_busy_worker(cluster, killed)

    def on_event(event):
        events.append(event)
        kill(event)

    try:
        result = run_batch(root, lib, _config(cluster), on_event=on_event)
    finally:
        client.close()
    return lib, result, events, killed


def _every_good_clip_lands_once_and_failures_are_recorded(archive, full_run):
    root, expect = archive
    lib, result, events, killed = full_run
    assert len(expect) >= 30
    rows = list(csv.DictReader(result.summary_csv.read_text().splitlines()))
    got = {r["source"]: (r["status"], int(r["exit_code"])) for r in rows}
    assert got == expect  # nothing else walked: hidden files, text, the find folder
    for r in rows:
        if r["status"] != "added":
            assert r["reason"], r
    assert "no subject" in next(r["reason"] for r in rows if r["source"] == "empty/screen-00.mp4")
    added = [r for r in rows if r["status"] == "added"]
    assert all(r["entry"] for r in added)
    assert all(int(r["loop_length"]) >= 2 and float(r["seam_ratio"]) < 1.5 for r in added)
    entries = _entries(lib)
    assert len(entries) == sum(1 for s, _ in expect.values() if s == "added")
    assert sorted(e["id"] for e in entries) == sorted(r["entry"] for r in added)
    assert {e["kind"] for e in entries} == {"loop", "mocap"}
    assert all("synthetic" in e["tags"] for e in entries)
    _check_consistent(lib)
    c = result.counts
    assert (c.added, c.failed, c.no_loop, c.skipped, c.pending) == (N_GOOD, 13, 3, 0, 0)
    # JSON lines say the same, the gallery was rebuilt once, progress was told
    lines = [json.loads(x) for x in result.summary_jsonl.read_text().splitlines()]
    assert {x["rel"]: (x["status"], x["exit_code"]) for x in lines} == expect
    assert result.gallery is not None and result.gallery.is_file()
    assert [e.kind for e in events].count("gallery") == 1
    assert events[0].kind == "start" and events[-1].kind == "end"


def _a_worker_killed_mid_clip_is_retried_and_leaves_nothing_half_done(archive, full_run):
    """The fixture SIGKILLed a worker while it ran a clip: Dask retried that clip elsewhere, and
    every clip still landed exactly once (checked above and by _check_consistent)."""
    lib, result, events, killed = full_run
    assert killed, "no worker was busy when the hook looked"
    pid, keys = killed[0]
    assert keys, "the killed worker had no task"
    records = [json.loads(x) for x in result.summary_jsonl.read_text().splitlines()]
    by_slug = {r["rel"].replace("/", "-"): r for r in records}
    redone = [by_slug[k[len("videoloop-find-") : -9]] for k in keys]
    for rec in redone:
        assert not rec["worker"].endswith(f":{pid}"), rec
        assert rec["status"] in ("added", "failed", "no-loop") and rec["exit_code"] != 1, rec
    _check_consistent(lib)


def _rerun_does_nothing_and_status_says_so(archive, full_run, cluster, capsys, monkeypatch):
    from videoloop.batch import batch_status, run_batch

    root, expect = archive
    lib, *_ = full_run
    before = sorted(p.name for p in (lib / "entries").iterdir())
    state_before = (lib / "batch" / "state.jsonl").read_bytes()
    site = (lib / "site" / "index.html").stat().st_mtime_ns

    def no_reading(clip):
        raise AssertionError(f"a done clip was read again: {clip.rel}")

    with monkeypatch.context() as m:  # done clips are known by path, size and mtime: not read at all
        m.setattr("videoloop.batch.run.clip_fingerprint", no_reading)
        again = run_batch(root, lib, _config(cluster))
    assert again.counts.skipped == len(expect) and again.counts.added == 0
    assert sorted(p.name for p in (lib / "entries").iterdir()) == before
    assert (lib / "batch" / "state.jsonl").read_bytes() == state_before
    assert (lib / "site" / "index.html").stat().st_mtime_ns == site
    st = batch_status(lib)
    assert (st.added, st.no_loop, st.failed, st.pending) == (N_GOOD, 3, 13, 0)
    assert st.by_exit_code == {4: 1, 5: 12}
    from videoloop.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["batch", "--status", str(lib)])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert f"done        {N_GOOD}" in out and "pending      0" in out and "broken/corrupt.mp4: exit 4" in out


def _a_lost_state_is_recovered_from_the_library(archive, full_run, cluster):
    """Filed but not recorded (a crash between the two): the entry's fingerprint and
    options are found in the library, and nothing is filed twice."""
    from videoloop.batch import run_batch

    root, _ = archive
    lib, *_ = full_run
    state = lib / "batch" / "state.jsonl"
    kept = state.read_bytes()
    n = len(_entries(lib))
    try:
        state.write_bytes(b"")
        res = run_batch(root, lib, _config(cluster, glob="a/*.mp4", gallery=False))
        assert res.counts.in_library == 4 and res.counts.added == 0
        lines = [json.loads(x) for x in res.summary_jsonl.read_text().splitlines()]
        assert [r["worker"] for r in lines] == [""] * 4  # known before any task ran
        assert len(_entries(lib)) == n
    finally:
        state.write_bytes(kept)


def test_a_whole_archive(archive, cluster, tmp_path, capsys, monkeypatch):
    """One story on one cluster (so that xdist does not run it twice): the archive with a worker
    killed mid-run, then a rerun, --status, a lost state, the command with other options."""
    (tmp_path / "lib").mkdir()
    run = _full_run(archive, cluster, tmp_path / "lib")
    _every_good_clip_lands_once_and_failures_are_recorded(archive, run)
    _a_worker_killed_mid_clip_is_retried_and_leaves_nothing_half_done(archive, run)
    _rerun_does_nothing_and_status_says_so(archive, run, cluster, capsys, monkeypatch)
    _a_lost_state_is_recovered_from_the_library(archive, run, cluster)
    (tmp_path / "cli").mkdir()
    _the_command_on_a_cluster_and_options_key_the_work(archive, cluster, tmp_path / "cli", capsys)


def _batch_cmd(*args) -> list[str]:
    return [
        sys.executable,
        "-c",
        "import sys; from videoloop.cli import main; main(sys.argv[1:])",
        "batch",
        *args,
    ]


def test_ctrl_c_of_the_client_then_rerun(archive, cluster, tmp_path):
    """SIGINT to a real `videoloop batch` process (on the shared cluster, whose workers are warm):
    exit 130, one line, a consistent library, the run marked interrupted; the rerun completes it."""
    root, expect = archive
    want = {k: v for k, v in expect.items() if k.split("/")[0] in ("b", "c")}
    lib = tmp_path / "lib"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = _batch_cmd(str(root), "--library", str(lib), "--glob", "[bc]/*.mp4", "--tag", "synthetic")
    proc = subprocess.Popen(
        [*cmd, "--scheduler", cluster.scheduler_address],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=str(tmp_path),
    )
    state = lib / "batch" / "state.jsonl"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        if state.exists() and state.read_text().count('"added"') >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    os.kill(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith("videoloop: interrupted"), err
    assert "Traceback" not in err
    _check_consistent(lib)
    done = {r["rel"] for r in _state(lib)}
    assert 3 <= len(done) < len(want)
    run_json = json.loads(next((lib / "batch" / "runs").glob("*/run.json")).read_text())
    assert run_json["interrupted"] is True
    from videoloop.batch import batch_status

    assert batch_status(lib).pending == len(want) - len(done)
    # the rerun (on the shared cluster) completes it, nothing twice
    from videoloop.batch import run_batch

    res = run_batch(root, lib, _config(cluster, glob="[bc]/*.mp4"))
    assert res.counts.skipped == len(done)
    assert res.counts.added + res.counts.skipped == len(want)
    final = {rec["rel"]: (rec["status"], rec["exit_code"]) for rec in _state(lib)}
    assert final == want
    _check_consistent(lib)
    assert len(_entries(lib)) == len(want)


def _the_command_on_a_cluster_and_options_key_the_work(archive, cluster, tmp_path, capsys):
    """`videoloop batch --scheduler ... --json`: a clip filed by `library add` is found in the
    library; other --find-option settings are other work (found and filed again), the same
    ones are skipped."""
    from videoloop.cli import main

    root, _ = archive
    lib = tmp_path / "lib"
    base = ["batch", str(root), "--library", str(lib), "--scheduler", cluster.scheduler_address]
    base += ["--glob", "a/walker-00.mp4", "--tag", "casia", "--no-gallery", "--json"]

    def run(*extra):
        with pytest.raises(SystemExit) as exit_:
            main([*base, *extra])
        assert exit_.value.code == 0
        return json.loads(capsys.readouterr().out)["counts"]

    clip = root / "a" / "walker-00.mp4"
    with pytest.raises(SystemExit) as exit_:  # filed by hand first, with `library add`'s defaults
        main(["library", "--library", str(lib), "add", str(clip), "--subject", "other", "--motion", "walk"])
    assert exit_.value.code == 0
    capsys.readouterr()
    assert (run()["in_library"], run()["skipped"]) == (1, 1)
    assert run("--find-option", "max-seam=1.4")["added"] == 1
    assert run("--find-option", "--max-seam 1.4")["skipped"] == 1
    entries = _entries(lib)
    assert len(entries) == 2 and sorted(e["tags"] for e in entries) == [[], ["casia"]]
    params = [json.loads((lib / "entries" / e["id"] / "report.json").read_text())["params"] for e in entries]
    assert sorted(p["loop"]["max_seam"] for p in params) == [1.4, 1.5]
    assert not (lib / "site").exists()
