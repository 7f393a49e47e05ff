"""Exports: what animators take away from a loop.

- RGBA image sequences with a sidecar (:func:`write_frames`) and rotoscope
  kits with Blender and Maya import scripts (:func:`write_rotoscope`);
- looping GIFs (:func:`write_gif`) and movies (:func:`write_movie`);
- Muybridge-style photo plates (:func:`render_plate`, :func:`write_plate`);
- choosing the frames (:func:`select_frames`: ``start_at``, ``every``) and
  exporting a saved loop again (:func:`export_loop`);
- splicing two loops (:func:`splice_loops`) and compositing loops into a
  scene (:func:`render_composite`, :func:`write_composite`);
- backgrounds for all of them (:func:`compose_background`);
- printable PDFs (:class:`PageConfig`), contact sheets of any clip (:func:`write_sheet`),
  mirroring (:func:`flip_loop`), and which outputs videoloop made itself
  (:func:`made_by_videoloop`); seam crossfades are in :mod:`videoloop.export.crossfade`.

The writers take frames (arrays) and import nothing above this package.
:mod:`~videoloop.export.run` (``export_loop``, ``read_loop_frames``) and
:mod:`~videoloop.export.splice` read frames back from a report's source
through :mod:`videoloop.reread`, so they stand a layer higher: their names
load on first use (``__getattr__`` below), and the mocap renderer can import
the writers without importing the reader.
"""

from .background import Background, compose_background, fill_image, resolve_background
from .composite import Sprite, measured_travel, render_composite, sprite_position, write_composite
from .frames import frame_filename, write_frames
from .gif import GifInfo, GifStructure, gif_delays_ms, inspect_gif, write_gif
from .mirror import flip_frames, flip_loop
from .movie import MOVIE_FORMATS, MovieInfo, fps_fraction, movie_frame_count, write_movie
from .ownership import made_by_videoloop
from .pdf import PageConfig
from .plate import (
    PlateConfig,
    PlateInfo,
    PlateLayout,
    auto_cols,
    contrast_ground,
    plate_caption,
    plate_layout,
    plate_pdf,
    render_plate,
    write_plate,
)
from .rotoscope import RotoscopeInfo, blender_fps, write_rotoscope
from .sequence import contact_position, feet_spread, loop_order, parse_start_at
from .sheet import SheetConfig, Span, sheet_indices, write_sheet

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
    "MOVIE_FORMATS",
    "MovieInfo",
    "fps_fraction",
    "movie_frame_count",
    "write_movie",
    "PlateConfig",
    "PlateInfo",
    "PlateLayout",
    "auto_cols",
    "plate_caption",
    "plate_layout",
    "render_plate",
    "write_plate",
    "plate_pdf",
    "contrast_ground",
    "PageConfig",
    "SheetConfig",
    "Span",
    "sheet_indices",
    "write_sheet",
    "flip_frames",
    "flip_loop",
    "made_by_videoloop",
    "RotoscopeInfo",
    "blender_fps",
    "write_rotoscope",
    "ExportConfig",
    "ExportResult",
    "LoopFrames",
    "export_loop",
    "read_loop_frames",
    "select_frames",
    "contact_position",
    "feet_spread",
    "loop_order",
    "parse_start_at",
    "Seam",
    "Splice",
    "SpliceConfig",
    "splice_loops",
    "write_splice",
    "Sprite",
    "measured_travel",
    "render_composite",
    "sprite_position",
    "write_composite",
]


_LAYER_ABOVE = {
    "run": ("ExportConfig", "ExportResult", "LoopFrames", "export_loop", "read_loop_frames", "select_frames"),
    "splice": ("Seam", "Splice", "SpliceConfig", "splice_loops", "write_splice"),
}


def __getattr__(name):
    import importlib

    for module, names in _LAYER_ABOVE.items():
        if name in names:
            return getattr(importlib.import_module(f".{module}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
