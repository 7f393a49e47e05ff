"""``videoloop export``, ``splice`` and ``composite``: what animators take away from a loop."""

from __future__ import annotations

import json
from pathlib import Path

import click

from .options import Progress, force_option, json_option, quiet_option

__all__ = ["export", "splice", "composite"]

EXPORT_EPILOG = """\b
Examples:
  videoloop export walk.loop --plate --gif
  videoloop export walk.loop --plate --style clean --cell-height 600 --cols 8
  videoloop export walk.loop --gif --every 3 --start-at contact --max-size 320
  videoloop export walk.loop --movie --repeat 4 --background '#202020'
  videoloop export walk.loop --movie --background transparent      # loop.webm with alpha
  videoloop export walk.loop --rotoscope -o ~/shots/walk --force
  videoloop export walk.loop --gif --source /new/place/clip.mp4    # the clip moved
"""


class _StartAt(click.ParamType):
    name = "contact|first|N"

    def convert(self, value, param, ctx):
        from ..export.sequence import parse_start_at

        if isinstance(value, int):
            return value
        try:
            return parse_start_at(value)
        except ValueError as err:
            self.fail(str(err), param, ctx)


def _background_option(help_text):
    return click.option("--background", metavar="transparent|#RRGGBB|IMAGE", help=help_text)


@click.command(epilog=EXPORT_EPILOG)
@click.argument("loop_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--plate", is_flag=True, help="Photo plate: plate.png and plate.pdf.")
@click.option("--gif", is_flag=True, help="loop.gif: loops forever at the true rate, one palette.")
@click.option("--movie", is_flag=True,
              help="loop.mp4 (H.264, yuv420p, plays everywhere); with --background transparent "
                   "loop.webm (VP9 with alpha), or ProRes 4444 loop.mov with --movie-format mov.")
@click.option("--frames", "frames_", is_flag=True, help="frames/: numbered RGBA PNGs loop.0001.png ... + loop.json.")
@click.option("--rotoscope", is_flag=True,
              help="rotoscope/: the RGBA sequence plus import_loop.py (Blender) and import_loop_maya.py (Maya).")
@click.option("--every", type=click.IntRange(min=1), default=1, show_default=True,
              help="Keep every K-th frame (a stylised cycle, played at fps/K).")
@_background_option("Background of the plate, GIF and movie (frames and rotoscope keep alpha). "
                    "Default: the plate's style, white GIF and movie.")
@click.option("--start-at", type=_StartAt(), default="first", show_default=True,
              help="Begin the cycle at the loop's first frame, the contact frame (front foot lands), "
                   "or loop position N (0-based).")
@click.option("--cols", type=click.IntRange(min=1), help="Plate: cells per row (default: automatic).")
@click.option("--style", type=click.Choice(["muybridge", "clean"]), default="muybridge", show_default=True,
              help="Plate: dark with a measuring grid, or white for printing.")
@click.option("--cell-height", type=click.IntRange(16, 4000), default=240, show_default=True,
              help="Plate: height of each frame in pixels (600 prints 2 inches tall at 300 dpi).")
@click.option("--max-size", type=click.IntRange(min=2), help="GIF and movie: longer side at most this many pixels.")
@click.option("--repeat", type=click.IntRange(min=1), help="Movie: play the loop N times (default 1).")
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), help="Movie: fill S seconds instead.")
@click.option("--movie-format", type=click.Choice(["auto", "mp4", "webm", "mov"]), default="auto", show_default=True,
              help="auto: mp4, or webm when the background is transparent; mov: ProRes (4444 with alpha).")
@click.option("--source", type=click.Path(path_type=Path), help="Where the source clip is now, if it moved.")
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path),
              help="Folder for the outputs (default: LOOP_DIR itself).")
@force_option
@json_option
@quiet_option
def export(loop_dir, plate, gif, movie, frames_, rotoscope, every, background, start_at, cols, style,
           cell_height, max_size, repeat, duration, movie_format, source, output, force, as_json, quiet):
    """Export a found loop again from LOOP_DIR/report.json, without recomputing it.

    Only the loop's frames are read again from the source clip (an error says
    so when the clip has moved or changed: give --source). Outputs go into
    LOOP_DIR (or -o DIR); existing ones are replaced only with --force.
    """
    from ..export.plate import PlateConfig
    from ..export.run import ExportConfig, export_loop
    from ..report import load_report

    outputs = tuple(name for name, on in (("plate", plate), ("gif", gif), ("movie", movie),
                                          ("frames", frames_), ("rotoscope", rotoscope)) if on)
    if not outputs:
        raise click.UsageError("nothing to export: give one or more of --plate --gif --movie --frames --rotoscope")
    if repeat is not None and duration is not None:
        raise click.UsageError("give --repeat or --duration, not both")
    try:
        config = ExportConfig(outputs=outputs, every=every, start_at=start_at, background=background,
                              plate=PlateConfig(style=style, cols=cols, cell_height=cell_height),
                              max_size=max_size, repeat=repeat, duration_s=duration, movie_format=movie_format)
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    report = load_report(loop_dir)
    progress = Progress(quiet=quiet or as_json)
    try:
        result = export_loop(report, output or loop_dir, config=config, source=source, force=force,
                             progress=progress)
    except ValueError as err:
        raise click.UsageError(str(err)) from err
    finally:
        progress.done()
    if as_json:
        click.echo(json.dumps(result.as_dict(), indent=1))
    elif not quiet:
        thinned = f", every {result.every}th frame" if result.every > 1 else ""
        click.echo(f"{len(result.source_frames)} frames at {result.fps:.4g} fps, starting at source frame "
                   f"{result.source_frames[0]} (loop position {result.start_position}){thinned}")
        for name, out in result.outputs.items():
            where = out.get("png") or out.get("path")
            extra = f", {out['size_bytes'] / 1024:.0f} KB" if "size_bytes" in out else ""
            size = f", {out['width']}x{out['height']}" if "width" in out else ""
            click.echo(f"wrote {name}: {where}{size}{extra}")
