"""One-page PDFs of plates and contact sheets: lossless pictures, vector lettering, paper sizes.

The page holds the plate's picture (everything but its lettering) as one
8-bit RGB image, compressed losslessly (Flate, PNG "up" predictor), and the
lettering as real text in Helvetica (one of the PDF's standard fonts, so
nothing is embedded and text stays selectable and sharp at any zoom).

Paper: ``'a4'``, ``'letter'``, ``'a3'`` (portrait or landscape), or ``'fit'``
(the page is the picture's size at the chosen dpi). On a paper size the
picture is rendered to fill the printable area at ``dpi`` (see
:func:`printable_px`), centred, the margins in the plate's paper colour.

Text widths are measured with Liberation Sans, which has Helvetica's
metrics (DejaVu Sans, wider, when it is absent).
"""

from __future__ import annotations

import dataclasses
import zlib
from collections.abc import Sequence
from functools import lru_cache
from typing import ClassVar

import numpy as np

__all__ = ["PAPERS", "ORIENTATIONS", "PageConfig", "page_size_pt", "printable_px", "pdf_bytes"]

MM_PT = 72.0 / 25.4
#: Paper sizes (width, height) in points, portrait.
PAPERS = {"a4": (210 * MM_PT, 297 * MM_PT), "letter": (612.0, 792.0), "a3": (297 * MM_PT, 420 * MM_PT)}
ORIENTATIONS = ("auto", "portrait", "landscape")
ASCENT = 0.8  # top of a line to its baseline, as a fraction of the font size (PIL's "la" anchor)


@dataclasses.dataclass(frozen=True)
class PageConfig:
    """The PDF page.

    Attributes
    ----------
    paper : {'a4', 'letter', 'a3', 'fit'}
    orientation : {'auto', 'portrait', 'landscape'}
        ``auto``: the one the picture fills more of.
    dpi : int
        Pixels per inch of the picture on paper.
    margin_mm : float
        Margin on every side (paper sizes only).
    """

    paper: str = "a4"
    orientation: str = "auto"
    dpi: int = 300
    margin_mm: float = 10.0

    #: Papers named (``fit``: the page is the picture's own size) and the dpi allowed.
    PAPER_NAMES: ClassVar[tuple] = (*PAPERS, "fit")
    DPI_RANGE: ClassVar[tuple] = (36, 1200)

    def __post_init__(self):
        if self.paper not in self.PAPER_NAMES:
            raise ValueError(f"paper: expected one of {list(self.PAPER_NAMES)}, got {self.paper!r}")
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"orientation: expected one of {list(ORIENTATIONS)}, got {self.orientation!r}")
        lo, hi = self.DPI_RANGE
        if not lo <= self.dpi <= hi:
            raise ValueError(f"dpi: must be in {lo}..{hi}, got {self.dpi!r}")
        if not 0 <= self.margin_mm <= 50:
            raise ValueError(f"margin_mm: must be in 0..50, got {self.margin_mm!r}")


def page_size_pt(paper: str, orientation: str) -> tuple[float, float]:
    """(width, height) of a paper in points, turned to ``orientation`` ('portrait'/'landscape').

    Examples
    --------
    >>> [round(v) for v in page_size_pt('a4', 'landscape')]
    [842, 595]
    """
    w, h = PAPERS[paper]
    return (h, w) if orientation == "landscape" else (w, h)


def printable_px(page: PageConfig, orientation: str) -> tuple[int, int]:
    """(width, height) in pixels at ``page.dpi`` of the area inside the margins."""
    w, h = page_size_pt(page.paper, orientation)
    m = page.margin_mm * MM_PT
    return int((w - 2 * m) * page.dpi / 72.0), int((h - 2 * m) * page.dpi / 72.0)


@lru_cache(maxsize=32)
def _measure_font(size: int, bold: bool):
    from PIL import ImageFont

    names = (
        ["LiberationSans-Bold.ttf", "DejaVuSans-Bold.ttf"]
        if bold
        else ["LiberationSans-Regular.ttf", "DejaVuSans.ttf"]
    )
    for name in names:
        for folder in ("/usr/share/fonts/truetype/liberation/", "/usr/share/fonts/truetype/dejavu/", ""):
            try:
                return ImageFont.truetype(folder + name, size)
            except OSError:
                continue
    return ImageFont.load_default(size=size)


