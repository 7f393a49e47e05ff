"""Run every benchmark case: ``python -m benchmarks.run [--quick] [--out results.json]``.

Each figure is a ratio against a baseline measured in the same run (absolute
times on shared machines are noisy); each is summarised as min/median/max
over repeats. See ``benchmarks/README.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .clips import FPS, PERIOD_FRAMES, ClipSpec, cache_dir, ensure_clip
from .machine import machine_facts

__all__ = ["main", "all_clip_specs", "is_true_cycle"]

GIB = 1024**3
MIB = 1024**2


# ------------------------------------------------------------------ helpers
def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def stats(xs) -> dict:
    """``{min, median, max, n}`` of a list of numbers."""
    xs = [float(x) for x in xs]
    return {"min": min(xs), "median": statistics.median(xs), "max": max(xs), "n": len(xs)}


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _timed_cpu(fn):
    """``(wall seconds, CPU seconds of this process (all threads), result)`` of ``fn()``."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def is_true_cycle(length: int | None, period: float = PERIOD_FRAMES, tol: float = 1.0) -> bool:
    """Whether a loop of ``length`` frames is a whole number of gait periods (+- ``tol``).

    >>> is_true_cycle(63), is_true_cycle(32), is_true_cycle(16), is_true_cycle(None)
    (True, True, False, False)
    """
    if not length:
        return False
    k = round(length / period)
    return k >= 1 and abs(length - k * period) <= tol


def _run_child(args: list[str], *, env: dict | None = None) -> tuple[dict | None, int, int, float]:
    """Run ``python -m benchmarks._child ARGS``; return (json, exit status, ru_maxrss, wall s).

    Use the child's own ``peak_rss_bytes`` (VmHWM): ``ru_maxrss`` also counts
    the parent's pages that the fork copied before ``exec``.
    """
    return _run_measured([sys.executable, "-m", "benchmarks._child", *args], parse_json=True, env=env)


#: ``$VIDEOLOOP_BENCH_MOVIEPY_PATH``: a folder put first on moviepy's child's ``PYTHONPATH``
#: (``pip install --target DIR moviepy pillow==11.3.0 ...``: moviepy 2.2 pins Pillow < 12, which
#: need not be the Pillow videoloop runs with).
MOVIEPY_PATH = os.environ.get("VIDEOLOOP_BENCH_MOVIEPY_PATH")


def _moviepy_env() -> dict | None:
    if not MOVIEPY_PATH:
        return None
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (MOVIEPY_PATH, env.get("PYTHONPATH")) if p)
    return env


def _run_child_tree(
    args: list[str], *, every_s: float = 0.1, hang_s: float = 60.0
) -> tuple[dict | None, dict]:
    """Run ``python -m benchmarks._child ARGS`` and sample its whole process tree.

    ``find`` may analyse in worker processes, whose memory the child's own
    ``VmHWM`` does not include. Every ``every_s`` seconds the RSS and the PSS
    (shared pages divided among the processes sharing them, so forked workers
    are not double counted) of the child and all its descendants are summed;
    the peaks of the sums are returned with the process count. Sampling can
    miss a peak shorter than ``every_s``; the child's VmHWM is a lower bound.
    A tree that uses no CPU for ``hang_s`` seconds is killed and marked ``hung``.
    Needs psutil (the ``bench`` extra).
    """
    import threading

    import psutil

    cmd = [sys.executable, "-m", "benchmarks._child", *args]
    peak = {"tree_rss_bytes": 0, "tree_pss_bytes": 0, "max_processes": 0, "hung": False}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        p = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=str(Path(__file__).resolve().parents[1]))
        stop = threading.Event()

        def sample():
            root = psutil.Process(p.pid)
            last_cpu, last_progress = 0.0, time.monotonic()
            while not stop.is_set():
                try:
                    procs = [root, *root.children(recursive=True)]
                except psutil.Error:
                    break
                rss = pss = 0
                cpu = 0.0
                for q in procs:
                    try:
                        info = q.memory_full_info()
                        rss += info.rss
                        pss += getattr(info, "pss", info.rss)
                        ct = q.cpu_times()
                        cpu += ct.user + ct.system
                    except psutil.Error:
                        pass
                if cpu > last_cpu + 0.5:
                    last_cpu, last_progress = cpu, time.monotonic()
                elif time.monotonic() - last_progress > hang_s:
                    # no CPU used by the whole tree for hang_s: a deadlock; kill exactly this tree
                    peak["hung"] = True
                    _log(
                        f"  ! no progress for {hang_s:.0f} s (deadlock?): killing process tree {[q.pid for q in procs]}"
                    )
                    for q in reversed(procs):
                        try:
                            q.kill()
                        except psutil.Error:
                            pass
                    break
                peak["tree_rss_bytes"] = max(peak["tree_rss_bytes"], rss)
                peak["tree_pss_bytes"] = max(peak["tree_pss_bytes"], pss)
                peak["max_processes"] = max(peak["max_processes"], len(procs))
                stop.wait(every_s)

        t = threading.Thread(target=sample, daemon=True)
        t.start()
        p.wait()
        stop.set()
        t.join()
        out.seek(0)
        err.seek(0)
        text, etext = out.read().decode(), err.read().decode()
    lines = [ln for ln in text.splitlines() if ln.startswith("{")]
    data = json.loads(lines[-1]) if lines else None
    if data is None:
        _log(f"  ! {' '.join(cmd[:6])} ... exited {p.returncode}: {etext.strip()[-400:]}")
    return data, peak


