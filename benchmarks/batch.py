"""Benchmark of ``videoloop batch``: clips per minute with 1 and 2 local workers, against
the sum of the decode-only times of the same clips, and the client's and workers' peak memory.

``python -m benchmarks.batch [--clips 8] [--seconds 6] [--height 360] [--out benchmarks/batch_results.json]``

The clips are synthetic green-screen walkers in place (``samples.synthetic``,
one seed each, so that every clip is its own source), encoded with PyAV like
``benchmarks.clips`` and cached under ``$VIDEOLOOP_BENCH_CACHE/batch-*``.
Each batch is the real command line, ``videoloop batch ARCHIVE --library LIB
--workers N --no-gallery --json -q``, in a fresh process and a fresh library;
its process tree is sampled every 0.1 s with psutil (the ``bench`` extra):
the client is the ``videoloop`` process, the workers are the processes it
spawns (Dask's Nanny keeps each worker in a child process). The baseline is
decoding every frame of every clip to rgb24 at full size with PyAV
(``benchmarks.run._decode``), one clip after another, in this process.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from .clips import FPS, PERIOD_FRAMES, cache_dir
from .machine import machine_facts

__all__ = ["make_archive", "measure_batch", "main"]

ROOT = Path(__file__).resolve().parents[1]


def make_archive(n_clips: int, *, seconds: float, height: int) -> Path:
    """The benchmark archive (cached): ``n_clips`` walkers of ``seconds`` at ``height`` p."""
    import av

    from samples.synthetic import WalkerSpec, iter_walker

    width = int(round(height * 16 / 9 / 2)) * 2
    key = hashlib.sha1(f"{n_clips}-{seconds}-{height}-{PERIOD_FRAMES}-v1".encode()).hexdigest()[:10]
    folder = cache_dir() / f"batch-{key}"
    done = folder / ".complete"
    if done.exists():
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(n_clips):
        path = folder / f"take-{k:03d}.mp4"
        spec = WalkerSpec(
            width=width,
            height=height,
            n_frames=int(round(seconds * FPS)),
            period_frames=PERIOD_FRAMES,
            mode="in_place",
            background="green",
            seed=k + 1,
        )
        tmp = path.with_suffix(".tmp.mp4")
        with av.open(str(tmp), "w") as out:
            stream = out.add_stream("libx264", rate=FPS)
            stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
            stream.options = {"preset": "veryfast", "crf": "20"}
            for item in iter_walker(spec):
                for packet in stream.encode(av.VideoFrame.from_ndarray(item.frame, format="rgb24")):
                    out.mux(packet)
            for packet in stream.encode():
                out.mux(packet)
        os.replace(tmp, path)
    done.write_text("ok\n")
    return folder


def decode_only(archive: Path) -> dict:
    """Seconds to decode every clip (one after another), and the frames decoded."""
    from .run import _decode

    t0 = time.perf_counter()
    frames = sum(_decode(p, None) for p in sorted(archive.glob("*.mp4")))
    return {"seconds": time.perf_counter() - t0, "frames": frames}


def _sample_tree(pid: int, peaks: dict, stop: threading.Event, every_s: float = 0.1) -> None:
    import psutil

    root = psutil.Process(pid)
    while not stop.is_set():
        try:
            kids = root.children(recursive=True)
            peaks["client"] = max(peaks["client"], root.memory_info().rss)
        except psutil.Error:
            break
        for q in kids:
            try:
                if "resource_tracker" in " ".join(q.cmdline()):
                    continue
                rss = q.memory_info().rss
            except psutil.Error:
                continue
            peaks["workers"][q.pid] = max(peaks["workers"].get(q.pid, 0), rss)
        stop.wait(every_s)


def measure_batch(archive: Path, workers: int) -> dict:
    """One ``videoloop batch`` run with ``workers`` local workers in a fresh library."""
    with tempfile.TemporaryDirectory(prefix="videoloop-bench-batch-") as tmp:
        cmd = [sys.executable, "-m", "videoloop", "batch", str(archive), "--library", f"{tmp}/lib"]
        cmd += ["--workers", str(workers), "--no-gallery", "--json", "-q"]
        peaks = {"client": 0, "workers": {}}
        stop = threading.Event()
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
        sampler = threading.Thread(target=_sample_tree, args=(proc.pid, peaks, stop), daemon=True)
        sampler.start()
        out, err = proc.communicate()
        wall = time.perf_counter() - t0
        stop.set()
        sampler.join()
        if proc.returncode != 0:
            raise RuntimeError(f"videoloop batch exited {proc.returncode}: {err.strip()[-400:]}")
        result = json.loads(out)
        lines = [json.loads(x) for x in Path(result["summary_jsonl"]).read_text().splitlines()]
    counts = result["counts"]
    return {
        "workers": workers,
        "wall_s": wall,
        "run_elapsed_s": counts["elapsed_s"],
        "added": counts["added"],
        "failed": counts["failed"] + counts["no_loop"],
        "clips_per_min": len(lines) / wall * 60,
        "worker_task_s": sum(r["seconds"] for r in lines),
        "client_filing_s": sum(r.get("add_seconds") or 0 for r in lines),
        "client_peak_rss_bytes": peaks["client"],
        "worker_peak_rss_bytes": max(peaks["workers"].values(), default=0),
        "processes": len(peaks["workers"]),
    }


def _mib(n) -> str:
    return f"{n / 2**20:.0f} MiB"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "batch_results.json")
    args = ap.parse_args(argv)
    archive = make_archive(args.clips, seconds=args.seconds, height=args.height)
    base = decode_only(archive)
    runs = [measure_batch(archive, n) for n in (1, 2)]
    load = os.getloadavg()
    res = {
        "clips": args.clips,
        "seconds_each": args.seconds,
        "height": args.height,
        "decode_only": base,
        "runs": runs,
        "load_average": load,
        "machine": machine_facts(),
    }
    args.out.write_text(json.dumps(res, indent=1) + "\n")
    print(
        f"{args.clips} clips of {args.seconds:g} s at {args.height}p; decode-only sum {base['seconds']:.1f} s"
    )
    print(
        "workers | wall s | clips/min | wall / decode-only | worker task s | client filing s | client peak | worker peak"
    )
    for r in runs:
        print(
            f"{r['workers']:7d} | {r['wall_s']:6.1f} | {r['clips_per_min']:9.1f} | "
            f"{r['wall_s'] / base['seconds']:18.2f}x | {r['worker_task_s']:13.1f} | {r['client_filing_s']:15.1f} | "
            f"{_mib(r['client_peak_rss_bytes']):>11} | {_mib(r['worker_peak_rss_bytes']):>11}"
        )
    print(f"load average during the run: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
