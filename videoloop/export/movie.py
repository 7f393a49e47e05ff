"""Loop movies: H.264 MP4 that everything plays, or alpha-keeping WebM / MOV.

The container is chosen by the file's suffix:

============  ==========================  =================  =============
suffix        codec                       pixel format       alpha
============  ==========================  =================  =============
``.mp4``      H.264 (libx264), CRF 18     yuv420p            no
``.webm``     VP9 (libvpx-vp9)            yuva420p/yuv420p   yes
``.mov``      ProRes (prores_ks)          yuva444p10le /     4444 when
                                          yuv422p10le        transparent
============  ==========================  =================  =============

MP4 is what QuickTime, browsers and editors play; its frames are padded to
even dimensions (yuv420p needs them) and laid over the background. With a
transparent background use ``.webm`` (VP9 with alpha, for the web) or
``.mov`` (ProRes 4444, for editing). The loop is repeated ``repeat`` times,
or as many frames as fill ``duration_s``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..fsutil import atomic_file
from ._image import capped_size, check_rgba, resize_rgba
from .background import Background, compose_background, resolve_background

__all__ = ["MovieInfo", "MOVIE_FORMATS", "movie_frame_count", "write_movie", "fps_fraction"]

#: suffix -> (codec, pix_fmt without alpha, pix_fmt with alpha or None)
MOVIE_FORMATS = {
    ".mp4": ("libx264", "yuv420p", None),
    ".webm": ("libvpx-vp9", "yuv420p", "yuva420p"),
    ".mov": ("prores_ks", "yuv422p10le", "yuva444p10le"),
}


@dataclasses.dataclass(frozen=True)
class MovieInfo:
    """What :func:`write_movie` wrote."""

    path: Path
    codec: str
    pix_fmt: str
    n_frames: int
    width: int
    height: int
    fps: float
    has_alpha: bool
    size_bytes: int

    @property
    def duration_s(self) -> float:
        return self.n_frames / self.fps


def fps_fraction(fps: float) -> Fraction:
    """An exact rational frame rate (29.97 -> 30000/1001).

    Examples
    --------
    >>> fps_fraction(29.97), fps_fraction(25)
    (Fraction(30000, 1001), Fraction(25, 1))
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")
    if abs(fps - round(fps)) < 1e-3:
        return Fraction(round(fps))
    ntsc = fps * 1.001
    if abs(ntsc - round(ntsc)) < 1e-2:
        return Fraction(round(ntsc) * 1000, 1001)
    return Fraction(fps).limit_denominator(1001)


def movie_frame_count(
    loop_frames: int, *, repeat: int | None = None, duration_s: float | None = None, fps: float
) -> int:
    """Frames in a movie of a loop repeated ``repeat`` times or filling ``duration_s``.

    Examples
    --------
    >>> movie_frame_count(24, repeat=3, fps=30), movie_frame_count(24, duration_s=2, fps=30)
    (72, 60)
    """
    if repeat is not None and duration_s is not None:
        raise ValueError("repeat/duration_s: give one, not both")
    if duration_s is not None:
        if not duration_s > 0:
            raise ValueError(f"duration_s: must be positive, got {duration_s!r}")
        return max(1, round(duration_s * fps))
    repeat = 1 if repeat is None else repeat
    if repeat < 1:
        raise ValueError(f"repeat: must be >= 1, got {repeat!r}")
    return loop_frames * repeat


def _even_pad(image: np.ndarray) -> np.ndarray:
    """Pad to even height and width: transparent for RGBA, the edge repeated for RGB."""
    import cv2

    h, w = image.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return image
    if image.shape[2] == 4:
        return cv2.copyMakeBorder(image, 0, h % 2, 0, w % 2, cv2.BORDER_CONSTANT, value=(0, 0, 0, 0))
    return cv2.copyMakeBorder(image, 0, h % 2, 0, w % 2, cv2.BORDER_REPLICATE)


def _codec_options(codec: str, *, crf: int | None, transparent: bool) -> dict:
    if codec == "libx264":
        return {"crf": str(18 if crf is None else crf), "preset": "medium"}
    if codec == "libvpx-vp9":
        return {
            "crf": str(30 if crf is None else crf),
            "b": "0",
            "row-mt": "1",
            "deadline": "good",
            "cpu-used": "4",
        }
    return {"profile": "4" if transparent else "3", "vendor": "apl0"}


