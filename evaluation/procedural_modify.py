"""What the procedural modifications (issue 17, Lehtonen & Takala) do to the Bandai Namco walks.

Every recipe of the paper's Fig. 7 is applied to ``normal_001``
(../shared/data/mocap/bandai-namco-1) and measured:

- **posture change**: the gap between the recipe's posture and the
  neutral's, on the posture measure of ``evaluation/style_transfer.py``
  (each joint's mean position relative to the hips over the middle 60 % of
  the frames, heading removed; mean distance between joints), divided by the
  leg length;
- **path length**: the length of the paths of hands, feet and head relative
  to the hips in the body's frame, per second, as a ratio to the neutral's,
  and its change in leg lengths per second;
- **feet**: the largest slide of a planted ankle (against the neutral's own
  motion over the same support period) after the path change with the repair
  and without it, and after the whole recipe (for those without a timing
  change, whose feet plant at other frames), in % of the leg length;
- **closeness to the real take**: for the recipes with a styled take of the
  same name (sad, tired, feminine, masculine -> ``masculinity``, angry; and
  ``proud``, which has no recipe in the paper, against ``strong``, the
  nearest): ``1 - gap(recipe, take) / gap(neutral, take)`` averaged over the
  two takes (1: the recipe has the take's posture, 0: no closer than the
  neutral, < 0: farther), beside the takes' own path-length ratios.

Run::

    python evaluation/procedural_modify.py                 # table
    python evaluation/procedural_modify.py --json
    python evaluation/procedural_modify.py --pictures /tmp # plates and the timing plot
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from videoloop.mocap import find_body, measure, read_bvh  # noqa: E402
from videoloop.mocap.gait import analyse_gait, foot_contacts  # noqa: E402
from videoloop.mocap.pose import body_positions, mean_posture, posture_gap  # noqa: E402
from videoloop.style.modify import (  # noqa: E402
    PATH_GAINS,
    RECIPES,
    ModifyConfig,
    PathConfig,
    TimingConfig,
    foot_slide,
    modify,
    modify_paths,
    recipe_config,
    retime,
)

DATA = ROOT / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"
#: recipe -> the Bandai style of the same name (proud has no recipe: compared with strong)
TAKES = {
    "sad": "sad",
    "tired": "tired",
    "feminine": "feminine",
    "masculine": "masculinity",
    "angry": "angry",
    "strong": "proud",
}


def _read(data: Path, name: str):
    return read_bvh(data / f"dataset-1_walk_{name}.bvh")


def path_length_per_s(motion, body=None) -> float:
    """Summed path length of hands, feet and head relative to the hips (body frame), per second."""
    body = body or find_body(motion.skeleton)
    ends = [body.left_arm.hand, body.right_arm.hand, body.left_leg.foot, body.right_leg.foot, body.head]
    rel = body_positions(motion, body=body)[:, ends]
    return float(np.linalg.norm(np.diff(rel, axis=0), axis=-1).sum() / motion.duration_s)


def evaluate(data: Path) -> dict:
    n = _read(data, "normal_001")
    body = find_body(n.skeleton)
    leg = measure(n, body=body).leg_length
    contacts = foot_contacts(n, body=body)
    pn = mean_posture(n)
    path_n = path_length_per_s(n, body)
    takes = {}
    for style in sorted(set(TAKES.values())):
        ms = [_read(data, f"{style}_00{k}") for k in (1, 2)]
        takes[style] = {
            "postures": [mean_posture(m) for m in ms],
            "path_ratio": [round(path_length_per_s(m) / path_n, 3) for m in ms],
        }
    rows = []
    for name, recipe in RECIPES.items():
        cfg = recipe_config(name)
        out = modify(n, config=cfg)
        po = mean_posture(out)
        path_o = path_length_per_s(out, body)
        row = {
            "recipe": name,
            "letters": recipe.letters,
            "modifications": recipe.describe(),
            "posture_change_leg": round(posture_gap(po, pn) / leg, 4),
            "path_ratio": round(path_o / path_n, 3),
            "path_change_leg_per_s": round((path_o - path_n) / leg, 3),
            "frames": out.n_frames,
        }
        if cfg.paths.gain != 1.0:
            raw = modify_paths(n, config=cfg.paths)
            row["slide_repaired_pct"] = round(
                100
                * foot_slide(
                    modify(n, config=ModifyConfig(paths=cfg.paths)), contacts, reference=n, body=body
                ).worst
                / leg,
                3,
            )
            row["slide_unrepaired_pct"] = round(
                100 * foot_slide(raw, contacts, reference=n, body=body).worst / leg, 2
            )
        if cfg.timing.mode == "none":  # a retimed walk plants its feet at other frames
            row["slide_recipe_pct"] = round(
                100 * foot_slide(out, contacts, reference=n, body=body).worst / leg, 3
            )
        style = TAKES.get(name)
        if style:
            t = takes[style]
            g0 = [posture_gap(pn, p) for p in t["postures"]]
            gr = [posture_gap(po, p) for p in t["postures"]]
            row["take"] = style
            row["gap_neutral_take_leg"] = round(float(np.mean(g0)) / leg, 4)
            row["gap_recipe_take_leg"] = round(float(np.mean(gr)) / leg, 4)
            row["closeness"] = round(float(np.mean([1 - b / a for a, b in zip(g0, gr)])), 3)
            row["take_path_ratio"] = t["path_ratio"]
        rows.append(row)
    return {"leg_length": round(leg, 3), "path_per_s_neutral": round(path_n, 2), "rows": rows}


def _table(res) -> str:
    head = (
        f"{'recipe':<18}{'mods':<5}{'posture':>8}{'paths':>7}{'d paths':>8}{'slide':>7}{'unrep.':>7}{'recipe':>7}"
        f"   {'take':<12}{'gap n':>7}{'gap r':>7}{'close':>7}  take paths"
    )
    lines = [head, "-" * len(head)]
    for r in res["rows"]:
        slide = f"{r['slide_repaired_pct']:7.2f}" if "slide_repaired_pct" in r else f"{'-':>7}"
        unrep = f"{r['slide_unrepaired_pct']:7.1f}" if "slide_unrepaired_pct" in r else f"{'-':>7}"
        whole = f"{r['slide_recipe_pct']:7.2f}" if "slide_recipe_pct" in r else f"{'-':>7}"
        line = (
            f"{r['recipe']:<18}{r['letters']:<5}{r['posture_change_leg']:8.3f}{r['path_ratio']:7.2f}"
            f"{r['path_change_leg_per_s']:8.2f}{slide}{unrep}{whole}"
        )
        if "take" in r:
            tp = " / ".join(f"{x:.2f}" for x in r["take_path_ratio"])
            line += (
                f"   {r['take']:<12}{r['gap_neutral_take_leg']:7.3f}{r['gap_recipe_take_leg']:7.3f}"
                f"{r['closeness']:7.2f}  {tp}"
            )
        lines.append(line)
    lines.append(
        "posture, gap n (neutral-take), gap r (recipe-take): leg lengths; paths: ratio to the neutral; "
        "d paths: leg lengths/s;"
    )
    lines.append(
        "slide / unrep.: worst planted-ankle slide of the path change with / without the repair, recipe: "
        "of the whole recipe (untimed ones), % of the leg; "
        "close = 1 - gap r / gap n (mean of both takes)"
    )
    return "\n".join(lines)


# ------------------------------------------------------------------ pictures


def _stride_frames(m, cells: int) -> list[int]:
    g = analyse_gait(m)
    lefts = [s for s in g.steps if s.foot == "left"]
    start = lefts[len(lefts) // 2].contact if lefts else 0
    stride = 2 * g.step_frames if np.isfinite(g.step_frames) else m.n_frames / 2
    return [min(m.n_frames - 1, int(round(start + k * stride / cells))) for k in range(cells)]


def _plate_rows(motions: dict, *, cells: int, cell_height: int) -> np.ndarray:
    from videoloop.export import PlateConfig, render_plate
    from videoloop.mocap.render import RenderConfig, render_layout, render_rgba

    first = next(iter(motions.values()))
    cfg = RenderConfig(width=int(cell_height * 0.8), height=cell_height, camera="follow")
    cfg = RenderConfig(
        width=cfg.width, height=cfg.height, camera="follow", scale=render_layout(first, config=cfg).scale
    )
    rows = []
    for label, m in motions.items():
        pick = _stride_frames(m, cells)
        frames = list(render_rgba(m, config=cfg))
        rows.append(
            render_plate(
                [frames[f] for f in pick],
                source_frames=pick,
                caption=[label],
                config=PlateConfig(cols=cells, cell_height=cell_height, style="clean"),
            )
        )
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=255) for r in rows]
    return np.concatenate(rows, axis=0)


def _save_small(img: np.ndarray, path: Path) -> int:
    Image.fromarray(img).quantize(colors=64, dither=Image.Dither.NONE).save(path, optimize=True)
    return path.stat().st_size


def timing_plot(motion, *, size=(900, 420)) -> np.ndarray:
    """The right hand's path over one stride (body frame, side view) and its speed, three timings."""
    body = find_body(motion.skeleton)
    variants = {
        "original": motion,
        "constant speed": retime(motion, config=TimingConfig(mode="constant")),
        "added acceleration": retime(motion, config=TimingConfig(mode="accel")),
    }
    colours = {
        "original": (40, 40, 40),
        "constant speed": (30, 110, 220),
        "added acceleration": (220, 60, 40),
    }
    g = analyse_gait(motion)
    lefts = [s for s in g.steps if s.foot == "left"]
    a = lefts[len(lefts) // 2].contact
    b = min(motion.n_frames - 1, int(round(a + 2 * g.step_frames)))
    W, H = size
    img = Image.new("RGB", (W, H), (255, 255, 255))
    d = ImageDraw.Draw(img)
    hand = body.right_arm.hand
    data = {k: body_positions(m, body=body)[a : b + 1, hand] for k, m in variants.items()}
    allp = np.concatenate(list(data.values()))
    z0, z1 = allp[:, 2].min(), allp[:, 2].max()
    y0, y1 = allp[:, 1].min(), allp[:, 1].max()
    panel_w = (W - 40) // 3
    band = H * 0.5 - 40  # the trajectories' band: rows 30 .. H / 2 - 10
    scale = min((panel_w - 30) / max(z1 - z0, 1e-9), band / max(y1 - y0, 1e-9))
    top_y = 30 + 0.5 * (band - (y1 - y0) * scale)
    speeds = {k: np.linalg.norm(np.diff(p, axis=0), axis=-1) * motion.fps for k, p in data.items()}
    vmax = max(float(s.max()) for s in speeds.values())
    for i, (k, p) in enumerate(data.items()):
        ox = 20 + i * panel_w
        col = colours[k]
        d.text((ox + 5, 8), f"{k}: right hand, frames {a}-{b}", fill=col)
        pts = [(ox + 15 + (q[2] - z0) * scale, top_y + (y1 - q[1]) * scale) for q in p]
        d.line(pts, fill=(200, 200, 200), width=1)
        for x, y in pts:
            d.ellipse([x - 3, y - 3, x + 3, y + 3], fill=col)
        d.text((ox + 5, int(H * 0.5)), "forward ->  (body frame; dots: one per frame)", fill=(90, 90, 90))
    top, bottom = int(H * 0.58), H - 20
    d.rectangle([20, top, W - 20, bottom], outline=(160, 160, 160))
    d.text((25, top + 4), f"hand speed (0..{vmax:.0f} cm/s) over the stride", fill=(90, 90, 90))
    n = len(next(iter(speeds.values())))
    for k, s in speeds.items():
        xs = 20 + (np.arange(n) + 0.5) / n * (W - 40)
        ys = bottom - s / vmax * (bottom - top - 20)
        d.line(list(zip(xs.tolist(), ys.tolist())), fill=colours[k], width=2)
    return np.asarray(img)


def preset_plate(neutral_walk, *, cell=(170, 230)) -> np.ndarray:
    """Each posture preset on the walk's mean key pose, from the side (top) and the front (bottom)."""
    import dataclasses

    from videoloop.mocap import forward_kinematics
    from videoloop.mocap.pose import facing
    from videoloop.mocap.render import GREEN_SCREEN, RenderConfig, render_layout, render_rgba
    from videoloop.style.modify import POSTURE_PRESETS, mean_key_pose, preset_pose

    body = find_body(neutral_walk.skeleton)
    n = mean_key_pose(neutral_walk, body=body)
    cfg = RenderConfig(width=cell[0], height=cell[1], camera="follow")
    cfg = dataclasses.replace(cfg, scale=render_layout(n, config=cfg).scale)
    green = np.array([int(GREEN_SCREEN[i : i + 2], 16) for i in (1, 3, 5)], np.float32)

    def front(p):
        lay = render_layout(p, config=cfg, body=body)
        P = forward_kinematics(p).positions
        fwd = facing(P, body, fps=1.0, smooth_s=0.0)[0]
        left = np.cross([0.0, 1.0, 0.0], fwd)
        lay = dataclasses.replace(
            lay, forward=-left, centre=np.array([-P[0, body.hips] @ left]), depth=-(P @ fwd)
        )
        object.__setattr__(lay, "screen", lay.project(P))
        return lay

    rows = []
    for view in ("side", "front"):
        cells = []
        for name in ("neutral", *POSTURE_PRESETS):
            p = n if name == "neutral" else preset_pose(n, name, body=body)
            f = next(render_rgba(p, config=cfg, layout=front(p) if view == "front" else None, body=body))
            a = f[..., 3:] / 255.0
            im = Image.fromarray((f[..., :3] * a + green * (1 - a) + 0.5).astype(np.uint8))
            ImageDraw.Draw(im).text((4, 4), f"{name} ({view})", fill=(255, 255, 255))
            cells.append(np.asarray(im))
        rows.append(np.concatenate(cells, axis=1))
    return np.concatenate(rows, axis=0)


def pictures(data: Path, out: Path, *, cells: int = 8) -> list[tuple[Path, int]]:
    out.mkdir(parents=True, exist_ok=True)
    n = _read(data, "normal_001")
    paths = {
        "neutral (normal_001)": n,
        f"short paths (gain {PATH_GAINS['short']:g}), feet repaired": modify(
            n, config=ModifyConfig(paths=PathConfig(gain=PATH_GAINS["short"]))
        ),
        f"long paths (gain {PATH_GAINS['long']:g}), feet repaired": modify(
            n, config=ModifyConfig(paths=PathConfig(gain=PATH_GAINS["long"]))
        ),
    }
    written = []
    p = out / "procedural_paths.png"
    written.append((p, _save_small(_plate_rows(paths, cells=cells, cell_height=180), p)))
    recipes = {"neutral (normal_001)": n}
    for name, r in RECIPES.items():
        recipes[f"{name}: {r.describe()}"] = modify(n, config=recipe_config(name))
    p = out / "procedural_recipes.png"
    written.append((p, _save_small(_plate_rows(recipes, cells=6, cell_height=150), p)))
    p = out / "procedural_presets.png"
    written.append((p, _save_small(preset_plate(n), p)))
    p = out / "procedural_timing.png"
    written.append((p, _save_small(timing_plot(n), p)))
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=DATA, help="folder of the Bandai Namco BVH files")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--pictures", type=Path, help="also write the plates and the timing plot here")
    args = ap.parse_args(argv)
    if not (args.data / "dataset-1_walk_normal_001.bvh").exists():
        print(f"no Bandai Namco walks in {args.data}", file=sys.stderr)
        return 2
    t0 = time.time()
    res = evaluate(args.data)
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(_table(res))
        print(f"({time.time() - t0:.1f} s; leg length {res['leg_length']} cm)")
    if args.pictures:
        for p, size in pictures(args.data, args.pictures):
            print(f"wrote {p} ({size / 1024:.0f} KB)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
