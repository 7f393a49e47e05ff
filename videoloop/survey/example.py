"""A small example study of synthetic walks, for tests, benchmarks and trying the server out."""

from __future__ import annotations

from pathlib import Path

from ..mocap import write_bvh
from ..mocap.synth import synthetic_walk
from .create import ClipSpec, CreateConfig, create_study
from .study import forced_choice, paper_scales

__all__ = ["make_example_study"]


def make_example_study(root, *, name: str = "Example walks", n_clips: int = 3, questions=None, size=(96, 72)):
    """Write ``n_clips`` synthetic walks to ``root`` and make the study ``root/study``.

    The first walk is neutral; walk ``k`` leans ``6k`` degrees, strides slower and is
    marked ``intended=style<k>, source=walk0``. The questions are the paper's six scales
    and a forced choice among the styles and neutral, unless given.

    Returns
    -------
    Path
        The study folder.
    """

    root = Path(root)
    specs = []
    for k in range(n_clips):
        walk = synthetic_walk(n_strides=1, stride_frames=20 + 4 * k, lean_deg=6.0 * k)
        write_bvh(walk.motion, root / f"walk{k}.bvh")
        intended, source = ("neutral", None) if k == 0 else (f"style{k}", "walk0.bvh")
        specs.append(ClipSpec(str(root / f"walk{k}.bvh"), intended, source))
    choices = tuple(f"style{k}" for k in range(1, n_clips)) + ("neutral",)
    qs = questions or paper_scales() + (forced_choice(choices),)
    config = CreateConfig(name=name, questions=qs, width=size[0], height=size[1])
    create_study(root / "study", specs, config=config)
    return root / "study"
