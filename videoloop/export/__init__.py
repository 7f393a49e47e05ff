"""Exports: what animators take away from a loop.

RGBA image sequences with a sidecar (:func:`write_frames`), looping GIFs
(:func:`write_gif`), and the background compositing they share
(:func:`compose_background`).
"""

from .background import Background, compose_background, fill_image, resolve_background
from .frames import frame_filename, write_frames
from .gif import GifInfo, GifStructure, gif_delays_ms, inspect_gif, write_gif

__all__ = [
    "Background",
    "compose_background",
    "fill_image",
    "resolve_background",
    "frame_filename",
    "write_frames",
    "GifInfo",
    "GifStructure",
    "gif_delays_ms",
    "inspect_gif",
    "write_gif",
]
