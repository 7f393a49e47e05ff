"""Rotoscope kits: an RGBA sequence plus import scripts for Blender and Maya.

A kit is one folder::

    rotoscope/
        loop.0001.png ... loop.00NN.png   RGBA, 1-based, constant size
        loop.json                          sidecar (fps, size, ground line, pivot, source frames)
        import_loop.py                     Blender: blender -b --python import_loop.py
        import_loop_maya.py                Maya: run in the Script Editor

Both scripts carry the sidecar's numbers, find the images next to themselves
(or where they were exported), and build a plane of the images' aspect with
the feet on the ground and the centre line on the vertical axis, playing the
sequence cyclically at the loop's frame rate.
"""

from __future__ import annotations

import dataclasses
import math
import pprint
from collections.abc import Iterable, Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from ..fsutil import atomic_dir
from .frames import write_sequence_into

__all__ = ["RotoscopeInfo", "write_rotoscope", "render_script", "blender_fps"]

BLENDER_SCRIPT = "import_loop.py"
MAYA_SCRIPT = "import_loop_maya.py"
_TOKEN = "__VIDEOLOOP_CONFIG__"


@dataclasses.dataclass(frozen=True)
class RotoscopeInfo:
    """What :func:`write_rotoscope` wrote."""

    folder: Path
    n_frames: int
    width: int
    height: int
    blender_script: Path
    maya_script: Path
    sidecar: Path


def blender_fps(fps: float) -> tuple[int, float]:
    """Blender's ``(render.fps, render.fps_base)`` for a frame rate (rate = fps / fps_base).

    Examples
    --------
    >>> blender_fps(25), blender_fps(29.97)
    ((25, 1.0), (30, 1.001))
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")
    whole = max(1, math.ceil(fps - 1e-6))
    base = whole / fps
    if abs(base - 1.001) < 1e-4:
        base = 1.001
    elif abs(base - 1.0) < 1e-6:
        base = 1.0
    return whole, base


def render_script(template: str, config: dict) -> str:
    """Fill a script template (``'blender'`` or ``'maya'``) with a config dict.

    Returns
    -------
    str
        The Python source of the script.
    """
    names = {"blender": "blender_import_loop.py.tmpl", "maya": "maya_import_loop.py.tmpl"}
    if template not in names:
        raise ValueError(f"template: expected one of {sorted(names)}, got {template!r}")
    text = resources.files(__package__).joinpath("templates", names[template]).read_text()
    if text.count(_TOKEN) != 1:
        raise RuntimeError(f"template {names[template]} must contain {_TOKEN} once")
    literal = pprint.pformat(config, indent=1, width=100, sort_dicts=True)
    return text.replace(_TOKEN, literal)


def write_rotoscope(
    frames_rgba: Iterable[np.ndarray],
    dest_dir,
    *,
    name: str = "loop",
    fps: float,
    ground_line: int,
    pivot_x: int,
    source_frames: Sequence[int],
    plane_height: float = 2.0,
    clip: str | None = None,
    force: bool = False,
) -> RotoscopeInfo:
    """Write a rotoscope kit: RGBA sequence, sidecar, Blender and Maya import scripts.

    Parameters
    ----------
    frames_rgba : iterable of (h, w, 4) ndarray of uint8
        The loop's frames (streamed).
    dest_dir : str or Path
        The kit folder to create (atomically).
    name, fps, ground_line, pivot_x, source_frames
        As for :func:`videoloop.export.write_frames`.
    plane_height : float
        Height of the image plane in Blender units (metres); Maya gets it in
        centimetres (x 100).
    clip : str, optional
        The clip's name, recorded in the sidecar.
    force : bool

    Returns
    -------
    RotoscopeInfo
    """
    if not plane_height > 0:
        raise ValueError(f"plane_height: must be positive, got {plane_height!r}")
    dest_dir = Path(dest_dir)
    extra = {"clip": clip} if clip else None
    with atomic_dir(dest_dir, force=force) as tmp:
        sidecar = write_sequence_into(
            frames_rgba,
            tmp,
            name=name,
            fps=fps,
            ground_line=ground_line,
            pivot_x=pivot_x,
            source_frames=source_frames,
            extra=extra,
        )
        fps_int, fps_base = blender_fps(fps)
        config = {
            "name": name,
            "files": sidecar["files"],
            "n_frames": sidecar["n_frames"],
            "first_number": sidecar["first_number"],
            "width": sidecar["width"],
            "height": sidecar["height"],
            "ground_line": sidecar["ground_line"],
            "pivot_x": sidecar["pivot_x"],
            "source_frames": sidecar["source_frames"],
            "fps": float(fps),
            "fps_int": fps_int,
            "fps_base": fps_base,
            "scene_start": 1,
            "plane_height": float(plane_height),
            "plane_height_cm": float(plane_height) * 100.0,
        }
        (tmp / BLENDER_SCRIPT).write_text(render_script("blender", config))
        (tmp / MAYA_SCRIPT).write_text(render_script("maya", config))
    return RotoscopeInfo(
        folder=dest_dir,
        n_frames=sidecar["n_frames"],
        width=sidecar["width"],
        height=sidecar["height"],
        blender_script=dest_dir / BLENDER_SCRIPT,
        maya_script=dest_dir / MAYA_SCRIPT,
        sidecar=dest_dir / f"{name}.json",
    )
