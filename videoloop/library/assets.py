"""What an entry holds besides ``entry.json``: the standard exports and mocap facts.

A loop entry starts as a ``find`` folder (``report.json``, ``similarity.png``,
``loop.gif``, ``frames/``). :func:`add_standard_exports` adds, from the
folder's RGBA frames, the photo plate (``plate.png``), a movie of the loop
repeated (``loop.mp4``) and the rotoscope kit (``rotoscope/``: the RGBA
sequence, its sidecar, Blender and Maya import scripts), which replaces
``frames/`` (it holds the same images). An export whose module is not
available is skipped and named in the result.

A mocap entry holds the BVH file; :func:`bvh_facts` reads it with
:func:`videoloop.mocap.read_bvh` and :func:`write_mocap_preview` draws a
looping stick-figure GIF of it (side view) for the gallery.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import shutil
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputUnreadable, NoLoopFound
from ..export.gif import write_gif
from ..export.movie import write_movie
from ..export.plate import PlateConfig, plate_caption, write_plate
from ..export.rotoscope import BLENDER_SCRIPT, MAYA_SCRIPT, write_rotoscope
from ..mocap import forward_kinematics, read_bvh
from ..mocap.conventions import UP_AXIS
from ..mocap.gait import walk_cycle
from ..mocap.render import RenderConfig, render_rgba
from ..report import Report, load_report

__all__ = [
    "ExportsDone",
    "LIBRARY_BACKGROUND",
    "MOVIE_MIN_SECONDS",
    "read_frames_folder",
    "add_standard_exports",
    "loop_facts",
    "bvh_facts",
    "mocap_cycle",
    "write_mocap_preview",
    "MOCAP_BACKGROUND",
]

#: Background of the movie and the mocap preview (the find preview's grey).
LIBRARY_BACKGROUND = "#d9d9d4"
#: Background of the shaded mocap figure (its near limbs are light).
MOCAP_BACKGROUND = "#4b5361"
#: The movie repeats the loop at least this long.
MOVIE_MIN_SECONDS = 4.0
_PLATE_CELL_HEIGHT = 160
_MOVIE_MAX_SIZE = 480


@dataclasses.dataclass(frozen=True)
class ExportsDone:
    """What :func:`add_standard_exports` wrote.

    Attributes
    ----------
    files : dict
        role -> path inside the folder, for every asset now there.
    skipped : tuple of str
        Exports not made, each with its reason.
    """

    files: dict
    skipped: tuple


def read_frames_folder(folder) -> tuple[dict, Iterator[np.ndarray]]:
    """The sidecar of an RGBA sequence folder and a generator of its frames.

    Parameters
    ----------
    folder : str or Path
        A folder written by :func:`videoloop.export.write_frames`.

    Returns
    -------
    sidecar : dict
    frames : iterator of (h, w, 4) ndarray of uint8
        Straight-alpha RGBA, in sequence order (read lazily).

    Raises
    ------
    InputUnreadable
        The sidecar or an image is missing or damaged.
    """
    folder = Path(folder)
    sidecars = sorted(folder.glob("*.json"))
    if not sidecars:
        raise InputUnreadable(folder, "no sequence sidecar (NAME.json) in the frames folder")
    try:
        sidecar = json.loads(sidecars[0].read_text())
        names = [str(n) for n in sidecar["files"]]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputUnreadable(sidecars[0], f"damaged sequence sidecar ({err})") from err

    def frames():
        for name in names:
            bgra = cv2.imread(str(folder / Path(name).name), cv2.IMREAD_UNCHANGED)
            if bgra is None or bgra.ndim != 3 or bgra.shape[2] != 4:
                raise InputUnreadable(folder / name, "missing or not an RGBA PNG")
            yield cv2.cvtColor(bgra, cv2.COLOR_BGRA2RGBA)

    return sidecar, frames()


def loop_facts(report: Report) -> dict:
    """The loop facts an entry keeps from a report (start, stop, range, seconds, seam ratio ...)."""
    loop = report.loop
    if loop is None:
        return {}
    return {
        "start": loop.start,
        "stop": loop.stop,
        "length": loop.length,
        "seconds": loop.seconds,
        "seam_ratio": loop.seam_ratio,
        "cost": loop.cost,
        "good": bool(loop.good),
        "cycles": loop.cycles or 1,
        "kind": loop.kind,
        "best_frames": f"{loop.stop}-{loop.start}",
        "range": loop.stop - loop.start,
        "summary": report.summary,
    }


def add_standard_exports(folder, *, title: str, progress=None) -> ExportsDone:
    """Add plate, movie and rotoscope kit to a ``find`` folder, in place.

    Parameters
    ----------
    folder : str or Path
        A ``find`` folder with a good loop (``report.json`` and ``frames/``);
        the caller owns it (a staging folder: nothing here is atomic on its own).
    title : str
        The plate's caption title.
    progress : callable(stage, done, total), optional

    Returns
    -------
    ExportsDone
    """
    folder = Path(folder)
    report = load_report(folder).report  # checked field by field
    files = {"report": "report.json"}
    for role, name in (("similarity", "similarity.png"), ("gif", "loop.gif")):
        if (folder / name).is_file():
            files[role] = name
    if not (folder / "frames").is_dir():
        raise InputUnreadable(folder, "has no frames/ folder: only a good loop can be filed")
    skipped = []
    sidecar, _ = read_frames_folder(folder / "frames")
    n = int(sidecar["n_frames"])
    fps = float(sidecar["fps"])
    common = {"ground_line": int(sidecar["ground_line"]), "pivot_x": int(sidecar["pivot_x"])}
    source_frames = [int(i) for i in sidecar["source_frames"]]
    steps = [("plate", _plate), ("movie", _movie), ("rotoscope", _rotoscope)]
    for k, (role, fn) in enumerate(steps):
        if progress is not None:
            progress("exports", k, len(steps))
        try:
            made = fn(
                folder, report=report, title=title, n=n, fps=fps, common=common, source_frames=source_frames
            )
        except ImportError as err:
            skipped.append(f"{role}: exporter not available ({err})")
            continue
        files.update(made)
    if "rotoscope" in files:
        shutil.rmtree(folder / "frames")  # the kit holds the same images
        files["frames"] = files["rotoscope"]
    else:
        files["frames"] = "frames/"
    if progress is not None:
        progress("exports", len(steps), len(steps))
    return ExportsDone(files=files, skipped=tuple(skipped))


def _plate(folder, *, report, title, n, fps, common, source_frames):

    _, frames = read_frames_folder(folder / "frames")
    caption = plate_caption(
        title, total_frames=report.source.total_frames, start=source_frames[0], length=n, fps=fps
    )
    write_plate(
        frames,
        folder / "plate.png",
        source_frames=source_frames,
        caption=caption,
        config=PlateConfig(cell_height=_PLATE_CELL_HEIGHT),
        **common,
    )
    return {"plate": "plate.png"}


def _movie(folder, *, report, title, n, fps, common, source_frames):

    _, frames = read_frames_folder(folder / "frames")
    repeat = max(1, math.ceil(MOVIE_MIN_SECONDS * fps / n))
    write_movie(
        frames,
        folder / "loop.mp4",
        fps=fps,
        background=LIBRARY_BACKGROUND,
        repeat=repeat,
        max_size=_MOVIE_MAX_SIZE,
    )
    return {"movie": "loop.mp4"}


def _rotoscope(folder, *, report, title, n, fps, common, source_frames):

    _, frames = read_frames_folder(folder / "frames")
    write_rotoscope(
        frames,
        folder / "rotoscope",
        fps=fps,
        source_frames=source_frames,
        clip=report.source.name,
        **common,
    )
    return {
        "rotoscope": "rotoscope/",
        "blender_script": f"rotoscope/{BLENDER_SCRIPT}",
        "maya_script": f"rotoscope/{MAYA_SCRIPT}",
    }


# ------------------------------------------------------------------ mocap


def bvh_facts(path) -> tuple[dict, object]:
    """Facts about a BVH file (frames, fps, joints, ...) and its :class:`~videoloop.mocap.Motion`.

    Raises
    ------
    InputUnreadable
        The file is missing or not a valid BVH (from :func:`videoloop.mocap.read_bvh`).
    """

    path = Path(path)
    motion = read_bvh(path)
    raw = path.read_bytes()
    sk = motion.skeleton
    facts = {
        "name": path.name,
        "kind": "bvh",
        "fps": round(float(motion.fps), 4),
        "frame_time_s": motion.frame_time_s,
        "total_frames": motion.n_frames,
        "duration_s": round(float(motion.duration_s), 4),
        "joints": sk.n_joints,
        "channels": sk.n_channels,
        "joint_names": list(sk.names),
        "size_bytes": len(raw),
        "sha256": hashlib.sha256(raw).hexdigest(),
    }
    return facts, motion


def _side_view(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project (T, J, 3) Y-up positions onto the plane of travel: (T, J) horizontal, (T, J) height."""

    up = positions[..., UP_AXIS]
    ground = np.delete(positions, UP_AXIS, axis=-1)  # (T, J, 2)
    travel = ground[-1, 0] - ground[0, 0]
    if np.linalg.norm(travel) < 1e-6:
        flat = ground.reshape(-1, 2) - ground.reshape(-1, 2).mean(axis=0)
        _, _, vt = np.linalg.svd(flat, full_matrices=False)
        travel = vt[0]
    direction = travel / max(np.linalg.norm(travel), 1e-9)
    along = ground @ direction
    along = along - along[:, :1]  # follow the root: the figure walks in place
    return along, up