def write_movie(
    frames_rgba: Iterable[np.ndarray],
    dest,
    *,
    fps: float,
    background: Background = "#000000",
    repeat: int | None = None,
    duration_s: float | None = None,
    max_size: int | None = None,
    crf: int | None = None,
    force: bool = False,
) -> MovieInfo:
    """Encode a loop as a movie, repeated or filling a duration.

    Parameters
    ----------
    frames_rgba : iterable of (h, w, 4) ndarray of uint8
        One cycle of the loop, all the same size; streamed (and kept in memory
        only when it is to be repeated).
    dest : str or Path
        ``.mp4``, ``.webm`` or ``.mov`` (see the module table).
    fps : float
    background : {'transparent'} or '#rrggbb' or (r, g, b) or (H, W, 3) ndarray of uint8 or path
        ``'transparent'`` keeps alpha (``.webm``/``.mov`` only).
    repeat : int, optional
        Times to play the loop (1 by default).
    duration_s : float, optional
        Fill this many seconds instead (the last cycle may be partial).
    max_size : int, optional
        Cap on the longer side in pixels.
    crf : int, optional
        Quality for H.264/VP9 (lower is better; default 18 / 30).
    force : bool

    Returns
    -------
    MovieInfo

    Raises
    ------
    ValueError
        Bad frames, an unknown suffix, or a transparent background for ``.mp4``.
    OutputRefused
    """
    import av

    dest = Path(dest)
    suffix = dest.suffix.lower()
    if suffix not in MOVIE_FORMATS:
        raise ValueError(f"dest: suffix must be one of {sorted(MOVIE_FORMATS)}, got {dest.name!r}")
    codec, plain_fmt, alpha_fmt = MOVIE_FORMATS[suffix]
    bg = resolve_background(background)
    transparent = isinstance(bg, str)
    if transparent and alpha_fmt is None:
        raise ValueError(
            f"background: {suffix} cannot keep alpha; write .webm (VP9 with alpha) or .mov "
            f"(ProRes 4444), or give a background colour or image"
        )
    if max_size is not None and max_size < 2:
        raise ValueError(f"max_size: must be >= 2 pixels, got {max_size!r}")
    rate = fps_fraction(fps)

    pix_fmt = alpha_fmt if transparent else plain_fmt
    src_fmt = "rgba" if transparent else "rgb24"
    if duration_s is not None:
        movie_frame_count(1, duration_s=duration_s, fps=float(rate))  # validate early
    elif repeat is not None and repeat < 1:
        raise ValueError(f"repeat: must be >= 1, got {repeat!r}")
    one_pass = duration_s is None and (repeat or 1) == 1

    def prepared():
        size = None
        for k, frame in enumerate(frames_rgba):
            rgba = check_rgba(frame)
            if size is None:
                size = rgba.shape[:2]
                out_h, out_w = capped_size(*size, max_size)
            elif rgba.shape[:2] != size:
                raise ValueError(f"frames_rgba: frame {k} differs in size from the first; all must match")
            rgba = resize_rgba(rgba, out_h, out_w)
            yield _even_pad(rgba if transparent else compose_background(rgba, bg))

    with atomic_file(dest, force=force) as tmp:
        container_options = {} if suffix == ".webm" else {"movflags": "+faststart"}
        with av.open(str(tmp), mode="w", format=suffix[1:], options=container_options) as out:
            stream = None
            cycle: list[np.ndarray] = []
            n_out = 0

            def encode(image):
                nonlocal stream
                if stream is None:
                    stream = out.add_stream(codec, rate=rate)
                    stream.height, stream.width = image.shape[:2]
                    stream.pix_fmt = pix_fmt
                    stream.options = _codec_options(codec, crf=crf, transparent=transparent)
                for packet in stream.encode(av.VideoFrame.from_ndarray(image, format=src_fmt)):
                    out.mux(packet)

            limit = (
                None if duration_s is None else movie_frame_count(1, duration_s=duration_s, fps=float(rate))
            )
            for image in prepared():  # the first pass streams
                if limit is not None and n_out >= limit:
                    break
                encode(image)
                n_out += 1
                if not one_pass:
                    cycle.append(image)
            if n_out == 0:
                raise ValueError("frames_rgba: no frames given")
            total = (
                n_out
                if one_pass
                else movie_frame_count(len(cycle), repeat=repeat, duration_s=duration_s, fps=float(rate))
            )
            while n_out < total:  # further passes repeat the cycle
                encode(cycle[n_out % len(cycle)])
                n_out += 1
            for packet in stream.encode():
                out.mux(packet)
            height, width = stream.height, stream.width
    return MovieInfo(
        dest, codec, pix_fmt, n_out, width, height, float(rate), transparent, dest.stat().st_size
    )
