"""videoloop: find the seamless cycle in footage of a moving person or animal.

The public API::

    import videoloop
    result = videoloop.find_loop("walk.mp4", videoloop.FindConfig())
    result.loop.start, result.loop.stop, result.loop.seam_ratio

Importing ``videoloop`` only imports; heavy back-ends load lazily.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "find_loop", "FindConfig", "LoopResult", "load_report", "iter_loop_rgba"]


def __getattr__(name):
    if name in ("find_loop", "FindConfig", "LoopResult", "iter_loop_rgba"):
        from . import pipeline

        return getattr(pipeline, name)
    if name == "load_report":
        from .report import load_report

        return load_report
    raise AttributeError(f"module 'videoloop' has no attribute {name!r}")
