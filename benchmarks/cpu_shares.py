"""Where the whole command's CPU goes, by library: ``perf`` samples grouped (issue 15).

``python -m benchmarks.cpu_shares CLIP [--repeats 2] [--timeline] [-- extra find options]``
runs ``videoloop find CLIP -o TMP -q`` under ``perf record`` (every thread,
1 kHz) and prints, for each group of libraries, its share of the samples
and its CPU seconds: the decoder (libavcodec), the scaler (libswscale),
Python's interpreter, numpy, OpenCV, BLAS (its idle threads spin after a
call, which shows here as ``blas`` with few matrix products), the kernel
(scheduling, page faults), libc (copies, malloc) and the rest. With
``--timeline``, the first run's cores busy every 0.1 s, all threads and
the main thread: where the command leaves a core idle (start-up, the
work between the analysis pass and the export, the GIF's tail).

Shares of samples, unlike wall times, change little when the shared
machine's speed changes from one minute to the next (by up to 2x in the
sessions that measured issue 15), so an A/B of a change is best judged on
them and on the CPU seconds, over a few repeats. Needs ``perf`` (Linux
``linux-tools``); prints why and exits 2 without it.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: Library groups, the first whose pattern matches a DSO's name wins.
GROUPS = (
    ("decoder", re.compile(r"libavcodec|libdav1d|libvpx|libx26|libopenh264")),
    ("scaler", re.compile(r"libswscale")),
    ("python", re.compile(r"libpython|^python3")),
    ("numpy", re.compile(r"_multiarray_umath|_umath_linalg|numpy")),
    ("opencv", re.compile(r"cv2|libopencv")),
    ("blas", re.compile(r"openblas|libblas|mkl")),
    ("kernel", re.compile(r"\[kernel")),
    ("libc", re.compile(r"^libc\.so|^libm\.so|^ld-linux|libstdc\+\+")),
)

_LINE = re.compile(r"^\s*([0-9.]+)%\s+(\S.*?)\s*$")


def group_of(dso: str) -> str:
    """The group a DSO's name falls in (``other`` when none matches).

    Examples
    --------
    >>> group_of("libavcodec-6f073685.so.62.28.103"), group_of("[kernel.kallsyms]"), group_of("frame.abi3.so")
    ('decoder', 'kernel', 'other')
    """
    for name, pattern in GROUPS:
        if pattern.search(dso):
            return name
    return "other"


def shares_from_report(text: str) -> dict[str, float]:
    """Percent of samples per group from ``perf report --sort dso --stdio`` text.

    Examples
    --------
    >>> shares_from_report("# c\\n  60.00%  libavcodec.so.62\\n  30.00%  cv2.abi3.so\\n  10.00%  x.so\\n")
    {'decoder': 60.0, 'opencv': 30.0, 'other': 10.0}
    """
    out: dict[str, float] = {}
    for line in text.splitlines():
        if line.startswith("#"):
            continue
        m = _LINE.match(line)
        if m:
            group = group_of(m.group(2))
            out[group] = round(out.get(group, 0.0) + float(m.group(1)), 2)
    return out


def busy_timeline(samples, freq: int, step_s: float = 0.1) -> list[tuple[float, float, float]]:
    """Cores busy over time from ``(tid, seconds)`` samples: ``(start_s, all threads, first thread)`` a bin.

    The first sample's thread is the process's main thread (the command's
    own Python); ``freq`` samples a second make one busy core.

    Examples
    --------
    >>> main = [(1, t / 100) for t in range(20)]  # the main thread busy for 0.2 s
    >>> other = [(2, 0.1 + t / 100) for t in range(10)]  # a second thread for its last 0.1 s
    >>> busy_timeline(main + other, freq=100)
    [(0.0, 1.0, 1.0), (0.1, 2.0, 1.0)]
    """
    if not samples:
        return []
    samples = sorted(samples, key=lambda s: s[1])
    main, t0 = samples[0]
    n = int((samples[-1][1] - t0) / step_s) + 1
    every, mine = [0] * n, [0] * n
    for tid, t in samples:
        k = min(n - 1, int((t - t0) / step_s + 1e-9))
        every[k] += 1
        mine[k] += tid == main
    per_core = freq * step_s
    return [(round(k * step_s, 3), every[k] / per_core, mine[k] / per_core) for k in range(n)]


def _samples(data: Path) -> list[tuple[int, float]]:
    script = subprocess.run(
        ["perf", "script", "-i", str(data), "-F", "tid,time"], check=True, capture_output=True, text=True
    ).stdout
    out = []
    for line in script.splitlines():
        parts = line.replace(":", " ").split()
        if len(parts) >= 2:
            try:
                out.append((int(parts[0]), float(parts[1])))
            except ValueError:
                continue
    return out


def _run_once(clip: Path, extra: list[str], freq: int, timeline: bool = False):
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        cmd = [sys.executable, "-m", "videoloop", "find", str(clip), "-o", str(Path(tmp) / "x.loop"), "-q"]
        subprocess.run(
            ["perf", "record", "-q", "-F", str(freq), "-o", str(data), "--", *cmd, *extra],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        report = subprocess.run(
            ["perf", "report", "-i", str(data), "--sort", "dso", "--stdio"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        bins = busy_timeline(_samples(data), freq) if timeline else None
        return shares_from_report(report), cpu_seconds(report, freq), bins


def cpu_seconds(text: str, freq: int) -> float:
    """The profiled CPU time from a ``perf report`` header.

    A software clock event (``cpu-clock``, what a VM without hardware
    counters samples) counts nanoseconds; otherwise the sample count over
    the sampling rate (perf prints it rounded to thousands).

    Examples
    --------
    >>> cpu_seconds("# Samples: 3K of event 'cpu-clock:pppH'\\n# Event count (approx.): 3926926923\\n", 999)
    3.927
    >>> cpu_seconds("# Samples: 12K of event 'cycles'\\n# Event count (approx.): 9\\n", 1000)
    12.0
    """
    event = re.search(r"# Samples: (\d+)([KM]?) of event '([^']*)'", text)
    if event is None:
        return 0.0
    count = re.search(r"# Event count \(approx\.\): (\d+)", text)
    if count and event.group(3).split(":")[0] in ("cpu-clock", "task-clock"):
        return round(int(count.group(1)) / 1e9, 3)
    return int(event.group(1)) * {"": 1, "K": 1000, "M": 1_000_000}[event.group(2)] / freq


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("clip", type=Path)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--freq", type=int, default=999, help="samples a second a CPU")
    ap.add_argument(
        "--timeline", action="store_true", help="also print the first run's cores busy each 0.1 s"
    )
    ap.add_argument("extra", nargs="*", help="more options for find (after --)")
    args = ap.parse_args(argv)
    if shutil.which("perf") is None:
        print("cpu_shares: needs perf (linux-tools); not found on PATH", file=sys.stderr)
        return 2
    got = [_run_once(args.clip, args.extra, args.freq, args.timeline and k == 0) for k in range(args.repeats)]
    runs = [(shares, total) for shares, total, _ in got]
    groups = [g for g, _ in GROUPS] + ["other"]
    print(f"{args.clip.name}: videoloop find, perf at {args.freq} Hz, {args.repeats} runs")
    print(f"  {'group':10s} {'share of samples':>22s} {'CPU s':>14s}")
    for g in groups:
        shares = [r.get(g, 0.0) for r, _ in runs]
        secs = [r.get(g, 0.0) / 100 * total for r, total in runs]
        print(f"  {g:10s} {min(shares):9.1f} - {max(shares):5.1f} %   {min(secs):6.2f} - {max(secs):5.2f}")
    total = [t for _, t in runs]
    print(f"  {'all':10s} {'':>22s} {min(total):6.2f} - {max(total):5.2f}")
    if args.timeline and got and got[0][2]:
        print("  cores busy (all threads / the main thread), first run:")
        for start, every, mine in got[0][2]:
            print(f"  {start:6.1f} s  {every:4.2f} / {mine:4.2f}  " + "#" * int(round(every * 10)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
