"""Photo plates: the loop's frames in a labelled grid, in the spirit of Muybridge.

Two styles:

- ``'muybridge'``: a dark plate; each cell shows the subject in front of a
  ruled measuring grid (the grid is behind the subject, seen through its
  alpha), one horizontal rule on the ground line and one vertical rule on the
  subject's centre line; cells separated by thin light rules as on the
  original plates; light lettering.
- ``'clean'``: white, for printing: white cells with a faint ground line,
  thin grey cell rules, black lettering.

Under each cell a label gives its number in the loop (1-based) and the source
frame it shows (0-based, as in the report). A caption gives the clip's name
and the thesis' line ``Total frames: N, best frames: a-b, range: r`` (the
loop's transition from its last frame ``a`` back to its first ``b``, and
``r = a - b``, as :func:`videoloop.loop.thesis_line` writes it), the
frame rate and the duration of one cycle.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..fsutil import atomic_file
from ..track import Box
from ._image import check_rgba, resize_rgba
from .background import Background, fill_image, resolve_background
from .pdf import ORIENTATIONS, PageConfig, page_size_pt, pdf_bytes, printable_px

__all__ = [
    "PlateConfig",
    "PlateLayout",
    "contrast_ground",
    "PlateInfo",
    "plate_caption",
    "auto_cols",
    "plate_layout",
    "render_plate",
    "write_plate",
    "plate_pdf",
    "fit_cell_height",
    "PlateText",
    "PageConfig",
    "ORIENTATIONS",
]

_STYLES = {
    "muybridge": dict(
        paper=(26, 24, 21),
        cell=(10, 10, 10),
        grid=(58, 58, 56),
        rule=(120, 118, 112),
        border=(196, 188, 168),
        text=(226, 218, 198),
        subtext=(160, 154, 140),
    ),
    # the Muybridge plate for dark subjects: the same dark mount, pale cells with darker rules
    "muybridge-light": dict(
        paper=(26, 24, 21),
        cell=(214, 210, 198),
        grid=(176, 172, 162),
        rule=(104, 100, 92),
        border=(196, 188, 168),
        text=(226, 218, 198),
        subtext=(160, 154, 140),
    ),
    "clean": dict(
        paper=(255, 255, 255),
        cell=(255, 255, 255),
        grid=None,
        rule=(205, 205, 205),
        border=(170, 170, 170),
        text=(20, 20, 20),
        subtext=(90, 90, 90),
    ),
}


STYLES = ("muybridge", "clean")
GROUNDS = ("auto", "dark", "light")
#: Luminance of the two grounds, and how far (0..255) a subject pixel's must be from it to stand out.
GROUND_LUMA = {"dark": 10.0, "light": 208.0}
STANDS_OUT = 48.0


def _luma(rgb: np.ndarray) -> np.ndarray:
    return rgb[..., 0] * 0.299 + rgb[..., 1] * 0.587 + rgb[..., 2] * 0.114


def contrast_ground(frames_rgba: Sequence[np.ndarray]) -> tuple[str, dict]:
    """The ground ('dark' or 'light') more of the subject stands out against.

    A subject pixel (alpha >= 0.5) stands out when its luminance is at least
    ``STANDS_OUT`` from the ground's (``GROUND_LUMA``). Dark wins unless light
    shows at least 5 points more of the subject (Muybridge's plates are dark).

    Parameters
    ----------
    frames_rgba : sequence of (h, w, 4) ndarray of uint8

    Returns
    -------
    ground : {'dark', 'light'}
    visible : dict
        The fraction of subject pixels standing out on each ground.

    Examples
    --------
    >>> black = np.zeros((4, 4, 4), np.uint8); black[..., 3] = 255
    >>> contrast_ground([black])[0]
    'light'
    """
    lumas = [_luma(f[..., :3].astype(np.float32))[f[..., 3] >= 128] for f in frames_rgba]
    luma = np.concatenate(lumas) if lumas else np.zeros(0, np.float32)
    if luma.size == 0:
        return "dark", {"dark": 0.0, "light": 0.0}
    visible = {g: float(np.mean(np.abs(luma - v) >= STANDS_OUT)) for g, v in GROUND_LUMA.items()}
    return ("light" if visible["light"] > visible["dark"] + 0.05 else "dark"), visible


@dataclasses.dataclass(frozen=True)
class PlateConfig:
    """How a plate looks.

    Attributes
    ----------
    style : {'muybridge', 'clean'}
    ground : {'auto', 'dark', 'light'}
        The cells' ground in the ``'muybridge'`` style: dark (Muybridge's
        black backdrop), light (pale cells, dark rules), or ``'auto'``: the
        one more of the subject stands out against (:func:`contrast_ground`),
        so that black trousers or a dark suit do not vanish. ``'clean'`` is
        always white.
    cols : int or None
        Cells per row; None chooses a landscape layout with few empty cells.
    cell_height : int
        Height in pixels of each frame on the plate (raise it for print).
    labels : bool
        Label each cell with its number in the loop and its source frame.
    grid_rows : int
        Measuring-grid squares over the cell height (``'muybridge'`` style).
    caption_position : {'bottom', 'top'}
        Where the caption goes (a contact sheet's header goes on top).
    page : PageConfig
        The PDF's paper (A4, Letter, A3 or the plate's own size), orientation
        and dpi; the dpi is also recorded in the PNG.
    """

    style: str = "muybridge"
    ground: str = "auto"
    cols: int | None = None
    cell_height: int = 240
    labels: bool = True
    grid_rows: int = 12
    caption_position: str = "bottom"
    page: PageConfig = PageConfig()

    def __post_init__(self):
        if self.style not in STYLES:
            raise ValueError(f"style: expected one of {list(STYLES)}, got {self.style!r}")
        if self.ground not in GROUNDS:
            raise ValueError(f"ground: expected one of {list(GROUNDS)}, got {self.ground!r}")
        if self.cols is not None and self.cols < 1:
            raise ValueError(f"cols: must be >= 1, got {self.cols!r}")
        if not 16 <= self.cell_height <= 4000:
            raise ValueError(f"cell_height: must be in 16..4000 pixels, got {self.cell_height!r}")
        if self.grid_rows < 1:
            raise ValueError(f"grid_rows: must be >= 1, got {self.grid_rows!r}")
        if self.caption_position not in ("bottom", "top"):
            raise ValueError(f"caption_position: expected 'bottom' or 'top', got {self.caption_position!r}")
        if not isinstance(self.page, PageConfig):
            raise ValueError(f"page: expected a PageConfig, got {self.page!r}")


@dataclasses.dataclass(frozen=True)
class PlateLayout:
    """Where everything goes on a plate (pixels).

    Attributes
    ----------
    width, height : int
        Plate size.
    cols, rows : int
    cells : tuple of Box
        The frame area of each cell, in loop order.
    labels : tuple of Box
        The label strip under each cell (empty boxes when labels are off).
    caption : Box
        The caption area.
    """

    width: int
    height: int
    cols: int
    rows: int
    cells: tuple
    labels: tuple
    caption: Box


@dataclasses.dataclass(frozen=True)
class PlateInfo:
    """What :func:`write_plate` wrote."""

    png: Path
    pdf: Path | None
    width: int
    height: int
    cols: int
    rows: int
    n_cells: int
    page: dict | None = None


def plate_caption(
    name: str,
    *,
    total_frames: int,
    start: int,
    length: int,
    fps: float,
    shown: int | None = None,
    every: int = 1,
) -> list[str]:
    """The caption lines of a plate, with the thesis' frame line.

    Parameters
    ----------
    name : str
        Clip name (title line).
    total_frames : int
        Frames in the source.
    start, length : int
        The loop: source frames ``start .. start+length-1`` (so it ends at
        ``stop = start + length - 1``).
    fps : float
        Source frame rate.
    shown, every : int
        Cells on the plate and the thinning step, when thinned.

    Returns
    -------
    list of str

    Examples
    --------
    >>> plate_caption('female walk', total_frames=131, start=55, length=34, fps=30)[1]
    'Total frames: 131, best frames: 88-55, range: 33'
    """
    lines = [
        str(name),
        f"Total frames: {total_frames}, best frames: {start + length - 1}-{start}, range: {length - 1}",
    ]
    detail = f"{length} frames at {fps:g} fps, {length / fps:.2f} s per cycle"
    if every > 1:
        detail += (
            f"; every {every} frames ({shown if shown is not None else math.ceil(length / every)} shown)"
        )
    lines.append(detail)
    return lines


def auto_cols(n_cells: int, cell_width: int, cell_height: int, *, aspect: float = 1.5) -> int:
    """Cells per row giving a plate near ``aspect`` (width/height) with few empty cells.

    Examples
    --------
    >>> auto_cols(24, 100, 230), auto_cols(40, 100, 230), auto_cols(3, 100, 230)
    (8, 10, 3)
    """
    if n_cells < 1:
        raise ValueError(f"n_cells: must be >= 1, got {n_cells!r}")
    best, best_score = 1, math.inf
    for cols in range(1, n_cells + 1):
        rows = math.ceil(n_cells / cols)
        empty = rows * cols - n_cells
        ratio = (cols * cell_width) / (rows * cell_height)
        score = abs(math.log(ratio / aspect)) + 0.5 * empty / cols
        if score < best_score - 1e-9:
            best, best_score = cols, score
    return best


@lru_cache(maxsize=16)
def _font(size: int, bold: bool = False):
    from PIL import ImageFont

    names = (
        ["DejaVuSans-Bold.ttf", "LiberationSans-Bold.ttf"]
        if bold
        else ["DejaVuSans.ttf", "LiberationSans-Regular.ttf"]
    )
    dirs = ["", "/usr/share/fonts/truetype/dejavu/", "/usr/share/fonts/truetype/liberation/"]
    for name in names:
        for folder in dirs:
            try:
                return ImageFont.truetype(folder + name, size)
            except OSError:
                continue
    return ImageFont.load_default(size=size)


def _metrics(config: PlateConfig) -> dict:
    ch = config.cell_height
    return dict(
        margin=max(8, round(0.10 * ch)),
        gap=max(3, round(0.035 * ch)),
        label_h=max(12, round(0.12 * ch)) if config.labels else 0,
        title_size=max(12, round(0.11 * ch)),
        text_size=max(10, round(0.075 * ch)),
        label_size=max(9, round(0.07 * ch)),
        border=max(1, round(ch / 240)),
    )


def plate_layout(
    n_cells: int,
    frame_height: int,
    frame_width: int,
    *,
    config: PlateConfig = PlateConfig(),
    caption_lines: int = 3,
    aspect: float = 1.5,
) -> PlateLayout:
    """Lay out ``n_cells`` frames of ``frame_height`` x ``frame_width`` on a plate.

    ``aspect`` is the width/height the automatic column count aims at.

    Returns
    -------
    PlateLayout
    """
    if n_cells < 1:
        raise ValueError(f"n_cells: must be >= 1, got {n_cells!r}")
    m = _metrics(config)
    ch = config.cell_height
    cw = max(1, round(frame_width * ch / frame_height))
    step_h = ch + m["label_h"] + m["gap"]
    cols = config.cols or auto_cols(n_cells, cw + m["gap"], step_h, aspect=aspect)
    cols = min(cols, n_cells)
    rows = math.ceil(n_cells / cols)
    width = 2 * m["margin"] + cols * cw + (cols - 1) * m["gap"]
    caption_h = 0
    if caption_lines:
        caption_h = round(m["title_size"] * 1.5 + (caption_lines - 1) * m["text_size"] * 1.45) + m["gap"]
    on_top = config.caption_position == "top"
    grid_top = m["margin"] + (caption_h + m["gap"] if on_top and caption_lines else 0)
    cells, labels = [], []
    for k in range(n_cells):
        r, c = divmod(k, cols)
        top = grid_top + r * step_h
        left = m["margin"] + c * (cw + m["gap"])
        cells.append(Box(top, left, top + ch, left + cw))
        labels.append(Box(top + ch, left, top + ch + m["label_h"], left + cw))
    grid_bottom = grid_top + rows * step_h - m["gap"]
    if on_top:
        caption = Box(m["margin"], m["margin"], m["margin"] + caption_h, width - m["margin"])
        height = grid_bottom + m["margin"]
    else:
        caption = Box(
            grid_bottom + m["gap"], m["margin"], grid_bottom + m["gap"] + caption_h, width - m["margin"]
        )
        height = caption.bottom + m["margin"]
    return PlateLayout(width, height, cols, rows, tuple(cells), tuple(labels), caption)


def _cell_backdrop(
    ch: int, cw: int, *, style: dict, config: PlateConfig, ground_y: int, pivot_x: int, background
) -> np.ndarray:
    """The (ch, cw, 3) uint8 image behind the subject in every cell."""
    if isinstance(background, tuple):
        return np.broadcast_to(np.asarray(background, np.uint8), (ch, cw, 3)).copy()
    if isinstance(background, np.ndarray):
        return fill_image(background, ch, cw).copy()
    cell = np.empty((ch, cw, 3), np.uint8)
    cell[:] = style["cell"]
    line = max(1, round(ch / 300))
    if style["grid"] is not None:
        step = ch / config.grid_rows
        ys = np.arange(ground_y % step, ch, step).round().astype(int)
        xs = (
            np.concatenate([np.arange(pivot_x, -1, -step), np.arange(pivot_x + step, cw, step)])
            .round()
            .astype(int)
        )
        for y in ys:
            cell[max(0, y - line // 2) : y - line // 2 + line, :] = style["grid"]
        for x in xs:
            cell[:, max(0, x - line // 2) : x - line // 2 + line] = style["grid"]
        cell[:, max(0, pivot_x - line // 2) : pivot_x - line // 2 + line] = style["rule"]
    y0 = min(max(0, ground_y - line // 2), ch - line)
    cell[y0 : y0 + line, :] = style["rule"]
    return cell


def render_plate(
    frames_rgba: Iterable[np.ndarray],
    *,
    source_frames: Sequence[int] | None = None,
    caption: Sequence[str] = (),
    ground_line: int | None = None,
    pivot_x: int | None = None,
    background: Background | None = None,
    config: PlateConfig = PlateConfig(),
    cell_labels: Sequence[tuple[str, str]] | None = None,
) -> np.ndarray:
    """Render a photo plate of the loop's frames.

    Parameters
    ----------
    frames_rgba : iterable of (h, w, 4) ndarray of uint8
        The frames in plate order, all the same size (straight alpha). They
        are scaled to ``config.cell_height`` as they arrive.
    source_frames : sequence of int, optional
        The source frame of each cell, for the labels (omitted when None).
    caption : sequence of str
        Caption lines; the first is the title (see :func:`plate_caption`).
    ground_line, pivot_x : int, optional
        Row of the feet and column of the centre line in the frames: the
        grid's rules are drawn through them (default: bottom row, centre).
    background : {'transparent'} or '#rrggbb' or (r, g, b) or image, optional
        Replaces the style's cell backdrop (no grid); None or
        ``'transparent'`` keeps the style's.
    config : PlateConfig
    cell_labels : sequence of (str, str), optional
        Each cell's label as (left, right) text, replacing the number and
        source frame (a contact sheet's timestamp and frame).

    Returns
    -------
    (H, W, 3) ndarray of uint8
    """
    plate = _render(
        frames_rgba,
        source_frames=source_frames,
        caption=caption,
        ground_line=ground_line,
        pivot_x=pivot_x,
        background=background,
        config=config,
        cell_labels=cell_labels,
    )
    return _lettered(plate)


def _style_name(config: PlateConfig, cells) -> str:
    if config.style != "muybridge":
        return config.style
    ground = contrast_ground(cells)[0] if config.ground == "auto" else config.ground
    return "muybridge" if ground == "dark" else "muybridge-light"


@dataclasses.dataclass(frozen=True)
class PlateText:
    """One piece of lettering on a plate (pixels of the plate).

    Attributes
    ----------
    x, y : float
        The left (``align='left'``) or right end, and the top of the line.
    text : str
    size : int
        Font size in pixels.
    bold : bool
    fill : tuple of 3 int
    align : {'left', 'right'}
    """

    x: float
    y: float
    text: str
    size: int
    bold: bool
    fill: tuple
    align: str = "left"


@dataclasses.dataclass(frozen=True)
class _Plate:
    image: np.ndarray  # (H, W, 3) uint8, everything but the lettering
    layout: PlateLayout
    texts: tuple
    paper: tuple


def _scaled_cells(frames_rgba, height: int):
    cells, frame_size = [], None
    for k, frame in enumerate(frames_rgba):
        rgba = check_rgba(frame)
        if frame_size is None:
            frame_size = rgba.shape[:2]
            width = max(1, round(frame_size[1] * height / frame_size[0]))
        elif rgba.shape[:2] != frame_size:
            raise ValueError(f"frames_rgba: frame {k} differs in size from the first; all must match")
        cells.append(resize_rgba(rgba, height, width))
    if not cells:
        raise ValueError("frames_rgba: no frames given")
    return cells, frame_size


def _render(
    frames_rgba,
    *,
    config,
    caption=(),
    source_frames=None,
    ground_line=None,
    pivot_x=None,
    background=None,
    aspect=1.5,
    cell_labels=None,
):
    """The plate without its lettering, and the lettering (drawn by the PNG and PDF writers)."""
    from PIL import Image, ImageDraw

    bg = None if background is None else resolve_background(background)
    if isinstance(bg, str):
        bg = None
    ch = config.cell_height
    cells, frame_size = _scaled_cells(frames_rgba, ch)
    cw = cells[0].shape[1]
    style = _STYLES[_style_name(config, cells)]
    if source_frames is not None and len(source_frames) != len(cells):
        raise ValueError(f"source_frames: {len(source_frames)} given for {len(cells)} frames")
    if cell_labels is not None and len(cell_labels) != len(cells):
        raise ValueError(f"cell_labels: {len(cell_labels)} given for {len(cells)} frames")
    fh, fw = frame_size
    scale = ch / fh
    ground_y = round((fh if ground_line is None else ground_line) * scale)
    ground_y = min(max(ground_y, 0), ch - 1)
    pivot = round((fw / 2 if pivot_x is None else pivot_x) * scale)
    pivot = min(max(pivot, 0), cw - 1)
    layout = plate_layout(len(cells), fh, fw, config=config, caption_lines=len(caption), aspect=aspect)
    m = _metrics(config)

    plate = np.empty((layout.height, layout.width, 3), np.uint8)
    plate[:] = style["paper"]
    backdrop = _cell_backdrop(
        ch, cw, style=style, config=config, ground_y=ground_y, pivot_x=pivot, background=bg
    ).astype(np.float32)
    for rgba, box in zip(cells, layout.cells):
        a = rgba[..., 3:].astype(np.float32) * (1.0 / 255.0)
        comp = rgba[..., :3].astype(np.float32) * a + backdrop * (1.0 - a)
        plate[box.top : box.bottom, box.left : box.right] = np.clip(comp + 0.5, 0, 255).astype(np.uint8)

    image = Image.fromarray(plate)
    draw = ImageDraw.Draw(image)
    b = m["border"]
    for box in layout.cells:
        draw.rectangle(
            [box.left - b, box.top - b, box.right - 1 + b, box.bottom - 1 + b],
            outline=style["border"],
            width=b,
        )
    texts = []
    if config.labels:
        texts += _label_texts(
            draw, layout, source_frames, style=style, size=m["label_size"], cell_labels=cell_labels
        )
    if caption:
        texts += _caption_texts(draw, layout.caption, caption, style=style, m=m)
    return _Plate(np.asarray(image, dtype=np.uint8).copy(), layout, tuple(texts), tuple(style["paper"]))


def _label_texts(
    draw, layout: PlateLayout, source_frames, *, style: dict, size: int, cell_labels=None
) -> list[PlateText]:
    bold, font = _font(size, True), _font(size)
    out = []
    for k, box in enumerate(layout.labels):
        y = box.top + (box.height - size) // 2 + max(1, size // 8)
        if cell_labels is not None:
            number, right = cell_labels[k]
            choices = (right,)
        else:
            number = str(k + 1)
            if source_frames is None:
                choices = ()
            else:
                choices = (f"frame {source_frames[k]}", f"f{source_frames[k]}", f"{source_frames[k]}")
        out.append(PlateText(box.left + 2, y, number, size, True, style["text"]))
        for text in choices:
            room = box.width - 2 - draw.textlength(number, font=bold) - size * 0.6
            if draw.textlength(text, font=font) <= room:
                out.append(PlateText(box.right - 2, y, text, size, False, style["subtext"], "right"))
                break
    return out


def _caption_texts(draw, box: Box, lines: Sequence[str], *, style: dict, m: dict) -> list[PlateText]:
    y = box.top + m["gap"]
    out = []
    for k, line in enumerate(lines):
        size = m["title_size"] if k == 0 else m["text_size"]
        font = _font(size, k == 0)
        while size > 8 and draw.textlength(line, font=font) > box.width:
            size -= 1
            font = _font(size, k == 0)
        out.append(PlateText(box.left, y, line, size, k == 0, style["text"] if k == 0 else style["subtext"]))
        y += round(size * (1.5 if k == 0 else 1.45))
    return out


def _lettered(plate: _Plate) -> np.ndarray:
    """The plate with its lettering drawn in (the PNG)."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(plate.image)
    draw = ImageDraw.Draw(image)
    for t in plate.texts:
        font = _font(t.size, t.bold)
        x = t.x - draw.textlength(t.text, font=font) if t.align == "right" else t.x
        draw.text((x, t.y), t.text, fill=t.fill, font=font)
    return np.asarray(image, dtype=np.uint8).copy()


def fit_cell_height(
    n_cells: int,
    frame_height: int,
    frame_width: int,
    *,
    config: PlateConfig,
    caption_lines: int,
    area_px: tuple[int, int],
) -> int:
    """The largest cell height (16..4000) whose plate fits ``area_px`` (width, height), or 16.

    The automatic column count aims at the area's own aspect.
    """
    aspect = area_px[0] / area_px[1]

    def fits(ch):
        cfg = dataclasses.replace(config, cell_height=ch)
        lay = plate_layout(
            n_cells, frame_height, frame_width, config=cfg, caption_lines=caption_lines, aspect=aspect
        )
        return lay.width <= area_px[0] and lay.height <= area_px[1]

    lo, hi = 16, 4000
    if not fits(lo):
        return lo
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid - 1)
    return lo


