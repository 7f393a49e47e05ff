"""Where things live by default: the motion library's folder, stated once for every layer."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["DEFAULT_LIBRARY", "LIBRARY_ENV", "resolve_library"]

#: The library folder when none is given and ``$VIDEOLOOP_LIBRARY`` is unset.
DEFAULT_LIBRARY = "library"
LIBRARY_ENV = "VIDEOLOOP_LIBRARY"


def resolve_library(path=None) -> Path:
    """The library folder: ``path``, else ``$VIDEOLOOP_LIBRARY``, else ``./library``."""
    if path is not None and str(path) != "":
        return Path(path)
    return Path(os.environ.get(LIBRARY_ENV) or DEFAULT_LIBRARY)
