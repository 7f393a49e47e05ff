"""``similarity.png``: the filtered distance matrix as a heat map, with the loop marked.

Bright means similar. For short clips the whole matrix ``D'`` is drawn
(frame i down, frame j across); for long ones, the band that loops can use
(lag down, frame across). Unusable frames are hatched grey; the chosen loop
is a cyan square from its first to its last frame with a cross at its seam
``(stop + 1, start)``; alternatives are numbered orange rings. Below, the lag
profile shows the minima the period was chosen from.
"""

from __future__ import annotations

import cv2
import numpy as np
from PIL import Image, ImageDraw, ImageFont

__all__ = ["render_similarity_map", "tick_step", "wrap_text"]

_CYAN = (0, 220, 255)
_ORANGE = (255, 150, 40)
_GREY = (70, 70, 70)
_TEXT = (235, 235, 235)


def load_font(size: int):
    """Pillow's built-in scalable font (no font files needed on a fresh machine)."""
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType
        return ImageFont.load_default()


def _normalise(values: np.ndarray) -> np.ndarray:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return np.zeros(values.shape, np.float32)
    lo, hi = np.percentile(finite, [1, 99])
    if hi <= lo:
        hi = lo + 1e-6
    out = (values - lo) / (hi - lo)
    return np.clip(np.nan_to_num(out, nan=1.0), 0, 1).astype(np.float32)


def _colour(norm: np.ndarray, invalid: np.ndarray) -> np.ndarray:
    grey = ((1.0 - norm) * 255).astype(np.uint8)
    rgb = cv2.cvtColor(cv2.applyColorMap(grey, cv2.COLORMAP_MAGMA), cv2.COLOR_BGR2RGB)
    rgb[invalid] = _GREY
    return rgb


def render_similarity_map(result) -> np.ndarray:
    """Draw the heat map of a :class:`~videoloop.pipeline.LoopResult` (or a mocap one).

    Returns
    -------
    (H, W, 3) ndarray of uint8
    """
    track = getattr(result, "track", None)
    if track is not None:
        usable = np.asarray(track.usable, bool)
        first = int(result.frames[0])
    else:  # mocap: every pose is usable
        usable = np.ones(result.motion.n_frames, bool)
        first = 0
    if result.dp is not None:
        img, to_px, dense = _dense_image(result.dp, usable)
    else:
        img, to_px, dense = _band_image(result.dp_lags, usable)
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    font = load_font(13)
    loop = result.loop
    for k, alt in enumerate(result.selection.alternatives, 1):
        x, y = to_px(alt.start - first, alt.stop + 1 - first)
        draw.ellipse([x - 6, y - 6, x + 6, y + 6], outline=_ORANGE, width=2)
        draw.text((x + 7, y - 7), str(k), fill=_ORANGE, font=font)
    if loop is not None:
        s, e = loop.start - first, loop.stop - first
        if dense:
            x0, y0 = to_px(s, s)
            x1, y1 = to_px(e + 1, e + 1)
            draw.rectangle([x0, y0, x1, y1], outline=_CYAN, width=2)
        x, y = to_px(s, e + 1)
        draw.line([x - 8, y - 8, x + 8, y + 8], fill=_CYAN, width=3)
        draw.line([x - 8, y + 8, x + 8, y - 8], fill=_CYAN, width=3)
    body = _with_axes(np.asarray(pil), to_px, first=first, n=len(usable), dense=dense, result=result)
    caption = _caption(result, dense)
    profile = _profile_strip(result, body.shape[1])
    head = _text_strip(caption, body.shape[1], font)
    return np.vstack([head, body, profile])


_AXIS_LEFT, _AXIS_BOTTOM = 44, 30


def tick_step(span: int, *, target: int = 8) -> int:
    """A round step (1, 2, 5, 10, 20, 50, ...) giving about ``target`` ticks over ``span``.

    Examples
    --------
    >>> tick_step(11), tick_step(100), tick_step(354), tick_step(4000)
    (2, 20, 50, 500)
    """
    raw = max(1.0, span / max(1, target))
    base = 10 ** int(np.floor(np.log10(raw)))
    for m in (1, 2, 5, 10):
        if m * base >= raw - 1e-9:
            return int(m * base)
    return int(10 * base)


def _ticks(lo: int, hi: int) -> list[int]:
    step = tick_step(hi - lo)
    start = int(np.ceil(lo / step) * step)
    return list(range(start, hi + 1, step))


def _with_axes(body: np.ndarray, to_px, *, first: int, n: int, dense: bool, result) -> np.ndarray:
    """The heat map with frame ticks: source frames across (and down, or lags down for the band)."""
    h, w = body.shape[:2]
    pil = Image.new("RGB", (w + _AXIS_LEFT, h + _AXIS_BOTTOM), (20, 20, 20))
    pil.paste(Image.fromarray(body), (_AXIS_LEFT, 0))
    d = ImageDraw.Draw(pil)
    font = load_font(11)
    for frame in _ticks(first, first + n - 1):  # across: frame j (dense) or start frame (band)
        x, _ = to_px(frame - first, frame - first)
        x += _AXIS_LEFT
        d.line([x, h, x, h + 4], fill=_TEXT)
        label = str(frame)
        d.text((x - d.textlength(label, font=font) / 2, h + 6), label, fill=_TEXT, font=font)
    if dense:
        rows = [(frame, to_px(0, frame - first)[1]) for frame in _ticks(first, first + n - 1)]
    else:
        lags = result.dp_lags.shape[1]
        rows = [(lag, to_px(0, lag)[1]) for lag in _ticks(0, lags - 1)]
    for value, y in rows:
        d.line([_AXIS_LEFT - 4, y, _AXIS_LEFT, y], fill=_TEXT)
        label = str(value)
        top = min(max(0, y - 6), h - 12)  # the first and last labels stay inside the picture
        d.text((_AXIS_LEFT - 6 - d.textlength(label, font=font), top), label, fill=_TEXT, font=font)
    d.text((_AXIS_LEFT, h + 18), "frame" if dense else "start frame", fill=_TEXT, font=font)
    return np.asarray(pil)


def wrap_text(line: str, width: float, font) -> list[str]:
    """``line`` broken at spaces into lines no wider than ``width`` pixels (a longer word stays whole)."""
    words, out, current = line.split(" "), [], ""
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    for word in words:
        trial = word if not current else current + " " + word
        if current and probe.textlength(trial, font=font) > width:
            out.append(current)
            current = word
        else:
            current = trial
    out.append(current)
    return out


def _dense_image(dp: np.ndarray, usable: np.ndarray):
    n = dp.shape[0]
    cell = max(1, int(np.ceil(512 / n)))
    norm = _normalise(dp)
    invalid = ~np.isfinite(dp)
    img = _colour(norm, invalid)
    bad = ~usable
    hatch = (np.add.outer(np.arange(n), np.arange(n)) % 4) < 2
    mask = (bad[:, None] | bad[None, :]) & hatch
    img[mask] = (img[mask] * 0.4 + 90).astype(np.uint8)
    img = cv2.resize(img, (n * cell, n * cell), interpolation=cv2.INTER_NEAREST)

    def to_px(col, row):
        return (col + 0.5) * cell, (row + 0.5) * cell

    return img, to_px, True


def _band_image(lags: np.ndarray, usable: np.ndarray):
    n, width = lags.shape
    # frames across (pooled to at most 1600 columns), lags down
    pool = max(1, int(np.ceil(n / 1600)))
    cols = int(np.ceil(n / pool))
    padded = np.full((cols * pool, width), np.nan, np.float32)
    padded[:n] = lags
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            pooled = np.nanmin(padded.reshape(cols, pool, width), axis=1)
    norm = _normalise(pooled.T)
    img = _colour(norm, ~np.isfinite(pooled.T))
    ucols = np.zeros(cols * pool, bool)
    ucols[:n] = usable
    bad = ~ucols.reshape(cols, pool).all(axis=1)
    img[:, bad] = (img[:, bad] * 0.4 + 90).astype(np.uint8)
    cell = max(1, int(np.ceil(300 / width)))
    img = cv2.resize(img, (cols, width * cell), interpolation=cv2.INTER_NEAREST)

    def to_px(col, row):
        # col is start frame, row is stop+1: lag = row - col
        return col / pool + 0.5, (row - col + 0.5) * cell

    return img, to_px, False


def _caption(result, dense: bool) -> list[str]:
    loop = result.loop
    lines = [
        (
            "D' (filtered distances), frame i down, frame j across"
            if dense
            else "D' band: lag down, start frame across"
        )
        + "; bright = similar; grey = unusable frames",
    ]
    if loop is not None:
        lines.append(
            f"cyan: loop {loop.start}..{loop.stop} ({loop.length} frames), seam ratio "
            f"{loop.seam_ratio:.2f}{'' if result.good else ' (not good)'}; orange: alternatives"
        )
    return lines


def _text_strip(lines: list[str], width: int, font) -> np.ndarray:
    lines = [part for line in lines for part in wrap_text(line, width - 12, font)]
    h = 8 + 17 * len(lines)
    pil = Image.new("RGB", (width, h), (20, 20, 20))
    d = ImageDraw.Draw(pil)
    for k, line in enumerate(lines):
        d.text((6, 4 + 17 * k), line, fill=_TEXT, font=font)
    return np.asarray(pil)


def _profile_strip(result, width: int) -> np.ndarray:
    h = 120
    pil = Image.new("RGB", (width, h), (20, 20, 20))
    d = ImageDraw.Draw(pil)
    font = load_font(12)
    period = result.selection.period
    if period is None:
        d.text((6, 6), "no lag profile (clip too short for the length limits)", fill=_TEXT, font=font)
        return np.asarray(pil)
    prof = np.asarray(period.profile, np.float64)
    lags = np.flatnonzero(np.isfinite(prof))
    if lags.size < 2:
        return np.asarray(pil)
    lo, hi = lags[0], lags[-1]
    vmax = float(np.nanmax(prof)) or 1.0
    title = (
        f"lag profile (D' at each lag / ordinary step), lags {lo}..{hi}; cyan: cycle "
        f"{period.period_frames} frames"
    )
    title_lines = wrap_text(title, width - 12, font)[:2]
    x0, x1, y0, y1 = _AXIS_LEFT, width - 10, 9 + 13 * len(title_lines), h - 22

    def pt(lag, v):
        return x0 + (lag - lo) / max(1, hi - lo) * (x1 - x0), y1 - (v / vmax) * (y1 - y0)

    pts = [pt(lag, prof[lag]) for lag in lags]
    d.line(pts, fill=_TEXT, width=1)
    for m in period.minima:
        x, y = pt(m, prof[m])
        d.ellipse([x - 3, y - 3, x + 3, y + 3], outline=_ORANGE, width=2)
        d.text((x - 6, y + 4), str(m), fill=_ORANGE, font=font)
    x, _ = pt(period.period_frames, 0)
    d.line([x, y0, x, y1], fill=_CYAN, width=1)
    for k, part in enumerate(title_lines):
        d.text((6, 4 + 13 * k), part, fill=_TEXT, font=font)
    return np.asarray(pil)
