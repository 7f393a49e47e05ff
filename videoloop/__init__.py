"""videoloop: find the seamless cycle in footage of a moving person or animal.

The public API::

    import videoloop
    result = videoloop.find_loop("walk.mp4", videoloop.FindConfig())
    result.loop.start, result.loop.stop, result.loop.seam_ratio

Importing ``videoloop`` only imports; heavy back-ends load lazily.
"""

from __future__ import annotations

from ._version import __version__

__all__ = [
    "__version__",
    "find_loop",
    "find_any",
    "find_to_folder",
    "FindConfig",
    "LoopResult",
    "load_report",
    "iter_loop_rgba",
]


def __getattr__(name):
    if name in ("find_loop", "FindConfig", "LoopResult"):
        from . import pipeline

        return getattr(pipeline, name)
    if name == "iter_loop_rgba":
        from .reread import iter_loop_rgba

        return iter_loop_rgba
    if name in ("find_any", "find_to_folder"):
        from . import analyse

        return getattr(analyse, name)
    if name == "load_report":
        from .report import load_report

        return load_report
    raise AttributeError(f"module 'videoloop' has no attribute {name!r}")
