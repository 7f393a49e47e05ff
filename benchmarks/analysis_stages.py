"""The analysis pass alone, frame by frame, without the decoder beside it.

``python -m benchmarks.analysis_stages [--save F | --check F] [--profile] [--clips NAME ...]``

Each clip is decoded once at the analysis size into memory (at most
``--frames`` frames), its matte fitted as ``find`` fits it (the pipeline's
own pilot step), then :class:`videoloop.scan.Analyser` is fed every frame on
one thread: the CPU time per frame is the analysis's own cost, not shared
with the decoder's threads. A digest of everything the pass hands on (boxes,
areas, thumbnails, torso x, glimpses) is kept per clip: ``--save`` writes
them, ``--check`` compares them with a saved file, so a speed-up can be
shown to change nothing (exit 1 on a difference).

Clips: the benchmark walkers (1080p 10 s, in place and crossing), the shared
real clips where present (``../shared/data``), and synthetic footage classes
of ``samples.footage`` (written to a temporary PNG folder, so they go through
the same source code as a user's image sequence).
"""

from __future__ import annotations

import argparse
import cProfile
import hashlib
import io
import json
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "video"
REAL = {
    "frostofree": SHARED / "greenscreen" / "frostofree_greenscreen.mp4",
    "izzy90": SHARED / "greenscreen" / "izzy90_INPUT.avi",
    "casia_nm": SHARED / "casia_b" / "001-nm-01-090.avi",
    "cockatoo": SHARED / "classic" / "cockatoo.mp4",
}
BENCH = {"walker1080": ("in_place",), "cross1080": ("cross",)}
SYNTHETIC = ("outdoor_small", "shaky", "blink", "inplace_black")


def _clip_path(name: str, tmp: Path) -> Path | None:
    if name in REAL:
        return REAL[name] if REAL[name].exists() else None
    if name in BENCH:
        from .clips import ClipSpec, ensure_clip

        return Path(ensure_clip(ClipSpec(1080, 10, BENCH[name][0]), log=lambda m: print(m, file=sys.stderr)))
    import cv2

    from samples.footage import make_footage

    clip = make_footage(name)
    folder = tmp / name
    folder.mkdir()
    for i, f in enumerate(clip.frames):
        cv2.imwrite(str(folder / f"f{i:04d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    return folder


def analyse(path: Path, frames: int, profile: bool):
    """(per-frame CPU ms, digest, frames, profile text) of the analysis pass over one clip."""
    from videoloop.pipeline import FindConfig, _fit_on_pilot
    from videoloop.scan import Analyser
    from videoloop.source import open_source

    config = FindConfig()
    with open_source(str(path)) as src:
        model, _, scale, buffered = _fit_on_pilot(src, config, {})
        if buffered is None:
            buffered = []
            for item in src.iter_frames(max_side=config.analysis_size):
                buffered.append(item)
                if len(buffered) >= frames:
                    break
    decoded = [f for _, f in buffered[:frames]]
    analyser = Analyser(
        model,
        scale,
        alpha_threshold=config.track.alpha_threshold,
        config=config.scan,
        torso_band=config.track.torso_band,
    )
    prof = cProfile.Profile() if profile else None
    t = time.process_time()
    if prof:
        prof.enable()
    results = []
    for f in decoded:
        results.extend(analyser.feed(f))
    results.extend(analyser.finish())
    if prof:
        prof.disable()
    cpu = time.process_time() - t
    digest = hashlib.sha1()
    for box, area, thumb, torso, glance in results:
        digest.update(repr((box, round(float(area), 6), round(float(torso), 6))).encode())
        if thumb is not None:
            digest.update(thumb.tobytes())
        digest.update(np.asarray(glance).tobytes())
    text = ""
    if prof:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats("tottime").print_stats(30)
        text = buf.getvalue()
        text = text[text.find("ncalls") :]
    return 1000 * cpu / max(1, len(decoded)), digest.hexdigest(), len(decoded), model.method, text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.analysis_stages", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--clips", nargs="*", default=[*BENCH, *REAL, *SYNTHETIC])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--save", help="write the digests here")
    ap.add_argument("--check", help="compare the digests with this file (exit 1 on a difference)")
    ap.add_argument("--profile", action="store_true", help="print the top functions by own time per clip")
    a = ap.parse_args(argv)
    saved = json.loads(Path(a.check).read_text()) if a.check else {}
    out, differ = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.clips:
            path = _clip_path(name, Path(tmp))
            if path is None:
                print(f"{name:14s} skipped (not present)")
                continue
            ms, digest, n, method, text = analyse(path, a.frames, a.profile)
            out[name] = digest
            same = ""
            if name in saved:
                same = "same" if saved[name] == digest else "DIFFERENT"
                if saved[name] != digest:
                    differ.append(name)
            print(f"{name:14s} {method:10s} {n:4d} frames  {ms:6.2f} ms CPU a frame  {digest[:12]} {same}")
            if text:
                print(text)
    if a.save:
        Path(a.save).write_text(json.dumps(out, indent=1) + "\n")
    if differ:
        print("results differ on: " + ", ".join(differ))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
