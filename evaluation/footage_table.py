"""The footage table of issue 12: every real clip and every synthetic footage class through ``find``.

For each clip: the period found, the true one, the seam ratio, the matte
picked and why, the cut sides, the residual torso sway, and for the
synthetic classes the matte error against the true alpha. Writes a Markdown
table (stdout, or ``--out FILE``).

Run from the project root::

    python -m evaluation.footage_table                 # all of them
    python -m evaluation.footage_table --only synthetic
    python -m evaluation.footage_table --out /tmp/table.md
    python -m evaluation.footage_table --only temporal   # blinks before/after temporal consistency

Real clips are read from ``../shared/data/video`` (skipped when absent).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from samples.footage import FOOTAGE_CLASSES, make_footage
from videoloop import FindConfig, find_loop
from videoloop.errors import VideoloopError
from videoloop.matte import matte_error

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "video"

#: real clip -> (true period in frames or None for "no loop", note)
REAL = {
    "casia_b/001-nm-01-090.avi": (24, "CASIA-B normal walk"),
    "casia_b/001-bg-02-090.avi": (23, "CASIA-B with a bag"),
    "casia_b/001-cl-02-090.avi": (23, "CASIA-B in a coat"),
    "casia_b/001-bkgrd-090.avi": (None, "the empty plate: no subject"),
    "greenscreen/izzy90_INPUT.avi": (40.5, "render crossing a green screen"),
    "greenscreen/frostofree_greenscreen.mp4": (38.2, "silhouette walking in place on green"),
    "classic/The_Horse_in_Motion-anim.gif": (11, "Muybridge gallop, one stride"),
    "classic/newtonscradle.gif": (36, "Newton's cradle"),
    "classic/cockatoo.mp4": (None, "nothing periodic"),
}


def _row(name, true, run) -> dict:
    t0 = time.perf_counter()
    try:
        res = run()
    except VideoloopError as err:
        return {
            "clip": name,
            "true": true,
            "error": f"{type(err).__name__}: {err}",
            "s": time.perf_counter() - t0,
        }
    m = res.matte.describe()
    loop = res.loop
    return {
        "clip": name,
        "true": true,
        "found": None if loop is None else loop.length,
        "period": None if res.period is None else res.period.period_frames,
        "seam": None if loop is None else round(float(loop.seam_ratio), 3),
        "good": res.good,
        "matte": m["method"],
        "why": m["picked"],
        "cut": ",".join(res.track.cut_sides) or "-",
        "sway": round(res.track.sway_px(res.loop_frames() or None), 1),
        "result": res,
        "s": time.perf_counter() - t0,
    }


def _write_png_sequence(folder: Path, frames) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for k, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{k:04d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    return folder


def synthetic_rows(tmp: Path) -> list[dict]:
    rows = []
    for name in FOOTAGE_CLASSES:
        clip = make_footage(name)
        folder = _write_png_sequence(tmp / name, clip.frames)
        row = _row(
            f"synthetic/{name}",
            clip.period_frames,
            lambda f=folder, c=clip: find_loop(f, FindConfig(fps=c.fps)),
        )
        if "result" in row:
            res = row["result"]
            alphas = res.matte.alpha_batch(clip.frames[:: max(1, len(clip.frames) // 12)])
            truth = clip.alpha[:: max(1, len(clip.frames) // 12)]
            err = matte_error(alphas, truth)
            row["mse"] = round(err.mse, 5)
        rows.append(row)
    return rows


#: A frame "blinks" when the matte misses more than this fraction of the subject's true area.
BLINK_MISS = 0.04


def blink_stats(alphas: np.ndarray, truth: np.ndarray) -> dict:
    """Matte error of consecutive alphas against the truth: MSE, blinked frames, missed and extra area."""
    t, a = truth > 0.5, alphas > 0.5
    area = np.maximum(1, t.sum(axis=(1, 2)))
    miss = (t & ~a).sum(axis=(1, 2)) / area
    extra = (~t & a).sum(axis=(1, 2)) / area
    return {
        "mse": round(matte_error(alphas, truth).mse, 6),
        "blinked": int((miss > BLINK_MISS).sum()),
        "missed": round(float(miss.mean()), 4),
        "extra": round(float(extra.mean()), 4),
    }


def temporal_rows(names=None) -> list[dict]:
    """Each synthetic class matted frame by frame (the matte ``find`` fitted), without and with
    temporal consistency (:class:`videoloop.matte.temporal.BlinkFilter`, the default gap)."""
    from videoloop.matte import MatteConfig
    from videoloop.matte.temporal import BlinkFilter

    rows = []
    for name in names or FOOTAGE_CLASSES:
        clip = make_footage(name)
        cfg = MatteConfig()
        with tempfile.TemporaryDirectory() as tmp:
            folder = _write_png_sequence(Path(tmp) / name, clip.frames)
            model = find_loop(folder, FindConfig(fps=clip.fps)).matte  # the matte find fitted
        if model.method == "none":  # the whole frame is the subject: no silhouette to compare
            continue
        raw = model.alpha_batch(clip.frames)
        t0 = time.perf_counter()
        bf = BlinkFilter(cfg.temporal_gap, cfg.temporal_colour)
        out = []
        for f, a in zip(clip.frames, raw):
            out += bf.push(f, a)
        out += bf.flush()
        ms = (time.perf_counter() - t0) / len(clip.frames) * 1000
        filled = np.stack([a for _, _, a in out])
        rows.append(
            {
                "clip": f"synthetic/{name}",
                "matte": model.method,
                "before": blink_stats(raw, clip.alpha),
                "after": blink_stats(filled, clip.alpha),
                "ms": round(ms, 1),
                "made": len(clip.blinks),
            }
        )
    return rows


def temporal_table(rows) -> str:
    head = (
        "| clip | matte | MSE before | MSE after | blinked frames before | after | "
        "missed area before | after | extra area before | after | ms/frame |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        b, a = r["before"], r["after"]
        lines.append(
            f"| {r['clip']} | {r['matte']} | {b['mse']} | {a['mse']} | {b['blinked']} | {a['blinked']} | "
            f"{b['missed']} | {a['missed']} | {b['extra']} | {a['extra']} | {r['ms']} |"
        )
    return "\n".join(lines)


def real_rows() -> list[dict]:
    rows = []
    for rel, (true, _note) in REAL.items():
        path = DATA / rel
        if not path.exists():
            continue
        rows.append(_row(rel, true, lambda p=path: find_loop(p)))
    return rows


def _verdict(row) -> str:
    true, found = row["true"], row.get("found")
    if "error" in row:
        return "ok (refused)" if true is None else "MISS"
    if true is None:
        return "ok (not good)" if not row["good"] else "MISS (made-up loop)"
    if not row["good"] or found is None:
        return "MISS"
    return "ok" if abs(found - true) <= max(1.0, 0.04 * true) else "MISS"


def table(rows) -> str:
    head = "| clip | true | found | seam | matte | cut | sway px | matte MSE | verdict | why the matte |"
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        if "error" in r:
            lines.append(
                f"| {r['clip']} | {r['true']} | - | - | - | - | - | - | {_verdict(r)} | {r['error']} |"
            )
            continue
        lines.append(
            f"| {r['clip']} | {r['true']} | {r['found']} | {r['seam']} | {r['matte']} | {r['cut']} | "
            f"{r['sway']} | {r.get('mse', '-')} | {_verdict(r)} | {r['why']} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("real", "synthetic", "temporal"))
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    if args.only == "temporal":
        text = temporal_table(temporal_rows())
        if args.out:
            args.out.write_text(text + "\n")
        print(text)
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        if args.only != "synthetic":
            rows += real_rows()
        if args.only != "real":
            rows += synthetic_rows(Path(tmp))
    text = table(rows)
    if args.out:
        args.out.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())


def head_sway(loop_folder: Path) -> tuple[float, float]:
    """The head's sway (px, peak to peak) in the source over the loop's frames, and across ``frames/``.

    The head is the mean column of the top tenth of the silhouette
    (:func:`videoloop.track.head_x`). In the source the straight-line trend
    of a walker crossing the frame is removed first; across ``frames/`` the
    crops should already hold the torso still.
    """
    from PIL import Image

    from videoloop import load_report
    from videoloop.reread import refit_matte
    from videoloop.source import open_source
    from videoloop.track import box_from_alpha, head_x, sway_px

    rep = load_report(loop_folder)
    model = refit_matte(rep, rep.source.path)
    src_x, out_x = [], []
    with open_source(rep.source.path, fps=rep.source.fps) as src:
        for _, frame in src.iter_selected(rep.loop_frames()):
            a = model.alpha(frame)
            box, _ = box_from_alpha(a)
            src_x.append(head_x(a, box) if box is not None else np.nan)
    for png in sorted((loop_folder / "frames").glob("*.png")):
        a = np.asarray(Image.open(png))[..., 3].astype(np.float32) / 255.0
        box, _ = box_from_alpha(a)
        out_x.append(head_x(a, box) if box is not None else np.nan)
    return sway_px(src_x, detrend=True), sway_px(out_x, detrend=False)
