"""Numbered RGBA PNG sequences with a JSON sidecar (for rotoscoping in 3D packages).

The images are ``NAME.0001.png``, ``NAME.0002.png``, ... (1-based, the
Maya/Blender convention), all the same size, with straight (unpremultiplied)
alpha. The sidecar ``NAME.json`` in the same folder records what a script
needs to place them: fps, frame count, size, the ground line (the image row
the feet stand on) and the pivot column (the subject's vertical centre
line), and the source frame each image was cut from.
"""

from __future__ import annotations

import collections
import concurrent.futures
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import cv2
import numpy as np

from ..fsutil import atomic_dir
from ._image import check_rgba

__all__ = ["write_frames", "write_sequence_into", "frame_filename", "SIDECAR_VERSION"]

_PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 3, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP]

SIDECAR_VERSION = 1

#: PNG encoder threads beside the caller (OpenCV's encoder releases the GIL), at most
#: one a core, so that the next frames are made while these are encoded; each thread
#: has two frames in hand. The files and their bytes are the same as encoded in turn.
_ENCODERS = max(1, min(2, os.cpu_count() or 1))
_ENCODE_AHEAD = 2 * _ENCODERS


def _encode_png(bgra: np.ndarray, k: int) -> np.ndarray:
    # the "up" filter alone: half the time of libpng's adaptive choice and
    # the same size on these crops (measured: 10.8 vs 20.8 ms, 125 KB at 470x748)
    ok, buf = cv2.imencode(".png", bgra, _PNG_PARAMS)
    if not ok:
        raise ValueError(f"frames_rgba: frame {k} could not be encoded as PNG")
    return buf


def frame_filename(name: str, number: int) -> str:
    """The file name of image ``number`` of sequence ``name``.

    Examples
    --------
    >>> frame_filename('loop', 1)
    'loop.0001.png'
    """
    return f"{name}.{number:04d}.png"


def _check_name(name: str) -> None:
    if not name or "/" in name or "\\" in name or name.startswith("."):
        raise ValueError(f"name: must be a plain file name stem, got {name!r}")


def write_frames(
    frames_rgba: Iterable[np.ndarray],
    dest_dir,
    *,
    name: str = "loop",
    fps: float,
    ground_line: int,
    pivot_x: int,
    source_frames: Sequence[int],
    start_number: int = 1,
    force: bool = False,
    extra: Mapping | None = None,
) -> Path:
    """Write an RGBA image sequence ``NAME.0001.png ...`` and its sidecar ``NAME.json``.

    The frames are streamed: each is written as soon as it arrives. The folder
    appears only when every image and the sidecar are written
    (:func:`videoloop.fsutil.atomic_dir`).

    Parameters
    ----------
    frames_rgba : iterable of (h, w, 4) ndarray of uint8
        Straight-alpha frames, all the same size.
    dest_dir : str or Path
        The folder to create (e.g. ``clip.loop/frames``).
    name : str
        File name stem of the images and the sidecar.
    fps : float
        Playback rate of the sequence.
    ground_line : int
        Image row (0 = top) the subject's feet stand on, the same in every image.
    pivot_x : int
        Image column of the subject's vertical centre line.
    source_frames : sequence of int
        The source frame index (0-based) each image was cut from; one per image.
    start_number : int
        Number of the first image (1 by default).
    force : bool
        Replace an existing ``dest_dir``.
    extra : mapping, optional
        More JSON-serialisable fields for the sidecar (e.g. the clip name).

    Returns
    -------
    Path
        ``dest_dir``.

    Raises
    ------
    ValueError
        For frames of the wrong shape/dtype or of changing size, a count that
        differs from ``len(source_frames)``, or bad options.
    OutputRefused
        When ``dest_dir`` exists without ``force`` or cannot be written.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> out = pathlib.Path(tempfile.mkdtemp()) / 'frames'
    >>> frames = [np.zeros((4, 2, 4), np.uint8)] * 3
    >>> _ = write_frames(frames, out, fps=30, ground_line=3, pivot_x=1, source_frames=[7, 8, 9])
    >>> sorted(p.name for p in out.iterdir())  # .videoloop: the folder is ours (see fsutil)
    ['.videoloop', 'loop.0001.png', 'loop.0002.png', 'loop.0003.png', 'loop.json']
    >>> json.loads((out / 'loop.json').read_text())['source_frames']
    [7, 8, 9]
    """
    dest_dir = Path(dest_dir)
    with atomic_dir(dest_dir, force=force) as tmp:
        write_sequence_into(
            frames_rgba,
            tmp,
            name=name,
            fps=fps,
            ground_line=ground_line,
            pivot_x=pivot_x,
            source_frames=source_frames,
            start_number=start_number,
            extra=extra,
        )
    return dest_dir


