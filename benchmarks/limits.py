"""Memory ceilings: very large frames and very long clips are streamed, never all held.

``python -m benchmarks.limits [NAME ...]`` runs the whole ``videoloop find``
command in a fresh process on (1) a 100 000-frame clip of tiny frames, which
must take the banded distances and stay under 1 GiB, (2) ten 8K frames (1 GB
of pixels), which must stay under 0.6 GiB, and (3) a 100 000-frame BVH walk
(the project's synthetic walker, 55 minutes at 30 fps), which must finish
within 5 minutes and stay under 1.5 GiB (a dense matrix would be 37 GiB); it
prints each peak (and the BVH's time) and exits 1 when a ceiling is broken.
NAME picks the tests whose names contain it (``bvh``). These were unit tests;
they took two minutes of the suite, and a
ceiling is a measurement, so they live here (STYLE.md: speed and memory in
benchmarks). pytest still collects ``test_*`` here when asked for explicitly:
``python -m pytest benchmarks/limits.py``.
"""

import json
import subprocess
import sys
import time

import av
import numpy as np

GIB = 1 << 30


def _encode(path, frames, *, size, fps=25, crf="10"):
    with av.open(str(path), "w") as c:
        s = c.add_stream("libx264", rate=fps)
        s.width, s.height = size
        s.pix_fmt = "yuv420p"
        s.options = {"preset": "ultrafast", "crf": crf}
        for f in frames:
            for p in s.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                c.mux(p)
        for p in s.encode():
            c.mux(p)


def _tiny_frames(n, period=20):
    """A blob on a green screen, in place, changing shape and colour with a known period."""
    base = np.zeros((32, 32, 3), np.uint8)
    base[..., 1], base[..., 0] = 200, 40
    yy, xx = np.mgrid[0:32, 0:32]
    cycle = []
    for t in range(period):
        ph = 2 * np.pi * t / period
        f = base.copy()
        cx, cy = 16 + 5 * np.cos(ph), 16 + 4 * np.sin(2 * ph)
        f[(xx - cx) ** 2 / 16 + (yy - cy) ** 2 / 36 < 1] = (200, 60, 40) if np.sin(ph) > 0 else (60, 60, 200)
        cycle.append(f)
    for t in range(n):
        yield cycle[t % period]


_WRAPPER = """
import atexit, sys
def _hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            open(sys.argv[1], 'w').write(line.split()[1])
atexit.register(_hwm)
from videoloop.cli import main
main(sys.argv[2:])
"""


def _peak_child_rss_after(args, cwd):
    """Run the CLI; return the process and its peak resident memory in bytes.

    The peak is the child's own VmHWM (it starts afresh at exec, unlike
    ru_maxrss, which a fork from this large test process would inflate).
    """
    out = cwd / "peak.txt"
    proc = subprocess.run(
        [sys.executable, "-c", _WRAPPER, str(out), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=900,
    )
    return proc, (int(out.read_text()) * 1024 if out.exists() else None)


def test_a_long_clip_of_tiny_frames_uses_the_band(tmp_path):
    clip = tmp_path / "tiny.mp4"
    _encode(clip, _tiny_frames(100_000), size=(32, 32))
    proc, peak = _peak_child_rss_after(["find", str(clip), "-o", "t.loop", "--gait", "any", "-q"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((tmp_path / "t.loop" / "report.json").read_text())
    assert report["source"]["decoded_frames"] == 100_000
    assert report["loop"]["length"] == 20
    # the banded distances were used: more usable frames than the dense limit
    assert report["params"]["dense_limit"] < report["source"]["decoded_frames"]
    assert peak is not None and peak < 1 * GIB, f"peak {peak / GIB:.2f} GiB"
    print(f"  100 000 tiny frames: peak {peak / GIB:.2f} GiB (ceiling 1 GiB)")


def test_8k_frames_are_streamed_not_held(tmp_path):
    w, h = 7680, 4320
    base = np.zeros((h, w, 3), np.uint8)
    base[..., 1], base[..., 0] = 200, 40

    def frames():
        for t in range(10):
            f = base.copy()
            f[1500:3500, 1000 + 400 * t : 1600 + 400 * t] = (200, 80, 60)
            yield f

    clip = tmp_path / "8k.mp4"
    _encode(clip, frames(), size=(w, h), crf="30")
    proc, peak = _peak_child_rss_after(["find", str(clip), "-o", "k.loop"], tmp_path)
    # a rigid block sliding by: it does not change, so there is no cycle to find
    assert proc.returncode == 3, proc.stderr
    assert "hardly changes" in proc.stderr and "Traceback" not in proc.stderr
    report = json.loads((tmp_path / "k.loop" / "report.json").read_text())
    assert report["source"]["width"] == w and report["source"]["decoded_frames"] == 10
    # ten 8K frames are 1 GB; the run holds far less
    assert peak is not None and peak < 0.6 * GIB, f"peak {peak / GIB:.2f} GiB"
    print(f"  ten 8K frames: peak {peak / GIB:.2f} GiB (ceiling 0.6 GiB)")


def test_a_100_000_frame_bvh_walk_is_found_in_minutes(tmp_path):
    from videoloop.mocap.bvh import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    walk = synthetic_walk(n_strides=100_000 / 36, stride_frames=36.0, fps=30.0)
    write_bvh(walk.motion, tmp_path / "long.bvh")
    start = time.perf_counter()
    proc, peak = _peak_child_rss_after(["find", "long.bvh", "-o", "b.loop", "-q"], tmp_path)
    seconds = time.perf_counter() - start
    assert proc.returncode == 0, proc.stderr
    report = json.loads((tmp_path / "b.loop" / "report.json").read_text())
    assert report["source"]["decoded_frames"] == 100_000
    assert abs(report["loop"]["length"] - 36) <= 1, report["loop"]
    assert peak is not None and peak < 1.5 * GIB, f"peak {peak / GIB:.2f} GiB"
    assert seconds < 300, f"{seconds:.0f} s"
    print(f"  100 000-frame BVH: {seconds:.0f} s, peak {peak / GIB:.2f} GiB (ceilings 300 s, 1.5 GiB)")


TESTS = (
    test_a_long_clip_of_tiny_frames_uses_the_band,
    test_8k_frames_are_streamed_not_held,
    test_a_100_000_frame_bvh_walk_is_found_in_minutes,
)


def main(names=()) -> int:
    import tempfile
    from pathlib import Path

    failed = 0
    for test in TESTS:
        if names and not any(n in test.__name__ for n in names):
            continue
        with tempfile.TemporaryDirectory() as tmp:
            try:
                test(Path(tmp))
                print(f"PASS {test.__name__}")
            except AssertionError as err:
                failed += 1
                print(f"FAIL {test.__name__}: {err}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
