"""The motion library: a catalogue of video loops and mocap clips, and its gallery.

Any folder is a library. Each entry is a folder ``entries/<id>/`` with an
``entry.json`` (:mod:`videoloop.library.entry`) and its assets; the entry
folders are the truth and ``index.json`` is derived from them
(:meth:`Library.reindex`). :func:`add_clip`, :func:`add_loop_folder` and
:func:`add_bvh` file new entries; :func:`build_gallery` writes a static
site to browse them.
"""

from .add import EntryMeta, add_bvh, add_clip, add_loop_folder
from .entry import (
    ENTRY_VERSION,
    MOTIONS,
    SUBJECTS,
    Entry,
    EntryProblem,
    check_id,
    load_entry,
    slugify,
)
from .gallery import GalleryInfo, build_gallery
from .store import (
    DEFAULT_LIBRARY,
    LIBRARY_ENV,
    Library,
    NoSuchEntry,
    PresetFile,
    ReindexResult,
    Scan,
    resolve_library,
)

__all__ = [
    "Library",
    "Scan",
    "PresetFile",
    "ReindexResult",
    "NoSuchEntry",
    "resolve_library",
    "DEFAULT_LIBRARY",
    "LIBRARY_ENV",
    "Entry",
    "EntryProblem",
    "EntryMeta",
    "ENTRY_VERSION",
    "SUBJECTS",
    "MOTIONS",
    "check_id",
    "load_entry",
    "slugify",
    "add_clip",
    "add_loop_folder",
    "add_bvh",
    "build_gallery",
    "GalleryInfo",
]