def write_sequence_into(
    frames_rgba: Iterable[np.ndarray],
    folder: Path,
    *,
    name: str,
    fps: float,
    ground_line: int,
    pivot_x: int,
    source_frames: Sequence[int],
    start_number: int = 1,
    extra: Mapping | None = None,
) -> dict:
    """Write the images and sidecar of :func:`write_frames` into an existing ``folder``.

    For writers that build a larger folder atomically themselves. Returns the
    sidecar as a dict.
    """
    _check_name(name)
    if not (fps > 0 and np.isfinite(fps)):
        raise ValueError(f"fps: must be a positive number, got {fps!r}")
    if start_number < 0:
        raise ValueError(f"start_number: must be >= 0, got {start_number!r}")
    source_frames = [int(i) for i in source_frames]
    folder = Path(folder)
    size = None
    files: list[str] = []
    pending: collections.deque = collections.deque()

    def write_done(keep: int) -> None:
        while len(pending) > keep:
            fname, job = pending.popleft()
            # Python's own write, so a full disk raises OSError(ENOSPC) rather than
            # libpng printing to stderr
            (folder / fname).write_bytes(job.result().tobytes())
            files.append(fname)

    with concurrent.futures.ThreadPoolExecutor(_ENCODERS, thread_name_prefix="videoloop-png") as pool:
        for k, frame in enumerate(frames_rgba):
            rgba = check_rgba(frame)
            if size is None:
                size = rgba.shape[:2]
                h, w = size
                if not 0 <= ground_line <= h:
                    raise ValueError(f"ground_line: must be within 0..{h}, got {ground_line!r}")
                if not 0 <= pivot_x <= w:
                    raise ValueError(f"pivot_x: must be within 0..{w}, got {pivot_x!r}")
            elif rgba.shape[:2] != size:
                raise ValueError(
                    f"frames_rgba: frame {k} is {rgba.shape[1]}x{rgba.shape[0]}, "
                    f"the first was {size[1]}x{size[0]}; all frames must be the same size"
                )
            if k >= len(source_frames):
                raise ValueError(f"source_frames: {len(source_frames)} given for more frames than that")
            fname = frame_filename(name, start_number + k)
            bgra = cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGRA)  # a copy: the caller may reuse its array
            pending.append((fname, pool.submit(_encode_png, bgra, k)))
            write_done(_ENCODE_AHEAD)
        write_done(0)
    if not files:
        raise ValueError("frames_rgba: no frames given")
    if len(files) != len(source_frames):
        raise ValueError(f"source_frames: {len(source_frames)} given for {len(files)} frames")
    h, w = size
    sidecar = {
        "version": SIDECAR_VERSION,
        "name": name,
        "fps": float(fps),
        "n_frames": len(files),
        "duration_s": len(files) / float(fps),
        "width": int(w),
        "height": int(h),
        "ground_line": int(ground_line),
        "pivot_x": int(pivot_x),
        "alpha": "straight",
        "pattern": f"{name}.####.png",
        "first_number": int(start_number),
        "last_number": int(start_number + len(files) - 1),
        "cyclic": True,
        "files": files,
        "source_frames": source_frames,
    }
    if extra:
        for key, value in extra.items():
            sidecar.setdefault(str(key), value)
    (folder / f"{name}.json").write_text(json.dumps(sidecar, indent=2) + "\n")
    return sidecar
