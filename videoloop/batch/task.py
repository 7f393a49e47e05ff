"""The work one Dask task does on a worker: ``find`` on one clip, in a private folder.

:func:`find_clip` runs the same ``find`` as ``videoloop find``
(:func:`videoloop.analyse.find_any`) and, for a good video loop, writes the
same loop folder (:func:`~videoloop.export.loop_folder.write_loop_folder`, what
:func:`~videoloop.analyse.find_to_folder` writes)
into a private temporary folder on the worker, packs it into bytes and
removes it. Nothing is written anywhere else: the client alone files results
in the library, so a worker killed mid-clip leaves nothing a reader sees.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
import shutil
import socket
import tarfile
import tempfile
import time
from pathlib import Path

from ..analyse import find_any
from ..errors import EXIT_NO_LOOP, VideoloopError
from ..export.loop_folder import write_loop_folder

__all__ = ["ClipOutcome", "find_clip", "unpack_loop_folder", "LOOP_FOLDER_NAME"]

#: Name of the loop folder inside the packed payload.
LOOP_FOLDER_NAME = "clip.loop"


@dataclasses.dataclass(frozen=True)
class ClipOutcome:
    """What ``find`` made of one clip (returned by a task to the client).

    Attributes
    ----------
    status : {'good', 'no-loop', 'failed'}
    exit_code : int
        What ``videoloop find`` would exit with (0, 3, 4, 5, 2 ...).
    reason : str
        The verdict or the one-line error ("" for a good loop).
    loop_length : int or None
    seam_ratio : float or None
    matte : str
        The matte method (``chroma``, ``difference``, ``none``; ``pose`` for BVH).
    frames : int or None
        Frames in the clip.
    seconds : float
        Wall time of the task on the worker.
    worker : str
        ``host:pid`` of the worker process.
    payload : bytes or None
        The loop folder as an uncompressed tar (good video loops only).
    """

    status: str
    exit_code: int
    reason: str = ""
    loop_length: int | None = None
    seam_ratio: float | None = None
    matte: str = ""
    frames: int | None = None
    seconds: float = 0.0
    worker: str = ""
    payload: bytes | None = dataclasses.field(default=None, repr=False)


def _private_folder() -> str:
    """A temporary folder in the Dask worker's own scratch space (cleaned by Dask when a
    dead worker's space is purged), else the system's temporary folder."""
    base = None
    try:
        from distributed import get_worker

        base = get_worker().local_directory
    except (ImportError, ValueError, AttributeError):
        base = None
    return tempfile.mkdtemp(prefix="videoloop-find-", dir=base)


def _pack(folder: Path) -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        tar.add(folder, arcname=LOOP_FOLDER_NAME)
    return buf.getvalue()


def unpack_loop_folder(payload: bytes, dest) -> Path:
    """Unpack a task's payload into the folder ``dest``; return the loop folder inside it."""
    with tarfile.open(fileobj=io.BytesIO(payload), mode="r") as tar:
        tar.extractall(dest, filter="data")
    return Path(dest) / LOOP_FOLDER_NAME


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else round(float(x), 4)


def find_clip(clip, config) -> ClipOutcome:
    """Run ``find`` on one clip (the Dask task).

    Parameters
    ----------
    clip : videoloop.batch.Clip
    config : videoloop.FindConfig

    Returns
    -------
    ClipOutcome
        A user's failure (any :class:`~videoloop.errors.VideoloopError`:
        unreadable, no subject, a setting that does not fit this clip) is an
        outcome with its exit code; anything else (a bug, no memory) is
        raised, for Dask to retry and the client to record as an error.
    """
    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"

    def done(status, code, reason="", **kw):
        return ClipOutcome(status, code, reason, seconds=time.perf_counter() - t0, worker=worker, **kw)

    try:
        result = find_any(clip.path, config)  # the engine `videoloop find` picks (BVH: pose features)
    except VideoloopError as err:  # the clip's own failure (or a setting that does not fit it)
        return done("failed", err.exit_code, str(err))
    if clip.kind == "bvh":
        matte, frames = "pose", result.motion.n_frames
    else:
        matte, frames = result.matte.method, result.info.n_frames
    loop = result.loop
    facts = {
        "loop_length": None if loop is None else int(loop.length),
        "seam_ratio": None if loop is None else _finite(loop.seam_ratio),
        "matte": matte,
        "frames": int(frames),
    }
    if not result.good:
        verdict = result.selection.verdict or "the loop is not good"
        return done("no-loop", EXIT_NO_LOOP, verdict, **facts)
    if clip.kind == "bvh":  # the client files the BVH file itself (add_bvh)
        return done("good", 0, **facts)

    tmp = Path(_private_folder())
    try:
        write_loop_folder(result, tmp / LOOP_FOLDER_NAME, frames=True)  # the library files frames/
        payload = _pack(tmp / LOOP_FOLDER_NAME)
    except VideoloopError as err:  # the worker's disk is full or not writable
        return done("failed", err.exit_code, str(err), **facts)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return done("good", 0, payload=payload, **facts)
