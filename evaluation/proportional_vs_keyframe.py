"""The keyframe characteristic mapping and the proportional walk model, side by side (issue 16).

For each style of the Bandai Namco walks (../shared/data/mocap/bandai-namco-1):
learn from ``normal_001`` and ``<style>_001`` with both methods, embed into
``normal_001`` over all its frames, and compare with ``<style>_002``, a take
neither preset saw (the held-out evaluation of ``evaluation/style_transfer.py``):

- **posture**: mean joint positions relative to the hips over the middle
  60 % of the frames, heading removed (:func:`videoloop.mocap.pose.mean_posture`);
- **gap**: mean distance between two postures' joints, cm;
- **ratio**: ``(gap(n1, s2) - gap(embedded, s2)) / (gap(n1, s2) - gap(s1, s2))``:
  how much of the posture gap the method closes, of what the take it learned
  from closes;
- **retargeted**: the same, on a body with the hip joints 3x further apart,
  legs 1.3x and arms 0.8x (the paper's figure): the neutral and both takes
  rescaled alike, the presets learned on the original body; gaps in leg lengths;
- **step**: median step duration of the embedded walk / of take 2.

``--plates DIR`` also renders side-by-side plates (neutral / keyframe /
proportional / real styled take) for ``--plate-styles``, and for the CMU walk
(``../shared/data/mocap/cmu/131_01.bvh``: the walk / keyframe / proportional,
with the Bandai preset).

Run::

    python evaluation/proportional_vs_keyframe.py
    python evaluation/proportional_vs_keyframe.py --json
    python evaluation/proportional_vs_keyframe.py --styles sad old --plates /tmp/plates
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from videoloop.mocap import find_body, measure, read_bvh  # noqa: E402
from videoloop.mocap.gait import analyse_gait  # noqa: E402
from videoloop.mocap.pose import mean_posture, posture_gap  # noqa: E402
from videoloop.mocap.walking import steady_walk  # noqa: E402
from videoloop.style import embed, learn  # noqa: E402
from videoloop.style.proportional import embed_proportional, learn_proportional  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "mocap"
BANDAI = DATA / "bandai-namco-1"
CMU = DATA / "cmu" / "131_01.bvh"
STYLES = (
    "active",
    "angry",
    "childish",
    "chimpira",
    "feminine",
    "giant",
    "happy",
    "masculinity",
    "musical",
    "not-confident",
    "old",
    "proud",
    "sad",
    "tired",
)


def _walk(name):
    return read_bvh(BANDAI / f"dataset-1_walk_{name}.bvh")


def _ratio(n, e, s1, s2, scale=1.0):
    pn, pe, p1, p2 = (mean_posture(m) / scale for m in (n, e, s1, s2))
    g0, ge, gc = posture_gap(pn, p2), posture_gap(pe, p2), posture_gap(p1, p2)
    return (g0 - ge) / (g0 - gc) if g0 - gc > 1e-9 else float("nan"), g0, ge, gc


def evaluate(styles, *, filter_strength: float = 0.5) -> list[dict]:
    from test_style_proportional_real import rescaled

    n = _walk("normal_001")
    nb = rescaled(n)
    ll_b = measure(nb).leg_length
    rows = []
    for style in styles:
        s1, s2 = _walk(f"{style}_001"), _walk(f"{style}_002")
        kp = learn(n, s1, name=style, smoothing=filter_strength)
        pp = learn_proportional(n, s1, name=style)
        out = {"keyframe": embed(n, kp, 0, n.n_frames), "proportional": embed_proportional(n, pp)}
        row = {"style": style, "pose": pp.conceptual["styled"]["pose"]}
        for method, e in out.items():
            r, g0, ge, gc = _ratio(n, e, s1, s2)
            row[method] = {
                "ratio": round(r, 3),
                "gap_cm": round(ge, 2),
                "step_frames": analyse_gait(e).step_frames,
            }
        row["gap_neutral_cm"], row["gap_take1_cm"] = round(g0, 2), round(gc, 2)
        row["step_frames_take2"] = analyse_gait(s2).step_frames
        b1, b2 = rescaled(s1), rescaled(s2)
        for method, e in (
            ("keyframe", embed(nb, kp, 0, nb.n_frames)),
            ("proportional", embed_proportional(nb, pp)),
        ):
            r, *_ = _ratio(nb, e, b1, b2, scale=ll_b)
            row[method]["retargeted_ratio"] = round(r, 3)
        rows.append(row)
    return rows


def _fmt(v, width=9):
    return f"{'n/a':>{width}}" if v is None or not np.isfinite(v) else f"{v:{width}.2f}"


def _table(rows, *, min_ceiling_cm: float = 0.5) -> str:
    head = (
        f"{'style':<14}{'pose':>5}{'gap n1':>8}{'gap s1':>8}{'gap kf':>8}{'gap pr':>8}   {'ratio kf':>9}{'ratio pr':>9}"
        f"   {'retgt kf':>9}{'retgt pr':>9}   step frames kf / pr / s2"
    )
    lines = [head, "-" * len(head)]
    kept = []
    for r in rows:
        k, p = r["keyframe"], r["proportional"]
        ok = r["gap_neutral_cm"] - r["gap_take1_cm"] >= min_ceiling_cm
        if ok:
            kept.append(r)
        ratios = [
            (x if ok else None)
            for x in (k["ratio"], p["ratio"], k["retargeted_ratio"], p["retargeted_ratio"])
        ]
        lines.append(
            f"{r['style']:<14}{r['pose']:>5}{r['gap_neutral_cm']:8.2f}{r['gap_take1_cm']:8.2f}"
            f"{k['gap_cm']:8.2f}{p['gap_cm']:8.2f}   {_fmt(ratios[0])}{_fmt(ratios[1])}   {_fmt(ratios[2])}{_fmt(ratios[3])}"
            f"   {k['step_frames']:.0f} / {p['step_frames']:.0f} / {r['step_frames_take2']:.0f}"
        )
    lines.append("-" * len(head))

    def med(method, key):
        return float(np.median([r[method][key] for r in kept])) if kept else float("nan")

    gk = np.mean([r["keyframe"]["gap_cm"] for r in rows])
    gp = np.mean([r["proportional"]["gap_cm"] for r in rows])
    lines.append(
        f"{'mean gap / median ratio':<35}{gk:8.2f}{gp:8.2f}   {_fmt(med('keyframe', 'ratio'))}"
        f"{_fmt(med('proportional', 'ratio'))}   {_fmt(med('keyframe', 'retargeted_ratio'))}"
        f"{_fmt(med('proportional', 'retargeted_ratio'))}"
    )
    lines.append(
        "gaps in cm to the held-out take 2; ratio = closed / ceiling (1 = as close as the take learned from; "
        f"n/a where take 1 is within {min_ceiling_cm} cm of the neutral's gap); retgt = the same on the rescaled "
        "body (hips 3x, legs 1.3x, arms 0.8x; takes rescaled kinematically, which favours joint-rotation transfer)"
    )
    return "\n".join(lines)


def _plate(motions, labels, path, *, cells=8, scale_from=None):
    from PIL import Image, ImageDraw

    from videoloop.mocap.render import GREEN_SCREEN, RenderConfig, render_layout, render_rgba

    g = np.array([int(GREEN_SCREEN[i : i + 2], 16) for i in (1, 3, 5)], np.float32)
    base = scale_from or motions[0]
    cfg0 = RenderConfig(width=200, height=260, camera="follow")
    scale0, ll0 = render_layout(base, config=cfg0).scale, measure(base).leg_length
    rows = []
    for m, label in zip(motions, labels):  # every body drawn at the same leg length (cm and inches alike)
        cfg = RenderConfig(width=200, height=260, camera="follow", scale=scale0 * ll0 / measure(m).leg_length)
        gait = analyse_gait(m)
        steady = steady_walk(m, gait)  # a stride of the steady walk (not CMU 131_01's kick or turn)
        pool = steady.steps if steady is not None else gait.steps
        steps = [s for s in pool if s.foot == "left"]
        start = steps[(len(steps) - 1) // 2].contact if steps else 0
        step = steady.step_frames if steady is not None else gait.step_frames
        stride = 2 * step if np.isfinite(step) else m.fps
        pick = [min(m.n_frames - 1, int(round(start + k * stride / cells))) for k in range(cells)]
        frames = list(render_rgba(m, config=cfg))
        row = []
        for f in pick:
            a = frames[f][..., 3:] / 255.0
            im = Image.fromarray((frames[f][..., :3] * a + g * (1 - a) + 0.5).astype(np.uint8))
            ImageDraw.Draw(im).text((5, 5), f"{label}  {f}", fill=(255, 255, 255))
            row.append(np.asarray(im))
        rows.append(np.concatenate(row, axis=1))
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(rows, axis=0)).save(path)
    return path


def plates(styles, out: Path) -> list[Path]:
    n = _walk("normal_001")
    written = []
    for style in styles:
        s1 = _walk(f"{style}_001")
        kp, pp = learn(n, s1, name=style), learn_proportional(n, s1, name=style)
        ms = [n, embed(n, kp, 0, n.n_frames), embed_proportional(n, pp), s1]
        written.append(
            _plate(ms, ["neutral", "keyframe", "proportional", f"real {style}"], out / f"plate_{style}.png")
        )
        if CMU.exists():
            cmu = read_bvh(CMU)
            find_body(cmu.skeleton)
            ms, labels = [cmu], ["CMU walk"]
            try:
                ms.append(embed(cmu, kp, 0, cmu.n_frames))
                labels.append("keyframe")
            except ValueError as err:
                print(f"keyframe preset on the CMU walk: {err}", file=sys.stderr)
            ms += [embed_proportional(cmu, pp), s1]
            labels += ["proportional", f"real {style} (Bandai)"]
            written.append(_plate(ms, labels, out / f"plate_cmu_{style}.png"))
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--styles", nargs="*", default=list(STYLES))
    ap.add_argument("--filter", type=float, default=0.5, dest="filter_strength")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--plates", type=Path, help="also render side-by-side plates into this folder")
    ap.add_argument("--plate-styles", nargs="*", default=["sad", "proud"])
    args = ap.parse_args(argv)
    if not (BANDAI / "dataset-1_walk_normal_001.bvh").exists():
        print(f"no Bandai Namco walks in {BANDAI}", file=sys.stderr)
        return 2
    t0 = time.time()
    rows = evaluate(args.styles, filter_strength=args.filter_strength)
    print(json.dumps(rows, indent=1) if args.json else _table(rows))
    if args.plates:
        for p in plates(args.plate_styles, args.plates):
            print(f"wrote {p}", file=sys.stderr)
    print(f"({time.time() - t0:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