def _run_measured(cmd: list[str], *, parse_json: bool = False, cpu: bool = False, env: dict | None = None):
    """Run a command; its exit status, ``ru_maxrss`` (from ``os.wait4``) and wall time.

    With ``cpu``, the first value is ``{"cpu_s": user + sys of the child}`` (its threads
    and its own children) instead of its JSON.
    """
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        p = subprocess.Popen(
            cmd, stdout=out, stderr=err, cwd=str(Path(__file__).resolve().parents[1]), env=env
        )
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        if cpu:
            return {"cpu_s": usage.ru_utime + usage.ru_stime}, p.returncode, usage.ru_maxrss * 1024, wall
        out.seek(0)
        err.seek(0)
        text, etext = out.read().decode(), err.read().decode()
    data = None
    if parse_json:
        lines = [ln for ln in text.splitlines() if ln.startswith("{")]
        if lines:
            data = json.loads(lines[-1])
    if p.returncode not in (0, 3) or (parse_json and data is None):
        _log(f"  ! {' '.join(cmd[:6])} ... exited {p.returncode}: {etext.strip()[-400:]}")
    return data, p.returncode, usage.ru_maxrss * 1024, wall


# ----------------------------------------------------- case 1: distances
def _broadcast(f: np.ndarray, *, block_bytes: int = GIB) -> np.ndarray:
    """Plain numpy broadcast ``sqrt(((a[:,None]-b[None])**2).sum(-1))``, in row blocks."""
    n, d = f.shape
    rows = max(1, block_bytes // (n * d * 4))
    out = np.empty((n, n), np.float32)
    for i in range(0, n, rows):
        out[i : i + rows] = np.sqrt(((f[i : i + rows, None, :] - f[None, :, :]) ** 2).sum(-1))
    return out


def case_distance(*, quick: bool, d: int = 80 * 50 * 3, max_lag: int = 120) -> list[dict]:
    from videoloop.similarity import banded_distances, distance_matrix
    from videoloop.similarity import distance as dist_mod

    sizes = (500, 2000) if quick else (500, 2000, 10000)
    rows = []
    for n in sizes:
        repeats = {500: 5, 2000: 3, 10000: 2}[n]
        rng = np.random.default_rng(n)
        f = rng.random((n, d), dtype=np.float32)
        subjects = {
            "dense distance_matrix": lambda: distance_matrix(f),
            f"banded_distances L={max_lag}": lambda: banded_distances(f, max_lag=max_lag),
        }

        def banded_small_block():
            old = dist_mod._BLOCK
            dist_mod._BLOCK = 2 * (max_lag + 1)
            try:
                return banded_distances(f, max_lag=max_lag)
            finally:
                dist_mod._BLOCK = old

        subjects[f"banded, block {2 * (max_lag + 1)} (proposal)"] = banded_small_block
        # the broadcast's work is n*n*d; beyond ~5e9 elements it takes minutes
        if n * n * d <= 5e9:
            subjects["numpy broadcast"] = lambda: _broadcast(f)
        floor_fn = lambda: f @ f.T  # noqa: E731
        floor_fn()  # warm up BLAS threads
        floor_t, sub_t = [], {k: [] for k in subjects}
        for r in range(repeats):
            floor_t.append(_timed(floor_fn))
            for k, fn in subjects.items():
                sub_t[k].append(_timed(fn))
        _log(f"  distance N={n}: floor {statistics.median(floor_t) * 1e3:.0f} ms")
        for k in subjects:
            rows.append(
                {
                    "n": n,
                    "d": d,
                    "subject": k,
                    "floor_s": stats(floor_t),
                    "subject_s": stats(sub_t[k]),
                    "ratio_to_floor": stats([s / b for s, b in zip(sub_t[k], floor_t)]),
                }
            )
        if "numpy broadcast" not in subjects:
            rows.append(
                {
                    "n": n,
                    "d": d,
                    "subject": "numpy broadcast",
                    "skipped": f"n*n*d = {n * n * d:.1e} elements (> 5e9; minutes, >> 4 GB unblocked)",
                }
            )
        # correctness spot check: the band equals the dense matrix on the band
        if n <= 2000:
            dense = distance_matrix(f)
            band = banded_distances(f, max_lag=max_lag)
            i = np.arange(n - max_lag)
            err = float(np.nanmax(np.abs(band[i, max_lag] - dense[i, i + max_lag])))
            for row in rows:
                if row["n"] == n and row["subject"].startswith("banded_distances"):
                    row["band_vs_dense_max_abs_err"] = err
        del f
    return rows


# ----------------------------------------------------- case 2: end to end
def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _ffmpeg_decode(path: Path) -> tuple[float, float]:
    """``ffmpeg -i CLIP -f null -`` (the issue's baseline: decode only): ``(wall s, CPU s)``."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(
        ["ffmpeg", "-v", "error", "-nostdin", "-i", str(path), "-f", "null", "-"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0, _children_cpu() - c0


def _decode(path: Path, size: tuple[int, int] | None) -> int:
    """Decode every frame to rgb24 as ``videoloop.source`` does (PyAV, thread_type AUTO)."""
    import av

    n = 0
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        s.thread_type = "AUTO"
        for frame in c.decode(s):
            if size is None:
                frame.to_ndarray(format="rgb24")
            else:
                frame.to_ndarray(format="rgb24", width=size[0], height=size[1], interpolation="AREA")
            n += 1
    return n


def case_end_to_end(*, quick: bool) -> list[dict]:
    from videoloop.pipeline import FindConfig, find_loop
    from videoloop.source import _scaled_size

    cfg = FindConfig()
    lengths = (10,) if quick else (10, 60, 180)
    specs = [ClipSpec(height, secs) for height in (720, 1080) for secs in lengths]
    # a clip with two keyframes: its pilots cost a whole decode, so it is
    # decoded once and kept (the other path through the pipeline)
    specs.append(ClipSpec(1080, 10, "cross"))
    if CLIPS:
        specs = [s for s in specs if s.label in CLIPS]
    rows = []
    for spec in specs:
        secs = spec.seconds
        path = ensure_clip(spec, log=_log)
        repeats = REPEATS or {10: 3, 60: 2, 180: 2}[secs]
        a_size = _scaled_size(spec.width, spec.height, cfg.analysis_size)
        dec_full, dec_small, find_t, dec_cpu, find_cpu, results, cli_t = [], [], [], [], [], [], []
        ff, loads = [], []
        for r in range(repeats):
            loads.append(os.getloadavg()[0])
            if ONLY_CLI:
                # the pair alone, back to back: ffmpeg decode-only, then the whole command
                ff.append(_ffmpeg_decode(path))
                cli_t.append(_cli_find(path))
                if WITH_FRAMES:
                    cli_t[-1]["with_frames"] = _cli_find(path, "--frames")
                continue
            wall, cpu, _ = _timed_cpu(lambda: _decode(path, None))
            dec_full.append(wall)
            dec_cpu.append(cpu)
            dec_small.append(_timed(lambda: _decode(path, a_size)))
            wall, cpu, res = _timed_cpu(lambda: find_loop(str(path), cfg))
            find_t.append(wall)
            find_cpu.append(cpu)
            results.append(res)
            # the pair, back to back: ffmpeg decode-only, then the whole command
            ff.append(_ffmpeg_decode(path))
            cli_t.append(_cli_find(path))
            if WITH_FRAMES:  # the same command asked for frames/ too (their cost per output frame)
                cli_t[-1]["with_frames"] = _cli_find(path, "--frames")
        loads.append(os.getloadavg()[0])
        if ONLY_CLI:
            rows.append(_cli_row(spec, cli_t, ff, loads))
            if WITH_FRAMES:
                rows[-1]["with_frames"] = _with_frames(cli_t, ff)
            continue
        med = sorted(range(repeats), key=lambda k: find_t[k])[repeats // 2]
        timings = dict(results[med].timings_s)
        total = timings.get("total", find_t[med])
        loop = results[med].loop
        row = {
            "clip": spec.label,
            "frames": spec.n_frames,
            "size": [spec.width, spec.height],
            "analysis_size": list(a_size),
            "decode_rgb24_s": stats(dec_full),
            "decode_at_analysis_size_s": stats(dec_small),
            "find_s": stats(find_t),
            "decode_cpu_s": stats(dec_cpu),
            "find_cpu_s": stats(find_cpu),
            "ratio_to_decode": stats([a / b for a, b in zip(find_t, dec_full)]),
            "ratio_to_decode_at_analysis_size": stats([a / b for a, b in zip(find_t, dec_small)]),
            "cpu_ratio_to_decode": stats([a / b for a, b in zip(find_cpu, dec_cpu)]),
            # the command line: the analysis, then the loop folder (report,
            # heat map, the loop's full-resolution RGBA frames, GIF preview)
            "cli_s": stats([c["wall_s"] for c in cli_t]),
            "cli_ratio_to_decode": stats([c["wall_s"] / b for c, b in zip(cli_t, dec_full)]),
            "ffmpeg_decode_s": stats([w for w, _ in ff]),
            "ffmpeg_decode_cpu_s": stats([c for _, c in ff]),
            "cli_ratio_to_ffmpeg": stats([c["wall_s"] / w for c, (w, _) in zip(cli_t, ff)]),
            "cli_cpu_ratio_to_ffmpeg": stats([c["cpu_s"] / cf for c, (_, cf) in zip(cli_t, ff)]),
            "export_ms_per_frame": stats(
                [1000 * c["export_s"] / c["loop_frames"] for c in cli_t if c["loop_frames"]] or [float("nan")]
            ),
            "cli_parts_s": cli_t[sorted(range(repeats), key=lambda k: cli_t[k]["wall_s"])[repeats // 2]],
            "load_average_1min": stats(loads),
            "timings_s": timings,
            "share": {k: v / total for k, v in timings.items() if k != "total"},
            "loop_length": None if loop is None else loop.length,
            "true_cycle": is_true_cycle(None if loop is None else loop.length),
        }
        _log(
            f"  e2e {spec.label}: find {row['find_s']['median']:.1f} s, decode {row['decode_rgb24_s']['median']:.1f} s"
            f" -> x{row['ratio_to_decode']['median']:.2f}"
        )
        if WITH_FRAMES:
            row["with_frames"] = _with_frames(cli_t, ff)
        rows.append(row)
        del results
    return rows


def _with_frames(cli_t: list, ff: list) -> dict:
    """``find --frames`` beside the default command: its ratios and the export's cost a frame."""
    fr = [c["with_frames"] for c in cli_t]
    return {
        "cli_s": stats([c["wall_s"] for c in fr]),
        "cli_cpu_s": stats([c["cpu_s"] for c in fr]),
        "cli_ratio_to_ffmpeg": stats([c["wall_s"] / w for c, (w, _) in zip(fr, ff)]),
        "cli_cpu_ratio_to_ffmpeg": stats([c["cpu_s"] / cf for c, (_, cf) in zip(fr, ff)]),
        "export_ms_per_frame": stats([1000 * c["export_s"] / c["loop_frames"] for c in fr]),
        # the CPU that --frames adds to the default command, a frame
        "frames_extra_cpu_ms_per_frame": stats(
            [1000 * (c["cpu_s"] - d["cpu_s"]) / c["loop_frames"] for c, d in zip(fr, cli_t)]
        ),
    }


def _cli_row(spec: ClipSpec, cli_t: list, ff: list, loads: list) -> dict:
    """An end-to-end row of the issue's pair alone (``--only-cli``): ffmpeg and the command line."""
    return {
        "clip": spec.label,
        "frames": spec.n_frames,
        "size": [spec.width, spec.height],
        "only_cli": True,
        "cli_s": stats([c["wall_s"] for c in cli_t]),
        "cli_cpu_s": stats([c["cpu_s"] for c in cli_t]),
        "ffmpeg_decode_s": stats([w for w, _ in ff]),
        "ffmpeg_decode_cpu_s": stats([c for _, c in ff]),
        "cli_ratio_to_ffmpeg": stats([c["wall_s"] / w for c, (w, _) in zip(cli_t, ff)]),
        "cli_cpu_ratio_to_ffmpeg": stats([c["cpu_s"] / cf for c, (_, cf) in zip(cli_t, ff)]),
        "export_ms_per_frame": stats(
            [1000 * c["export_s"] / c["loop_frames"] for c in cli_t if c["loop_frames"]] or [float("nan")]
        ),
        "cli_parts_s": cli_t[sorted(range(len(cli_t)), key=lambda k: cli_t[k]["wall_s"])[len(cli_t) // 2]],
        "peak_rss_bytes": stats([c["peak_rss_bytes"] for c in cli_t]),
        "load_average_1min": stats(loads),
        "loop_length": cli_t[0]["loop_frames"],
        "true_cycle": is_true_cycle(cli_t[0]["loop_frames"]),
    }


def _cli_find(path: Path, *extra: str) -> dict:
    """``videoloop find CLIP -o DIR --force -q`` in a fresh process: wall time and its parts.

    ``analysis`` and ``export`` come from the report's ``timings_s``; the
    rest of the wall time (``startup``: interpreter, imports, opening and
    checking the clip) is what is left.
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "clip.loop"
        cmd = [sys.executable, "-m", "videoloop", "find", str(path), "-o", str(out), "--force", "-q"]
        cmd += [*FIND_ARGS, *extra]
        data, code, rss, wall = _run_measured(cmd, cpu=True)
        if code not in (0, 3):
            raise RuntimeError(f"{' '.join(cmd)} exited {code}")
        cpu = data["cpu_s"]
        report = json.loads((out / "report.json").read_text())
        timings = report["timings_s"]
        # output frames: those of the loop (the GIF's; and frames/ when asked for)
        loop = report.get("compound") or report.get("loop") or {}
        loop_frames = len(loop["frames"]) if "frames" in loop else int(loop.get("length") or 0)
    analysis, export = timings.get("total", 0.0), timings.get("export", 0.0)
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_rss_bytes": rss,
        "loop_frames": loop_frames,
        "analysis_s": analysis,
        "export_s": export,
        "startup_s": max(0.0, wall - analysis - export),
    }


# ---------------------------------------------------------- case: start-up
#: What ``videoloop find`` on a video imports before it reads a frame (the
#: CLI loads each command lazily: ``videoloop/cli/__init__.py`` COMMANDS).
STARTUP_IMPORTS = "import videoloop.cli, videoloop.cli.find, videoloop.analyse, av"


def case_startup(*, quick: bool) -> dict:
    """Fresh interpreters: bare, with find's imports, and with the scipy.stats ``find`` loads at run time.

    Wall and CPU (user + sys of the child) of ``python -c ...``; the bare
    interpreter is the baseline measured in the same run.
    """
    n = 5 if quick else 9
    cmds = {
        "python -c pass": "pass",
        "numpy, cv2, av, PIL (the floor)": "import numpy, cv2, av, PIL.Image",
        "find's imports": STARTUP_IMPORTS,
        "videoloop find --help": "import sys; from videoloop.cli import main; sys.argv[1:] = ['find', '--help']; main()",
    }
    out = {}
    for _ in range(n):
        for label, code in cmds.items():
            c0, t0 = _children_cpu(), time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=False, stdout=subprocess.DEVNULL)
            wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
            out.setdefault(label, {"wall": [], "cpu": []})
            out[label]["wall"].append(wall)
            out[label]["cpu"].append(cpu)
    return {label: {"wall_s": stats(v["wall"]), "cpu_s": stats(v["cpu"])} for label, v in out.items()}


# ----------------------------------------------------------- case 3: memory
#: What the memory case runs: the command line (with its exports) or find_loop alone.
MEMORY_JOB = os.environ.get("VIDEOLOOP_BENCH_MEMORY_JOB", "cli")


def case_memory(*, quick: bool) -> dict:
    height, base = (720, 3.75) if quick else (1080, 11.25)
    job = MEMORY_JOB
    with tempfile.TemporaryDirectory() as tmp:
        imp, _, _, _ = _run_child(["import"])
        rss_import = imp["peak_rss_bytes"]
        points = []
        for mult in (1, 4, 16):
            spec = ClipSpec(height, base * mult)
            path = ensure_clip(spec, log=_log)
            t0 = time.perf_counter()
            args = (
                ["cli", "find", str(path), "-o", os.path.join(tmp, f"out{mult}.loop"), "--force", "-q"]
                if job == "cli"
                else ["find", str(path)]
            )
            data, tree = _run_child_tree(args)
            data = None if data is None else {"exit": 0, **data}
            wall = time.perf_counter() - t0
            if data is None:
                points.append(
                    {
                        "clip": spec.label,
                        "multiple": mult,
                        "frames": spec.n_frames,
                        "exit": None,
                        "failed": "hung (killed)" if tree["hung"] else "no result",
                        **tree,
                        "wall_s": wall,
                    }
                )
                _log(f"  memory {spec.label}: FAILED ({points[-1]['failed']})")
                continue
            # the headline: the whole tree's sampled PSS, never below the main process's own VmHWM
            rss = max(tree["tree_pss_bytes"], data["peak_rss_bytes"])
            points.append(
                {
                    "clip": spec.label,
                    "multiple": mult,
                    "frames": spec.n_frames,
                    "exit": data["exit"],
                    "peak_rss_bytes": rss,
                    "main_process_vmhwm_bytes": data["peak_rss_bytes"],
                    **tree,
                    "ratio_to_import_rss": rss / rss_import,
                    "wall_s": wall,
                }
            )
            _log(
                f"  memory {spec.label}: peak {rss / MIB:.0f} MiB (main process {data['peak_rss_bytes'] / MIB:.0f} MiB,"
                f" {tree['max_processes']} processes; exit {data['exit']})"
            )
    ok = [p for p in points if "peak_rss_bytes" in p]
    n = np.array([p["frames"] for p in ok], float)
    m = np.array([p["peak_rss_bytes"] for p in ok], float)
    slope, icpt = np.polyfit(n, m, 1) if len(ok) >= 2 else (float("nan"), float("nan"))
    w = ClipSpec(height, base).width
    return {
        "job": "videoloop find CLIP -o DIR --force -q" if job == "cli" else "find_loop(CLIP) (no exports)",
        "points": points,
        "import_only_rss_bytes": rss_import,
        "growth_bytes_per_frame": float(slope),
        "intercept_bytes": float(icpt),
        "frame_bytes_full_res": w * height * 3,
        "growth_in_full_frames_per_frame": float(slope / (w * height * 3)),
    }


# ------------------------------------------------------------- case 4: peer
def case_peer(*, quick: bool) -> list[dict]:
    from videoloop.loop import LoopConfig

    lc = LoopConfig()
    window = lc.max_seconds
    rows = []
    # 720p only: at 1080p moviepy holds 120 float64 frames (6 GB) and needs ~10 min a clip
    clips = []
    for mode in ("in_place", "cross"):
        spec = ClipSpec(720, 10, mode)
        clips.append((spec.label, mode, ensure_clip(spec, log=_log), PERIOD_FRAMES))
    frost = Path(__file__).resolve().parents[2] / "shared/data/video/greenscreen/frostofree_greenscreen.mp4"
    if frost.exists():  # the real clip (5 cycles take about 191 frames)
        clips.append(("frostofree 720p", "in_place", frost, 191 / 5))
    for label, mode, path, period in clips:
        ours, _, _, _ = _run_child(["find", str(path)])
        ours_rss = ours["peak_rss_bytes"] if ours else None
        # the whole command too, in a fresh process: start-up, analysis, report, heat map, GIF
        cli = _cli_find(path)
        _log(
            f"  peer {label}: ours {ours and ours['seconds']:.1f} s (command {cli['wall_s']:.1f} s); moviepy ..."
        )
        theirs, _, _, _ = _run_child(
            [
                "moviepy",
                str(path),
                "--window",
                str(window),
                "--threshold",
                "10",
                "--min-span",
                str(lc.min_seconds),
            ],
            env=_moviepy_env(),
        )
        their_rss = theirs["peak_rss_bytes"] if theirs else None
        row = {
            "clip": label,
            "mode": mode,
            "window_s": window,
            "distance_threshold": 10.0,
            "ours": ours,
            "ours_peak_rss_bytes": ours_rss,
            "ours_command": cli,
            "moviepy": theirs,
            "moviepy_peak_rss_bytes": their_rss,
            "load_average_1min": os.getloadavg()[0],
        }
        if ours and theirs:
            row["speedup"] = stats([theirs["seconds"] / ours["seconds"]])
            row["speedup_command"] = stats([theirs["seconds"] / cli["wall_s"]])
            row["memory_ratio"] = their_rss / ours_rss
            row["ours_true_cycle"] = is_true_cycle((ours.get("best") or {}).get("length"), period)
            row["moviepy_true_cycle"] = is_true_cycle((theirs.get("best") or {}).get("length"), period)
            _log(
                f"  peer {label}: moviepy {theirs['seconds']:.1f} s -> x{row['speedup']['median']:.1f}"
                f" (x{row['speedup_command']['median']:.1f} the whole command);"
                f" cycle ours={row['ours_true_cycle']} moviepy={row['moviepy_true_cycle']}"
            )
        rows.append(row)
    return rows


# ------------------------------------------------------------------ report
def _fmt(s: dict | None, unit: str = "x") -> str:
    if not s:
        return "-"
    return f"{s['median']:.2f}{unit} ({s['min']:.2f}-{s['max']:.2f}, n={s['n']})"


def targets(res: dict) -> list[dict]:
    out = []
    for row in res.get("end_to_end", []):
        if row["size"][1] == 1080 and "ratio_to_decode" in row:
            r = row["ratio_to_decode"]["median"]
            out.append(
                {
                    "target": f"1080p end to end <= 2x decode-only ({row['clip']})",
                    "value": r,
                    "pass": r <= 2.0,
                }
            )
            if "cli_ratio_to_decode" in row:
                r = row["cli_ratio_to_decode"]["median"]
                out.append(
                    {
                        "target": f"1080p command line with its exports <= 2x decode-only ({row['clip']})",
                        "value": r,
                        "pass": r <= 2.0,
                    }
                )
    for row in res.get("end_to_end", []):
        # the targets (15): the whole command against ffmpeg decode-only
        if "cli_ratio_to_ffmpeg" in row:
            secs = row["frames"] / FPS
            limit = 2.0 if secs <= 15 else 1.5
            r = row["cli_ratio_to_ffmpeg"]["median"]
            out.append(
                {
                    "target": f"videoloop find (default outputs) <= {limit}x ffmpeg decode-only ({row['clip']})",
                    "value": r,
                    "pass": r <= limit,
                }
            )
        if row["size"][1] == 1080 and "export_ms_per_frame" in row:
            v = row["export_ms_per_frame"]["median"]
            out.append(
                {
                    "target": f"loop folder export <= 15 ms per 1080p output frame ({row['clip']})",
                    "value": v,
                    "pass": v <= 15,
                }
            )
    st = res.get("startup")
    if st:
        v = st["find's imports"]["wall_s"]["median"]
        out.append(
            {"target": "start-up and imports for find on a video <= 0.3 s", "value": v, "pass": v <= 0.3}
        )
    mem = res.get("memory")
    if mem:
        big = [p for p in mem["points"] if p["clip"] == "1080p-180s" and "peak_rss_bytes" in p]
        if big:
            v = big[0]["peak_rss_bytes"] / GIB
            out.append({"target": "peak memory, 3-minute 1080p < 1 GiB", "value": v, "pass": v < 1.0})
        else:
            out.append(
                {
                    "target": "peak memory, 3-minute 1080p < 1 GiB",
                    "value": None,
                    "pass": None,
                    "note": "not measured (--quick)",
                }
            )
    for row in res.get("peer", []):
        if "speedup" in row:
            v = row["speedup"]["median"]
            out.append({"target": f">= 50x faster than moviepy ({row['clip']})", "value": v, "pass": v >= 50})
        if "speedup_command" in row:
            v = row["speedup_command"]["median"]
            out.append(
                {"target": f">= 50x moviepy, whole command ({row['clip']})", "value": v, "pass": v >= 50}
            )
            out.append(
                {
                    "target": f"finds the cycle where moviepy does not ({row['clip']})",
                    "value": float(row["ours_true_cycle"]),
                    "pass": bool(row["ours_true_cycle"]),
                }
            )
    for row in res.get("distance", []):
        if row["subject"] == "dense distance_matrix":
            v = row["ratio_to_floor"]["median"]
            out.append(
                {
                    "target": f"distance matrix <= 1.5x matmul floor (N={row['n']})",
                    "value": v,
                    "pass": v <= 1.5,
                }
            )
    return out


def print_table(res: dict) -> None:
    p = print
    m = res["machine"]
    p(
        f"machine: {m['cpu']}, {m['usable_cpus']} cpus, {m['memory_bytes'] / GIB:.1f} GiB; numpy {m['numpy']} "
        f"({m['blas']}), opencv {m['opencv']}, av {m['av']}, moviepy {m['moviepy']}"
    )
    if res.get("distance"):
        p(
            f"\n1. distance matrix (ratio to f @ f.T, float32, d={res['distance'][0]['d']}): median (min-max, n)"
        )
        p(f"  {'N':>6}  {'floor ms':>9}  {'subject':<34} ratio")
        for r in res["distance"]:
            if "skipped" in r:
                p(f"  {r['n']:>6}  {'':>9}  {r['subject']:<34} skipped: {r['skipped']}")
            else:
                p(
                    f"  {r['n']:>6}  {r['floor_s']['median'] * 1e3:>9.0f}  {r['subject']:<34} {_fmt(r['ratio_to_floor'])}"
                )
    if res.get("end_to_end"):
        p("\n2. end to end: find_loop vs decode-only (PyAV, thread_type AUTO, rgb24)")
        first = res["end_to_end"][0]
        at = "x".join(str(v) for v in first.get("analysis_size", [])) or "analysis size"
        p(
            f"  {'clip':<16} {'decode s':>9} {'find s':>8}  {'ratio':<28} {'vs decode@' + at:<17}"
            f" {'CPU ratio':<10} stage shares"
        )
        for r in res["end_to_end"]:
            if r.get("only_cli"):
                continue
            shares = ", ".join(f"{k} {v:.0%}" for k, v in r["share"].items())
            cpu = r.get("cpu_ratio_to_decode")
            p(
                f"  {r['clip']:<16} {r['decode_rgb24_s']['median']:>9.2f} {r['find_s']['median']:>8.2f}  "
                f"{_fmt(r['ratio_to_decode']):<28} {r['ratio_to_decode_at_analysis_size']['median']:>6.2f}x"
                f"{'':11}{cpu['median'] if cpu else float('nan'):>5.2f}x     "
                f"{shares}; loop {r['loop_length']} ({'true cycle' if r['true_cycle'] else 'WRONG'})"
            )
        if any("cli_s" in r for r in res["end_to_end"]):
            p(
                "\n   the command line, videoloop find CLIP -o DIR (analysis + loop folder: report, heat map,"
                " GIF; no frames/ unless --frames)"
            )
            p(
                f"  {'clip':<16} {'find s':>8}  {'ratio to decode':<28} {'ffmpeg s':>8}  {'ratio to ffmpeg':<28}"
                f" {'CPU ratio to ffmpeg':<26}  {'export ms/frame':<26} parts (s)"
            )
            for r in res["end_to_end"]:
                if "cli_s" not in r:
                    continue
                parts = r["cli_parts_s"]
                ffs = r.get("ffmpeg_decode_s")
                load = r.get("load_average_1min")
                p(
                    f"  {r['clip']:<16} {r['cli_s']['median']:>8.2f}  {_fmt(r.get('cli_ratio_to_decode')):<28} "
                    f"{ffs['median'] if ffs else float('nan'):>8.2f}  {_fmt(r.get('cli_ratio_to_ffmpeg')):<28} "
                    f"{_fmt(r.get('cli_cpu_ratio_to_ffmpeg')):<26}  "
                    f"{_fmt(r.get('export_ms_per_frame'), ' ms'):<26} "
                    f"startup {parts['startup_s']:.2f}, analysis {parts['analysis_s']:.2f}, "
                    f"export {parts['export_s']:.2f}; {parts['loop_frames']} output frames"
                    + (f"; load {load['min']:.1f}-{load['max']:.1f}" if load else "")
                )
                wf = r.get("with_frames")
                if wf:
                    p(
                        f"  {'  --frames':<16} {wf['cli_s']['median']:>8.2f}  {'':<28} {'':>8}  "
                        f"{_fmt(wf['cli_ratio_to_ffmpeg']):<28} {_fmt(wf['cli_cpu_ratio_to_ffmpeg']):<26}  "
                        f"{_fmt(wf['export_ms_per_frame'], ' ms'):<26}"
                    )
    st = res.get("startup")
    if st:
        p("\n   start-up: fresh interpreters (wall and CPU s, median (min-max, n))")
        for label, v in st.items():
            p(f"  {label:<30} wall {_fmt(v['wall_s'], ' s'):<28} CPU {_fmt(v['cpu_s'], ' s')}")
    mem = res.get("memory")
    if mem:
        p(
            f"\n3. memory: peak of {mem.get('job', 'videoloop find')}: whole process tree, sampled PSS"
            f" (import-only {mem['import_only_rss_bytes'] / MIB:.0f} MiB)"
        )
        for pt in mem["points"]:
            if "peak_rss_bytes" not in pt:
                p(
                    f"  {pt['clip']:<12} {pt['multiple']:>3}x {pt['frames']:>6} frames  FAILED: {pt.get('failed')}"
                )
                continue
            p(
                f"  {pt['clip']:<12} {pt['multiple']:>3}x {pt['frames']:>6} frames  {pt['peak_rss_bytes'] / MIB:>7.0f} MiB"
                f"  ({pt['ratio_to_import_rss']:.1f}x import-only;"
                f" main process {pt.get('main_process_vmhwm_bytes', 0) / MIB:.0f}"
                f" MiB, {pt.get('max_processes', 1)} processes)  exit {pt['exit']}"
            )
        p(
            f"  growth {mem['growth_bytes_per_frame'] / 1024:.1f} KiB/frame "
            f"(= {mem['growth_in_full_frames_per_frame']:.4f} full-resolution frames per frame)"
        )
    if res.get("peer"):
        p(
            "\n4. peer: moviepy FramesMatches.from_clip (window 4 s, threshold 10) vs ours (find_loop), 10 s clips"
        )
        for r in res["peer"]:
            o, t = r.get("ours") or {}, r.get("moviepy") or {}
            ob, tb = o.get("best") or {}, t.get("best") or {}
            cmd = r.get("speedup_command")
            p(
                f"  {r['clip']:<18} ours {o.get('seconds', float('nan')):6.1f} s {r['ours_peak_rss_bytes'] / MIB:5.0f} MiB "
                f"loop {ob.get('length')} ({'cycle' if r.get('ours_true_cycle') else 'not the cycle'}) | moviepy "
                f"{t.get('seconds', float('nan')):6.1f} s {r['moviepy_peak_rss_bytes'] / MIB:5.0f} MiB "
                f"best {tb.get('length')} ({'cycle' if r.get('moviepy_true_cycle') else 'not the cycle'}) "
                f"| speedup x{r.get('speedup', {}).get('median', float('nan')):.1f}"
                + (f", whole command x{cmd['median']:.1f}" if cmd else "")
            )
    p("\ntargets:")
    for t in res["targets"]:
        verdict = "n/a " if t["pass"] is None else ("PASS" if t["pass"] else "FAIL")
        val = "-" if t["value"] is None else f"{t['value']:.2f}"
        p(f"  [{verdict}] {t['target']}: {val}{'  ' + t['note'] if t.get('note') else ''}")


def _code_state() -> dict:
    """The commit measured and the files that differed from it (a shared checkout)."""
    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True).stdout.rstrip(
                "\n"
            )
        except OSError:
            return ""

    dirty = [ln[3:] for ln in git("status", "--porcelain", "--untracked-files=no").splitlines()]
    return {"commit": git("rev-parse", "HEAD"), "modified_files": dirty}


def all_clip_specs(*, quick: bool) -> list[ClipSpec]:
    """Every clip a run needs (for pre-generation)."""
    lengths = (10,) if quick else (10, 60, 180)
    specs = [ClipSpec(h, s) for h in (720, 1080) for s in lengths]
    height, base = (720, 3.75) if quick else (1080, 11.25)
    specs += [ClipSpec(height, base * m) for m in (1, 4, 16)]
    specs += [ClipSpec(720, 10, mode) for mode in ("in_place", "cross")]
    return list(dict.fromkeys(specs))


CASES = {
    "distance": case_distance,
    "end_to_end": case_end_to_end,
    "startup": case_startup,
    "memory": case_memory,
    "peer": case_peer,
}
#: ``--repeats``: overrides each case's own repeat count where it has one (end to end).
REPEATS = 0
#: ``--clips``: end-to-end clips to run (labels such as ``1080p-10s``); empty: all.
CLIPS: tuple = ()
#: ``--only-cli``: end to end times only the issue's pair (ffmpeg, then the command line).
ONLY_CLI = False
#: ``--with-frames``: end to end also times ``find --frames`` (the full-resolution frames/).
WITH_FRAMES = False
#: ``--find-args``: more options for every ``videoloop find`` the benchmark runs.
FIND_ARGS: tuple = ()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.run", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick", action="store_true", help="small sizes and 10 s clips only (minutes, not an hour)"
    )
    ap.add_argument(
        "--out",
        default="benchmarks/results.json",
        help="JSON file to write (default benchmarks/results.json)",
    )
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated subset of {','.join(CASES)}")
    ap.add_argument(
        "--keep",
        action="store_true",
        help="keep the cases already in --out that this run does not redo (one table from runs in parts)",
    )
    ap.add_argument(
        "--repeats",
        type=int,
        default=0,
        help="repeats of each end-to-end clip (default 3 for 10 s, 2 longer)",
    )
    ap.add_argument(
        "--clips",
        default="",
        help="end to end: comma-separated clip labels (720p-10s, 1080p-60s, 1080p-180s, 1080p-10s-cross, ...)",
    )
    ap.add_argument(
        "--only-cli",
        action="store_true",
        help="end to end: only ffmpeg -i CLIP -f null - and videoloop find CLIP, back to back (the issue's pair)",
    )
    ap.add_argument(
        "--with-frames",
        action="store_true",
        help="end to end: also time videoloop find CLIP --frames (the full-resolution frames/)",
    )
    ap.add_argument(
        "--find-args",
        default="",
        help="more options for every videoloop find run, e.g. '--temporal-gap 0' (one string)",
    )
    a = ap.parse_args(argv)
    # the children run as an installed package does, with its bytecode cached (a setting of
    # PYTHONDONTWRITEBYTECODE would compile every videoloop module at each start: 0.3 s of CPU)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    os.environ.setdefault("PYTHONPYCACHEPREFIX", str(cache_dir() / "pycache"))
    global REPEATS, CLIPS, ONLY_CLI, WITH_FRAMES, FIND_ARGS
    FIND_ARGS = tuple(shlex.split(a.find_args))
    REPEATS = a.repeats
    CLIPS = tuple(c.strip() for c in a.clips.split(",") if c.strip())
    ONLY_CLI, WITH_FRAMES = a.only_cli, a.with_frames
    chosen = [c.strip() for c in a.cases.split(",") if c.strip()]
    for c in chosen:
        if c not in CASES:
            ap.error(f"--cases: unknown case {c!r}")
    res = {
        "command": " ".join(["python -m benchmarks.run", *(argv if argv is not None else sys.argv[1:])]),
        "quick": a.quick,
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": machine_facts(),
        "code": _code_state(),
        "load_average_at_start": list(os.getloadavg()),
        "clip": {"fps": FPS, "period_frames": PERIOD_FRAMES},
    }
    if a.keep and Path(a.out).exists():
        old = json.loads(Path(a.out).read_text())
        kept = [c for c in CASES if c in old and c not in chosen]
        for c in kept:
            res[c] = old[c]
        if kept:
            res["kept_from_earlier_run"] = {
                "cases": kept,
                "command": old.get("command"),
                "started": old.get("started"),
            }
    for c in chosen:
        _log(f"case {c} ...")
        t0 = time.perf_counter()
        res[c] = CASES[c](quick=a.quick)
        _log(f"case {c} done in {time.perf_counter() - t0:.0f} s")
        Path(a.out).write_text(json.dumps(res, indent=1))  # partial results survive an interrupted run
    res["targets"] = targets(res)
    Path(a.out).write_text(json.dumps(res, indent=1))
    print_table(res)
    print(f"\nwrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