def text_width(text: str, size: float, bold: bool = False) -> float:
    """Width of ``text`` in Helvetica at ``size`` (same units as ``size``)."""
    font = _measure_font(100, bold)
    return font.getlength(text) * size / 100.0


def _pdf_string(text: str) -> bytes:
    raw = text.encode("cp1252", errors="replace")
    return b"(" + raw.replace(b"\\", b"\\\\").replace(b"(", b"\\(").replace(b")", b"\\)") + b")"


def _image_stream(image: np.ndarray) -> bytes:
    """Flate data of an (H, W, 3) uint8 image with the PNG "up" predictor on every row."""
    rows = image.reshape(image.shape[0], -1)
    up = rows.copy()
    up[1:] -= rows[:-1]  # uint8 arithmetic wraps modulo 256, as the predictor wants
    filtered = np.concatenate([np.full((rows.shape[0], 1), 2, np.uint8), up], axis=1)
    return zlib.compress(filtered.tobytes(), 6)


def _colour(rgb) -> bytes:
    return " ".join(f"{c / 255.0:.4f}" for c in rgb).encode()


def pdf_bytes(
    image: np.ndarray,
    texts: Sequence,
    *,
    page_pt: tuple[float, float],
    scale_pt: float,
    paper_colour=(255, 255, 255),
) -> bytes:
    """A one-page PDF: ``image`` centred on the page, ``texts`` over it in Helvetica.

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
        The picture, without lettering.
    texts : sequence of PlateText
        Lettering in the picture's pixel coordinates (top-left origin).
    page_pt : (float, float)
        Page width and height in points.
    scale_pt : float
        Points per picture pixel (72 / dpi).
    paper_colour : tuple of 3 int
        Colour of the page around the picture.

    Returns
    -------
    bytes
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image: expected (H, W, 3) uint8, got {image.shape!r} {image.dtype}")
    h, w = image.shape[:2]
    pw, ph = page_pt
    x0, y0 = (pw - w * scale_pt) / 2.0, (ph - h * scale_pt) / 2.0
    top = y0 + h * scale_pt
    ops = [
        _colour(paper_colour) + b" rg 0 0 %.3f %.3f re f" % (pw, ph),
        b"q %.4f 0 0 %.4f %.4f %.4f cm /Im0 Do Q" % (w * scale_pt, h * scale_pt, x0, y0),
    ]
    for t in texts:
        size = t.size * scale_pt
        width = text_width(t.text, size, t.bold)
        x = x0 + t.x * scale_pt - (width if t.align == "right" else 0.0)
        y = top - (t.y + ASCENT * t.size) * scale_pt
        font = b"/F2" if t.bold else b"/F1"
        ops.append(
            b"BT " + font + b" %.3f Tf " % size + _colour(t.fill) + b" rg %.3f %.3f Td " % (x, y)
            + _pdf_string(t.text) + b" Tj ET"
        )  # fmt: skip
    content = b"\n".join(ops)
    data = _image_stream(image)
    objects = [
        b"<< /Type /Catalog /Pages 2 0 R >>",
        b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
        b"<< /Type /Page /Parent 2 0 R /MediaBox [0 0 %.3f %.3f] /Contents 4 0 R "
        b"/Resources << /XObject << /Im0 5 0 R >> /Font << /F1 6 0 R /F2 7 0 R >> >> >>" % (pw, ph),
        b"<< /Length %d >>\nstream\n" % len(content) + content + b"\nendstream",
        b"<< /Type /XObject /Subtype /Image /Width %d /Height %d /ColorSpace /DeviceRGB "
        b"/BitsPerComponent 8 /Filter /FlateDecode "
        b"/DecodeParms << /Predictor 12 /Colors 3 /BitsPerComponent 8 /Columns %d >> /Length %d >>\nstream\n"
        % (w, h, w, len(data))
        + data
        + b"\nendstream",
        b"<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>",
        b"<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica-Bold /Encoding /WinAnsiEncoding >>",
    ]
    out = bytearray(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
    offsets = []
    for k, body in enumerate(objects, start=1):
        offsets.append(len(out))
        out += b"%d 0 obj\n" % k + body + b"\nendobj\n"
    xref = len(out)
    out += b"xref\n0 %d\n0000000000 65535 f \n" % (len(objects) + 1)
    out += b"".join(b"%010d 00000 n \n" % o for o in offsets)
    out += b"trailer\n<< /Size %d /Root 1 0 R >>\nstartxref\n%d\n%%%%EOF\n" % (len(objects) + 1, xref)
    return bytes(out)
