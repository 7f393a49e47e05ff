"""Build the shipped example library (the repository's ``library/``) from our own samples.

Run from the repository root::

    python -m videoloop.library.build_example            # writes ./library
    python -m videoloop.library.build_example -o ../scratch/lib --force

It files, with ``videoloop library add``'s code:

- ``samples/walker_green.mp4`` (green screen, chroma key),
- ``samples/walker_textured.mp4`` (no screen: difference matte against
  ``samples/walker_textured_plate.png``),
- two BVH walks made by :func:`videoloop.mocap.synth.synthetic_walk`, a
  neutral one and a stooped one, and the style preset ``styles/stooped.json``
  learned from the pair with :func:`videoloop.style.learn`.

Everything in it is synthetic and made by this repository: no third-party
material. The video entries record their clips relative to the library
(``../samples/...``), so a clone anywhere finds them. The whole library is built in a temporary folder and moved into
place when complete. ``samples/walker_inplace.mp4`` is left out to keep the
library under 3 MB.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from ..errors import VideoloopError
from ..fsutil import atomic_dir
from ..mocap import read_bvh, write_bvh
from ..mocap.synth import synthetic_walk
from ..pipeline import FindConfig
from ..source import load_plate
from ..style import learn, save_preset
from .add import EntryMeta, add_bvh, add_clip
from .store import Library

__all__ = ["EXAMPLE_CLIPS", "STOOPED", "build_example", "main"]

#: (sample file, find options, entry fields) of the example's video entries.
EXAMPLE_CLIPS = (
    (
        "walker_green.mp4",
        {},
        dict(
            subject="female",
            motion="walk",
            title="Walker on a green screen",
            tags=("synthetic", "side-view", "green-screen"),
            notes="Synthetic walker crossing an uneven green screen right to left, with a soft shadow, "
            "flicker and noise. The loop is one whole stride (24 frames), not the 12-frame step.",
        ),
    ),
    (
        "walker_textured.mp4",
        {"matte": "difference", "background": "walker_textured_plate.png"},
        dict(
            subject="female",
            motion="walk",
            title="Walker in a room (no screen)",
            tags=("synthetic", "side-view", "difference-matte"),
            notes="The same walker over a static, colourful room; cut out with a difference matte "
            "against the clean plate walker_textured_plate.png.",
        ),
    ),
)


#: How the example's styled BVH walk differs from the neutral one (synthetic_walk parameters).
STOOPED = dict(stride_frames=40.0, lean_deg=20.0, head_deg=10.0, step_length=24.0, arm_swing_deg=10.0)


#: How the example's clips are analysed, where it differs from ``find``'s defaults.
EXAMPLE_ANALYSIS_SIZE = 640
EXAMPLE_MAX_SEAM = 2.0


def _find_config(samples: Path, options: dict):
    """The example's find settings, with a sample's matte options (a clean plate for the difference matte)."""
    import dataclasses

    config = FindConfig(analysis_size=EXAMPLE_ANALYSIS_SIZE)
    config = dataclasses.replace(config, loop=dataclasses.replace(config.loop, max_seam=EXAMPLE_MAX_SEAM))
    matte = dataclasses.replace(config.matte, method=options.get("matte", "auto"))
    background = options.get("background")
    if background is not None:
        plate = samples / background
        matte = dataclasses.replace(matte, background=load_plate(plate), background_name=plate.name)
        return dataclasses.replace(config, matte=matte, background_path=str(plate.resolve()))
    return dataclasses.replace(config, matte=matte)


def build_example(dest, *, samples, force: bool = False, log=print) -> Library:
    """Build the example library into ``dest`` (atomically).

    Parameters
    ----------
    dest : str or Path
        The library folder to create.
    samples : str or Path
        The repository's ``samples/`` folder.
    force : bool
        Replace an existing ``dest``.
    log : callable(str)
    """

    samples = Path(samples)
    dest = Path(dest)
    with atomic_dir(dest, force=force) as tmp:
        lib = Library(tmp)
        for name, options, fields in EXAMPLE_CLIPS:
            entry = add_clip(
                lib, str(samples / name), EntryMeta(**fields), config=_find_config(samples, options)
            )
            log(f"added {entry.id} from samples/{name}")
        with tempfile.TemporaryDirectory() as work:
            neutral = synthetic_walk(n_strides=3.0).motion
            stooped = synthetic_walk(n_strides=3.0, **STOOPED).motion
            paths = {}
            for name, motion in (("synthetic_walk", neutral), ("synthetic_walk_stooped", stooped)):
                paths[name] = Path(work) / f"{name}.bvh"
                write_bvh(motion, paths[name])
            neutral, stooped = (read_bvh(paths[n]) for n in ("synthetic_walk", "synthetic_walk_stooped"))
            preset = learn(
                neutral,
                stooped,
                name="stooped",
                neutral_path=paths["synthetic_walk"].name,
                styled_path=paths["synthetic_walk_stooped"].name,
                licence="synthetic, made by videoloop.mocap.synth (MIT)",
            )
            save_preset(preset, lib.styles_dir / "stooped.json")
            log("saved the style preset styles/stooped.json")
            entry = add_bvh(
                lib,
                paths["synthetic_walk"],
                EntryMeta(
                    subject="other",
                    motion="walk",
                    style="neutral",
                    title="Procedural walk (BVH)",
                    tags=("synthetic", "procedural"),
                    actor="videoloop.mocap.synth.synthetic_walk",
                    notes="A procedural walker (Y up, centimetres) with designed foot contacts and key poses: "
                    "three strides of 36 frames at 30 fps.",
                ),
            )
            log(f"added {entry.id} (synthetic BVH walk)")
            entry = add_bvh(
                lib,
                paths["synthetic_walk_stooped"],
                EntryMeta(
                    subject="other",
                    motion="walk",
                    style="stooped",
                    title="Procedural walk, stooped (BVH)",
                    tags=("synthetic", "procedural"),
                    actor="videoloop.mocap.synth.synthetic_walk",
                    notes="The same walker bent forward (spine 20 degrees, neck 10), with shorter, slower "
                    "steps and less arm swing; the style preset styles/stooped.json is learned from "
                    "this pair.",
                ),
            )
            log(f"added {entry.id} (synthetic BVH walk, stooped)")
        scan = lib.reindex().scan
        log(f"{len(scan.entries)} entries")
    return Library(dest)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m videoloop.library.build_example", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "-o", "--output", type=Path, default=Path("library"), help="library folder (default ./library)"
    )
    parser.add_argument(
        "--samples", type=Path, default=Path("samples"), help="the samples folder (default ./samples)"
    )
    parser.add_argument("--force", action="store_true", help="replace an existing library folder")
    args = parser.parse_args(argv)

    try:
        build_example(
            args.output, samples=args.samples, force=args.force, log=lambda m: print(m, file=sys.stderr)
        )
    except VideoloopError as err:
        print(f"videoloop: error: {err}", file=sys.stderr)
        return err.exit_code
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