def plate_pdf(frames_rgba: Sequence[np.ndarray], *, caption: Sequence[str] = (), config: PlateConfig, **kw):
    """The PDF of a plate on ``config.page``: (bytes, facts dict).

    On a paper size the plate is rendered anew at the largest cell height
    that fills the printable area at the page's dpi (orientation ``auto``:
    whichever allows the larger cells); with ``'fit'`` the page is the plate.
    """
    page = config.page
    frames = list(frames_rgba)
    if page.paper == "fit":
        plate = _render(frames, caption=caption, config=config, **kw)
        h, w = plate.image.shape[:2]
        scale = 72.0 / page.dpi
        size_pt, orientation = (w * scale, h * scale), ("landscape" if w > h else "portrait")
    else:
        fh, fw = check_rgba(frames[0]).shape[:2] if frames else (1, 1)
        options = [page.orientation] if page.orientation != "auto" else ["landscape", "portrait"]
        best = None
        for orientation in options:
            area = printable_px(page, orientation)
            ch = fit_cell_height(len(frames), fh, fw, config=config, caption_lines=len(caption), area_px=area)
            if best is None or ch > best[1]:
                best = (orientation, ch, area)
        orientation, ch, area = best
        plate = _render(
            frames,
            caption=caption,
            config=dataclasses.replace(config, cell_height=ch),
            aspect=area[0] / area[1],
            **kw,
        )
        h, w = plate.image.shape[:2]
        scale = min(72.0 / page.dpi, 72.0 / page.dpi * min(area[0] / w, area[1] / h))
        size_pt = page_size_pt(page.paper, orientation)
    data = pdf_bytes(plate.image, plate.texts, page_pt=size_pt, scale_pt=scale, paper_colour=plate.paper)
    facts = {
        "paper": page.paper,
        "orientation": orientation,
        "page_mm": [round(v / 72.0 * 25.4, 1) for v in size_pt],
        "dpi": round(72.0 / scale, 1),
        "image_px": [w, h],
    }
    return data, facts


