"""Hardening: a FIFO, a device or a socket given to any option that reads a file is refused at once
(exit 4, one line naming what it is), and so is a folder where a file is expected (issue 13).

A FIFO blocks the reader for ever on old code; so that a regression fails instead of hanging, each
FIFO gets a writer that opens and closes it after two seconds (the blocked read then sees an empty
file, not the refusal this asks for). ``/dev/zero`` never ends: before the fix it was read as a joint
map until the memory ran out, so run these under a memory limit when trying them on old code.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import tempfile
import threading
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_OK
from videoloop.mocap.bvh import write_bvh
from videoloop.mocap.synth import synthetic_walk

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs and sockets")


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, err


@contextlib.contextmanager
def unblocking(path: Path, after: float = 2.0):
    """Open and close `path` for writing every 50 ms after `after` seconds, releasing a blocked reader."""
    stop = threading.Event()

    def run():
        if stop.wait(after):
            return
        while not stop.is_set():
            with contextlib.suppress(OSError):
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            stop.wait(0.05)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("special")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    with pytest.raises(SystemExit) as exc:
        main(["find", str(clip), "-o", str(root / "walk.loop"), "-q"])
    assert exc.value.code == EXIT_OK
    write_bvh(synthetic_walk(n_strides=3).motion, root / "walk.bvh")
    return root


#: Every option that reads a file: (name, argv with X for the special file, suffix X is given).
COMMANDS = [
    ("find --joint-map", lambda r, o: ["find", r / "walk.bvh", "-o", o, "--joint-map", "X"], ".json"),
    (
        "find --background",
        lambda r, o: ["find", r / "walk.mp4", "-o", o, "--matte", "difference", "--background", "X"],
        ".png",
    ),
    ("find SOURCE", lambda r, o: ["find", "X", "-o", o], ".mp4"),
    (
        "export --background",
        lambda r, o: ["export", r / "walk.loop", "--plate", "--background", "X", "-o", o],
        ".png",
    ),
    ("export --source", lambda r, o: ["export", r / "walk.loop", "--gif", "--source", "X", "-o", o], ".mp4"),
    (
        "splice --source-a",
        lambda r, o: ["splice", r / "walk.loop", r / "walk.loop", "--source-a", "X", "-o", o],
        ".mp4",
    ),
    (
        "composite --background",
        lambda r, o: [
            "composite",
            "--background",
            "X",
            r / "walk.loop",
            "--at",
            "10,10",
            "--duration",
            "1",
            "-o",
            f"{o}.mp4",
        ],
        ".png",
    ),
    ("sheet SOURCE", lambda r, o: ["sheet", "X", "-o", f"{o}.png"], ".mp4"),
    (
        "library add SOURCE",
        lambda r, o: ["library", "--library", o, "add", "X", "--subject", "male", "--motion", "walk"],
        ".mp4",
    ),
    (
        "library add --background",
        lambda r, o: [
            "library",
            "--library",
            o,
            "add",
            r / "walk.mp4",
            "--subject",
            "male",
            "--motion",
            "walk",
            "--matte",
            "difference",
            "--background",
            "X",
        ],
        ".png",
    ),
    ("library add BVH", lambda r, o: ["library", "--library", o, "add", "X", "--motion", "walk"], ".bvh"),
    (
        "style embed --style",
        lambda r, o: ["style", "embed", r / "walk.bvh", "--style", "X", "-o", f"{o}.bvh"],
        ".json",
    ),
    ("mocap info BVH", lambda r, o: ["mocap", "info", "X"], ".bvh"),
    ("survey create --clip", lambda r, o: ["survey", "create", o, "--clip", "X"], ".mp4"),
]


@pytest.mark.parametrize("kind", ["fifo", "socket", "device"])
@pytest.mark.parametrize("name, argv, suffix", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_a_special_file_is_refused_at_once(inputs, tmp_path, capsys, kind, name, argv, suffix):
    with _special(kind, suffix) as path:
        out = tmp_path / "out"
        args = [path if a == "X" else a for a in argv(inputs, out)]
        with unblocking(path) if kind == "fifo" else contextlib.nullcontext():
            code, err = cli(args, capsys)
    lines = err.strip().splitlines()
    assert code == EXIT_INPUT and len(lines) == 1 and "Traceback" not in err, err
    assert "regular file" in err and str(path) in err, err
    assert not out.exists() and not Path(f"{out}.mp4").exists() and not Path(f"{out}.png").exists()


FILE_ONLY = [
    c
    for c in COMMANDS
    if c[0]
    in (
        "find --joint-map",
        "export --background",
        "composite --background",
        "style embed --style",
        "mocap info BVH",
        "survey create --clip",
    )
]


@pytest.mark.parametrize("name, argv, suffix", FILE_ONLY, ids=[c[0] for c in FILE_ONLY])
def test_a_folder_where_a_file_is_expected_is_refused(inputs, tmp_path, capsys, name, argv, suffix):
    with _special("folder", suffix) as path:
        out = tmp_path / "out"
        code, err = cli([path if a == "X" else a for a in argv(inputs, out)], capsys)
    assert code == EXIT_INPUT and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "folder" in err or "regular file" in err, err
    assert not out.exists()


@contextlib.contextmanager
def _special(kind: str, suffix: str):
    if kind == "device":
        yield Path("/dev/zero")
        return
    folder = Path(tempfile.mkdtemp(prefix="vl13", dir="/tmp"))  # a socket's path must be short
    path = folder / f"x{suffix}"
    sock = None
    try:
        if kind == "fifo":
            os.mkfifo(path)
        elif kind == "socket":
            sock = socket.socket(socket.AF_UNIX)
            sock.bind(str(path))
        else:
            path.mkdir()
        yield path
    finally:
        if sock is not None:
            sock.close()
        shutil.rmtree(folder, ignore_errors=True)


def test_check_input_says_what_the_path_is(tmp_path):
    from videoloop.errors import InputUnreadable
    from videoloop.inputs import check_input

    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    with pytest.raises(InputUnreadable, match="is a FIFO, not a regular file"):
        check_input(fifo)
    with pytest.raises(InputUnreadable, match="is a folder; a file is needed"):
        check_input(tmp_path, kind="file")
    assert check_input(tmp_path) == tmp_path
    assert check_input(tmp_path / "missing.mp4") == tmp_path / "missing.mp4"  # left to the reader
    link = tmp_path / "l"
    link.symlink_to(fifo)
    with pytest.raises(InputUnreadable, match="FIFO"):
        check_input(link)
