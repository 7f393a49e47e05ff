"""A neutral walk beside the same walk with a characteristic embedded: a plate and a GIF.

Learns ``<style>`` from the Bandai Namco ``normal_001`` and ``<style>_001``,
embeds it into ``normal_001``, and renders both at the same scale with the
camera following the hips:

- ``<out>/side_by_side_<style>.png``: rows of 8 frames over one stride
  each, from a left heel strike, on a green screen: the neutral walk, the
  embedded walk, and (for reference) the take the style was learned from;
- ``<out>/side_by_side_<style>.gif``: both playing side by side at their own
  timing (the embedded one is retimed by the style's ratio).

Run::

    python evaluation/side_by_side.py --style old --out /tmp
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from videoloop.export import write_gif  # noqa: E402
from videoloop.mocap import read_bvh  # noqa: E402
from videoloop.mocap.gait import analyse_gait  # noqa: E402
from videoloop.mocap.render import GREEN_SCREEN, RenderConfig, render_layout, render_rgba  # noqa: E402
from videoloop.style import embed, learn  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"


def _over_green(rgba):
    g = np.array([int(GREEN_SCREEN[i : i + 2], 16) for i in (1, 3, 5)], np.float32)
    a = rgba[..., 3:] / 255.0
    return (rgba[..., :3] * a + g * (1 - a) + 0.5).astype(np.uint8)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--style", default="old")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--out", type=Path, default=Path("/tmp"))
    ap.add_argument("--cells", type=int, default=8)
    args = ap.parse_args(argv)
    n = read_bvh(args.data / "dataset-1_walk_normal_001.bvh")
    s1 = read_bvh(args.data / f"dataset-1_walk_{args.style}_001.bvh")
    out = embed(n, learn(n, s1, name=args.style), 0, n.n_frames)
    cfg = RenderConfig(width=240, height=300, camera="follow")
    scale = render_layout(n, config=cfg).scale
    cfg = RenderConfig(width=240, height=300, camera="follow", scale=scale)
    rows, rendered = [], []
    for m in (n, out, s1):
        g = analyse_gait(m)
        mid = [s for s in g.steps if s.foot == "left"][len(g.steps) // 4]
        stride = 2 * g.step_frames
        pick = [int(round(mid.contact + k * stride / args.cells)) for k in range(args.cells)]
        frames = list(render_rgba(m, config=cfg))
        cells = []
        for f in pick[: args.cells]:
            im = Image.fromarray(_over_green(frames[f]))
            ImageDraw.Draw(im).text(
                (6, 6), f"{m.name.replace('dataset-1_walk_', '')}  frame {f}", fill=(255, 255, 255)
            )
            cells.append(np.asarray(im))
        rows.append(np.concatenate(cells, axis=1))
        rendered.append(frames)
    plate = np.concatenate(rows, axis=0)
    args.out.mkdir(parents=True, exist_ok=True)
    png = args.out / f"side_by_side_{args.style}.png"
    Image.fromarray(plate).save(png)
    fn, fo = rendered[:2]
    T = max(len(fn), len(fo))
    pairs = (np.concatenate([fn[min(t, len(fn) - 1)], fo[min(t, len(fo) - 1)]], axis=1) for t in range(T))
    gif = args.out / f"side_by_side_{args.style}.gif"
    write_gif(pairs, gif, fps=n.fps, background=GREEN_SCREEN, force=True, max_size=480)
    print(f"wrote {png} ({plate.shape[1]}x{plate.shape[0]}) and {gif} ({T} frames)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
