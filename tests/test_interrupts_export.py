"""Ctrl-C and SIGTERM while export / splice / composite / library write: 130 / 143, nothing left behind.

Each test starts the real command line in a subprocess, waits until the
command has actually begun writing (its temporary appears next to the
output), interrupts it, and checks the exit code, the one-line message, that
an earlier output (which ``--force`` would have replaced) is byte-identical
and that the output's folder lists exactly what it did before.

One module fixture makes a 2x-upscaled copy of the green walker and runs
``find`` on it once with a wide crop margin, so the loop's frames are large
enough (556x654 RGBA) for each writer to take a second or more.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import av
import cv2
import numpy as np
import pytest

from tests.conftest import ROOT, SAMPLES
from videoloop.fsutil import MARKER

SIGNALS = [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
SIGNAL_IDS = ["ctrl-c", "sigterm"]
EARLIER = b"an earlier output, to be kept\n"


def _env() -> dict:
    """The subprocess imports this checkout, whatever is installed."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _videoloop(*args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "videoloop", *map(str, args)],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def snapshot(folder: Path) -> dict:
    """Every path under ``folder`` (hidden ones included) -> its bytes (None for folders)."""
    return {
        str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(folder.rglob("*"))
    }


def interrupt(args, *, watch: Path, pattern: str, sig, cwd: Path, timeout: float = 90.0) -> tuple[int, str]:
    """Run ``videoloop ARGS``; once ``watch.glob(pattern)`` matches a new path, send ``sig``.

    Returns the exit code and stderr. Fails when the command ends before
    writing started (the run was too short to interrupt) or never starts writing.
    """
    before = set(watch.glob(pattern))
    proc = subprocess.Popen(
        [sys.executable, "-m", "videoloop", *map(str, args)],
        cwd=cwd,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + timeout
        while not (set(watch.glob(pattern)) - before):
            if proc.poll() is not None:
                _, err = proc.communicate()
                pytest.fail(f"exited {proc.returncode} before writing {pattern} in {watch}:\n{err}")
            if time.monotonic() > deadline:
                pytest.fail(f"no {pattern} in {watch} after {timeout} s")
            time.sleep(0.005)
        assert proc.poll() is None, "finished before it could be interrupted"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc.returncode, err


def check_message(err: str, word: str) -> None:
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("videoloop: ") and word in lines[0], err


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A folder with ``big.mp4`` (the green walker at 640x480) and its find folder ``walk.loop``."""
    root = tmp_path_factory.mktemp("interrupt_exports")
    with av.open(str(SAMPLES / "walker_green.mp4")) as src:
        frames = [f.to_ndarray(format="rgb24") for f in src.decode(video=0)]
    with av.open(str(root / "big.mp4"), "w") as dst:
        stream = dst.add_stream("libx264", rate=25)
        stream.width, stream.height, stream.pix_fmt = 640, 480, "yuv420p"
        stream.options = {"preset": "ultrafast", "crf": "12"}
        for f in frames:
            big = cv2.resize(f, (640, 480), interpolation=cv2.INTER_LINEAR)
            for packet in stream.encode(av.VideoFrame.from_ndarray(big, format="rgb24")):
                dst.mux(packet)
        for packet in stream.encode():
            dst.mux(packet)
    res = _videoloop("find", root / "big.mp4", "-o", root / "walk.loop", "--margin", "1", "-q", cwd=root)
    assert res.returncode == 0, res.stderr
    cv2.imwrite(str(root / "street.png"), np.full((720, 1280, 3), (90, 120, 150), np.uint8))
    return root


def _earlier(out: Path, names) -> None:
    """Earlier outputs ``out/NAME``: files, or folders videoloop wrote (its marker) with a file in them."""
    out.mkdir()
    for name in names:
        if Path(name).suffix:
            (out / name).write_bytes(EARLIER + name.encode())
        else:
            (out / name).mkdir()
            (out / name / MARKER).write_bytes(b"")
            (out / name / "loop.0001.png").write_bytes(EARLIER + name.encode())


# ---- videoloop export -----------------------------------------------------------------------------

# kind -> (extra options, the earlier output, the temporary that shows writing has begun).
# The plate is interrupted while its PNG is written (the vector PDF that follows takes a few
# milliseconds, too short to catch); PNG and PDF are one output: neither may change.
EXPORTS = {
    "movie": (["--movie", "--duration", "30"], ["loop.mp4"], ".loop.tmp-*.mp4"),
    "rotoscope": (["--rotoscope"], ["rotoscope"], ".rotoscope.tmp-*/loop.0001.png"),
    "frames": (["--frames"], ["frames"], ".frames.tmp-*/loop.0001.png"),
    "gif": (["--gif"], ["loop.gif"], ".loop.tmp-*.gif"),
    "plate": (["--plate", "--cell-height", "1200"], ["plate.png", "plate.pdf"], ".plate.tmp-*.png"),
}
EXPORT_CASES = [
    pytest.param(kind, *SIGNALS[k], id=f"{kind}-{SIGNAL_IDS[k]}")
    for kind, k in [
        ("movie", 0),
        ("movie", 1),
        ("rotoscope", 0),
        ("rotoscope", 1),
        ("frames", 1),
        ("gif", 0),
        ("plate", 1),
    ]
]


@pytest.mark.parametrize("kind,sig,code,word", EXPORT_CASES)
def test_export_interrupted(work, tmp_path, kind, sig, code, word):
    options, names, temporary = EXPORTS[kind]
    out = tmp_path / "out"
    # The GIF's temporary lives ~80 ms (Pillow writes it after every frame is read): on a loaded
    # machine the signal, sent once the watcher has seen it, can land after the replace. That
    # run is not the case under test: try again (up to 3 times). An interrupted writer that
    # changes the output every time still fails below.
    for _ in range(3):
        if out.exists():
            shutil.rmtree(out)
        _earlier(out, names)
        before = snapshot(out)
        rc, err = interrupt(
            ["export", work / "walk.loop", *options, "-o", out, "--force"],
            watch=out,
            pattern=temporary,
            sig=sig,
            cwd=tmp_path,
        )
        if rc != 0 and snapshot(out) == before:
            break
    assert rc == code, err
    check_message(err, word)
    assert snapshot(out) == before  # the earlier output byte for byte, and no temporaries
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# ---- splice and composite ---------------------------------------------------------------------------


def test_splice_interrupted(work, tmp_path):
    dest = tmp_path / "ab.loop"
    dest.mkdir()
    (dest / "splice.json").write_bytes(EARLIER)
    before = snapshot(tmp_path)
    rc, err = interrupt(
        ["splice", work / "walk.loop", work / "walk.loop", "-o", dest, "--force"],
        watch=tmp_path,
        pattern=".ab.loop.tmp-*/frames/loop.0001.png",
        sig=signal.SIGTERM,
        cwd=tmp_path,
    )
    assert rc == 143, err
    check_message(err, "terminated")
    assert snapshot(tmp_path) == before


def test_composite_interrupted(work, tmp_path):
    dest = tmp_path / "scene.mp4"
    dest.write_bytes(EARLIER)
    before = snapshot(tmp_path)
    rc, err = interrupt(
        [
            "composite",
            "--background",
            work / "street.png",
            work / "walk.loop",
            "--at",
            "640,700",
            "--travel",
            "auto",
            "-o",
            dest,
            "--duration",
            "20",
            "--force",
        ],
        watch=tmp_path,
        pattern=".scene.tmp-*.mp4",
        sig=signal.SIGINT,
        cwd=tmp_path,
    )
    assert rc == 130, err
    check_message(err, "interrupted")
    assert snapshot(tmp_path) == before


# ---- videoloop library ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def library(work):
    """A library with one entry (the find folder filed once)."""
    lib = work / "lib"
    res = _videoloop(
        "library",
        "--library",
        lib,
        "add",
        work / "walk.loop",
        "--subject",
        "female",
        "--motion",
        "walk",
        "-q",
        cwd=work,
    )
    assert res.returncode == 0, res.stderr
    return lib


@pytest.mark.parametrize("sig,code,word", SIGNALS, ids=SIGNAL_IDS)
def test_library_add_interrupted(work, library, tmp_path, sig, code, word):
    """Interrupted while it writes the entry's movie in its staging folder: the library is unchanged."""
    before = snapshot(library)
    rc, err = interrupt(
        ["library", "--library", library, "add", work / "walk.loop", "--subject", "male", "--motion", "walk"],
        watch=library / "entries",
        pattern=".staging-*/entry/.loop.tmp-*.mp4",
        sig=sig,
        cwd=tmp_path,
    )
    assert rc == code, err
    check_message(err, word)
    assert snapshot(library) == before


def test_library_gallery_interrupted(library, tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "index.html").write_bytes(EARLIER)
    before = snapshot(tmp_path)
    rc, err = interrupt(
        ["library", "--library", library, "gallery", "-o", site, "--force"],
        watch=tmp_path,
        pattern=".site.tmp-*/assets/gallery.css",
        sig=signal.SIGINT,
        cwd=tmp_path,
    )
    assert rc == 130, err
    check_message(err, "interrupted")
    assert snapshot(tmp_path) == before
