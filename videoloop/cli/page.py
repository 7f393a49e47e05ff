"""The PDF page options shared by ``export --plate`` and ``sheet`` (choices and defaults from PageConfig)."""

from __future__ import annotations

import click

from ..export.pdf import ORIENTATIONS, PageConfig

__all__ = ["page_options"]


def page_options(pdf: str, picture: str, png: str):
    """``--paper``, ``--orientation`` and ``--dpi``, their help naming `pdf`, `picture` and `png`.

    Examples
    --------
    >>> @click.command()
    ... @page_options("plate.pdf", "plate", "plate.png")
    ... def c(paper, orientation, dpi): ...
    >>> [p.name for p in c.params]
    ['paper', 'orientation', 'dpi']
    """
    default = PageConfig()

    def decorate(f):
        for option in reversed(
            (
                click.option(
                    "--paper",
                    type=click.Choice(PageConfig.PAPER_NAMES),
                    default=default.paper,
                    show_default=True,
                    help=f"{pdf}: paper size (fit: the page is the {picture} at --dpi).",
                ),
                click.option(
                    "--orientation",
                    type=click.Choice(ORIENTATIONS),
                    default=default.orientation,
                    show_default=True,
                    help=f"{pdf}: page orientation (auto: the one the {picture} fills more of).",
                ),
                click.option(
                    "--dpi",
                    type=click.IntRange(*PageConfig.DPI_RANGE),
                    default=default.dpi,
                    show_default=True,
                    help=f"{pdf}: pixels per inch of the {picture} on paper (also recorded in {png}).",
                ),
            )
        ):
            f = option(f)
        return f

    return decorate
