"""Digests of what ``videoloop find`` writes, to show a speed-up changes no output.

``python -m benchmarks.folder_digests --save F | --check F [--clips walker1080 frostofree ...]``

Each clip is run through the real command twice, with its default folder
(the GIF's pixels) and with ``--frames`` (every frame's pixels and the GIF's),
and the loop's bounds are kept too. ``--check`` exits 1 when any differs from
a saved file. Clips: the 1080p benchmark walkers (in place, crossing) and the
shared real clips where present. The companion for the analysis pass alone is
``benchmarks.analysis_stages --save/--check``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "video"
REAL = {
    "frostofree": SHARED / "greenscreen" / "frostofree_greenscreen.mp4",
    "izzy90": SHARED / "greenscreen" / "izzy90_INPUT.avi",
    "casia_nm": SHARED / "casia_b" / "001-nm-01-090.avi",
}
CLIPS = ("walker1080", "cross1080", *REAL)


def _clip(name: str) -> Path | None:
    if name in REAL:
        return REAL[name] if REAL[name].exists() else None
    from .clips import ClipSpec, ensure_clip

    return Path(ensure_clip(ClipSpec(1080, 10, "cross" if name == "cross1080" else "in_place")))


def digest_folder(folder: Path) -> dict:
    """The pixels of ``loop.gif`` and ``frames/*.png`` (sha1) and the loop's bounds."""
    out = {}
    gif = folder / "loop.gif"
    if gif.exists():
        h = hashlib.sha1()
        im = Image.open(gif)
        try:
            while True:
                h.update(np.asarray(im.convert("RGB")).tobytes())
                im.seek(im.tell() + 1)
        except EOFError:
            pass
        out["gif"] = h.hexdigest()
    fr = folder / "frames"
    if fr.exists():
        h = hashlib.sha1()
        for p in sorted(fr.glob("*.png")):
            h.update(np.asarray(Image.open(p)).tobytes())
        out["frames"] = h.hexdigest()
    rep = json.loads((folder / "report.json").read_text())
    out["loop"] = [rep["loop"]["start"], rep["loop"]["stop"]] if rep.get("loop") else None
    return out


def main() -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.folder_digests", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--save")
    ap.add_argument("--check")
    ap.add_argument("--clips", nargs="*", default=list(CLIPS))
    a = ap.parse_args()
    saved = json.loads(Path(a.check).read_text()) if a.check else {}
    res, bad = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.clips:
            path = _clip(name)
            if path is None:
                print(f"{name}: skipped (not present)")
                continue
            for mode in ("default", "frames"):
                d = Path(tmp) / f"{name}-{mode}"
                cmd = [sys.executable, "-m", "videoloop", "find", str(path), "-o", str(d), "-q"]
                cmd += ["--frames"] if mode == "frames" else []
                subprocess.run(cmd, check=False)
                key = f"{name}:{mode}"
                res[key] = digest_folder(d)
                s = saved.get(key)
                verdict = "" if s is None else ("same" if s == res[key] else "DIFFERENT")
                if s is not None and s != res[key]:
                    bad.append(key)
                print(key, res[key], verdict, flush=True)
    if a.save:
        Path(a.save).write_text(json.dumps(res, indent=1))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
