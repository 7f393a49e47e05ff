"""``--force`` replaces only our own outputs; never the input, a device or a folder that is not ours.

And a temporary left by a killed run is cleaned up by the next run of the same output.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, SAMPLES
from videoloop.errors import EXIT_OUTPUT, OutputRefused
from videoloop.fsutil import MARKER, atomic_dir, atomic_file, clean_stale_temporaries


def run(args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "videoloop", *map(str, args)], cwd=cwd, capture_output=True, text=True, env=env
    )
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture
def clip(tmp_path):
    path = tmp_path / "walk.mp4"
    path.write_bytes((SAMPLES / "walker_green.mp4").read_bytes())
    return path


def test_find_never_replaces_its_own_input(tmp_path, clip):
    before = clip.read_bytes()
    code, _, err = run(["find", clip, "-o", clip, "--force"], tmp_path)
    assert code == EXIT_OUTPUT and "is the input" in err and len(err.splitlines()) == 1
    assert clip.read_bytes() == before


def test_a_clip_whose_name_looks_like_a_pattern_is_still_the_input(tmp_path, clip):
    odd = clip.rename(tmp_path / "100%walk.mp4")
    before = odd.read_bytes()
    code, _, err = run(["find", odd, "-o", odd, "--force"], tmp_path)
    assert code == EXIT_OUTPUT and "is the input" in err
    assert odd.read_bytes() == before


def test_find_never_replaces_a_folder_holding_its_input(tmp_path, clip):
    code, _, err = run(["find", clip, "-o", tmp_path, "--force"], tmp_path)
    assert code == EXIT_OUTPUT and "is the input" in err
    assert clip.exists()


def test_force_does_not_replace_a_folder_that_is_not_ours(tmp_path, clip):
    theirs = tmp_path / "walk.loop"
    theirs.mkdir()
    (theirs / "thesis.tex").write_text("months of work")
    code, _, err = run(["find", clip, "-o", theirs, "--force"], tmp_path)
    assert code == EXIT_OUTPUT and "did not write" in err
    assert (theirs / "thesis.tex").read_text() == "months of work"


def test_force_replaces_our_own_folder_and_marks_it(tmp_path, clip):
    ours = tmp_path / "walk.loop"
    ours.mkdir()
    (ours / "report.json").write_text('{"earlier": true}')  # written by an earlier version
    code, _, err = run(["find", clip, "-o", ours, "--force", "-q"], tmp_path)
    assert code == 0, err
    assert (ours / MARKER).exists() and '"earlier"' not in (ours / "report.json").read_text()


def test_a_special_file_is_never_replaced(tmp_path):
    fifo = tmp_path / "out.gif"
    os.mkfifo(fifo)
    with pytest.raises(OutputRefused, match="special file"):
        with atomic_file(fifo, force=True) as tmp:
            tmp.write_bytes(b"GIF89a")
    assert fifo.exists() and not fifo.is_file()
    with pytest.raises(OutputRefused, match="special file"):
        with atomic_dir(fifo, force=True):
            pass


def test_force_replaces_a_file_only_with_one_of_its_kind(tmp_path):
    notes = tmp_path / "plate.png"
    notes.write_text("not a png, but named one")
    with atomic_file(notes, force=True) as tmp:
        tmp.write_bytes(b"\x89PNG")
    assert notes.read_bytes() == b"\x89PNG"
    folder = tmp_path / "loop.gif"
    folder.mkdir()
    with pytest.raises(OutputRefused, match="is a folder"):
        with atomic_file(folder, force=True) as tmp:
            tmp.write_bytes(b"GIF89a")
    assert folder.is_dir()


def test_a_killed_runs_temporary_is_cleaned_by_the_next_run(tmp_path):
    dead = tmp_path / ".walk.loop.tmp-dead"
    dead.mkdir()
    # a process id that is not running (the kernel never hands out 2**22 + 1)
    (dead / ".videoloop-owner").write_text(f"{os.uname().nodename} {2**22 + 1}\n")
    alive = tmp_path / ".walk.loop.tmp-alive"
    alive.mkdir()
    (alive / ".videoloop-owner").write_text(f"{os.uname().nodename} {os.getpid()}\n")
    with atomic_dir(tmp_path / "walk.loop") as tmp:
        (tmp / "report.json").write_text("{}")
    assert not dead.exists()  # its owner is gone
    assert alive.exists()  # a run still writing it
    assert clean_stale_temporaries(tmp_path / "walk.loop") == []
