"""OpenCV's background subtractors as ``--matte auto`` candidates (issue 12, item 1): how well each mattes.

For every synthetic footage class without a screen (:mod:`samples.footage`),
each candidate is fitted on the pilot frames ``find`` would take and scored
as auto scores it (:func:`videoloop.matte.score.score_alphas`), and its
alphas of every frame are compared with the true alpha (MSE). Candidates:

- ``difference``: the per-pixel median of the pilots (what auto has);
- ``mog2``: MOG2 learnt on the pilots, applied without learning (what auto has);
- ``knn``/``gsoc``/``cnt`` *apply*: the subtractor learnt on the pilots and then
  applied to each frame in turn (its model changes with every frame, even at
  learning rate 0: a frame does not matte the same twice, so an export's
  re-read would not match ``find``'s);
- ``knn``/``gsoc``/``cnt`` *image*: the subtractor's learnt background image,
  keyed by the difference matte's noise-scaled score (deterministic).

Run from the project root: ``python -m evaluation.subtractors [--classes a,b]``.
"""

from __future__ import annotations

import argparse
import sys
import time

import cv2
import numpy as np

from samples.footage import make_footage
from videoloop.matte import MatteConfig, fit_matte, matte_error
from videoloop.matte.model import _background_model
from videoloop.matte.score import score_alphas

CLASSES = ("outdoor_small", "shaky", "inplace_black", "inplace_white", "blink", "jumping_jack")


def _make(kind: str):
    if kind == "knn":
        return cv2.createBackgroundSubtractorKNN(history=100, detectShadows=True)
    if kind == "gsoc":
        return cv2.bgsegm.createBackgroundSubtractorGSOC()
    return cv2.bgsegm.createBackgroundSubtractorCNT()


def _learnt(kind: str, pilots: np.ndarray):
    sub = _make(kind)
    for _ in range(2):
        for x in pilots:
            sub.apply(cv2.cvtColor(x, cv2.COLOR_RGB2BGR))
    return sub


def candidates(frames: np.ndarray, pilots: np.ndarray):
    """``name -> alphas of every frame`` and ``name -> alphas of the pilots``."""
    cfg = MatteConfig()
    out, on_pilots, ms = {}, {}, {}
    for name in ("difference", "mog2"):
        t0 = time.perf_counter()
        model = fit_matte(pilots, MatteConfig(method=name))
        out[name] = model.alpha_batch(frames)
        ms[name] = (time.perf_counter() - t0) / len(frames) * 1000
        on_pilots[name] = model.alpha_batch(pilots)
    for kind in ("knn", "gsoc", "cnt"):
        # image: the learnt background, keyed as the difference matte keys its median
        t0 = time.perf_counter()
        sub = _learnt(kind, pilots)
        image = cv2.cvtColor(sub.getBackgroundImage(), cv2.COLOR_BGR2RGB)
        desc = {"background": f"{kind} image"}
        model = _background_model("difference", pilots, cfg, "", image, desc, cfg.shadow_floor, False, False)
        out[f"{kind} image"] = model.alpha_batch(frames)
        ms[f"{kind} image"] = (time.perf_counter() - t0) / len(frames) * 1000
        on_pilots[f"{kind} image"] = model.alpha_batch(pilots)
        # apply: the subtractor's own foreground, frame after frame (its model drifts)
        t0 = time.perf_counter()
        sub = _learnt(kind, pilots)
        fg = [sub.apply(cv2.cvtColor(x, cv2.COLOR_RGB2BGR), learningRate=0) for x in frames]
        ms[f"{kind} apply"] = (time.perf_counter() - t0) / len(frames) * 1000
        out[f"{kind} apply"] = np.stack([(f == 255).astype(np.float32) for f in fg])
        sub = _learnt(kind, pilots)
        on_pilots[f"{kind} apply"] = np.stack(
            [
                (sub.apply(cv2.cvtColor(x, cv2.COLOR_RGB2BGR), learningRate=0) == 255).astype(np.float32)
                for x in pilots
            ]
        )
        # the same frame applied twice to the learnt model: does it matte the same?
        sub = _learnt(kind, pilots)
        a = sub.apply(cv2.cvtColor(frames[0], cv2.COLOR_RGB2BGR), learningRate=0)
        for x in frames[1:6]:
            sub.apply(cv2.cvtColor(x, cv2.COLOR_RGB2BGR), learningRate=0)
        b = sub.apply(cv2.cvtColor(frames[0], cv2.COLOR_RGB2BGR), learningRate=0)
        ms[f"{kind} apply repeat differs"] = float(np.mean(a != b))
    return out, on_pilots, ms


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--classes", default=",".join(CLASSES))
    args = ap.parse_args(argv)
    print("| class | candidate | auto score | MSE vs truth | ms/frame |")
    print("|---|---|---|---|---|")
    for name in args.classes.split(","):
        clip = make_footage(name)
        pilots = clip.frames[np.linspace(0, len(clip.frames) - 1, 24).round().astype(int)]
        out, on_pilots, ms = candidates(clip.frames, pilots)
        for cand, alphas in out.items():
            score = score_alphas(on_pilots[cand]).score
            mse = matte_error(alphas, clip.alpha).mse
            print(f"| {name} | {cand} | {score:.3f} | {mse:.5f} | {ms[cand]:.1f} |", flush=True)
        for kind in ("knn", "gsoc", "cnt"):
            print(
                f"| {name} | {kind}: pixels that differ when a frame is applied again | "
                f"{ms[f'{kind} apply repeat differs']:.4f} | | |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
