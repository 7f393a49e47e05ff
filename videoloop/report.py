"""``report.json``: what a ``find`` run found, versioned, enough to export again.

The report names the source (path, size and a fingerprint, so a changed or
moved clip is noticed), the loop and its alternatives, the period and how it
was chosen, the usable runs, the per-frame track, the crop, the matte and
every parameter. Frame indices are 0-based source frames.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import math
import os
from pathlib import Path

from .errors import InputUnreadable
from .track import Box, CropPlan

__all__ = [
    "REPORT_VERSION",
    "LoopReport",
    "report_dict",
    "load_report",
    "write_report",
    "source_fingerprint",
    "relative_source",
    "check_source",
]

REPORT_VERSION = 1
_CHUNK = 1 << 20


def source_fingerprint(path) -> dict:
    """Size, mtime and a hash of the first and last MiB (or of a folder's listing)."""
    p = Path(path)
    h = hashlib.sha256()
    if p.is_dir() or not p.exists():
        folder = p if p.is_dir() else p.parent
        names = sorted(os.listdir(folder)) if folder.is_dir() else []
        size = 0
        for name in names:
            try:
                st = (folder / name).stat()
            except OSError:
                continue
            size += st.st_size
            h.update(f"{name}:{st.st_size}\n".encode())
        return {"size_bytes": size, "sha256_head_tail": h.hexdigest()}
    st = p.stat()
    with open(p, "rb") as fh:
        h.update(fh.read(_CHUNK))
        if st.st_size > 2 * _CHUNK:
            fh.seek(-_CHUNK, os.SEEK_END)
            h.update(fh.read(_CHUNK))
    return {"size_bytes": st.st_size, "sha256_head_tail": h.hexdigest()}


def _candidate(c, fps, good=None) -> dict | None:
    if c is None:
        return None
    d = c.as_dict(fps)
    if good is not None:
        d["good"] = good
    return d


def report_dict(result, *, files: dict | None = None) -> dict:
    """The JSON-able report of a :class:`~videoloop.pipeline.LoopResult`."""
    from . import __version__
    from .pipeline import thesis_line

    info = result.info
    fps = info.fps
    cfg = result.config
    sel = result.selection
    loop = _candidate(result.loop, fps, good=result.good)
    if loop is not None:
        loop["cycles"] = cfg.loop.cycles
    period = sel.period
    src_path = info.path if "%" in info.path or "*" in info.path else str(Path(info.path).resolve())
    track = []
    for f, b, u, r, s in zip(
        result.track.frames,
        result.track.boxes,
        result.track.usable,
        result.track.reasons,
        result.track.ground_speed_px,
    ):
        track.append(
            {
                "frame": int(f),
                "box": b.as_list() if b is not None else None,
                "usable": bool(u),
                "reason": r,
                "ground_speed_px": None if not math.isfinite(s) else round(float(s), 3),
            }
        )
    profile = None
    if period is not None:
        profile = [None if not math.isfinite(v) else round(float(v), 4) for v in period.profile]
    return {
        "version": REPORT_VERSION,
        "tool": f"videoloop {__version__}",
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "source": {
            "path": src_path,
            "name": Path(info.path).name,
            "kind": info.kind,
            "fps": fps,
            "fps_assumed": info.fps_assumed,
            "total_frames": info.n_frames,
            "decoded_frames": result.decoded_frames,
            "width": info.width,
            "height": info.height,
            "duration_s": round(info.duration_s, 4),
            "frame_delays_s": list(info.frame_delays_s) if info.frame_delays_s else None,
            "trim": {"start": int(result.frames[0]), "end": int(result.frames[-1])},
            **source_fingerprint(src_path if Path(src_path).exists() else Path(src_path).parent),
        },
        "summary": thesis_line(info.n_frames, result.loop) if result.loop is not None else None,
        "loop": loop,
        "alternatives": [
            _candidate(c, fps, good=bool(c.seam_ratio <= sel.max_seam)) for c in sel.alternatives
        ],
        "compound": None
        if result.compound is None
        else {
            "length": result.compound.length,
            "seconds": round(result.compound.length / fps, 4),
            "cost": round(result.compound.cost, 6),
            "worst_seam_ratio": round(result.compound.worst_seam_ratio, 4),
            "good": result.good,
            "transitions": [_candidate(c, fps) for c in result.compound.transitions],
            "frames": list(result.compound.frames),
        },
        "period": None
        if period is None
        else {
            "frames": period.period_frames,
            "step_frames": period.step_frames,
            "minima": list(period.minima),
            "choice": period.choice,
            "gait": cfg.loop.gait,
            "lag_profile": profile,
        },
        "thresholds": {
            "max_seam": sel.max_seam,
            "min_length": sel.length_limits[0],
            "max_length": sel.length_limits[1],
        },
        "verdict": sel.verdict,
        "usable": [list(r) for r in result.track.runs()],
        "track": track,
        "crop": dataclasses.asdict(result.crop),
        "matte": {**result.matte.describe(), "pilot_frames": list(result.pilot_frames)},
        "sigma": result.sigma,
        "params": cfg.params(),
        "timings_s": result.timings_s,
        "files": files or {},
    }


def mocap_report_dict(result, *, files: dict | None = None) -> dict:
    """The report of a :class:`~videoloop.mocap.find.MocapLoopResult`, in the same shape."""
    from . import __version__
    from .mocap.find import MOCAP_RENDER, mocap_ground_line
    from .pipeline import thesis_line

    motion = result.motion
    fps = float(motion.fps)
    sel = result.selection
    loop = _candidate(result.loop, fps, good=result.good)
    if loop is not None:
        loop["cycles"] = result.config.cycles
    period = sel.period
    n = motion.n_frames
    return {
        "version": REPORT_VERSION,
        "tool": f"videoloop {__version__}",
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "source": {
            "path": result.path,
            "name": Path(result.path).name,
            "kind": "bvh",
            "fps": fps,
            "fps_assumed": False,
            "total_frames": n,
            "decoded_frames": n,
            "width": MOCAP_RENDER.width,
            "height": MOCAP_RENDER.height,
            "duration_s": round(n / fps, 4),
            "frame_delays_s": None,
            "trim": {"start": 0, "end": n - 1},
            "joints": len(motion.skeleton.names) if hasattr(motion.skeleton, "names") else None,
            **source_fingerprint(result.path),
        },
        "summary": thesis_line(n, result.loop) if result.loop is not None else None,
        "loop": loop,
        "alternatives": [
            _candidate(c, fps, good=bool(c.seam_ratio <= sel.max_seam)) for c in sel.alternatives
        ],
        "compound": None,
        "period": None
        if period is None
        else {
            "frames": period.period_frames,
            "step_frames": period.step_frames,
            "minima": list(period.minima),
            "choice": period.choice
            + (
                ""
                if not math.isfinite(result.stride_frames)
                else f"; the feet measure a stride of {result.stride_frames:.1f} frames"
            ),
            "gait": "any (pose features tell the legs apart)",
            "lag_profile": [None if not math.isfinite(v) else round(float(v), 4) for v in period.profile],
        },
        "thresholds": {
            "max_seam": sel.max_seam,
            "min_length": sel.length_limits[0],
            "max_length": sel.length_limits[1],
        },
        "verdict": sel.verdict,
        "usable": [[0, n - 1]],
        "track": [],
        "crop": {
            "width": MOCAP_RENDER.width,
            "height": MOCAP_RENDER.height,
            "ground_line": mocap_ground_line(result.motion),
            "margin": 0,
            "align": "feet",
            "floor_y": None,
        },
        "matte": {"method": "none", "picked": "mocap: the figure is drawn, not matted"},
        "params": {"loop": dataclasses.asdict(result.config), "render": dataclasses.asdict(MOCAP_RENDER)},
        "timings_s": {},
        "files": files or {},
    }


def write_report(report: dict, path) -> None:
    """Write a report dict as indented JSON (the caller makes it atomic)."""
    Path(path).write_text(json.dumps(report, indent=1, allow_nan=False) + "\n")


_REQUIRED = {
    "version": int,
    "source": dict,
    "loop": (dict, type(None)),
    "alternatives": list,
    "usable": list,
    "track": list,
    "crop": dict,
    "matte": dict,
    "params": dict,
}


@dataclasses.dataclass(frozen=True)
class LoopReport:
    """A loaded ``report.json`` and the folder it lives in.

    Attributes
    ----------
    path : Path
        The ``report.json`` file.
    data : dict
        The parsed report.
    """

    path: Path
    data: dict

    @property
    def folder(self) -> Path:
        return self.path.parent

    @property
    def source(self) -> dict:
        return self.data["source"]

    @property
    def loop(self) -> dict | None:
        return self.data["loop"]

    @property
    def fps(self) -> float:
        return float(self.source["fps"])

    def loop_frames(self) -> list[int]:
        """Source frames of the loop in play order (a compound loop's when there is one)."""
        compound = self.data.get("compound")
        if compound:
            try:
                return [int(i) for i in compound["frames"]]
            except (KeyError, TypeError, ValueError, AttributeError) as err:
                raise InputUnreadable(
                    self.path, "is damaged: 'compound.frames' is not a list of frames"
                ) from err
        if self.loop is None:
            raise InputUnreadable(self.path, "the report has no loop to export")
        return list(range(int(self.loop["start"]), int(self.loop["stop"]) + 1))

    def crop_plan(self) -> CropPlan:
        c = self.data["crop"]
        try:
            return CropPlan(
                width=int(c["width"]),
                height=int(c["height"]),
                ground_line=int(c["ground_line"]),
                margin=int(c.get("margin", 0)),
                align=c.get("align", "feet"),
                floor_y=c.get("floor_y"),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise InputUnreadable(self.path, f"the report's crop is damaged ({err})") from err

    def boxes(self) -> dict[int, Box | None]:
        out: dict[int, Box | None] = {}
        try:
            for t in self.data["track"]:
                out[int(t["frame"])] = Box.from_list(t["box"]) if t.get("box") is not None else None
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise InputUnreadable(self.path, f"the report's track is damaged ({err})") from err
        return out

    def ground_speed(self) -> dict[int, float | None]:
        try:
            return {int(t["frame"]): t.get("ground_speed_px") for t in self.data["track"]}
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise InputUnreadable(self.path, f"the report's track is damaged ({err})") from err


def load_report(location) -> LoopReport:
    """Load and check a report from a loop folder or a ``report.json`` path.

    Raises
    ------
    InputUnreadable
        Missing, not JSON, another version, or fields missing / of the wrong type.
    """
    p = Path(location)
    path = p / "report.json" if p.is_dir() else p
    if not path.exists():
        raise InputUnreadable(path, "no report.json here; run `videoloop find` first")
    try:
        data = json.loads(path.read_text())
    except UnicodeDecodeError as err:
        raise InputUnreadable(path, "is not a text file") from err
    except json.JSONDecodeError as err:
        raise InputUnreadable(path, f"is damaged: not JSON (line {err.lineno}: {err.msg})") from err
    if not isinstance(data, dict):
        raise InputUnreadable(path, "is damaged: not a JSON object")
    for key, kind in _REQUIRED.items():
        if key not in data:
            raise InputUnreadable(path, f"is damaged: '{key}' is missing")
        if not isinstance(data[key], kind):
            raise InputUnreadable(path, f"is damaged: '{key}' has the wrong type")
    if data["version"] != REPORT_VERSION:
        raise InputUnreadable(
            path, f"has version {data['version']!r}; this videoloop reads version {REPORT_VERSION}"
        )
    src = data["source"]
    for key in ("path", "fps", "total_frames", "width", "height"):
        if key not in src:
            raise InputUnreadable(path, f"is damaged: 'source.{key}' is missing")
    loop = data["loop"]
    if loop is not None:
        try:
            start, stop = int(loop["start"]), int(loop["stop"])
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise InputUnreadable(path, "is damaged: 'loop' needs integer start and stop") from err
        if not 0 <= start <= stop < int(src["total_frames"]):
            raise InputUnreadable(path, f"is damaged: loop {start}..{stop} is outside the clip")
    return LoopReport(path=path, data=data)


def relative_source(path: str, folder) -> str | None:
    """The source's path from beside the loop `folder` (its parent), if it lies there or below.

    Written to the report as ``source.relative_path``, so that a loop folder
    moved together with its clip still finds it. None for image patterns and
    for sources elsewhere.
    """
    if "%" in path or "*" in path:
        return None
    rel = os.path.relpath(Path(path).resolve(), Path(folder).resolve().parent)
    return None if rel == os.pardir or rel.startswith(os.pardir + os.sep) else Path(rel).as_posix()


def check_source(report: LoopReport, source=None) -> str:
    """The path to read frames from, after checking it is the report's source.

    Without `source`, a clip no longer at the report's path is looked for
    where it would be had it moved together with the loop folder
    (``source.relative_path``) and beside the folder under its own name; it
    is taken only if its size and fingerprint match.

    Raises
    ------
    InputUnreadable
        Moved (not found: give ``--source``) or changed (size or content).
    """
    src = report.source
    path = str(source) if source is not None else src["path"]
    pattern = "%" in path or "*" in path
    target = Path(path)
    if not pattern and not target.exists():
        found = _moved_with_the_folder(report) if source is None else None
        if found is not None:
            return found  # its fingerprint was checked there
        raise InputUnreadable(
            path, "the report's source clip is not there (moved?); give its new place with --source"
        )
    probe = target.parent if pattern else target
    want = src.get("sha256_head_tail")
    if want:
        got = source_fingerprint(probe)
        if got["sha256_head_tail"] != want or got["size_bytes"] != src.get("size_bytes"):
            raise InputUnreadable(path, "has changed since the report was made; run `videoloop find` again")
    return path


def _moved_with_the_folder(report: LoopReport) -> str | None:
    src = report.source
    beside = report.folder.parent
    names = [src.get("relative_path"), src.get("name")]
    want = (src.get("size_bytes"), src.get("sha256_head_tail"))
    if want[1] is None:
        return None  # nothing to recognise the clip by
    for name in names:
        if not isinstance(name, str) or not name:
            continue
        candidate = beside / name
        if candidate.exists():
            got = source_fingerprint(candidate)
            if (got["size_bytes"], got["sha256_head_tail"]) == want:
                return str(candidate)
    return None
