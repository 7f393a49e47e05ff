"""``videoloop export``, ``splice`` and ``composite``: what animators take away from a loop."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import EXIT_NO_LOOP
from ..export.composite import Sprite, check_composite_length, measured_travel, write_composite
from ..export.pdf import PageConfig
from ..export.plate import PlateConfig
from ..export.run import ExportConfig, export_loop, select_frames
from ..export.sequence import parse_start_at
from ..export.splice import SpliceConfig, read_frames_of, splice_loops, write_splice
from ..fsutil import check_writable_target
from ..report import load_report
from .options import BackgroundSpec, InputPath, Progress, SourcePath, force_option, json_option, quiet_option
from .page import page_options

__all__ = ["export", "splice", "composite"]

EXPORT_EPILOG = """\b
Examples:
  videoloop export walk.loop --plate --gif
  videoloop export walk.loop --plate --style clean --cell-height 600 --cols 8
  videoloop export walk.loop --plate --paper letter --orientation landscape --dpi 300
  videoloop export walk.loop --gif --every 3 --start-at contact --max-size 320
  videoloop export walk.loop --movie --repeat 4 --background '#202020'
  videoloop export walk.loop --gif --movie --crossfade 4 --flip -o faced-right --force
  videoloop export walk.loop --movie --background transparent      # loop.webm with alpha
  videoloop export walk.loop --rotoscope -o ~/shots/walk --force
  videoloop export walk.loop --gif --source /new/place/clip.mp4    # the clip moved
