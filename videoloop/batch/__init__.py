"""Batch: a whole footage archive into library entries, on a Dask cluster (local by default).

:func:`run_batch` walks an archive (:func:`walk_archive`: videos,
image-sequence folders, BVH files), runs ``find`` on each clip as a Dask task
(:func:`~videoloop.batch.task.find_clip`) and files the good loops in a
library from the client alone. What is done is kept in
``LIBRARY/batch/state.jsonl`` (:class:`BatchState`), so a rerun does only
what is left; :func:`batch_status` says what is done, failed and pending.

Dask (``pip install 'videoloop[batch]'``) is imported only when a batch
runs; without it :func:`run_batch` raises :class:`DaskMissing`.
"""

from .archive import VIDEO_SUFFIXES, Clip, count_clips, glob_regex, walk_archive
from .cluster import ClusterInfo, DaskMissing, require_dask
from .run import BatchConfig, BatchCounts, BatchEvent, BatchResult, run_batch
from .state import BatchState, clip_fingerprint, is_final, options_hash
from .status import BatchStatus, batch_status
from .task import ClipOutcome, find_clip

__all__ = [
    "run_batch",
    "BatchConfig",
    "BatchCounts",
    "BatchEvent",
    "BatchResult",
    "batch_status",
    "BatchStatus",
    "walk_archive",
    "count_clips",
    "glob_regex",
    "Clip",
    "VIDEO_SUFFIXES",
    "BatchState",
    "clip_fingerprint",
    "options_hash",
    "is_final",
    "find_clip",
    "ClipOutcome",
    "ClusterInfo",
    "DaskMissing",
    "require_dask",
]
