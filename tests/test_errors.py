"""Bad input, faults and refusals across commands: one line, a documented code, nothing lost."""

import json
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from videoloop.errors import EXIT_INPUT, EXIT_OK, EXIT_OUTPUT


def run(args, cwd):
    proc = subprocess.run([sys.executable, "-m", "videoloop", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


@pytest.fixture(scope="module")
def loop_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("errors")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_inplace.mp4", clip)
    code, out, err = run(["find", str(clip), "-o", "walk.loop", "-q"], root)
    assert code == 0, err
    return root


def _copy_loop(loop_dir, tmp_path):
    dst = tmp_path / "walk.loop"
    shutil.copytree(loop_dir / "walk.loop", dst)
    return dst


@pytest.mark.parametrize("damage", ["not-json", "missing-loop", "outside", "wrong-version", "frames-text"])
def test_export_refuses_a_damaged_report(loop_dir, tmp_path, damage):
    folder = _copy_loop(loop_dir, tmp_path)
    path = folder / "report.json"
    data = json.loads(path.read_text())
    if damage == "not-json":
        path.write_text(path.read_text()[:200])
    else:
        if damage == "missing-loop":
            del data["loop"]
        elif damage == "outside":
            data["loop"]["stop"] = 10_000
        elif damage == "wrong-version":
            data["version"] = 99
        elif damage == "frames-text":
            data["track"] = "nothing"
        path.write_text(json.dumps(data))
    before = sorted(p.name for p in folder.iterdir())
    code, out, err = run(["export", str(folder), "--plate", "-o", str(tmp_path / "out")], tmp_path)
    assert code == EXIT_INPUT and one_line(err), err
    assert "report.json" in err
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in folder.iterdir()) == before


def test_export_notices_a_changed_or_moved_source(loop_dir, tmp_path):
    folder = _copy_loop(loop_dir, tmp_path)
    data = json.loads((folder / "report.json").read_text())
    clip = Path(data["source"]["path"])
    moved = tmp_path / "moved.mp4"
    shutil.copy(clip, moved)
    # moved: point the report at a path that is not there
    data["source"]["path"] = str(tmp_path / "gone.mp4")
    (folder / "report.json").write_text(json.dumps(data))
    code, out, err = run(["export", str(folder), "--gif", "-o", str(tmp_path / "a")], tmp_path)
    assert code == EXIT_INPUT and one_line(err) and "--source" in err
    code, out, err = run(["export", str(folder), "--gif", "-o", str(tmp_path / "a"), "--source", str(moved)],
                         tmp_path)
    assert code == EXIT_OK, err
    # changed: another clip in its place
    shutil.copy(SAMPLES / "walker_green.mp4", moved)
    code, out, err = run(["export", str(folder), "--gif", "-o", str(tmp_path / "b"), "--source", str(moved)],
                         tmp_path)
    assert code == EXIT_INPUT and one_line(err) and "changed" in err
    assert not (tmp_path / "b").exists()


def test_output_not_writable(tmp_path):
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", "/sys/videoloop-test.loop"], tmp_path)
    assert code == EXIT_OUTPUT and one_line(err)
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", str(blocker / "w.loop")], tmp_path)
    assert code == EXIT_OUTPUT and one_line(err) and "not a folder" in err


@pytest.fixture
def tiny_disk(tmp_path):
    """A 300 KB tmpfs (needs root and mount rights; skipped otherwise)."""
    mnt = tmp_path / f"small-{uuid.uuid4().hex[:6]}"
    mnt.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(mnt)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_disk_filling_up_during_a_write(tiny_disk):
    earlier = tiny_disk / "w.loop"
    earlier.mkdir()
    (earlier / "report.json").write_text("{}")
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", str(earlier), "--force"], tiny_disk)
    assert code == EXIT_OUTPUT and one_line(err) and "disk full" in err
    assert sorted(p.name for p in tiny_disk.iterdir()) == ["w.loop"]
    assert (earlier / "report.json").read_text() == "{}"
