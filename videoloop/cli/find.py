"""``videoloop find``: from a clip to its best seamless cycle."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..analyse import find_to_folder, no_loop_error
from ..export.config import OUTPUTS, ExportConfig
from ..fsutil import check_writable_target
from ..loop import LoopConfig
from ..loop.config import GAITS
from ..matte import MatteConfig
from ..matte.config import METHODS as MATTE_METHODS
from ..pipeline import FindConfig
from ..report import Report
from ..similarity import FeatureConfig, SimilarityConfig
from ..source import load_plate
from ..track import TrackConfig
from .options import (
    InputPath,
    Progress,
    SourcePath,
    default_output,
    force_option,
    json_option,
    length_type,
    quiet_option,
)

__all__ = ["find", "build_config"]

EPILOG = """\b
Examples:
  videoloop find samples/walker_green.mp4
  videoloop find clip.mp4 -o walk.loop --force --json
  videoloop find frames/%04d.png --fps 24 --matte chroma --key blue
  videoloop find take2.avi --matte difference --background plate.png
  videoloop find run.mov --min-length 0.3s --max-length 2s --cycles 2
  videoloop find walk.mp4 --export plate,movie,rotoscope
"""


#: ``--deblock`` -> :attr:`FindConfig.deblock <videoloop.pipeline.FindConfig>`.
DEBLOCK_CHOICES = {"auto": None, "on": True, "off": False}
_DEBLOCK_DEFAULT = next(k for k, v in DEBLOCK_CHOICES.items() if v is FindConfig.deblock)


def build_config(
    *,
    fps,
    start,
    end,
    matte,
    key,
    background,
    min_length,
    max_length,
    cycles,
    gait,
    max_seam,
    sigma,
    filter_m,
    feature_size,
    analysis_size,
    align,
    margin,
    compound=None,
    temporal_gap=MatteConfig.temporal_gap,
    deblock=_DEBLOCK_DEFAULT,
):
    """Options -> :class:`~videoloop.pipeline.FindConfig` (lengths in seconds stay seconds)."""
    plate = load_plate(background) if background is not None else None
    matte_kw = {"background_name": str(background)} if background is not None else {}
    matte_cfg = MatteConfig(method=matte, key=key, background=plate, temporal_gap=temporal_gap, **matte_kw)
    return FindConfig(
        matte=matte_cfg,
        track=TrackConfig(margin_frac=margin, align=align),
        similarity=SimilarityConfig(
            features=FeatureConfig(size=feature_size), filter_m=filter_m, sigma=sigma
        ),
        loop=LoopConfig.from_limits(min_length, max_length, cycles=cycles, gait=gait, max_seam=max_seam),
        fps=fps,
        start=start,
        end=end,
        analysis_size=analysis_size,
        background_path=str(Path(background).resolve()) if background else None,
        compound_length=compound,
        deblock=DEBLOCK_CHOICES[deblock],
    )


def summary_lines(report: Report) -> list[str]:
    """What ``find`` prints: the clip, the period's reasoning, the thesis' line."""
    src = report.source
    runs = report.usable
    tracked = f"subject tracked in frames {runs[0][0]}-{runs[-1][1]}" if runs else "subject never usable"
    what = "poses" if src.kind == "bvh" else f"{src.width}x{src.height}"
    lines = [
        f"{src.name}: {src.total_frames} frames at {src.fps:.4g} fps, {what}; {tracked}; "
        f"matte: {report.matte.method}"
    ]
    if report.period is not None:
        lines.append(f"period: {report.period.choice}")
    loop = report.loop
    if loop is not None:
        kind = "" if loop.kind == "cycle" else f", {loop.kind}"
        lines.append(
            f"{report.summary}  ({loop.seconds:.2f} s, {loop.length} frames "
            f"{loop.start}..{loop.stop}, seam ratio {loop.seam_ratio:.2f}{kind})"
        )
    compound = report.compound
    if compound is not None:
        jumps = ", ".join(f"{t.stop}->{t.start}" for t in compound.transitions)
        lines.append(
            f"compound loop: {compound.length} frames ({compound.seconds:.2f} s), jumps {jumps}, "
            f"worst seam ratio {compound.worst_seam_ratio:.2f}"
        )
    return lines


def _export_hook(text: str):
    """``--export plate,movie`` -> an ExportConfig for what ``find`` does not already write."""

    wanted = [w.strip() for w in text.split(",") if w.strip()]
    bad = [w for w in wanted if w not in OUTPUTS]
    if bad:
        raise click.BadParameter(f"unknown {bad}; choose from {', '.join(OUTPUTS)}", param_hint="--export")
    rest = tuple(w for w in wanted if w not in ("gif", "frames"))
    return ExportConfig(outputs=rest) if rest else None


@click.command(epilog=EPILOG)
@click.argument("source", type=SourcePath(str))
@click.option(
    "-o", "--output", type=click.Path(path_type=Path), help="Folder to write (default ./NAME.loop)."
)
@force_option
@json_option
@quiet_option
@click.option(
    "--fps",
    type=click.FloatRange(min=0, min_open=True),
    help="Frame rate (image sequences; overrides a video's).",
)
@click.option("--start", type=click.IntRange(min=0), help="First frame to use (0-based).")
@click.option("--end", type=click.IntRange(min=0), help="Last frame to use (0-based, inclusive).")
@click.option(
    "--matte",
    type=click.Choice(list(MATTE_METHODS)),
    default=MatteConfig.method,
    show_default=True,
    help="How to cut the subject out: chroma key, difference against a background, a plain dark or "
    "light backdrop, OpenCV's MOG2 background subtractor, or none; auto scores the candidates "
    "on pilot frames (report.json matte.candidates).",
)
@click.option(
    "--key",
    default=MatteConfig.key,
    show_default=True,
    help="Chroma key colour: auto, green, blue or #RRGGBB.",
)
@click.option(
    "--background",
    type=InputPath(),
    help="Clean plate (image or clip without the subject) for --matte difference.",
)
@click.option(
    "--temporal-gap",
    type=click.IntRange(0, 3),
    default=MatteConfig.temporal_gap,
    show_default=True,
    help="Fill a part that blinks out of the matte for up to this many frames from the frames "
    "around it (0: off).",
)
@click.option(
    "--min-length", type=length_type, help="Shortest loop: frames (12) or seconds (0.4s). Default 0.25s."
)
@click.option("--max-length", type=length_type, help="Longest loop: frames or seconds. Default 4s.")
@click.option(
    "--cycles",
    type=click.IntRange(min=1),
    default=LoopConfig.cycles,
    show_default=True,
    help="Cycles in the loop.",
)
@click.option(
    "--gait",
    type=click.Choice(list(GAITS)),
    default=LoopConfig.gait,
    show_default=True,
    help="biped: the cycle is a whole stride (two steps); any: the first repeat is the cycle; "
    "auto: decided from the motion (a dip at half the first repeat, crossing the frame, legs swapped seen).",
)
@click.option(
    "--max-seam",
    type=click.FloatRange(min=0, min_open=True),
    default=LoopConfig.max_seam,
    show_default=True,
    help="Seam ratios above this are 'no good loop' (exit 3); so is footage with no repeat at all.",
)
@click.option(
    "--sigma",
    type=click.FloatRange(min=0, min_open=True),
    help="Transition-probability sigma (default: 0.05 x mean D').",
)
@click.option(
    "--filter-m",
    type=click.IntRange(*SimilarityConfig.FILTER_M_RANGE),
    default=SimilarityConfig.filter_m,
    show_default=True,
    help="Diagonal filter over 2m neighbouring frames (keeps dynamics); 0 = off.",
)
@click.option(
    "--feature-size",
    type=click.IntRange(*FeatureConfig.SIZE_RANGE),
    default=FeatureConfig.size,
    show_default=True,
    help="Longer side of the per-frame feature image, px.",
)
@click.option(
    "--analysis-size",
    type=click.IntRange(*FindConfig.ANALYSIS_SIZE_RANGE),
    default=FindConfig.analysis_size,
    show_default=True,
    help="Longer side at which frames are matted and tracked, px.",
)
@click.option(
    "--deblock",
    type=click.Choice(list(DEBLOCK_CHOICES)),
    default=_DEBLOCK_DEFAULT,
    show_default=True,
    help="Decode the analysis with H.264's deblocking filter: auto skips it for a chroma key whose "
    "pilot frames are keyframes (a third less decoding) and keeps it otherwise: for other mattes "
    "skipping it changes results.",
)
@click.option(
    "--align",
    type=click.Choice(["feet", "floor"]),
    default=TrackConfig.align,
    show_default=True,
    help="Crop alignment: feet on the ground line (walks) or the floor fixed (hops, jumps).",
)
@click.option(
    "--margin",
    type=click.FloatRange(0, 1),
    default=TrackConfig.margin_frac,
    show_default=True,
    help="Crop margin around the largest box, fraction of its height.",
)
@click.option(
    "--export",
    "exports",
    metavar="LIST",
    default="",
    help="Also export right away: a comma list of plate, gif, movie, frames, rotoscope "
    "(default settings; gif is always written, frames is --frames; use `videoloop export` for its options).",
)
@click.option(
    "--frames",
    "frames_",
    is_flag=True,
    help="Also write frames/: the loop's full-resolution aligned RGBA crops (loop.0001.png ... + "
    "loop.json), for rotoscoping; `videoloop export --frames` makes them later.",
)
@click.option(
    "--joint-map",
    "joint_map",
    type=InputPath(),
    help="BVH only: a JSON file from role to joint name (hips, left_foot, ...) for a skeleton "
    "named some other way (see `videoloop mocap info --help`).",
)
@click.option(
    "--compound",
    type=click.IntRange(min=2),
    metavar="FRAMES",
    help="Also build a compound loop of this many frames (several loops played as one; "
    "Video Textures); the exports then play it.",
)
def find(
    source,
    output,
    force,
    as_json,
    quiet,
    fps,
    start,
    end,
    matte,
    key,
    background,
    temporal_gap,
    min_length,
    max_length,
    cycles,
    gait,
    max_seam,
    sigma,
    filter_m,
    feature_size,
    analysis_size,
    deblock,
    align,
    margin,
    exports,
    frames_,
    compound,
    joint_map,
):
    """Find the best seamless cycle in SOURCE and write NAME.loop/.

    SOURCE is a video (mp4, mov, avi, webm, ogg, gif...), a folder of images,
    a pattern such as frames/%04d.png, or a BVH mocap walk (its cycle is found
    with the same engine on pose features and drawn as a shaded figure). The folder gets report.json,
    similarity.png (the distance matrix with the loop marked) and loop.gif (a
    looping preview of the cut-out subject); with --frames also frames/ (the
    loop's aligned full-resolution RGBA crops, loop.0001.png ...).

    Exits 0 with a good loop, 3 when even the best seam is poor (the report is
    still written, the loop marked not good).
    """
    dest = output or default_output(source, ".loop")
    check_writable_target(dest, force=force, inputs=(source, background))
    try:
        config = build_config(
            fps=fps,
            start=start,
            end=end,
            matte=matte,
            key=key,
            background=background,
            min_length=min_length,
            max_length=max_length,
            cycles=cycles,
            gait=gait,
            max_seam=max_seam,
            sigma=sigma,
            filter_m=filter_m,
            feature_size=feature_size,
            analysis_size=analysis_size,
            deblock=deblock,
            align=align,
            margin=margin,
            compound=compound,
            temporal_gap=temporal_gap,
        )
    except ValueError as err:  # a combination of options the configs refuse
        raise click.BadParameter(str(err)) from err
    extra = _export_hook(exports)
    progress = Progress(quiet=quiet or as_json)
    try:
        result, report = find_to_folder(
            source,
            dest,
            config,
            exports=extra,
            frames=frames_ or "frames" in [w.strip() for w in exports.split(",")],
            force=force,
            progress=progress,
            joint_map=joint_map,
        )
    finally:
        progress.done()
    if as_json:
        click.echo(json.dumps(report.to_json(), indent=1))
    elif not quiet:
        for line in summary_lines(report):
            click.echo(line)
        click.echo(f"wrote {dest}/")
    err = no_loop_error(result, report)
    if err is not None:
        raise err  # the report is written; the CLI's one boundary maps it to exit 3
    return 0
