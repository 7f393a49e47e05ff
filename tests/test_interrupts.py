"""Ctrl-C and SIGTERM during a long run: exit 130 / 143, no temporaries, earlier outputs intact."""

import os
import signal
import subprocess
import sys
import time

import av
import pytest

from tests.conftest import ROOT, SAMPLES


def _env() -> dict:
    """The subprocess imports this checkout, whatever is installed."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


@pytest.fixture(scope="module")
def long_clip(tmp_path_factory):
    """The green walker sample played 16 times over (1600 frames: ``find`` takes about 8 s)."""
    out = tmp_path_factory.mktemp("long") / "long.mp4"
    with av.open(str(SAMPLES / "walker_green.mp4")) as src:
        frames = [f.to_ndarray(format="rgb24") for f in src.decode(video=0)]
    with av.open(str(out), "w") as dst:
        stream = dst.add_stream("libx264", rate=25)
        stream.width, stream.height, stream.pix_fmt = 320, 240, "yuv420p"
        for _ in range(16):
            for f in frames:
                for packet in stream.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                    dst.mux(packet)
        for packet in stream.encode():
            dst.mux(packet)
    return out


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"])
def test_interrupt_leaves_nothing_behind(tmp_path, long_clip, sig, code):
    out = tmp_path / "walk.loop"
    out.mkdir()
    (out / "report.json").write_text('{"earlier": true}')
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "videoloop",
            "find",
            str(long_clip),
            "-o",
            str(out),
            "--force",
            "--analysis-size",
            "2000",
        ],
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.5)
    assert proc.poll() is None, "finished before it could be interrupted"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err and ("interrupted" in err or "terminated" in err)
    assert len(err.splitlines()) == 1, err
    assert (out / "report.json").read_text() == '{"earlier": true}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.loop"]
