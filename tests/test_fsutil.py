import os
import stat

import pytest

from videoloop.errors import OutputRefused
from videoloop.fsutil import atomic_dir, atomic_file


def test_atomic_dir_replaces_only_when_complete(tmp_path):
    dest = tmp_path / "out.loop"
    with atomic_dir(dest) as tmp:
        (tmp / "a.txt").write_text("one")
    assert (dest / "a.txt").read_text() == "one"
    with pytest.raises(OutputRefused, match="already exists"):
        with atomic_dir(dest):
            pass
    with pytest.raises(RuntimeError):
        with atomic_dir(dest, force=True) as tmp:
            (tmp / "a.txt").write_text("two")
            raise RuntimeError("killed half way")
    assert (dest / "a.txt").read_text() == "one"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.loop"]  # no temporaries left
    with atomic_dir(dest, force=True) as tmp:
        (tmp / "b.txt").write_text("two")
    assert sorted(p.name for p in dest.iterdir()) == [".videoloop", "b.txt"]  # the marker: ours
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.loop"]


def test_outputs_get_ordinary_permissions(tmp_path):
    with atomic_dir(tmp_path / "d") as tmp:
        pass
    with atomic_file(tmp_path / "f.txt") as tmp:
        tmp.write_text("x")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE((tmp_path / "d").stat().st_mode) == 0o777 & ~mask
    assert stat.S_IMODE((tmp_path / "f.txt").stat().st_mode) == 0o666 & ~mask


def test_disk_full_is_output_refused(tmp_path):
    import errno

    with pytest.raises(OutputRefused, match="disk full"):
        with atomic_file(tmp_path / "f.bin"):
            raise OSError(errno.ENOSPC, "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_unwritable_place_refused(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("a file, not a folder")
    with pytest.raises(OutputRefused, match="not a folder"):
        with atomic_dir(blocker / "x.loop"):
            pass
    # sysfs refuses new folders even to root
    with pytest.raises(OutputRefused):
        with atomic_dir("/sys/videoloop-test.loop"):
            pass
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(OutputRefused, match="not writable"):
            with atomic_dir(ro / "x"):
                pass


def test_an_interrupt_just_after_the_temporary_file_is_made_leaves_nothing(tmp_path, monkeypatch):
    import videoloop.fsutil as fsutil

    def interrupted_close(fd):
        real_close(fd)
        raise KeyboardInterrupt  # as SIGTERM's handler raises, between two statements

    real_close = os.close
    monkeypatch.setattr(fsutil.os, "close", interrupted_close)
    with pytest.raises(KeyboardInterrupt):
        with fsutil.atomic_file(tmp_path / "loop.gif"):
            pass
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_just_after_the_temporary_folder_is_made_leaves_nothing(tmp_path, monkeypatch):
    import socket

    import videoloop.fsutil as fsutil

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(socket, "gethostname", interrupted)  # the first thing written inside it
    with pytest.raises(KeyboardInterrupt):
        with fsutil.atomic_dir(tmp_path / "walk.loop"):
            pass
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []
