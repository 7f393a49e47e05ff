"""Looping GIFs: true frame rate, one palette, optional transparency.

Three things make a loop GIF look right:

- **Timing.** GIF delays are whole centiseconds. Rounding each delay on its
  own drifts (30 fps would play at 33.3 fps with 30 ms delays); instead the
  frame *start times* are rounded, so the delays alternate (30 fps: 30, 40,
  30 ms, ...) and a cycle lasts its true duration to within 10 ms.
- **One palette.** A palette per frame makes colours flicker as the loop
  plays. The palette is made once from frames sampled over the whole loop
  and written as the file's single global colour table.
- **Transparency.** With a transparent background, pixels with alpha under a
  threshold use a reserved palette index, and every frame is disposed to the
  background (disposal 2) so the moving subject leaves no trail.
"""

from __future__ import annotations

import concurrent.futures
import math
import struct
import threading
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import BadOption
from ..fsutil import atomic_file
from ._image import capped_size, check_rgba, resize_rgba
from .background import Background, compose_background, resolve_background

__all__ = ["GifInfo", "GifStructure", "gif_delays_ms", "write_gif", "inspect_gif"]

_MAX_PALETTE_SAMPLES = 400_000
_MAX_PALETTE_FRAMES = 32


@dataclass(frozen=True)
class GifInfo:
    """What :func:`write_gif` wrote.

    Attributes
    ----------
    path : Path
    n_frames : int
        Frames in the file (identical consecutive frames are merged by the
        encoder, their delays added).
    delays_ms : tuple of int
        Delay of each frame in milliseconds (multiples of 10).
    size_bytes : int
    width, height : int
    """

    path: Path
    n_frames: int
    delays_ms: tuple
    size_bytes: int
    width: int
    height: int

    @property
    def duration_s(self) -> float:
        """Duration of one pass through the loop, in seconds."""
        return sum(self.delays_ms) / 1000.0


@dataclass(frozen=True)
class GifStructure:
    """The block structure of a GIF file, read without decoding pixels.

    Attributes
    ----------
    width, height : int
        Logical screen size.
    n_frames : int
    delays_ms : tuple of int
    loop_count : int or None
        From the NETSCAPE2.0 extension: 0 = forever; None = no extension (plays once).
    global_palette_size : int
        Entries in the global colour table (0 when absent).
    local_palettes : int
        Number of frames that carry their own colour table.
    disposals : tuple of int
    transparent_indices : tuple of (int or None)
    """

    width: int
    height: int
    n_frames: int
    delays_ms: tuple
    loop_count: int | None
    global_palette_size: int
    local_palettes: int
    disposals: tuple
    transparent_indices: tuple


#: Longest delay a GIF frame can hold: 16 bits of centiseconds.
MAX_DELAY_CS = 65535


def gif_delays_ms(n_frames: int, fps: float) -> list[int]:
    """Per-frame GIF delays (ms, multiples of 10) that keep ``fps`` over the loop.

    Frame k starts at ``round(k * 100 / fps)`` centiseconds; the delays are
    the differences, so their sum is the loop's true duration rounded to 10 ms.

    Parameters
    ----------
    n_frames : int
    fps : float

    Returns
    -------
    list of int

    Examples
    --------
    >>> gif_delays_ms(6, 30)
    [30, 40, 30, 30, 40, 30]
    >>> sum(gif_delays_ms(41, 30))
    1370
    """
    if n_frames < 0:
        raise ValueError(f"n_frames: must be >= 0, got {n_frames!r}")
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")
    if 100.0 / fps > MAX_DELAY_CS:
        # the format stores a delay in 16 bits of centiseconds: a longer one would wrap round
        raise BadOption(
            f"a GIF frame lasts at most {MAX_DELAY_CS / 100:g} s; {fps:g} fps asks {1 / fps:g} s "
            "(use a smaller --every or a movie)"
        )
    starts = [math.floor(k * 100.0 / fps + 0.5) for k in range(n_frames + 1)]
    return [10 * (b - a) for a, b in zip(starts[:-1], starts[1:])]


def _sample_pixels(frames: list[np.ndarray], masks: list[np.ndarray] | None) -> np.ndarray:
    """(N, 3) uint8 pixels sampled from frames spread over the loop (opaque ones only)."""
    n = len(frames)
    picks = np.unique(np.linspace(0, n - 1, min(n, _MAX_PALETTE_FRAMES)).round().astype(int))
    chunks = []
    for i in picks:
        rgb = frames[i][..., :3].reshape(-1, 3)
        if masks is not None:
            rgb = rgb[masks[i].reshape(-1)]
        chunks.append(rgb)
    pixels = np.concatenate(chunks) if chunks else np.zeros((0, 3), np.uint8)
    if len(pixels) > _MAX_PALETTE_SAMPLES:
        rng = np.random.default_rng(0)
        pixels = pixels[rng.choice(len(pixels), _MAX_PALETTE_SAMPLES, replace=False)]
    return pixels


class _StreamedSample:
    """:func:`_sample_pixels`'s exact pixels for `n` opaque frames of ``hw`` pixels, gathered as they arrive.

    The frames it picks and, past ``_MAX_PALETTE_SAMPLES``, the random
    choice among their pixels depend only on `n` and ``hw``; the choice is
    drawn in a thread while the frames are being made, and each picked
    frame's share taken when it comes, so that the palette need not wait
    for them after the last frame.
    """

    def __init__(self, n: int, hw: int, pool):
        self.n, self.hw = n, hw
        self.picks = np.unique(np.linspace(0, n - 1, min(n, _MAX_PALETTE_FRAMES)).round().astype(int))
        self._slot = {int(k): j for j, k in enumerate(self.picks)}
        self._plan = pool.submit(self._draw)
        self._waiting: list[tuple[int, np.ndarray]] = []
        self.pixels: np.ndarray | None = None

    def _draw(self):
        total = len(self.picks) * self.hw
        if total <= _MAX_PALETTE_SAMPLES:
            return None
        rng = np.random.default_rng(0)
        idx = rng.choice(total, _MAX_PALETTE_SAMPLES, replace=False)
        slot = (idx // self.hw).astype(np.uint8)  # at most _MAX_PALETTE_FRAMES: numpy's radix sort
        order = np.argsort(slot, kind="stable")
        bounds = np.searchsorted(slot[order], np.arange(len(self.picks) + 1))
        return [
            (order[bounds[j] : bounds[j + 1]], idx[order[bounds[j] : bounds[j + 1]]] - j * self.hw)
            for j in range(len(self.picks))
        ]

    def add(self, k: int, rgb: np.ndarray) -> None:
        """Frame `k` (0-based, ``(h, w, 3)``) has arrived."""
        j = self._slot.get(k)
        if j is not None:
            self._waiting.append((j, rgb))
        if self._plan.done():
            self._take()

    def _take(self) -> None:
        plan = self._plan.result()
        if self.pixels is None:
            total = len(self.picks) * self.hw
            self.pixels = np.empty((min(total, _MAX_PALETTE_SAMPLES), 3), np.uint8)
        for j, rgb in self._waiting:
            flat = rgb.reshape(-1, 3)
            if plan is None:
                self.pixels[j * self.hw : (j + 1) * self.hw] = flat
            else:
                where, offsets = plan[j]
                self.pixels[where] = flat[offsets]
        self._waiting.clear()

    def result(self) -> np.ndarray:
        """The sample, once all `n` frames have been added."""
        self._take()
        return self.pixels


def _global_palette(pixels: np.ndarray, colors: int) -> np.ndarray:
    """(n, 3) uint8 distinct palette colours (n <= colors) for the sampled pixels."""
    from PIL import Image

    if len(pixels) == 0:
        return np.zeros((1, 3), np.uint8)
    strip = Image.fromarray(np.ascontiguousarray(pixels.reshape(1, -1, 3)))
    q = strip.quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    used = np.flatnonzero(np.bincount(np.asarray(q).reshape(-1), minlength=256))
    pal = np.asarray(q.getpalette()[: 3 * (int(used.max()) + 1)], np.uint8).reshape(-1, 3)[used]
    _, first = np.unique(pal, axis=0, return_index=True)
    return pal[np.sort(first)]


def _over_colour_lut(colour: tuple) -> np.ndarray:
    """``(3, 256, 256)`` uint8: channel c of a pixel of value v and alpha a over `colour`, at ``[c, a, v]``.

    Made with :func:`~videoloop.export.background.compose_background`'s own
    float32 arithmetic on every (alpha, value) pair, so a lookup gives its
    bytes exactly (tested), in a fraction of the time of the float maths.
    """
    a = np.arange(256, dtype=np.uint8)[:, None, None]
    v = np.arange(256, dtype=np.uint8)[None, :, None]
    alpha = a.astype(np.float32) * (1.0 / 255.0)
    under = np.asarray(colour, np.float32).reshape(1, 1, 3)
    out = v.astype(np.float32) * alpha + under * (1.0 - alpha)
    return np.ascontiguousarray(np.clip(out + 0.5, 0, 255).astype(np.uint8).transpose(2, 0, 1))


def _over_colour(rgba: np.ndarray, lut: np.ndarray, under: np.ndarray | None = None) -> np.ndarray:
    """``compose_background(rgba, colour)`` through :func:`_over_colour_lut`'s table: ``(h, w, 3)`` uint8.

    An opaque pixel is its own colour and a clear one the background's (the
    table's rows 255 and 0), so only the partly transparent ones are looked
    up. ``under``, an ``(h, w, 3)`` image of the background colour, may be
    given to save making it again for each frame.
    """
    import cv2

    a = cv2.extractChannel(rgba, 3)
    out = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)
    if under is None:
        under = np.empty_like(out)
        under[...] = lut[:, 0, 0]
    cv2.copyTo(under, cv2.compare(a, 0, cv2.CMP_EQ), out)
    part = np.flatnonzero(cv2.inRange(a, 1, 254).reshape(-1))
    if part.size:
        index = a.reshape(-1)[part].astype(np.intp) << 8
        rgb, flat = rgba.reshape(-1, 4), out.reshape(-1, 3)
        for c in range(3):
            flat[part, c] = lut[c].reshape(-1)[index + rgb[part, c]]
    return out


def _key_colour(palette: np.ndarray) -> np.ndarray:
    """A colour not in ``palette`` to reserve for transparent pixels."""
    taken = {tuple(c) for c in palette.tolist()}
    for cand in [(255, 0, 255), (0, 255, 0), (1, 2, 3)]:
        if cand not in taken:
            return np.asarray(cand, np.uint8)
    for v in range(256**3):  # pragma: no cover - a palette holds at most 255 colours
        cand = (v >> 16, (v >> 8) & 255, v & 255)
        if cand not in taken:
            return np.asarray(cand, np.uint8)
    raise AssertionError("unreachable")  # pragma: no cover


def _index_frame(rgb: np.ndarray, palette_image) -> np.ndarray:
    from PIL import Image

    q = Image.fromarray(np.ascontiguousarray(rgb)).quantize(palette=palette_image, dither=Image.Dither.NONE)
    return np.asarray(q, dtype=np.uint8)


def write_gif(
    frames_rgba: Iterable[np.ndarray],
    dest,
    *,
    fps: float,
    background: Background = "transparent",
    max_size: int | None = None,
    alpha_threshold: float = 0.5,
    colors: int = 255,
    force: bool = False,
    n_frames: int | None = None,
) -> GifInfo:
    """Write frames as a GIF that loops forever at their true rate with one palette.

    Parameters
    ----------
    frames_rgba : iterable of (h, w, 4) ndarray of uint8
        Straight-alpha frames, all the same size. They are held in memory
        (after ``max_size`` scaling), since the palette is made from the whole loop.
    dest : str or Path
    fps : float
        Rate of the loop; the delays alternate to keep it exactly (see
        :func:`gif_delays_ms`).
    background : {'transparent'} or '#rrggbb' or (r, g, b) or (H, W, 3) ndarray of uint8 or path
        ``'transparent'`` keeps the alpha (pixels with alpha under
        ``alpha_threshold`` become transparent, frames disposed to the
        background); otherwise frames are laid over it.
    max_size : int, optional
        Cap on the longer side in pixels (frames are scaled down, never up).
    alpha_threshold : float
        In (0, 1]: alpha at or above it is opaque in a transparent GIF.
    colors : int
        Palette size, 2..256 (one entry is reserved when transparent).
    force : bool
        Replace an existing ``dest``.
    n_frames : int, optional
        How many frames `frames_rgba` holds, when it is an iterator (a
        sequence's length is used by itself). Speed only: over a plain
        background the palette's sample is then taken as the frames arrive,
        and the palette made as soon as the last one is in; a different
        count gives the same file, only later.

    Returns
    -------
    GifInfo

    Raises
    ------
    ValueError
        Bad frames or options.
    OutputRefused
        ``dest`` exists without ``force`` or cannot be written.

    Warns
    -----
    UserWarning
        When some delays are under 20 ms (``fps`` over 50): browsers play
        such frames at 100 ms; thin the loop (``every=2``) instead.
    """
    from PIL import Image

    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")
    if not 0 < alpha_threshold <= 1:
        raise ValueError(f"alpha_threshold: must be in (0, 1], got {alpha_threshold!r}")
    if max_size is not None and max_size < 1:
        raise ValueError(f"max_size: must be a positive number of pixels, got {max_size!r}")
    if not 2 <= colors <= 256:
        raise ValueError(f"colors: must be in 2..256, got {colors!r}")
    bg = resolve_background(background)
    transparent = isinstance(bg, str)
    # a plain colour is laid under each frame by table lookup (the same bytes, faster)
    lut = _over_colour_lut(bg) if isinstance(bg, tuple) else None

    if n_frames is None and hasattr(frames_rgba, "__len__"):
        n_frames = len(frames_rgba)
    with concurrent.futures.ThreadPoolExecutor(2, thread_name_prefix="videoloop-gif") as pool:
        frames: list[np.ndarray] = []
        sample = under = None
        size = None
        for k, frame in enumerate(frames_rgba):
            rgba = check_rgba(frame)
            if size is None:
                size = rgba.shape[:2]
                out_h, out_w = capped_size(*size, max_size)
                if not transparent and n_frames:
                    sample = _StreamedSample(n_frames, out_h * out_w, pool)
            elif rgba.shape[:2] != size:
                raise ValueError(
                    f"frames_rgba: frame {k} is {rgba.shape[1]}x{rgba.shape[0]}, the first was "
                    f"{size[1]}x{size[0]}; all frames must be the same size"
                )
            rgba = resize_rgba(rgba, out_h, out_w)
            if transparent:
                frames.append(rgba)
            else:
                if lut is None:
                    frames.append(compose_background(rgba, bg))
                else:
                    if under is None:
                        under = np.empty((out_h, out_w, 3), np.uint8)
                        under[...] = bg
                    frames.append(_over_colour(rgba, lut, under))
                if sample is not None:
                    sample.add(k, frames[-1])
        if not frames:
            raise ValueError("frames_rgba: no frames given")

        threshold = min(255, max(1, math.ceil(alpha_threshold * 255 - 1e-9)))
        masks = [f[..., 3] >= threshold for f in frames] if transparent else None
        n_colours = colors - 1 if transparent else colors
        if sample is not None and len(frames) == n_frames:
            pixels = sample.result()
        else:
            pixels = _sample_pixels(frames, masks)
        palette = _global_palette(pixels, min(n_colours, 256))
        key = len(palette)
        full = np.concatenate([palette, _key_colour(palette)[None]]) if transparent else palette
        full_bytes = full.tobytes()
        own = threading.local()

        def indexed(k: int):
            # Pillow maps to the palette without the GIL: two frames at a time, each thread with
            # its own copy of the palette (Pillow keeps its colour cache in it)
            if not hasattr(own, "palette"):
                own.palette = Image.new("P", (1, 1))
                own.palette.putpalette(palette.tobytes())
            idx = _index_frame(frames[k][..., :3], own.palette)
            if transparent:
                idx = np.where(masks[k], idx, np.uint8(key))
            im = Image.frombytes("P", (out_w, out_h), np.ascontiguousarray(idx).tobytes())
            im.putpalette(full_bytes)
            return im

        delays = gif_delays_ms(len(frames), fps)
        if min(delays) < 20:
            warnings.warn(
                f"GIF at {fps:g} fps needs delays under 20 ms, which browsers play at 100 ms; "
                f"thin the loop (every=2) for a GIF that plays at the right speed",
                UserWarning,
                stacklevel=2,
            )
        # Pillow takes each frame as it is mapped (the next ones are mapped meanwhile)
        images = iter(pool.map(indexed, range(len(frames))))
        options = dict(
            save_all=True,
            append_images=images,
            duration=delays,
            loop=0,
            palette=full_bytes,
            optimize=False,
        )
        if transparent:
            options.update(transparency=key, disposal=2, background=key)
        else:
            options.update(disposal=1)
        dest = Path(dest)
        with atomic_file(dest, force=force) as tmp:
            next(images).save(tmp, format="GIF", **options)
    frames.clear()
    found = inspect_gif(dest)
    return GifInfo(
        path=dest,
        n_frames=found.n_frames,
        delays_ms=found.delays_ms,
        size_bytes=dest.stat().st_size,
        width=found.width,
        height=found.height,
    )


def _skip_sub_blocks(data: bytes, pos: int) -> int:
    while True:
        n = data[pos]
        pos += 1
        if n == 0:
            return pos
        pos += n


def inspect_gif(path) -> GifStructure:
    """Read a GIF's block structure (frames, delays, loop flag, palettes) without decoding.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    GifStructure

    Raises
    ------
    ValueError
        When the file is not a well-formed GIF.
    """
    data = Path(path).read_bytes()
    if data[:6] not in (b"GIF87a", b"GIF89a"):
        raise ValueError(f"path: {path!s} is not a GIF")
    try:
        width, height, packed = struct.unpack_from("<HHB", data, 6)
        pos = 13
        global_size = 0
        if packed & 0x80:
            global_size = 2 ** ((packed & 7) + 1)
            pos += 3 * global_size
        n_frames = local = 0
        delays: list[int] = []
        disposals: list[int] = []
        transparent: list[int | None] = []
        loop_count = None
        pending = (0, 0, None)
        while True:
            block = data[pos]
            if block == 0x3B:
                break
            if block == 0x21:
                label = data[pos + 1]
                if label == 0xF9:
                    flags, delay_cs, t_index = struct.unpack_from("<BHB", data, pos + 3)
                    pending = (delay_cs * 10, (flags >> 2) & 7, t_index if flags & 1 else None)
                elif label == 0xFF and data[pos + 3 : pos + 14] == b"NETSCAPE2.0":
                    loop_count = struct.unpack_from("<H", data, pos + 16)[0]
                pos = _skip_sub_blocks(data, pos + 2)
            elif block == 0x2C:
                image_packed = data[pos + 9]
                pos += 10
                if image_packed & 0x80:
                    local += 1
                    pos += 3 * 2 ** ((image_packed & 7) + 1)
                pos = _skip_sub_blocks(data, pos + 1)
                n_frames += 1
                delays.append(pending[0])
                disposals.append(pending[1])
                transparent.append(pending[2])
                pending = (0, 0, None)
            else:
                raise ValueError(f"path: {path!s}: unknown GIF block 0x{block:02x} at byte {pos}")
    except (IndexError, struct.error) as err:
        raise ValueError(f"path: {path!s} is a truncated GIF") from err
    return GifStructure(
        width=width,
        height=height,
        n_frames=n_frames,
        delays_ms=tuple(delays),
        loop_count=loop_count,
        global_palette_size=global_size,
        local_palettes=local,
        disposals=tuple(disposals),
        transparent_indices=tuple(transparent),
    )
