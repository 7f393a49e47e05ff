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
:mod:`~videoloop.export.run` (``export_loop``),
:mod:`~videoloop.export.loop_frames` (``read_loop_frames``) and
:mod:`~videoloop.export.splice` read frames back from a report's source
through :mod:`videoloop.reread`, so they stand a layer higher. Every name
here loads on first use (``__getattr__`` below): the mocap renderer can
import the writers without the reader, and ``find`` does not pay for the
writers it never uses.
"""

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


#: Where each name lives. Nothing is imported until a name is used: ``find``
#: needs three writers, and importing them all (plates with their fonts, PDF,
#: contact sheets, composites) cost it start-up; the readers (``run``,
#: ``splice``) stand a layer higher and must not load with the writers.
_WHERE = {
    "background": ("Background", "compose_background", "fill_image", "resolve_background"),
    "composite": ("Sprite", "measured_travel", "render_composite", "sprite_position", "write_composite"),
    "frames": ("frame_filename", "write_frames"),
    "gif": ("GifInfo", "GifStructure", "gif_delays_ms", "inspect_gif", "write_gif"),
    "mirror": ("flip_frames", "flip_loop"),
    "movie": ("MOVIE_FORMATS", "MovieInfo", "fps_fraction", "movie_frame_count", "write_movie"),
    "ownership": ("made_by_videoloop",),
    "pdf": ("PageConfig",),
    "plate": (
        "PlateConfig",
        "PlateInfo",
        "PlateLayout",
        "auto_cols",
        "contrast_ground",
        "plate_caption",
        "plate_layout",
        "plate_pdf",
        "render_plate",
        "write_plate",
    ),
    "rotoscope": ("RotoscopeInfo", "blender_fps", "write_rotoscope"),
    "sequence": ("contact_position", "feet_spread", "loop_order", "parse_start_at"),
    "sheet": ("SheetConfig", "Span", "sheet_indices", "write_sheet"),
    "config": ("ExportConfig",),
    "loop_frames": ("LoopFrames", "read_loop_frames", "select_frames"),
    "run": ("ExportResult", "export_loop"),
    "splice": ("Seam", "Splice", "SpliceConfig", "splice_loops", "write_splice"),
}


def __getattr__(name):
    import importlib

    for module, names in _WHERE.items():
        if name in names:
            return getattr(importlib.import_module(f".{module}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
