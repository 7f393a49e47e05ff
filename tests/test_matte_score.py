"""Auto's plausibility score (issue 12, item 2): a small walker outdoors gets a matte, photographs
played as a movie (each frame its own exposure and framing) do not."""

import numpy as np

from samples.footage import make_footage
from samples.synthetic import WalkerSpec, render_walker
from videoloop.matte import MatteConfig, fit_matte
from videoloop.matte.score import MIN_PLAUSIBLE, score_alphas


def _pilots(frames, k=24):
    return frames[np.linspace(0, len(frames) - 1, k).round().astype(int)]


def test_a_walker_a_tenth_of_the_frame_tall_is_plausible():
    # 24 px tall in a 320x240 frame, noise 5, flicker 8 %: it covers about 0.0015 of the frame
    clip = render_walker(
        WalkerSpec(
            n_frames=60,
            period_frames=24,
            background="textured",
            figure_height_frac=0.10,
            noise_sigma=5.0,
            flicker=0.08,
            start_x_frac=0.85,
            seed=3,
        )
    )
    model = fit_matte(_pilots(clip.frames), MatteConfig())
    assert model.method in ("difference", "mog2")
    best = max(c["score"] for c in model.candidates if c.get("score") is not None)
    assert best > 4 * MIN_PLAUSIBLE
    assert score_alphas(clip.alpha[::3]).present > 0.9


def test_photographs_played_as_a_movie_are_the_whole_frame():
    clip = make_footage("photographs")
    model = fit_matte(_pilots(clip.frames), MatteConfig())
    assert model.method == "none"
    best = max(c["score"] for c in model.candidates if c.get("score") is not None)
    # the difference matte's allowance for a jittery frame's residual misalignment at the
    # background's edges (JITTER_ALIGN_PX) lifts its score here from under 0.02 to about 0.03
    assert best < 0.5 * MIN_PLAUSIBLE
