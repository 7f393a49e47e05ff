"""Hardening: ``-o /dev/null --force`` and ``-o /dev/full`` are refused (exit 6, one line) and the
device is left as it was, for find, export and the library's commands (issue 13).

As root, ``find clip -o /dev/null --force`` once replaced ``/dev/null`` with a loop folder. So
that trying these tests on old code cannot break the machine's ``/dev/null``, they write to
private device nodes with the same numbers (``mknod`` in the test's folder; needs root), and a
last test checks the real ``/dev/null`` and ``/dev/full`` are refused too (only with the fix).
"""

from __future__ import annotations

import os
import shutil
import stat

import pytest

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_OK, EXIT_OUTPUT

#: (major, minor) of /dev/null and /dev/full on Linux.
DEVICES = {"null": (1, 3), "full": (1, 7)}


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, err


@pytest.fixture(scope="module")
def loop_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("devices")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    with pytest.raises(SystemExit) as exc:
        main(["find", str(clip), "-o", str(root / "walk.loop"), "-q"])
    assert exc.value.code == EXIT_OK
    return root


@pytest.fixture(params=sorted(DEVICES))
def device(request, tmp_path):
    """A private character device with /dev/null's or /dev/full's numbers."""
    path = tmp_path / "dev" / request.param
    path.parent.mkdir()
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(*DEVICES[request.param]))
    except (PermissionError, OSError) as err:
        pytest.skip(f"cannot make a device node here ({err})")
    return path


def _commands(root, out, entry="walker"):
    return {
        "find": ["find", root / "walk.mp4", "-o", out],
        "export": ["export", root / "walk.loop", "--gif", "-o", out],
        "library gallery": ["library", "--library", root / "lib", "gallery", "-o", out],
        "library export": ["library", "--library", root / "lib", "export", entry, out],
    }


@pytest.fixture(scope="module")
def library(loop_dir):
    lib = loop_dir / "lib"
    args = [
        "library",
        "--library",
        lib,
        "add",
        loop_dir / "walk.loop",
        "--subject",
        "male",
        "--motion",
        "walk",
    ]
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args + ["-q"]])
    assert exc.value.code == EXIT_OK
    (entry,) = (lib / "entries").iterdir()
    return entry.name


@pytest.mark.parametrize("force", [True, False], ids=["force", "no-force"])
@pytest.mark.parametrize("command", ["find", "export", "library gallery", "library export"])
def test_a_device_as_the_output_is_refused_and_kept(loop_dir, library, device, capsys, command, force):
    before = os.lstat(device)
    args = _commands(loop_dir, device, library)[command] + (["--force"] if force else [])
    code, err = cli(args, capsys)
    assert code == EXIT_OUTPUT and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    after = os.lstat(device)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev and after.st_ino == before.st_ino
    assert sorted(p.name for p in device.parent.iterdir()) == [device.name], "a temporary was left beside it"


@pytest.mark.parametrize("name", ["/dev/null", "/dev/full"])
@pytest.mark.parametrize("command", ["find", "export", "library gallery"])
def test_the_real_dev_null_and_dev_full_are_refused(loop_dir, library, capsys, name, command):
    before = os.lstat(name)
    code, err = cli(_commands(loop_dir, name, library)[command] + ["--force"], capsys)
    assert code == EXIT_OUTPUT and len(err.strip().splitlines()) == 1, err
    assert "device" in err or "is not a folder" in err, err  # export writes into a folder
    after = os.lstat(name)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