"""


class _StartAt(click.ParamType):
    name = "contact|first|N"

    def convert(self, value, param, ctx):

        if isinstance(value, int):
            return value
        try:
            return parse_start_at(value)
        except ValueError as err:
            self.fail(str(err), param, ctx)


def _background_option(help_text):
    return click.option("--background", type=BackgroundSpec(), help=help_text)


@click.command(epilog=EXPORT_EPILOG)
@click.argument("loop_dir", type=InputPath("folder"))
@click.option("--plate", is_flag=True, help="Photo plate: plate.png and plate.pdf.")
@click.option("--gif", is_flag=True, help="loop.gif: loops forever at the true rate, one palette.")
@click.option(
    "--movie",
    is_flag=True,
    help="loop.mp4 (H.264, yuv420p, plays everywhere); with --background transparent "
    "loop.webm (VP9 with alpha), or ProRes 4444 loop.mov with --movie-format mov.",
)
@click.option(
    "--frames", "frames_", is_flag=True, help="frames/: numbered RGBA PNGs loop.0001.png ... + loop.json."
)
@click.option(
    "--rotoscope",
    is_flag=True,
    help="rotoscope/: the RGBA sequence plus import_loop.py (Blender) and import_loop_maya.py (Maya).",
)
@click.option(
    "--every",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Keep every K-th frame (a stylised cycle, played at fps/K).",
)
@click.option(
    "--crossfade",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    metavar="N",
    help="GIF, movie and frames: blend the seam over N frames with the footage next to the loop "
    "(the loop keeps its length).",
)
@click.option(
    "--flip",
    is_flag=True,
    help="Mirror left to right (plates, GIF, movie, frames and their pivot, rotoscope).",
)
@_background_option(
    "Background of the plate, GIF and movie (frames and rotoscope keep alpha). "
    "Default: the plate's style, white GIF and movie."
)
@click.option(
    "--start-at",
    type=_StartAt(),
    default="first",
    show_default=True,
    help="Begin the cycle at the loop's first frame, the contact frame (front foot lands), "
    "or loop position N (0-based).",
)
@click.option("--cols", type=click.IntRange(min=1), help="Plate: cells per row (default: automatic).")
@click.option(
    "--style",
    type=click.Choice(["muybridge", "clean"]),
    default="muybridge",
    show_default=True,
    help="Plate: dark with a measuring grid, or white for printing.",
)
@click.option(
    "--ground",
    type=click.Choice(["auto", "dark", "light"]),
    default="auto",
    show_default=True,
    help="Plate (muybridge style): the cells' ground; auto picks the one the subject stands out on.",
)
@page_options("plate.pdf", "plate", "plate.png")
@click.option(
    "--cell-height",
    type=click.IntRange(16, 4000),
    default=240,
    show_default=True,
    help="Plate: height of each frame in pixels (600 prints 2 inches tall at 300 dpi).",
)
@click.option(
    "--max-size", type=click.IntRange(min=2), help="GIF and movie: longer side at most this many pixels."
)
@click.option("--repeat", type=click.IntRange(min=1), help="Movie: play the loop N times (default 1).")
@click.option(
    "--duration", type=click.FloatRange(min=0, min_open=True), help="Movie: fill S seconds instead."
)
@click.option(
    "--movie-format",
    type=click.Choice(["auto", "mp4", "webm", "mov"]),
    default="auto",
    show_default=True,
    help=(
        "auto: mp4, or webm when the background is transparent; "
        "mov: ProRes (4444 with alpha when transparent, else 422 HQ)."
    ),
)
@click.option("--source", type=SourcePath(), help="Where the source clip is now, if it moved.")
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for the outputs (default: LOOP_DIR itself).",
)
@force_option
@json_option
@quiet_option
def export(
    loop_dir,
    plate,
    gif,
    movie,
    frames_,
    rotoscope,
    every,
    crossfade,
    flip,
    background,
    start_at,
    cols,
    style,
    ground,
    paper,
    orientation,
    dpi,
    cell_height,
    max_size,
    repeat,
    duration,
    movie_format,
    source,
    output,
    force,
    as_json,
    quiet,
):
    """Export a found loop again from LOOP_DIR/report.json, without recomputing it.

    Only the loop's frames are read again from the source clip (an error says
    so when the clip has moved or changed: give --source). Outputs go into
    LOOP_DIR (or -o DIR); existing ones are replaced only with --force.
    """

    outputs = tuple(
        name
        for name, on in (
            ("plate", plate),
            ("gif", gif),
            ("movie", movie),
            ("frames", frames_),
            ("rotoscope", rotoscope),
        )
        if on
    )
    if not outputs:
        raise click.UsageError(
            "nothing to export: give one or more of --plate --gif --movie --frames --rotoscope"
        )
    if repeat is not None and duration is not None:
        raise click.UsageError("give --repeat or --duration, not both")
    try:
        config = ExportConfig(
            outputs=outputs,
            every=every,
            start_at=start_at,
            background=background,
            plate=PlateConfig(
                style=style,
                ground=ground,
                cols=cols,
                cell_height=cell_height,
                page=PageConfig(paper=paper, orientation=orientation, dpi=dpi),
            ),
            max_size=max_size,
            repeat=repeat,
            duration_s=duration,
            movie_format=movie_format,
            crossfade=crossfade,
            flip=flip,
        )
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    report = load_report(loop_dir)
    progress = Progress(quiet=quiet or as_json)
    try:
        result = export_loop(
            report, output or loop_dir, config=config, source=source, force=force, progress=progress
        )
    finally:
        progress.done()
    if as_json:
        click.echo(json.dumps(result.as_dict(), indent=1))
    elif not quiet:
        thinned = f", every {result.every} frames" if result.every > 1 else ""
        click.echo(
            f"{len(result.source_frames)} frames at {result.fps:.4g} fps, starting at source frame "
            f"{result.source_frames[0]} (loop position {result.start_position}){thinned}"
        )
        variant = result.outputs.get("variant")
        if variant and variant["crossfade"]:
            click.echo(
                f"seam crossfaded over {variant['crossfade']} frames with source frames "
                f"{variant['blended_source_frames'][0]}..{variant['blended_source_frames'][-1]} "
                f"({variant['side']} the loop) in {', '.join(variant['crossfaded'])}"
            )
        if variant and variant["flip"]:
            click.echo("mirrored left to right")
        for name, out in result.outputs.items():
            if name == "variant":
                continue
            where = out.get("png") or out.get("path")
            extra = f", {out['size_bytes'] / 1024:.0f} KB" if "size_bytes" in out else ""
            size = f", {out['width']}x{out['height']}" if "width" in out else ""
            click.echo(f"wrote {name}: {where}{size}{extra}")


SPLICE_EPILOG = """\b
Examples:
  videoloop splice walk1.loop walk2.loop -o walk12.loop
  videoloop splice walk1.loop walk2.loop -o walk12.loop --max-fraction 0.7 --json --force
  videoloop splice walk1.loop walk2.loop -o walk12.loop --max-seam 2 --force
