"""The report's pictures, drawn with Pillow: heat maps and the factor-loadings plane.

Heat maps follow the paper's figures: strong perceptions dark (sequential,
0-2), differences on a diverging blue-white-red scale; the intended style's
cell is outlined (the paper underlines it); each cell shows its mean and, when
there is one, its interval.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

__all__ = ["heatmap_image", "loadings_image"]

_SEQ = np.array([[247, 251, 255], [198, 219, 239], [107, 174, 214], [33, 113, 181], [8, 48, 107]], np.float64)
_DIV = np.array(
    [[33, 102, 172], [146, 197, 222], [247, 247, 247], [244, 165, 130], [178, 24, 43]], np.float64
)


def _font(size: int, bold: bool = False):
    from PIL import ImageFont

    names = ["DejaVuSans-Bold.ttf"] if bold else ["DejaVuSans.ttf"]
    for name in names + ["LiberationSans-Regular.ttf"]:
        for folder in ("", "/usr/share/fonts/truetype/dejavu/", "/usr/share/fonts/truetype/liberation/"):
            try:
                return ImageFont.truetype(folder + name, size)
            except OSError:
                continue
    return ImageFont.load_default(size=size)


def _colour(t: float, ramp: np.ndarray) -> tuple:
    t = min(max(t, 0.0), 1.0) * (len(ramp) - 1)
    i = min(int(t), len(ramp) - 2)
    c = ramp[i] + (ramp[i + 1] - ramp[i]) * (t - i)
    return tuple(int(round(x)) for x in c)


def heatmap_image(
    values: np.ndarray,
    *,
    rows,
    cols,
    title: str,
    vmin: float,
    vmax: float,
    diverging: bool = False,
    marked: np.ndarray | None = None,
    low: np.ndarray | None = None,
    high: np.ndarray | None = None,
    stars: np.ndarray | None = None,
    note: str = "",
) -> Image.Image:
    """A labelled heat map.

    Parameters
    ----------
    values : (R, C) ndarray of float64
        NaN cells are drawn hatched grey.
    rows, cols : sequence of str
    vmin, vmax : float
        The colour scale's ends.
    diverging : bool
        Blue-white-red around the middle instead of light-to-dark.
    marked : (R, C) ndarray of bool, optional
        Cells to outline (the intended style).
    low, high : (R, C) ndarray of float64, optional
        Interval shown under each mean.
    stars : (R, C) ndarray of bool, optional
        Cells marked with ``*`` (a significant difference).

    Returns
    -------
    PIL.Image.Image
        RGB.
    """
    values = np.asarray(values, np.float64)
    R, C = values.shape
    f, fb, fs = _font(15), _font(17, True), _font(11)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    row_w = int(max([probe.textlength(r, font=f) for r in rows] + [40])) + 16
    col_h = int(max([probe.textlength(c, font=f) for c in cols] + [40])) + 16
    cw, ch = 78, 48 if low is not None else 36
    top = 46 + col_h
    W = max(row_w + C * cw + 20, 360, int(probe.textlength(title, font=fb)) + 24)
    if note:
        W = max(W, row_w + 215 + int(probe.textlength(note, font=fs)) + 12)
    H = top + R * ch + 64
    img = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(img)
    d.text((12, 12), title, fill="black", font=fb)
    ramp = _DIV if diverging else _SEQ
    for j, name in enumerate(cols):  # column labels, rotated
        label = Image.new("RGBA", (col_h, cw), (255, 255, 255, 0))
        ImageDraw.Draw(label).text((4, cw / 2 - 9), name, fill="black", font=f)
        label = label.rotate(90, expand=True)
        img.paste(label, (row_w + j * cw, 46), label)
    for i, name in enumerate(rows):
        d.text(
            (row_w - 8 - probe.textlength(name, font=f), top + i * ch + ch / 2 - 9),
            name,
            fill="black",
            font=f,
        )
    for i in range(R):
        for j in range(C):
            x0, y0 = row_w + j * cw, top + i * ch
            v = values[i, j]
            if np.isnan(v):
                d.rectangle([x0, y0, x0 + cw, y0 + ch], fill=(225, 225, 225))
                for k in range(-ch, cw, 8):
                    d.line(
                        [x0 + max(k, 0), y0 + max(-k, 0), x0 + min(k + ch, cw), y0 + min(cw - k, ch)],
                        fill=(200,) * 3,
                    )
                continue
            fill = _colour((v - vmin) / (vmax - vmin), ramp)
            d.rectangle([x0, y0, x0 + cw, y0 + ch], fill=fill)
            dark = 0.299 * fill[0] + 0.587 * fill[1] + 0.114 * fill[2] < 128
            ink = "white" if dark else "black"
            text = f"{v:+.2f}" if diverging else f"{v:.2f}"
            if stars is not None and stars[i, j]:
                text += "*"
            tw = probe.textlength(text, font=f)
            d.text(
                (x0 + (cw - tw) / 2, y0 + 4 if low is not None else y0 + ch / 2 - 9), text, fill=ink, font=f
            )
            if low is not None and not np.isnan(low[i, j]):
                ci = f"{low[i, j]:.2f}..{high[i, j]:.2f}"
                d.text((x0 + (cw - probe.textlength(ci, font=fs)) / 2, y0 + 27), ci, fill=ink, font=fs)
            if marked is not None and marked[i, j]:
                d.rectangle([x0 + 2, y0 + 2, x0 + cw - 2, y0 + ch - 2], outline=(240, 160, 0), width=3)
    d.rectangle([row_w, top, row_w + C * cw, top + R * ch], outline=(90, 90, 90))
    # colour bar
    bx, by = row_w, top + R * ch + 16
    for k in range(200):
        d.line([bx + k, by, bx + k, by + 10], fill=_colour(k / 199, ramp))
    d.text((bx, by + 13), f"{vmin:g}", fill="black", font=fs)
    d.text((bx + 200 - probe.textlength(f"{vmax:g}", font=fs), by + 13), f"{vmax:g}", fill="black", font=fs)
    if note:
        d.text((bx + 215, by - 2), note, fill=(70, 70, 70), font=fs)
    return img


def loadings_image(loadings: np.ndarray, poles, *, title: str, size: int = 560) -> Image.Image:
    """Each item's loadings on the first two factors, as points in the plane (the paper's Fig. 8).

    A bipolar item appears twice: its right pole at the loadings, its left pole
    opposite (the scale runs from one to the other through the origin).
    """
    L = np.asarray(loadings, np.float64)[:, :2]
    img = Image.new("RGB", (size, size + 40), "white")
    d = ImageDraw.Draw(img)
    f, fb, fs = _font(14), _font(17, True), _font(11)
    d.text((12, 10), title, fill="black", font=fb)
    m, top = 50, 40
    span = size - 2 * m

    def at(x, y):
        return m + (x + 1) / 2 * span, top + m + (1 - (y + 1) / 2) * span

    for k in np.linspace(-1, 1, 9):
        shade = (150, 150, 150) if abs(k) < 1e-9 else (230, 230, 230)
        d.line([at(k, -1), at(k, 1)], fill=shade)
        d.line([at(-1, k), at(1, k)], fill=shade)
    d.ellipse([*at(-1, 1), *at(1, -1)], outline=(200, 200, 200))
    for k in (-1, 1):
        d.text((at(k, -1)[0] - 6, at(k, -1)[1] + 4), f"{k:+d}", fill="black", font=fs)
        d.text((at(-1, k)[0] - 24, at(-1, k)[1] - 6), f"{k:+d}", fill="black", font=fs)
    d.text((at(1, -1)[0] - 60, at(1, -1)[1] + 18), "factor 1", fill="black", font=f)
    d.text((m - 40, top + 20), "factor 2", fill="black", font=f)
    for (x, y), (left, right) in zip(L, poles):
        if left:
            d.line([at(-x, -y), at(x, y)], fill=(180, 200, 230), width=2)
        for sx, name, colour in ((1, right, (178, 24, 43)), (-1, left, (33, 102, 172))):
            if not name:
                continue
            px, py = at(sx * x, sx * y)
            d.ellipse([px - 4, py - 4, px + 4, py + 4], fill=colour)
            ang = math.atan2(-(sx * y), sx * x)
            tw = d.textlength(name, font=f)
            tx = px + 8 * math.cos(ang) - (tw if math.cos(ang) < -0.2 else 0)
            tx = min(max(tx, 2), size - tw - 2)
            d.text((tx, py - 8 - 8 * math.sin(ang)), name, fill=colour, font=f)
    return img
