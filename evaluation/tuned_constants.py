"""Re-checks of two tuned constants of issue 12 on synthetic cases (and the shared clips where present).

- ``videoloop.pipeline._GIF_WHOLE_GAIN`` (1.15): a GIF's whole clip is its loop
  when its seam ratio is at most this many times the best loop's inside it.
  Printed per GIF: the whole clip's seam, the best inner loop's, their ratio,
  and whether the whole clip should win (it is made of whole cycles) or not
  (it was cut from a longer take part-way through a cycle).
- ``videoloop.matte.score.MIN_PLAUSIBLE`` (0.08): below it no matte is
  plausible and the whole frame is the subject. Printed per clip: the best
  candidate's score and what auto picked, for clips that need a matte (small
  walkers outdoors, harder than ``outdoor_small``) and clips that do not
  (photographs played as a movie: each frame its own exposure and framing).

Run from the project root: ``python -m evaluation.tuned_constants``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

import videoloop.pipeline as pipeline
from samples.footage import _photographs
from samples.synthetic import WalkerSpec, render_walker
from videoloop import FindConfig, find_loop
from videoloop.matte import MatteConfig, fit_matte

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "video"


def _gif(path: Path, frames: np.ndarray, fps: float = 25.0) -> Path:
    ims = [Image.fromarray(f).convert("P", palette=Image.ADAPTIVE, colors=255) for f in frames]
    ims[0].save(path, save_all=True, append_images=ims[1:], duration=int(round(1000 / fps)), loop=0)
    return path


def gif_ratio(path: Path) -> dict:
    """The whole GIF's seam ratio against the best loop inside it (by watching the pipeline's choice)."""
    seen = {}
    original = pipeline._whole_gif_loop

    def spy(features, usable, frames, sel, config):
        whole = original(features, usable, frames, sel, config)
        seen["inner"] = None if sel.best is None else float(sel.best.seam_ratio)
        seen["inner_len"] = None if sel.best is None else sel.best.length
        seen["whole"] = None if whole is None else float(whole.best.seam_ratio)
        return whole

    pipeline._whole_gif_loop = spy
    try:
        res = find_loop(path, FindConfig())
    finally:
        pipeline._whole_gif_loop = original
    seen["picked"] = None if res.loop is None else res.loop.length
    seen["n"] = len(res.track.frames)
    if seen.get("inner") and seen.get("whole") is not None:
        seen["ratio"] = round(seen["whole"] / seen["inner"], 3)
    return seen


def gif_cases(tmp: Path):
    rows = []
    for period, cycles, cut in (
        (24, 2, 0),
        (23.4, 2, 0),
        (20, 3, 0),
        (26, 2, 0),
        (24, 2, 7),
        (23.4, 2, 9),
        (20, 3, 5),
    ):
        n = int(round(period * cycles)) - cut
        c = render_walker(
            WalkerSpec(n_frames=n, period_frames=period, mode="in_place", noise_sigma=1.0, seed=11)
        )
        name = f"walker in place, period {period}, {n} frames" + (f" (cut {cut} frames short)" if cut else "")
        r = gif_ratio(_gif(tmp / f"w{period}-{cycles}-{cut}.gif", c.frames))
        rows.append((name, "whole" if not cut else "inner", r))
    for rel in ("classic/The_Horse_in_Motion-anim.gif", "classic/newtonscradle.gif"):
        if (DATA / rel).exists():
            rows.append((rel, "whole", gif_ratio(DATA / rel)))
    return rows


def plausible_cases():
    rows = []
    for fig, noise, flicker in (
        (0.13, 5, 0.08),
        (0.10, 5, 0.08),
        (0.08, 6, 0.10),
        (0.13, 9, 0.15),
        (0.07, 8, 0.12),
    ):
        c = render_walker(
            WalkerSpec(
                n_frames=60,
                period_frames=24,
                background="textured",
                figure_height_frac=fig,
                noise_sigma=noise,
                flicker=flicker,
                start_x_frac=0.85,
                seed=3,
            )
        )
        rows.append((f"walker {fig:.2f} of the height, noise {noise}, flicker {flicker}", "matte", c.frames))
    for seed in (1, 2, 3):
        rows.append((f"photographs (seed {seed})", "none", _photographs(36, seed)[0]))
    out = []
    for name, want, frames in rows:
        pilots = frames[np.linspace(0, len(frames) - 1, 24).round().astype(int)]
        model = fit_matte(pilots, MatteConfig())
        scores = [c["score"] for c in model.candidates if c.get("score") is not None]
        out.append((name, want, round(max(scores), 3), model.method))
    return out


def main(argv=None) -> int:
    print(f"_GIF_WHOLE_GAIN = {pipeline._GIF_WHOLE_GAIN}")
    print("| GIF | should win | frames | whole seam | best inner seam (length) | ratio | loop taken |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, want, r in gif_cases(Path(tmp)):
            print(
                f"| {name} | {want} | {r['n']} | {r.get('whole')} | {r.get('inner')} ({r.get('inner_len')}) | "
                f"{r.get('ratio')} | {r['picked']} |",
                flush=True,
            )
    from videoloop.matte.score import MIN_PLAUSIBLE

    print(f"\nMIN_PLAUSIBLE = {MIN_PLAUSIBLE}")
    print("| clip | needs | best candidate score | auto picked |")
    print("|---|---|---|---|")
    for name, want, best, method in plausible_cases():
        print(f"| {name} | {want} | {best} | {method} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