def write_plate(
    frames_rgba: Iterable[np.ndarray],
    dest_png,
    dest_pdf=None,
    *,
    source_frames: Sequence[int] | None = None,
    caption: Sequence[str] = (),
    ground_line: int | None = None,
    pivot_x: int | None = None,
    background: Background | None = None,
    config: PlateConfig = PlateConfig(),
    cell_labels: Sequence[tuple[str, str]] | None = None,
    force: bool = False,
) -> PlateInfo:
    """Render a plate (:func:`render_plate`) and write it as PNG and, optionally, PDF.

    Parameters
    ----------
    frames_rgba, source_frames, caption, ground_line, pivot_x, background, config, cell_labels
        As for :func:`render_plate`.
    dest_png : str or Path
    dest_pdf : str or Path, optional
        A one-page PDF on ``config.page`` (see :func:`plate_pdf`): lossless
        picture, vector lettering.
    force : bool
        Replace existing files.

    Returns
    -------
    PlateInfo
    """
    from PIL import Image

    dest_png = Path(dest_png)
    dest_pdf = None if dest_pdf is None else Path(dest_pdf)
    frames = list(frames_rgba)
    kw = dict(
        source_frames=source_frames,
        ground_line=ground_line,
        pivot_x=pivot_x,
        background=background,
        cell_labels=cell_labels,
    )
    plate = _render(frames, caption=caption, config=config, **kw)
    image = Image.fromarray(_lettered(plate))
    pdf, page = (None, None) if dest_pdf is None else plate_pdf(frames, caption=caption, config=config, **kw)
    dpi = config.page.dpi
    # PNG and PDF are one output: both are written to temporaries before either replaces an
    # earlier file, so an interrupt or a failure while writing the PDF keeps the earlier PNG too.
    with atomic_file(dest_png, force=force) as tmp_png:
        image.save(tmp_png, format="PNG", dpi=(dpi, dpi), optimize=False)
        if dest_pdf is not None:
            with atomic_file(dest_pdf, force=force) as tmp_pdf:
                tmp_pdf.write_bytes(pdf)
    layout = plate.layout
    return PlateInfo(
        dest_png, dest_pdf, layout.width, layout.height, layout.cols, layout.rows, len(layout.cells), page
    )