def mocap_cycle(motion) -> dict | None:
    """The walk cycle of a mocap clip, or None when none is found.

    Found by :func:`videoloop.mocap.gait.walk_cycle` (the video-looping
    selection on pose features). Frame indices are 0-based, ``stop``
    inclusive, as in a loop report.
    """

    try:
        sel = walk_cycle(motion)
    except (NoLoopFound, ValueError):  # not a walk: no feet, or no step fits
        return None
    c = sel.best
    if c is None:
        return None
    return {
        "start": int(c.start),
        "stop": int(c.stop),
        "length": int(c.length),
        "seconds": round(c.length / motion.fps, 4),
        "seam_ratio": round(float(c.seam_ratio), 4),
        "good": bool(sel.good),
        "best_frames": f"{c.stop}-{c.start}",
        "range": int(c.stop - c.start),
        "method": "videoloop.mocap.gait.walk_cycle (pose features)",
    }


def write_mocap_preview(
    motion, dest, *, cycle: dict | None = None, size: int = 180, max_frames: int = 90
) -> dict:
    """Write a looping GIF of a motion seen from the side, the camera following the hips.

    A humanoid is drawn with :func:`videoloop.mocap.render.render_rgba`
    (shaded limbs); any other skeleton as a stick figure.

    Parameters
    ----------
    motion : videoloop.mocap.Motion
    dest : str or Path
        The ``.gif`` to write (the caller owns the folder).
    cycle : dict, optional
        From :func:`mocap_cycle`: when good, the preview is that cycle (it
        loops seamlessly); otherwise the clip's start.
    size : int
        Height of the preview, px (the width is 4/5 of it).
    max_frames : int
        At most this many frames (and at most 30 fps) when there is no cycle.

    Returns
    -------
    dict
        ``n_frames``, ``fps``, ``width``, ``height``, ``frames`` (the source
        frames shown: start, stop, step) and ``figure`` ({'shaded', 'stick'}).
    """

    if size < 32:
        raise ValueError(f"size: must be >= 32 px, got {size!r}")
    if cycle is not None and cycle.get("good"):
        start, stop, step = int(cycle["start"]), int(cycle["stop"]), 1
    else:
        step = max(1, math.ceil(motion.fps / 30.0 - 1e-9))
        start, stop = 0, min(motion.n_frames, max_frames * step) - 1
    part = motion.replace(
        values=motion.values[start : stop + 1 : step], frame_time_s=motion.frame_time_s * step
    )
    fps = motion.fps / step
    try:
        frames = list(
            render_rgba(part, config=RenderConfig(width=size * 4 // 5, height=size, camera="follow"))
        )
        figure, background = "shaded", MOCAP_BACKGROUND
    except (ImportError, ValueError):  # not a humanoid the renderer knows (or no renderer)
        frames = _stick_frames(part, size=size)
        figure, background = "stick", LIBRARY_BACKGROUND
    info = write_gif(frames, dest, fps=fps, background=background, colors=64)
    return {
        "n_frames": info.n_frames,
        "fps": round(fps, 4),
        "width": info.width,
        "height": info.height,
        "frames": [start, stop, step],
        "figure": figure,
    }


def _stick_frames(motion, *, size: int) -> list:
    """Side-view stick figure frames (root followed), (size, size, 4) uint8 each."""

    fk = forward_kinematics(motion)
    pos = fk.positions
    ends = fk.end_sites
    J = pos.shape[1]
    both_along, both_up = _side_view(np.concatenate([pos, np.where(np.isnan(ends), pos, ends)], axis=1))
    along, e_along = both_along[:, :J], both_along[:, J:]
    up, e_up = both_up[:, :J], both_up[:, J:]
    lo, hi = float(min(up.min(), e_up.min())), float(max(up.max(), e_up.max()))
    span = max(hi - lo, float(np.ptp(along)), float(np.ptp(e_along)), 1e-6)
    scale = 0.8 * size / span
    cx, floor = size / 2, size * 0.9

    def px(a, u):
        return np.stack([cx + a * scale, floor - (u - lo) * scale], axis=-1).round().astype(np.int32)

    joints = px(along, up)
    tips = px(e_along, e_up)
    parents = motion.skeleton.parents
    has_end = [e is not None for e in motion.skeleton.end_sites]
    frames = []
    for t in range(len(joints)):
        img = np.zeros((size, size, 4), np.uint8)
        cv2.line(img, (0, int(floor)), (size - 1, int(floor)), (120, 120, 110, 255), 1, cv2.LINE_8)
        for j, p in enumerate(parents):
            if p >= 0:
                cv2.line(
                    img,
                    tuple(map(int, joints[t, p])),
                    tuple(map(int, joints[t, j])),
                    (30, 30, 40, 255),
                    2,
                    cv2.LINE_8,
                )
            if has_end[j]:
                cv2.line(
                    img,
                    tuple(map(int, joints[t, j])),
                    tuple(map(int, tips[t, j])),
                    (30, 30, 40, 255),
                    2,
                    cv2.LINE_8,
                )
        frames.append(img)
    return frames