"""


@click.command(epilog=SPLICE_EPILOG)
@click.argument("loop_a", type=InputPath("folder"))
@click.argument("loop_b", type=InputPath("folder"))
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder to write (splice.json, frames/, loop.gif).",
)
@click.option(
    "--min-fraction",
    type=click.FloatRange(0, 1, min_open=True),
    default=0.5,
    show_default=True,
    help="Shortest run taken from each loop, as a fraction of it.",
)
@click.option(
    "--max-fraction",
    type=click.FloatRange(0, 1, min_open=True),
    default=1.0,
    show_default=True,
    help="Longest run taken from each loop (1 allows a whole cycle).",
)
@click.option(
    "--max-seam",
    type=click.FloatRange(min=0, min_open=True),
    help="Largest seam ratio of a good splice (default: A's report's, as find's --max-seam, 1.5).",
)
@click.option("--source-a", type=SourcePath(), help="Where A's source clip is now, if it moved.")
@click.option("--source-b", type=SourcePath(), help="Where B's source clip is now, if it moved.")
@force_option
@json_option
@quiet_option
def splice(
    loop_a, loop_b, output, min_fraction, max_fraction, max_seam, source_a, source_b, force, as_json, quiet
):
    """Join two loops of the same motion (two takes) into one longer loop with two seams.

    Frames are compared with the distances `find` uses (same features, same
    filter over neighbouring frames); the runs of A and B and the two seams
    A->B and B->A are chosen to make both seams as smooth as possible. B is
    scaled to A's subject height and set on A's ground line. The folder gets
    a report.json that export, composite and splice read; when a seam ratio
    is over --max-seam the splice is not good: exit 3, with the verdict, and
    no loop.gif (as find does).
    """

    check_writable_target(output, force=force)
    ra, rb = load_report(loop_a), load_report(loop_b)
    try:
        config = SpliceConfig.for_report(
            ra.report, min_fraction=min_fraction, max_fraction=max_fraction, max_seam=max_seam
        )
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    progress = Progress(quiet=quiet or as_json)
    try:
        a = read_frames_of(ra, source=source_a, progress=progress)
        b = read_frames_of(rb, source=source_b, progress=progress)
    finally:
        progress.done()
    result = splice_loops(a, b, config=config)
    doc = write_splice(
        result, output, a_name=str(loop_a), b_name=str(loop_b), a_report=ra, b_report=rb, force=force
    )
    if as_json:
        click.echo(json.dumps(doc, indent=1))
    elif not quiet:
        ab, ba = result.seams
        click.echo(
            f"{len(doc['a_frames'])} frames of A from source frame {doc['a_frames'][0]}, then "
            f"{len(doc['b_frames'])} of B from {doc['b_frames'][0]} (cyclic): {doc['length']} frames"
        )
        click.echo(
            f"seam A {ab.from_frame} -> B {ab.to_frame}: ratio {ab.seam_ratio:.2f}; "
            f"seam B {ba.from_frame} -> A {ba.to_frame}: ratio {ba.seam_ratio:.2f}"
        )
        click.echo(f"wrote {output}/")
    if not result.good:
        if not quiet:
            click.echo(f"videoloop: splice not good: {result.verdict}", err=True)
        return EXIT_NO_LOOP
    return 0


COMPOSITE_EPILOG = """\b
Examples:
  videoloop composite --background street.png walk.loop --at 900,600 -o scene.mp4 --duration 6
  videoloop composite --background street.png walk.loop --at 900,600 --travel auto \\
      --wrap -o crossing.mp4 --frames 300
  videoloop composite --background studio.png walk.loop --at 400,500 --travel 0 -o inplace.gif --cycles 2
  videoloop composite --background field.png \\
      walk.loop --at 1200,620 --travel auto \\
      walk.loop --at 1500,560 --scale 0.8 --offset 7 --travel auto \\
      run.loop --at 300,700 --travel 0 -o march.gif --duration 4 --max-size 480
Per-loop options follow their LOOP_DIR:
  --at X,Y        background pixel of the feet at the start (required)
  --scale S       size factor (1)
  --offset N      start N frames into the cycle (0)
  --travel T      auto (the subject's own measured ground speed, so feet do not
                  slide), 0 (in place), or pixels per output frame (+ = right)
  --every K       every K-th frame of the loop (stylised)
  --source PATH   where the loop's source clip is now, if it moved
