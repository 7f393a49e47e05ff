"""The batch's parts without a cluster: the archive walk, --glob, the state file, --find-option,
the task on its own, progress lines, and the message when Dask is missing."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click
import numpy as np
import pytest

from videoloop.batch import BatchState, find_clip, glob_regex, is_final, options_hash, walk_archive
from videoloop.batch.archive import Clip
from videoloop.errors import OutputRefused


def _touch(path: Path, data: bytes = b"x") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)


def test_walk_takes_videos_sequences_and_bvh_and_skips_the_rest(tmp_path):
    root = tmp_path / "footage"
    _touch(root / "b" / "take.MOV")
    _touch(root / "a" / "walk.mp4")
    _touch(root / "a" / "walk.bvh")
    _touch(root / "a" / "notes.txt")
    _touch(root / "a" / ".hidden.mp4")
    _touch(root / ".cache" / "x.mp4")
    for i in range(3):
        _touch(root / "seq" / f"{i:04d}.png")
    _touch(root / "one-image" / "still.png")  # one image is not a sequence
    _touch(root / "walk.loop" / "report.json")  # a find folder: skipped with what is below
    _touch(root / "walk.loop" / "frames" / "loop.0001.png")
    _touch(root / "walk.loop" / "frames" / "loop.0002.png")
    _touch(root / "lib" / "index.json")  # a library inside the archive
    (root / "lib" / "entries").mkdir()
    _touch(root / "lib" / "entries" / "x" / "loop.mp4")
    os.symlink(root / "a", root / "link-to-a")  # not followed
    got = [(c.rel, c.kind) for c in walk_archive(root)]
    assert got == [
        ("a/walk.bvh", "bvh"),
        ("a/walk.mp4", "video"),
        ("b/take.MOV", "video"),
        ("seq", "images"),
    ]
    assert all(Path(c.path).is_absolute() for c in walk_archive(root))
    assert [c.rel for c in walk_archive(root, exclude=[root / "a"])] == ["b/take.MOV", "seq"]


@pytest.mark.parametrize(
    "pattern, path, hit",
    [
        ("**/*-nm-*.avi", "001/nm/001-nm-01-090.avi", True),
        ("**/*-nm-*.avi", "001-nm-01-090.avi", True),
        ("**/*-nm-*.avi", "001/bg/001-bg-01-090.avi", False),
        ("*.avi", "deep/down/a.avi", True),
        ("a/*.avi", "a/b/c.avi", False),
        ("a/**", "a/b/c.avi", True),
        ("[ab]/*.mp4", "b/x.mp4", True),
        ("[!ab]/*.mp4", "b/x.mp4", False),
        ("take-?.mp4", "take-1.mp4", True),
        ("take-?.mp4", "take-10.mp4", False),
    ],
)
def test_glob(pattern, path, hit):
    assert bool(glob_regex(pattern).fullmatch(path)) is hit


def test_glob_refuses_nonsense():
    with pytest.raises(ValueError, match="glob"):
        glob_regex("a/[bc")
    with pytest.raises(ValueError, match="glob"):
        glob_regex("  ")


def _rec(key, status, code=0, **kw):
    return {"key": key, "status": status, "exit_code": code, **kw}


def test_state_survives_a_torn_line_and_only_one_batch_writes(tmp_path):
    with BatchState(tmp_path) as st:
        st.append(_rec("a|o", "added", entry="walk-a", source="/x/a.mp4", size=10, mtime_ns=5, options="o"))
        with pytest.raises(OutputRefused, match="another videoloop batch"), BatchState(tmp_path):
            pass
    path = tmp_path / "batch" / "state.jsonl"
    with open(path, "ab") as fh:
        fh.write(b'{"key": "b|o", "status": "add')  # killed mid-write
    with BatchState(tmp_path) as st:
        assert st.lookup("a|o") == {"status": "added", "exit_code": 0, "entry": "walk-a"}
        assert st.lookup("b|o") is None
        assert st.by_stat[("/x/a.mp4", 10, 5, "o")] == "a|o"
        st.append(_rec("c|o", "failed", 5))
    with BatchState(tmp_path) as st:  # the torn line stayed alone on its line
        assert st.lookup("c|o")["exit_code"] == 5
    lines = path.read_bytes().split(b"\n")
    assert json.loads(lines[-2])["key"] == "c|o"


def test_what_a_rerun_redoes():
    assert (
        is_final({"status": "added"})
        and is_final({"status": "in-library"})
        and is_final({"status": "no-loop"})
    )
    assert is_final({"status": "failed", "exit_code": 4}) and is_final({"status": "failed", "exit_code": 5})
    assert not is_final({"status": "failed", "exit_code": 4}, retry_failed=True)
    assert not is_final({"status": "failed", "exit_code": 6})  # disk full: try again
    assert not is_final({"status": "error", "exit_code": 1})  # a lost worker: try again


def test_find_options_are_parsed_by_find_itself():
    from videoloop.cli.batch import find_config_from_options
    from videoloop.pipeline import FindConfig

    assert find_config_from_options(()) == FindConfig()
    cfg = find_config_from_options(("--gait=any", "max-seam=2", "--min-length 0.5s", "--matte", "chroma"))
    assert cfg.loop.gait == "any" and cfg.loop.max_seam == 2.0 and cfg.loop.min_seconds == 0.5
    assert cfg.matte.method == "chroma"
    assert options_hash(cfg) != options_hash(FindConfig())
    for bad in (("--export=plate",), ("-o", "x"), ("--gait=triped",), ("--no-such-option",)):
        with pytest.raises(click.BadParameter):
            find_config_from_options(bad)


def test_options_hash_survives_the_report_round_trip():
    """The library check compares our hash with the hash of an entry's report.json params
    (`library add`'s defaults are checked on a cluster in test_batch.py)."""
    from videoloop.batch.state import params_hash
    from videoloop.cli.batch import find_config_from_options
    from videoloop.pipeline import FindConfig

    cfg = find_config_from_options(("--min-length", "0.5s", "--key", "#00ff00"))
    for c in (FindConfig(), cfg):
        assert params_hash(json.loads(json.dumps(c.params()))) == options_hash(c)
    assert options_hash(cfg) != options_hash(FindConfig())


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    from samples.make_samples import write_h264
    from samples.synthetic import WalkerSpec, render_walker

    root = tmp_path_factory.mktemp("clips")
    spec = WalkerSpec(width=96, height=64, n_frames=48, period_frames=16, mode="in_place", seed=3)
    write_h264(root / "walk.mp4", render_walker(spec).frames, fps=24)
    (root / "bad.mp4").write_bytes(np.random.default_rng(1).bytes(3000))
    return root


def test_the_task_alone(clips, tmp_path):
    from videoloop.batch.task import unpack_loop_folder
    from videoloop.pipeline import FindConfig

    good = find_clip(Clip(str(clips / "walk.mp4"), "walk.mp4", "video"), FindConfig())
    assert (good.status, good.exit_code, good.matte) == ("good", 0, "chroma")
    assert good.loop_length % 16 == 0  # whole strides of the 16-frame walk
    folder = unpack_loop_folder(good.payload, tmp_path)
    report = json.loads((folder / "report.json").read_text())
    assert report["loop"]["length"] == good.loop_length
    assert len(list((folder / "frames").glob("loop.*.png"))) == good.loop_length
    assert not list(Path(os.environ.get("TMPDIR", "/tmp")).glob("videoloop-find-*/clip.loop/report.json"))
    bad = find_clip(Clip(str(clips / "bad.mp4"), "bad.mp4", "video"), FindConfig())
    assert (bad.status, bad.exit_code, bad.payload) == ("failed", 4, None) and "bad.mp4" in bad.reason
    late = find_clip(Clip(str(clips / "walk.mp4"), "walk.mp4", "video"), FindConfig(start=500))
    assert (late.status, late.exit_code) == ("failed", 2) and "start" in late.reason


def test_progress_lines(capsys):
    from videoloop.batch import BatchCounts, BatchEvent
    from videoloop.cli.batch import BatchProgress

    rec = {"status": "failed", "rel": "x/bad.mp4", "exit_code": 4, "reason": "not a readable video"}
    ok = {"status": "added", "rel": "x/a.mp4", "entry": "walk-a", "loop_length": 16, "seam_ratio": 0.2}
    counts = BatchCounts(total=10, added=3, failed=1, running=2, eta_s=75)
    plain = BatchProgress(quiet=False, tty=False)
    plain(BatchEvent("start", counts, message="running on a local Dask cluster; dashboard http://x"))
    plain(BatchEvent("clip", counts, record=ok))
    plain(BatchEvent("clip", counts, record=rec))
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "videoloop batch: running on a local Dask cluster; dashboard http://x",
        "[4/10] added: x/a.mp4 -> walk-a (16 frames, seam ratio 0.20)",
        "[4/10] failed: x/bad.mp4: exit 4: not a readable video",
    ]
    tty = BatchProgress(quiet=False, tty=True)
    tty(BatchEvent("clip", counts, record=ok))
    tty(BatchEvent("clip", counts, record=rec))
    tty(BatchEvent("end", counts))
    err = capsys.readouterr().err
    assert "\rbatch [" in err and "3 added" in err and "2 running" in err and "4 pending" in err
    assert "ETA 1:15" in err and "x/a.mp4" not in err  # on a terminal only failures get a line
    assert "failed: x/bad.mp4: exit 4: not a readable video\n" in err
    BatchProgress(quiet=True, tty=False)(BatchEvent("clip", counts, record=rec))
    assert capsys.readouterr().err == ""


