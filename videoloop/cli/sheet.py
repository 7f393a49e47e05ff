"""``videoloop sheet``: a contact sheet of any clip (frames at an interval, with timestamps)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..export.pdf import PageConfig
from ..export.plate import PlateConfig
from ..export.sheet import SheetConfig, Span, parse_span, write_sheet
from .options import Progress, SourcePath, default_output, force_option, json_option, quiet_option
from .page import page_options

__all__ = ["sheet"]

SHEET_EPILOG = """\b
Examples:
  videoloop sheet clip.mp4 --every 0.5s
  videoloop sheet clip.mp4 --count 30 --start 2s --end 0:12 -o walk.sheet.png --pdf
  videoloop sheet clip.mp4 --every 12 --cols 6 --style clean --paper letter --pdf --force
  videoloop sheet frames/%04d.png --fps 24 --every 1s
"""


class _SpanType(click.ParamType):
    name = "TIME"

    def convert(self, value, param, ctx):

        if isinstance(value, Span):
            return value
        try:
            return parse_span(value)
        except ValueError as err:
            self.fail(str(err), param, ctx)


def _default_name(source: str) -> Path:
    """``clip.mp4`` -> ``./clip.sheet.png``; ``frames/%04d.png`` -> ``./frames.sheet.png``."""
    name = default_output(source, ".sheet.png")
    if name.name == "clip.sheet.png" and ("%" in source or "*" in source):
        folder = Path(source).parent.name
        if folder:
            return Path(folder + ".sheet.png")
    return name


@click.command(epilog=SHEET_EPILOG)
@click.argument("source", type=SourcePath(str))
@click.option("--every", type=_SpanType(), help="One cell every 0.5s (seconds) or every 12 (frames).")
@click.option("--count", type=click.IntRange(min=1), help="N cells spread evenly instead (default 24).")
@click.option("--start", type=_SpanType(), help="First time shown: 2s, 0:02 or a frame number.")
@click.option("--end", type=_SpanType(), help="Last time shown (inclusive).")
@click.option("--fps", type=click.FloatRange(min=0, min_open=True), help="Frame rate of an image sequence.")
@click.option("--cols", type=click.IntRange(min=1), help="Cells per row (default: automatic).")
@click.option(
    "--cell-height",
    type=click.IntRange(16, 4000),
    default=160,
    show_default=True,
    help="Height of each frame (px).",
)
@click.option(
    "--style",
    type=click.Choice(["muybridge", "clean"]),
    default="muybridge",
    show_default=True,
    help="Dark mount or white for printing.",
)
@click.option("--pdf", "with_pdf", is_flag=True, help="Also write the sheet as a PDF beside the PNG.")
@page_options("The PDF", "sheet", "the PNG")
@click.option(
    "--max-cells",
    type=click.IntRange(min=1),
    default=400,
    show_default=True,
    help="Refuse more cells than this.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="The PNG to write (default ./NAME.sheet.png); the PDF gets the same name with .pdf.",
)
@force_option
@json_option
@quiet_option
def sheet(
    source,
    every,
    count,
    start,
    end,
    fps,
    cols,
    cell_height,
    style,
    with_pdf,
    paper,
    orientation,
    dpi,
    max_cells,
    output,
    force,
    as_json,
    quiet,
):
    """Write a contact sheet of SOURCE: frames at an interval, each with its timestamp and frame number.

    Any clip `find` reads (video, GIF, image folder or pattern); the same
    renderer as the loop plates, with the clip's facts as a header.
    """

    if every is not None and count is not None:
        raise click.UsageError("give --every or --count, not both")
    png = output or _default_name(source)
    if png.suffix.lower() != ".png":
        raise click.BadParameter(
            f"{png}: the sheet is a .png (add --pdf for a PDF beside it)", param_hint="-o"
        )
    try:
        config = SheetConfig(
            start=start,
            end=end,
            every=every,
            count=count,
            max_cells=max_cells,
            plate=PlateConfig(
                style=style,
                ground="dark",
                cols=cols,
                cell_height=cell_height,
                caption_position="top",
                page=PageConfig(paper=paper, orientation=orientation, dpi=dpi),
            ),
        )
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    progress = Progress(quiet=quiet or as_json)
    try:
        info = write_sheet(
            source,
            png,
            png.with_suffix(".pdf") if with_pdf else None,
            config=config,
            fps=fps,
            force=force,
            progress=progress,
        )
    except ValueError as err:
        raise click.UsageError(str(err)) from err
    finally:
        progress.done()
    if as_json:
        click.echo(json.dumps(info.as_dict(), indent=1))
    elif not quiet:
        click.echo(
            f"{len(info.frames)} frames ({info.frames[0]}..{info.frames[-1]}) in {info.cols} columns x "
            f"{info.rows} rows"
        )
        click.echo(f"wrote {info.png} ({info.width}x{info.height})")
        if info.pdf is not None:
            click.echo(
                f"wrote {info.pdf} ({info.page['paper']} {info.page['orientation']}, {info.page['dpi']:g} dpi)"
            )
