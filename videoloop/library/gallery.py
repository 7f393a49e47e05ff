"""The gallery (being written)."""

from __future__ import annotations

import dataclasses

__all__ = ["GalleryInfo", "build_gallery"]


@dataclasses.dataclass(frozen=True)
class GalleryInfo:
    """What :func:`build_gallery` wrote."""


def build_gallery(library, dest, *, force=False):
    """Write the gallery site."""
    raise NotImplementedError("the gallery is being written")