def test_without_dask_one_line_and_exit_2(monkeypatch, tmp_path, capsys):
    from videoloop.cli import main

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(SystemExit) as exit_:
        main(["batch", str(tmp_path), "--library", str(tmp_path / "lib")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'videoloop[batch]'" in err[0]
    assert not (tmp_path / "lib").exists()


def test_cli_usage_errors(tmp_path, capsys):
    from videoloop.cli import main

    for args, code in (
        (["batch"], 2),
        (["batch", str(tmp_path / "nope")], 4),
        (["batch", str(tmp_path), "--find-option", "--gait=triped"], 2),
        (["batch", str(tmp_path), "--glob", "[ab"], 2),
        (["batch", str(tmp_path), "--memory-limit", "lots"], 2),
        (["batch", "--status", str(tmp_path)], 4),
    ):
        with pytest.raises(SystemExit) as exit_:
            main(args)
        assert exit_.value.code == code, args
        err = capsys.readouterr().err
        assert "Traceback" not in err and err.strip(), args


def test_a_bug_while_filing_one_clip_is_recorded_and_the_batch_goes_on(tmp_path, monkeypatch):
    from videoloop.batch import BatchConfig, ClipOutcome
    from videoloop.batch.run import _Run
    from videoloop.batch.summary import RunFiles
    from videoloop.library import EntryMeta, Library

    def broken(*args):
        raise NameError("name 'x' is not defined")

    monkeypatch.setattr("videoloop.batch.run._file", broken)
    lib = Library(tmp_path / "lib")
    clip = Clip(str(tmp_path / "a.mp4"), "a.mp4", "video")
    with BatchState(lib.root) as state, RunFiles(state.folder, {}) as files:
        job = _Run(lib, state, files, BatchConfig(), find_cfg=None, opts="o", meta=EntryMeta("other", "walk"),
                   total=1, on_event=None)  # fmt: skip
        job.settle(clip, "fp|o", "fp", None, ClipOutcome("good", 0, payload=b""))
        assert state.lookup("fp|o") == {"status": "error", "exit_code": 1, "entry": None}
    line = json.loads(files.jsonl_path.read_text())
    assert line["reason"].startswith("internal error while filing: NameError")
    assert job.tally.snapshot(0).failed == 1