"""


def _parse_sprites(args):
    specs, current = [], None
    it = iter(args)
    for token in it:
        if token.startswith("--"):
            if current is None:
                raise click.UsageError(f"{token} must follow a LOOP_DIR")
            key = token[2:]
            if key not in ("at", "scale", "offset", "travel", "every", "source"):
                raise click.UsageError(f"no such per-loop option: {token}")
            try:
                current[key] = next(it)
            except StopIteration:
                raise click.UsageError(f"{token} needs a value") from None
        else:
            current = {"loop": Path(token)}
            specs.append(current)
    if not specs:
        raise click.UsageError("give at least one LOOP_DIR --at X,Y")
    for spec in specs:
        if "at" not in spec:
            raise click.UsageError(f"{spec['loop']}: --at X,Y is required")
        try:
            x, y = (float(v) for v in spec["at"].split(","))
        except ValueError:
            raise click.UsageError(f"{spec['loop']}: --at expects X,Y, got {spec['at']!r}") from None
        spec["at"] = (x, y)
        try:
            spec["scale"] = float(spec.get("scale", 1.0))
            spec["offset"] = int(spec.get("offset", 0))
            spec["every"] = int(spec.get("every", 1))
            travel = spec.get("travel", "auto")
            spec["travel"] = travel if travel == "auto" else float(travel)
        except ValueError as err:
            raise click.UsageError(f"{spec['loop']}: bad per-loop option ({err})") from None
        if spec["scale"] <= 0 or spec["every"] < 1:
            raise click.UsageError(f"{spec['loop']}: --scale must be > 0 and --every >= 1")
        if not spec["loop"].is_dir():
            raise click.UsageError(f"{spec['loop']}: not a loop folder")
    return specs


@click.command(
    epilog=COMPOSITE_EPILOG,
    context_settings={"ignore_unknown_options": True, "allow_interspersed_args": True},
)
@click.option(
    "--background",
    required=True,
    type=InputPath("file"),
    help="The scene's background image (sets the output size).",
)
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="scene.mp4 (H.264), .webm, .mov or .gif.",
)
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), help="Length in seconds.")
@click.option("--frames", "n_frames", type=click.IntRange(min=1), help="Length in output frames.")
@click.option(
    "--cycles",
    type=click.IntRange(min=1),
    help="Length in whole cycles of the first loop (in-place sprites then loop seamlessly).",
)
@click.option(
    "--wrap",
    is_flag=True,
    help="A sprite that walks off one side re-enters on the other (keeps crossing).",
)
@click.option(
    "--fps", type=click.FloatRange(min=0, min_open=True), help="Output rate (default: the first loop's)."
)
@click.option(
    "--max-size", type=click.IntRange(min=2), help="Longer side of the output at most this many pixels."
)
@force_option
@json_option
@quiet_option
@click.argument("sprites", nargs=-1, type=click.UNPROCESSED)
def composite(
    background, output, duration, n_frames, cycles, wrap, fps, max_size, force, as_json, quiet, sprites
):
    """Composite loop sprites (LOOP_DIR --at X,Y [...] ...) over a background image.

    Each loop is placed with its feet at X,Y; with --travel auto it crosses
    the scene at the ground speed measured in its footage, scaled with it,
    so that its feet do not slide. Nearer sprites (feet lower in the
    picture) are drawn over farther ones.
    """

    if sum(v is not None for v in (duration, n_frames, cycles)) != 1:
        raise click.UsageError("give the output's length: one of --duration, --frames, --cycles")
    check_composite_length(duration_s=duration, n_frames=n_frames, cycles=cycles, fps=fps)
    specs = _parse_sprites(sprites)
    check_writable_target(output, force=force)
    progress = Progress(quiet=quiet or as_json)
    placed, described = [], []
    try:
        for spec in specs:
            report = load_report(spec["loop"])
            loop = select_frames(
                read_frames_of(report, source=spec.get("source"), progress=progress), every=spec["every"]
            )
            placed.append((report, loop, spec))
    finally:
        progress.done()
    out_fps = fps or placed[0][1].fps
    sprites_ = []
    for report, loop, spec in placed:
        if spec["travel"] == "auto":
            # source px per source frame -> background px per output frame
            travel = measured_travel(report) * spec["scale"] * report.fps / out_fps
        else:
            travel = spec["travel"]
        sprites_.append(
            Sprite(
                frames=loop.frames,
                fps=loop.fps,
                ground_line=loop.ground_line,
                pivot_x=loop.pivot_x,
                at=spec["at"],
                scale=spec["scale"],
                offset=spec["offset"],
                travel=travel,
                wrap=wrap,
            )
        )
        described.append(
            {
                "loop": str(spec["loop"]),
                "at": list(spec["at"]),
                "scale": spec["scale"],
                "offset": spec["offset"],
                "travel_px_per_frame": round(travel, 4),
                "frames": len(loop.frames),
            }
        )
    if cycles is not None:
        first = placed[0][1]
        n_frames = max(1, round(cycles * len(first.frames) * out_fps / first.fps))
    info = write_composite(
        background,
        sprites_,
        output,
        fps=out_fps,
        duration_s=duration,
        n_frames=n_frames,
        max_size=max_size,
        force=force,
    )
    info["sprites"] = described
    if as_json:
        click.echo(json.dumps(info, indent=1))
    elif not quiet:
        for d in described:
            click.echo(
                f"{d['loop']}: {d['frames']} frames at {tuple(d['at'])}, scale {d['scale']:g}, "
                f"travel {d['travel_px_per_frame']:+.2f} px/frame"
            )
        click.echo(
            f"wrote {output}: {info['frames']} frames, {info['width']}x{info['height']}, "
            f"{info['size_bytes'] / 1024:.0f} KB"
        )
