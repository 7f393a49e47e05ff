"""What a gallery build costs on disk and in time, for a library of N entries (issue 15).

``python -m benchmarks.gallery_size [--entries 30,300] [--repeats 3] [--other-fs /dev/shm] [--code DIR] [--json OUT]``
``python -m benchmarks.gallery_size --ab OLD_DIR [--entries 30,300] [--repeats 5]`` (an A/B of first builds)

The library is made cheaply: the shipped example library's four entries
(two video loops with their rotoscope frames, two BVH entries) copied again
and again under new ids until there are N (real copies, not links, so each
entry has its own files as a filed entry has). Then, in a fresh process each,
the real command line ``videoloop library --library LIB gallery -q``:

- ``first, files``: a first build with ``--frames-files`` outside the
  library (no zips: the frames published as hard-linked files);
- ``first``: a first build of the default site ``LIB/site`` (timed
  ``--repeats`` times, the site removed between: median, min-max);
- ``again``: the same site rebuilt with ``--force`` (nothing changed);
- ``second site``: a first build of another site outside the library on the
  same disk (``-o OTHER``);
- ``other fs`` (with ``--other-fs DIR``): a first build on another file
  system (where no hard link can be made: every asset is a copy).

For each: wall and CPU seconds (the child's user + system time), and bytes
on disk (``st_blocks``, each inode counted once, as ``du`` counts) and
apparent bytes (``st_size``, each inode once) of

- the site alone (what ``du -s SITE`` says: it counts files hard-linked from
  the library too),
- what the build added to the disk anywhere (library and sites together,
  after minus before: a cache kept in the library counts here),
- by kind: frames zips and other files, each split into files the site
  shares with the library (hard links) and files of its own,
- a copy of the site (``cp -r``: what it takes where it is copied to).

``du -s -B1`` and ``du -s -b`` of the site are printed beside, as a check.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import stat
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "library"


def make_library(folder: Path, n: int) -> Path:
    """A library of ``n`` entries: the shipped entries copied under new ids (``<id>-<k>``)."""
    src_entries = sorted(p for p in (SHIPPED / "entries").iterdir() if (p / "entry.json").is_file())
    (folder / "entries").mkdir(parents=True)
    shutil.copytree(SHIPPED / "styles", folder / "styles")
    for k in range(n):
        src = src_entries[k % len(src_entries)]
        new_id = f"{src.name}-{k:04d}"
        dst = folder / "entries" / new_id
        shutil.copytree(src, dst)
        data = json.loads((dst / "entry.json").read_text())
        data["id"] = new_id
        data["title"] = f"{data['title']} {k}"
        (dst / "entry.json").write_text(json.dumps(data, indent=1))
    return folder


def _inodes(folder: Path, *, skip: Path | None = None) -> dict:
    """``{(dev, ino): (path, lstat)}`` of every regular file under ``folder`` (not under ``skip``)."""
    seen = {}
    if not folder.exists():
        return seen
    for root, dirs, names in os.walk(folder):
        if skip is not None:
            dirs[:] = [d for d in dirs if Path(root) / d != skip]
        for name in names:
            p = Path(root) / name
            st = os.lstat(p)
            if stat.S_ISREG(st.st_mode):
                seen.setdefault((st.st_dev, st.st_ino), (p, st))
    return seen


def _disk(inodes: dict) -> tuple[int, int]:
    return (
        sum(st.st_blocks * 512 for _p, st in inodes.values()),
        sum(st.st_size for _p, st in inodes.values()),
    )


def _du(path: Path) -> tuple[int, int]:
    out = []
    for flag in ("-B1", "-b"):
        res = subprocess.run(["du", "-s", flag, str(path)], capture_output=True, text=True, check=True)
        out.append(int(res.stdout.split()[0]))
    return out[0], out[1]


def measure(lib: Path, site: Path, extra: list[str], *, scratch: Path, outside=(), code=None) -> dict:
    """One gallery build in a fresh process (of the package at ``code``, else the installed one)."""
    before = _inodes(lib)
    for o in outside:
        before.update(_inodes(o))
    cmd = [sys.executable, "-m", "videoloop", "library", "--library", str(lib), "gallery", "-q", *extra]
    t0 = time.perf_counter()
    r0 = os.times()
    res = subprocess.run(cmd, capture_output=True, text=True, **_child(code))
    r1 = os.times()
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"gallery failed ({res.returncode}): {res.stderr.strip()}")
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    lib_after = _inodes(lib, skip=site)
    site_inodes = _inodes(site)
    after = dict(lib_after)
    for o in outside:
        after.update(_inodes(o))
    after.update(site_inodes)
    added = tuple(a - b for a, b in zip(_disk(after), _disk(before), strict=True))
    kinds: dict = {}
    for key, (p, st) in site_inodes.items():
        kind = "zips" if p.name.endswith("-frames.zip") else "other"
        where = "shared with the library" if key in lib_after else "the site's own"
        row = kinds.setdefault(f"{kind}, {where}", [0, 0, 0])
        row[0] += st.st_blocks * 512
        row[1] += st.st_size
        row[2] += 1
    copy = scratch / "site-copy"
    shutil.rmtree(copy, ignore_errors=True)
    subprocess.run(["cp", "-r", str(site), str(copy)], check=True)
    copied = _disk(_inodes(copy))
    shutil.rmtree(copy)
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "site_disk": _disk(site_inodes)[0],
        "site_apparent": _disk(site_inodes)[1],
        "du_site": _du(site),
        "added_disk": added[0],
        "added_apparent": added[1],
        "kinds": {k: {"disk": v[0], "apparent": v[1], "files": v[2]} for k, v in sorted(kinds.items())},
        "copy_disk": copied[0],
        "copy_apparent": copied[1],
    }


def _child(code: Path | None) -> dict:
    """Where a child process runs: the package under ``code`` first on its path (its folder the cwd)."""
    if code is None:
        return {"cwd": tempfile.gettempdir()}
    return {"cwd": code, "env": {**os.environ, "PYTHONPATH": str(code)}}


def _package(code: Path | None) -> str:
    res = subprocess.run(
        [sys.executable, "-c", "import videoloop; print(videoloop.__file__)"],
        capture_output=True,
        text=True,
        check=True,
        **_child(code),
    )
    path = Path(res.stdout.strip())
    root = Path(__file__).resolve().parents[1]
    # named relative to the checkout (a results file names no machine's paths)
    return str(path.relative_to(root)) if path.is_relative_to(root) else f"(another tree)/{path.parent.name}"


def _mb(n: int) -> str:
    return f"{n / 1e6:7.1f} MB"


def _print(label: str, m: dict) -> None:
    print(
        f"  {label:<12} wall {m['wall_s']:6.2f} s  cpu {m['cpu_s']:6.2f} s  "
        f"site {_mb(m['site_disk'])} on disk ({_mb(m['site_apparent'])} apparent; du {_mb(m['du_site'][0])})  "
        f"added to the disk {_mb(m['added_disk'])} ({_mb(m['added_apparent'])} apparent)  "
        f"a copy of the site {_mb(m['copy_disk'])}"
    )
    for k, v in m["kinds"].items():
        print(f"      {k:<34} {v['files']:5d} files {_mb(v['disk'])} on disk, {_mb(v['apparent'])} apparent")


def _repeated(lib: Path, site: Path, extra: list[str], repeats: int, label: str, **m) -> dict:
    """A first build ``repeats`` times (the site removed between): sizes of the last, times of all."""
    rows = []
    for _ in range(repeats):
        shutil.rmtree(site, ignore_errors=True)
        rows.append(measure(lib, site, extra, **m))
    out = dict(rows[-1])
    for k in ("wall_s", "cpu_s"):
        v = sorted(r[k] for r in rows)
        out[k] = statistics.median(v)
        out[k.replace("_s", "_min_max")] = [v[0], v[-1]]
    _print(label, out)
    if repeats > 1:
        print(
            f"      {repeats} runs: wall {out['wall_min_max'][0]:.2f}-{out['wall_min_max'][1]:.2f} s, "
            f"cpu {out['cpu_min_max'][0]:.2f}-{out['cpu_min_max'][1]:.2f} s (median above)"
        )
    return out


def run(
    n: int, other_fs: Path | None, code: Path | None = None, files: bool = True, repeats: int = 1
) -> dict:
    with tempfile.TemporaryDirectory(prefix="gallery-size-") as tmp:
        tmp = Path(tmp)
        lib = make_library(tmp / "lib", n)
        lib_disk = _disk(_inodes(lib))
        print(f"N = {n}: library {_mb(lib_disk[0])} on disk ({_mb(lib_disk[1])} apparent)")
        out = {"entries": n, "library_disk": lib_disk[0], "library_apparent": lib_disk[1]}
        m = dict(scratch=tmp, code=code)
        if files:
            site = tmp / "files-site"
            out["first_files"] = _repeated(
                lib, site, ["-o", str(site), "--frames-files"], repeats, "first, files", **m
            )
            shutil.rmtree(site)
        out["first"] = _repeated(lib, lib / "site", [], repeats, "first", **m)
        out["again"] = measure(lib, lib / "site", ["--force"], **m)
        _print("again", out["again"])
        other = tmp / "other-site"
        out["second_site"] = measure(lib, other, ["-o", str(other)], outside=[lib / "site"], **m)
        _print("second site", out["second_site"])
        if other_fs is not None:
            with tempfile.TemporaryDirectory(prefix="gallery-size-", dir=other_fs) as o:
                site = Path(o) / "site"
                out["other_fs"] = measure(lib, site, ["-o", str(site)], **dict(m, scratch=Path(o)))
                _print("other fs", out["other_fs"])
        return out


def ab(n: int, old: Path, repeats: int) -> dict:
    """First builds of ``LIB/site`` by the package in ``old`` and by this one, alternately, ``repeats`` each."""
    with tempfile.TemporaryDirectory(prefix="gallery-size-") as tmp:
        tmp = Path(tmp)
        lib = make_library(tmp / "lib", n)
        rows: dict = {"old": [], "new": []}
        for _ in range(repeats):
            for which, code in (("old", old), ("new", None)):
                shutil.rmtree(lib / "site", ignore_errors=True)
                rows[which].append(measure(lib, lib / "site", [], scratch=tmp, code=code))
        out = {"entries": n, "load_after": os.getloadavg()[0]}
        for which, ms in rows.items():
            out[which] = {
                k: [min(m[k] for m in ms), statistics.median(m[k] for m in ms), max(m[k] for m in ms)]
                for k in ("wall_s", "cpu_s", "added_disk", "site_disk")
            }
            w, c, a = out[which]["wall_s"], out[which]["cpu_s"], out[which]["added_disk"][1]
            print(
                f"N = {n} {which}: first build wall {w[1]:.2f} s ({w[0]:.2f}-{w[2]:.2f}), "
                f"cpu {c[1]:.2f} s ({c[0]:.2f}-{c[2]:.2f}), added to the disk {_mb(a)}"
            )
        return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--entries", default="30,300", help="comma-separated library sizes (default 30,300)")
    ap.add_argument(
        "--other-fs", type=Path, help="also build a site on this other file system (e.g. /dev/shm)"
    )
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument(
        "--code",
        type=Path,
        help="measure the package in this folder instead (e.g. an older commit: "
        "git archive COMMIT videoloop | tar -x -C DIR); it has no --frames-files before issue 15's",
    )
    ap.add_argument("--no-files", action="store_true", help="skip the --frames-files build")
    ap.add_argument(
        "--ab",
        type=Path,
        metavar="OLD",
        help="only time first builds of LIB/site, alternately by the package in OLD and by this one",
    )
    ap.add_argument("--repeats", type=int, default=3, help="first builds timed this many times (default 3)")
    args = ap.parse_args(argv)
    code = None if args.code is None else args.code.resolve()
    if args.ab is not None:
        print(f"old: {_package(args.ab.resolve())}, new: {_package(None)}; load {os.getloadavg()[0]:.1f}")
        results = [ab(int(n), args.ab.resolve(), args.repeats) for n in args.entries.split(",")]
        if args.json:
            args.json.write_text(json.dumps({"ab": results}, indent=1))
        return 0
    print(f"package: {_package(code)}; {machine_facts().get('cpu', '')}; load {os.getloadavg()[0]:.1f}")
    results = [
        run(int(n), args.other_fs, code, not args.no_files, args.repeats) for n in args.entries.split(",")
    ]
    if args.json:
        args.json.write_text(json.dumps({"package": _package(code), "runs": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
