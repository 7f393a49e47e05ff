"""The typed report: what a ``find`` run found, as a tree of frozen dataclasses.

:class:`Report` is produced by ``LoopResult.to_report()`` (video) and
``MocapLoopResult.to_report()`` (BVH) and read by every consumer (exports,
library, gallery, splice, composite). ``to_json`` / ``from_json`` map it to
``report.json``:

- version 2 (written now) stores the per-frame track as columns (a list per
  field), so a 10 000-frame report stays well under 1 MB;
- version 1 (written before) stored it as one dict per frame, and is still read.

``from_json`` checks every field's type and range and raises
:class:`ReportDamaged` naming the field, so a hand-edited or crafted report
fails with one line before anything is written.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from ..inputs import FPS_RANGE
from ..track import Box, CropPlan

__all__ = [
    "REPORT_VERSION",
    "READABLE_VERSIONS",
    "MAX_SIDE",
    "MAX_FRAMES",
    "ReportDamaged",
    "SourceFacts",
    "Candidate",
    "CompoundFacts",
    "PeriodFacts",
    "Thresholds",
    "TrackColumns",
    "MatteFacts",
    "GifFacts",
    "Report",
]

REPORT_VERSION = 2
READABLE_VERSIONS = (1, 2)
#: Largest frame or crop side a report may name (px): 16K.
MAX_SIDE = 16384
#: Most frames a report may name (a day at 120 fps).
MAX_FRAMES = 120 * 86400


class ReportDamaged(ValueError):
    """A report field is missing or has the wrong type or range (``field`` names it).

    :func:`videoloop.report.load_report` turns it into
    :class:`~videoloop.errors.InputUnreadable` naming the file.
    """

    def __init__(self, field: str, problem: str):
        self.field = field
        super().__init__(f"'{field}' {problem}")


# ---------------------------------------------------------------- reading helpers
def _get(d: Mapping, key: str, where: str, *, optional: bool = False):
    if not isinstance(d, Mapping):
        raise ReportDamaged(where, "is not a JSON object")
    if key not in d:
        if optional:
            return None
        raise ReportDamaged(f"{where}.{key}" if where else key, "is missing")
    return d[key]


def _int(v, field: str, *, lo: int | None = None, hi: int | None = None, none: bool = False) -> int | None:
    if v is None and none:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not float(v).is_integer():
        raise ReportDamaged(field, f"must be an integer, got {_short(v)}")
    v = int(v)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ReportDamaged(field, f"is {v}, outside {lo}..{hi}")
    return v


def _float(v, field: str, *, positive: bool = False, none: bool = False) -> float | None:
    if v is None and none:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise ReportDamaged(field, f"must be a finite number, got {_short(v)}")
    if positive and not v > 0:
        raise ReportDamaged(field, f"must be positive, got {v!r}")
    return float(v)


def _str(v, field: str, *, none: bool = False) -> str | None:
    if v is None and none:
        return None
    if not isinstance(v, str):
        raise ReportDamaged(field, f"must be a string, got {_short(v)}")
    return v


def _bool(v, field: str, *, none: bool = False) -> bool | None:
    if v is None and none:
        return None
    if not isinstance(v, bool):
        raise ReportDamaged(field, f"must be true or false, got {_short(v)}")
    return v


def _list(v, field: str, *, none: bool = False, max_len: int = MAX_FRAMES) -> list | None:
    if v is None and none:
        return None
    if not isinstance(v, list):
        raise ReportDamaged(field, f"must be a list, got {_short(v)}")
    if len(v) > max_len:
        raise ReportDamaged(field, f"has {len(v)} items, more than {max_len}")
    return v


def _dict(v, field: str, *, none: bool = False) -> dict | None:
    if v is None and none:
        return None
    if not isinstance(v, dict):
        raise ReportDamaged(field, f"must be a JSON object, got {_short(v)}")
    return v


def _short(v) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _round(v: float | None, digits: int) -> float | None:
    return None if v is None or not math.isfinite(v) else round(float(v), digits)


# ---------------------------------------------------------------- the tree
@dataclasses.dataclass(frozen=True)
class SourceFacts:
    """The clip the report was made from, and how to recognise it again.

    ``path`` is absolute (or an image pattern) in what ``find`` writes; a
    library entry's report names it relative to beside the entry folder
    instead, so the library can move. ``relative_path`` is the clip seen from
    beside the loop folder, when it lies there or below.
    ``size_bytes`` and ``sha256_head_tail`` fingerprint it.
    """

    path: str
    name: str
    kind: str
    fps: float
    fps_assumed: bool
    total_frames: int
    decoded_frames: int
    width: int
    height: int
    duration_s: float
    frame_delays_s: tuple[float, ...] | None
    trim_start: int
    trim_end: int
    size_bytes: int | None = None
    sha256_head_tail: str | None = None
    relative_path: str | None = None
    joints: int | None = None

    def to_json(self) -> dict:
        out = {
            "path": self.path,
            "name": self.name,
            "kind": self.kind,
            "fps": self.fps,
            "fps_assumed": self.fps_assumed,
            "total_frames": self.total_frames,
            "decoded_frames": self.decoded_frames,
            "width": self.width,
            "height": self.height,
            "duration_s": self.duration_s,
            "frame_delays_s": None if self.frame_delays_s is None else list(self.frame_delays_s),
            "trim": {"start": self.trim_start, "end": self.trim_end},
        }
        if self.joints is not None:
            out["joints"] = self.joints
        if self.size_bytes is not None:
            out["size_bytes"] = self.size_bytes
        if self.sha256_head_tail is not None:
            out["sha256_head_tail"] = self.sha256_head_tail
        if self.relative_path is not None:
            out["relative_path"] = self.relative_path
        return out

    @classmethod
    def from_json(cls, d) -> SourceFacts:
        w = "source"
        d = _dict(d, w)
        total = _int(_get(d, "total_frames", w), f"{w}.total_frames", lo=0, hi=MAX_FRAMES)
        trim = _get(d, "trim", w, optional=True) or {}
        _dict(trim, f"{w}.trim")
        delays = _list(_get(d, "frame_delays_s", w, optional=True), f"{w}.frame_delays_s", none=True)
        path = _str(_get(d, "path", w), f"{w}.path")
        if not path:
            raise ReportDamaged(f"{w}.path", "is empty")
        return cls(
            path=path,
            name=_str(_get(d, "name", w, optional=True), f"{w}.name", none=True) or _basename(path),
            kind=_str(_get(d, "kind", w, optional=True), f"{w}.kind", none=True) or "video",
            fps=_checked_fps(_get(d, "fps", w), f"{w}.fps"),
            fps_assumed=bool(_bool(_get(d, "fps_assumed", w, optional=True), f"{w}.fps_assumed", none=True)),
            total_frames=total,
            decoded_frames=_int(
                _get(d, "decoded_frames", w, optional=True) or total, f"{w}.decoded_frames", lo=0, hi=total
            ),
            width=_int(_get(d, "width", w), f"{w}.width", lo=1, hi=MAX_SIDE),
            height=_int(_get(d, "height", w), f"{w}.height", lo=1, hi=MAX_SIDE),
            duration_s=_float(_get(d, "duration_s", w, optional=True) or 0.0, f"{w}.duration_s"),
            frame_delays_s=None
            if delays is None
            else tuple(_float(x, f"{w}.frame_delays_s[]", positive=True) for x in delays),
            trim_start=_int(trim.get("start", 0), f"{w}.trim.start", lo=0),
            trim_end=_int(trim.get("end", max(0, total - 1)), f"{w}.trim.end", lo=0),
            size_bytes=_int(_get(d, "size_bytes", w, optional=True), f"{w}.size_bytes", lo=0, none=True),
            sha256_head_tail=_str(_get(d, "sha256_head_tail", w, optional=True), f"{w}.sha256", none=True),
            relative_path=_str(_get(d, "relative_path", w, optional=True), f"{w}.relative_path", none=True),
            joints=_int(_get(d, "joints", w, optional=True), f"{w}.joints", lo=0, none=True),
        )


def _checked_fps(v, field: str) -> float:
    fps = _float(v, field, positive=True)
    if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
        raise ReportDamaged(field, f"is {fps!r}, outside {FPS_RANGE[0]}..{FPS_RANGE[1]:g}")
    return fps


def _basename(path: str) -> str:
    return path.replace("\\", "/").rstrip("/").rsplit("/", 1)[-1]


@dataclasses.dataclass(frozen=True)
class Candidate:
    """One loop: frames ``start..stop``, its seam's cost and ratio, and what kind it is."""

    start: int
    stop: int
    length: int
    seconds: float
    cost: float
    seam_ratio: float
    kind: str = "cycle"
    good: bool | None = None
    cycles: int | None = None

    @classmethod
    def of(cls, c, fps: float, *, good: bool | None = None, cycles: int | None = None) -> Candidate | None:
        """The report's record of a :class:`~videoloop.loop.LoopCandidate` (None stays None)."""
        if c is None:
            return None
        return cls(
            start=int(c.start),
            stop=int(c.stop),
            length=int(c.length),
            seconds=round(c.seconds(fps), 4),
            cost=round(float(c.cost), 6),
            seam_ratio=round(float(c.seam_ratio), 4),
            kind=c.kind,
            good=good,
            cycles=cycles,
        )

    def to_json(self) -> dict:
        out = {
            "start": self.start,
            "stop": self.stop,
            "length": self.length,
            "seconds": self.seconds,
            "cost": self.cost,
            "seam_ratio": self.seam_ratio,
            "kind": self.kind,
        }
        if self.good is not None:
            out["good"] = self.good
        if self.cycles is not None:
            out["cycles"] = self.cycles
        return out

    @classmethod
    def from_json(cls, d, where: str, *, total_frames: int) -> Candidate:
        d = _dict(d, where)
        start = _int(_get(d, "start", where), f"{where}.start", lo=0)
        stop = _int(_get(d, "stop", where), f"{where}.stop", lo=0)
        if not start <= stop < total_frames:
            raise ReportDamaged(where, f"{start}..{stop} is outside the clip's {total_frames} frames")
        length = _int(d.get("length", stop - start + 1), f"{where}.length", lo=1, hi=MAX_FRAMES)
        return cls(
            start=start,
            stop=stop,
            length=length,
            seconds=_float(d.get("seconds", 0.0), f"{where}.seconds"),
            cost=_float(d.get("cost", 0.0), f"{where}.cost"),
            seam_ratio=_float(d.get("seam_ratio", 0.0), f"{where}.seam_ratio"),
            kind=_str(d.get("kind", "cycle"), f"{where}.kind"),
            good=_bool(d.get("good"), f"{where}.good", none=True),
            cycles=_int(d.get("cycles"), f"{where}.cycles", lo=1, none=True),
        )


@dataclasses.dataclass(frozen=True)
class CompoundFacts:
    """A compound loop: primitive loops (``transitions``) played as ``frames``."""

    length: int
    seconds: float
    cost: float
    worst_seam_ratio: float
    good: bool
    transitions: tuple[Candidate, ...]
    frames: tuple[int, ...]

    def to_json(self) -> dict:
        return {
            "length": self.length,
            "seconds": self.seconds,
            "cost": self.cost,
            "worst_seam_ratio": self.worst_seam_ratio,
            "good": self.good,
            "transitions": [t.to_json() for t in self.transitions],
            "frames": list(self.frames),
        }

    @classmethod
    def from_json(cls, d, *, total_frames: int) -> CompoundFacts:
        w = "compound"
        d = _dict(d, w)
        frames = _list(_get(d, "frames", w), f"{w}.frames")
        return cls(
            length=_int(_get(d, "length", w), f"{w}.length", lo=1, hi=MAX_FRAMES),
            seconds=_float(d.get("seconds", 0.0), f"{w}.seconds"),
            cost=_float(d.get("cost", 0.0), f"{w}.cost"),
            worst_seam_ratio=_float(d.get("worst_seam_ratio", 0.0), f"{w}.worst_seam_ratio"),
            good=bool(_bool(d.get("good", False), f"{w}.good")),
            transitions=tuple(
                Candidate.from_json(t, f"{w}.transitions[]", total_frames=total_frames)
                for t in _list(d.get("transitions", []), f"{w}.transitions")
            ),
            frames=tuple(_int(i, f"{w}.frames[]", lo=0, hi=total_frames - 1) for i in frames),
        )


@dataclasses.dataclass(frozen=True)
class PeriodFacts:
    """How the cycle length was chosen (see :class:`~videoloop.loop.PeriodEstimate`)."""

    frames: int
    step_frames: int | None
    minima: tuple[int, ...]
    choice: str
    gait: str
    lag_profile: tuple[float | None, ...] | None
    #: drawn animation: the cycle in drawings and in frames (:class:`~videoloop.loop.DrawnCycle`)
    drawings: Mapping[str, Any] | None = None

    @classmethod
    def of(cls, period, *, gait: str, choice_suffix: str = "") -> PeriodFacts:
        """The report's record of a :class:`~videoloop.loop.PeriodEstimate`."""
        return cls(
            frames=period.period_frames,
            step_frames=period.step_frames,
            minima=tuple(period.minima),
            choice=period.choice + choice_suffix,
            gait=gait,
            lag_profile=tuple(_round(float(v), 4) for v in period.profile),
            drawings=None if getattr(period, "drawings", None) is None else dict(period.drawings),
        )

    def to_json(self) -> dict:
        return {
            "frames": self.frames,
            "step_frames": self.step_frames,
            "minima": list(self.minima),
            "choice": self.choice,
            "gait": self.gait,
            "lag_profile": None if self.lag_profile is None else list(self.lag_profile),
            **({"drawings": dict(self.drawings)} if self.drawings is not None else {}),
        }

    @classmethod
    def from_json(cls, d) -> PeriodFacts:
        w = "period"
        d = _dict(d, w)
        prof = _list(d.get("lag_profile"), f"{w}.lag_profile", none=True)
        return cls(
            frames=_int(_get(d, "frames", w), f"{w}.frames", lo=0, hi=MAX_FRAMES),
            step_frames=_int(d.get("step_frames"), f"{w}.step_frames", lo=0, none=True),
            minima=tuple(_int(m, f"{w}.minima[]", lo=0) for m in _list(d.get("minima", []), f"{w}.minima")),
            choice=_str(d.get("choice", ""), f"{w}.choice"),
            gait=_str(d.get("gait", ""), f"{w}.gait"),
            lag_profile=None
            if prof is None
            else tuple(_float(v, f"{w}.lag_profile[]", none=True) for v in prof),
            drawings=dict(_dict(d["drawings"], f"{w}.drawings")) if d.get("drawings") is not None else None,
        )


@dataclasses.dataclass(frozen=True)
class Thresholds:
    """The good-loop threshold and the loop length limits (frames) the selection used."""

    max_seam: float
    min_length: int
    max_length: int

    def to_json(self) -> dict:
        return {"max_seam": self.max_seam, "min_length": self.min_length, "max_length": self.max_length}

    @classmethod
    def from_json(cls, d) -> Thresholds:
        w = "thresholds"
        d = _dict(d, w)
        return cls(
            max_seam=_float(_get(d, "max_seam", w), f"{w}.max_seam", positive=True),
            min_length=_int(_get(d, "min_length", w), f"{w}.min_length", lo=0),
            max_length=_int(_get(d, "max_length", w), f"{w}.max_length", lo=0),
        )


@dataclasses.dataclass(frozen=True)
class TrackColumns:
    """The per-frame track as columns: source frame, box (None: no subject), usable, why not, ground speed.

    Also the torso's x and the pivot each crop is centred on (None: the box
    centre; empty in reports made before them), and the residual sway of the
    torso around the pivot over the usable frames (px).
    """

    frames: tuple[int, ...] = ()
    boxes: tuple[Box | None, ...] = ()
    usable: tuple[bool, ...] = ()
    reasons: tuple[str, ...] = ()
    ground_speed_px: tuple[float | None, ...] = ()
    torso_x: tuple[float | None, ...] = ()
    pivot_x: tuple[float | None, ...] = ()
    sway_px: float | None = None
    cut_sides: tuple[str, ...] = ()
    cadence: Mapping[str, Any] | None = None

    @classmethod
    def of(cls, track, *, loop_frames=None, cadence=None) -> TrackColumns:
        """The columns of a :class:`~videoloop.track.Track` (speeds rounded to 0.001 px).

        The sway is measured over `loop_frames` when given (the loop's), else
        over every usable frame.
        """
        torso = getattr(track, "torso", None)
        pivot = getattr(track, "pivot", None)
        return cls(
            frames=tuple(int(f) for f in track.frames),
            boxes=tuple(track.boxes),
            usable=tuple(bool(u) for u in track.usable),
            reasons=tuple(track.reasons),
            ground_speed_px=tuple(_round(float(s), 3) for s in track.ground_speed_px),
            torso_x=() if torso is None else tuple(_round(float(x), 2) for x in torso),
            pivot_x=() if pivot is None else tuple(_round(float(x), 2) for x in pivot),
            sway_px=None if pivot is None else _round(track.sway_px(loop_frames), 2),
            cut_sides=tuple(getattr(track, "cut_sides", ())),
            cadence=None if cadence is None else cadence.as_dict(),
        )

    def pivot_of(self) -> dict[int, float | None]:
        return dict(zip(self.frames, self.pivot_x)) if self.pivot_x else {}

    def box_of(self) -> dict[int, Box | None]:
        return dict(zip(self.frames, self.boxes))

    def speed_of(self) -> dict[int, float | None]:
        return dict(zip(self.frames, self.ground_speed_px))

    def to_json(self) -> dict:
        return {
            "frame": list(self.frames),
            "box": [None if b is None else b.as_list() for b in self.boxes],
            "usable": list(self.usable),
            "reason": list(self.reasons),
            "ground_speed_px": list(self.ground_speed_px),
            **({"torso_x": list(self.torso_x)} if self.torso_x else {}),
            **({"pivot_x": list(self.pivot_x), "sway_px": self.sway_px} if self.pivot_x else {}),
            **({"cut_sides": list(self.cut_sides)} if self.cut_sides else {}),
            **({"cadence": dict(self.cadence)} if self.cadence is not None else {}),
        }

    @classmethod
    def from_json(cls, d, *, version: int, total_frames: int) -> TrackColumns:
        if version == 1:  # one dict per frame
            rows = _list(d, "track")
            cols: dict[str, list] = {
                "frame": [],
                "box": [],
                "usable": [],
                "reason": [],
                "ground_speed_px": [],
            }
            for row in rows:
                _dict(row, "track[]")
                cols["frame"].append(_get(row, "frame", "track[]"))
                cols["box"].append(row.get("box"))
                cols["usable"].append(row.get("usable", False))
                cols["reason"].append(row.get("reason", ""))
                cols["ground_speed_px"].append(row.get("ground_speed_px"))
            d = cols
        d = _dict(d, "track")
        frames = _list(_get(d, "frame", "track"), "track.frame")
        n = len(frames)
        columns = {k: _list(_get(d, k, "track"), f"track.{k}") for k in ("box", "usable", "reason")}
        columns["ground_speed_px"] = _list(d.get("ground_speed_px", [None] * n), "track.ground_speed_px")
        for k in ("torso_x", "pivot_x"):
            if k in d:
                columns[k] = _list(d[k], f"track.{k}")
        for k, v in columns.items():
            if len(v) != n:
                raise ReportDamaged(f"track.{k}", f"has {len(v)} items for {n} frames")
        return cls(
            frames=tuple(_int(f, "track.frame[]", lo=0, hi=max(0, total_frames - 1)) for f in frames),
            boxes=tuple(_box(b) for b in columns["box"]),
            usable=tuple(bool(_bool(u, "track.usable[]")) for u in columns["usable"]),
            reasons=tuple(_str(r, "track.reason[]") for r in columns["reason"]),
            ground_speed_px=tuple(
                _float(s, "track.ground_speed_px[]", none=True) for s in columns["ground_speed_px"]
            ),
            torso_x=tuple(_float(x, "track.torso_x[]", none=True) for x in columns.get("torso_x", ())),
            pivot_x=tuple(_float(x, "track.pivot_x[]", none=True) for x in columns.get("pivot_x", ())),
            sway_px=_float(d.get("sway_px"), "track.sway_px", none=True),
            cut_sides=tuple(
                _str(x, "track.cut_sides[]") for x in _list(d.get("cut_sides", []), "track.cut_sides")
            ),
            cadence=dict(_dict(d["cadence"], "track.cadence")) if d.get("cadence") is not None else None,
        )


def _box(v) -> Box | None:
    if v is None:
        return None
    v = _list(v, "track.box[]", max_len=4)
    if len(v) != 4:
        raise ReportDamaged("track.box[]", f"must be [top, left, bottom, right], got {_short(v)}")
    vals = [_int(x, "track.box[]", lo=-MAX_SIDE, hi=2 * MAX_SIDE) for x in v]
    try:
        return Box.from_list(vals)
    except ValueError as err:
        raise ReportDamaged("track.box[]", str(err)) from err


@dataclasses.dataclass(frozen=True)
class MatteFacts:
    """Which matte was used and why, the frames it was fitted on, and its own description."""

    method: str
    picked: str
    pilot_frames: tuple[int, ...] = ()
    details: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    @classmethod
    def of(cls, description: Mapping, *, pilot_frames=()) -> MatteFacts:
        """From a matte model's ``describe()`` and the frames it was fitted on."""
        d = dict(description)
        return cls(
            method=str(d.pop("method")),
            picked=str(d.pop("picked", "")),
            pilot_frames=tuple(int(i) for i in pilot_frames),
            details=d,
        )

    def to_json(self) -> dict:
        out = {"method": self.method, "picked": self.picked, **self.details}
        if self.pilot_frames:
            out["pilot_frames"] = list(self.pilot_frames)
        return out

    @classmethod
    def from_json(cls, d, *, total_frames: int) -> MatteFacts:
        w = "matte"
        d = dict(_dict(d, w))
        pilot = _list(d.pop("pilot_frames", []) or [], f"{w}.pilot_frames", max_len=10000)
        return cls(
            method=_str(d.pop("method", "none"), f"{w}.method"),
            picked=_str(d.pop("picked", ""), f"{w}.picked"),
            pilot_frames=tuple(_int(i, f"{w}.pilot_frames[]", lo=0, hi=total_frames - 1) for i in pilot),
            details=d,
        )


@dataclasses.dataclass(frozen=True)
class GifFacts:
    """The preview GIF ``find`` wrote."""

    size_bytes: int
    width: int
    height: int
    duration_s: float

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, d) -> GifFacts:
        d = _dict(d, "gif")
        return cls(
            size_bytes=_int(_get(d, "size_bytes", "gif"), "gif.size_bytes", lo=0),
            width=_int(_get(d, "width", "gif"), "gif.width", lo=1, hi=MAX_SIDE),
            height=_int(_get(d, "height", "gif"), "gif.height", lo=1, hi=MAX_SIDE),
            duration_s=_float(_get(d, "duration_s", "gif"), "gif.duration_s"),
        )


def _crop_from_json(d) -> CropPlan:
    w = "crop"
    d = _dict(d, w)
    known = {f.name for f in dataclasses.fields(CropPlan)}
    kw = {k: v for k, v in d.items() if k in known}
    for k in ("width", "height", "ground_line"):
        kw[k] = _int(_get(d, k, w), f"{w}.{k}", lo=0, hi=MAX_SIDE * 2)
    kw["margin"] = _int(d.get("margin", 0), f"{w}.margin", lo=0, hi=MAX_SIDE * 2)
    kw["floor_y"] = _int(kw.get("floor_y"), f"{w}.floor_y", none=True)
    kw["align"] = _str(kw.get("align", "feet"), f"{w}.align")
    try:
        return CropPlan(**kw)
    except (TypeError, ValueError) as err:
        raise ReportDamaged(w, f"is damaged ({err})") from err


@dataclasses.dataclass(frozen=True)
class Report:
    """One ``report.json``: the source, the loop, how it was chosen, the track, crop and matte.

    ``params`` records the settings as plain JSON (their typed form is the
    stage configs); ``files`` names what the loop folder holds.
    """

    source: SourceFacts
    loop: Candidate | None
    alternatives: tuple[Candidate, ...]
    period: PeriodFacts | None
    thresholds: Thresholds | None
    verdict: str
    usable: tuple[tuple[int, int], ...]
    track: TrackColumns
    crop: CropPlan
    matte: MatteFacts
    params: Mapping[str, Any]
    summary: str | None = None
    compound: CompoundFacts | None = None
    sigma: float | None = None
    timings_s: Mapping[str, float] = dataclasses.field(default_factory=dict)
    files: Mapping[str, str] = dataclasses.field(default_factory=dict)
    gif: GifFacts | None = None
    tool: str = ""
    created: str = ""
    version: int = REPORT_VERSION

    @property
    def fps(self) -> float:
        return self.source.fps

    @property
    def good(self) -> bool:
        """Whether the report's loop (its compound loop when there is one) is good."""
        if self.compound is not None:
            return self.compound.good
        return bool(self.loop is not None and self.loop.good)

    def loop_frames(self) -> list[int]:
        """Source frames of the loop in play order (the compound loop's when there is one); [] without."""
        if self.compound is not None:
            return list(self.compound.frames)
        if self.loop is None:
            return []
        return list(range(self.loop.start, self.loop.stop + 1))

    def replace(self, **changes) -> Report:
        """A copy with some fields changed (the report is frozen)."""
        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict:
        """The JSON-able dict written as ``report.json`` (always the current version)."""
        out: dict[str, Any] = {
            "version": REPORT_VERSION,
            "tool": self.tool,
            "created": self.created,
            "source": self.source.to_json(),
            "summary": self.summary,
            "loop": None if self.loop is None else self.loop.to_json(),
            "alternatives": [c.to_json() for c in self.alternatives],
            "compound": None if self.compound is None else self.compound.to_json(),
            "period": None if self.period is None else self.period.to_json(),
            "thresholds": None if self.thresholds is None else self.thresholds.to_json(),
            "verdict": self.verdict,
            "usable": [list(r) for r in self.usable],
            "track": self.track.to_json(),
            "crop": dataclasses.asdict(self.crop),
            "matte": self.matte.to_json(),
        }
        if self.sigma is not None:
            out["sigma"] = self.sigma
        out["params"] = dict(self.params)
        out["timings_s"] = dict(self.timings_s)
        out["files"] = dict(self.files)
        if self.gif is not None:
            out["gif"] = self.gif.to_json()
        return out

    @classmethod
    def from_json(cls, d) -> Report:
        """Check and read a parsed ``report.json`` (version 1 or 2).

        Raises
        ------
        ReportDamaged
            A field is missing, of the wrong type, or out of range.
        """
        d = _dict(d, "report")
        version = _int(_get(d, "version", ""), "version")
        if version not in READABLE_VERSIONS:
            raise ReportDamaged("version", f"is {version}; this videoloop reads versions 1 and 2")
        source = SourceFacts.from_json(_get(d, "source", ""))
        n = source.total_frames
        loop = _get(d, "loop", "")
        compound = d.get("compound")
        period = d.get("period")
        thresholds = d.get("thresholds")
        gif = d.get("gif")
        usable = []
        for r in _list(_get(d, "usable", ""), "usable"):
            r = _list(r, "usable[]", max_len=2)
            if len(r) != 2:
                raise ReportDamaged("usable[]", f"must be [first, last], got {_short(r)}")
            usable.append((_int(r[0], "usable[]", lo=0), _int(r[1], "usable[]", lo=0)))
        return cls(
            version=version,
            tool=_str(d.get("tool", ""), "tool"),
            created=_str(d.get("created", ""), "created"),
            source=source,
            summary=_str(d.get("summary"), "summary", none=True),
            loop=None if loop is None else Candidate.from_json(loop, "loop", total_frames=n),
            alternatives=tuple(
                Candidate.from_json(c, "alternatives[]", total_frames=n)
                for c in _list(_get(d, "alternatives", ""), "alternatives", max_len=1000)
            ),
            compound=None if compound is None else CompoundFacts.from_json(compound, total_frames=n),
            period=None if period is None else PeriodFacts.from_json(period),
            thresholds=None if thresholds is None else Thresholds.from_json(thresholds),
            verdict=_str(d.get("verdict", ""), "verdict", none=True) or "",
            usable=tuple(usable),
            track=TrackColumns.from_json(_get(d, "track", ""), version=version, total_frames=n),
            crop=_crop_from_json(_get(d, "crop", "")),
            matte=MatteFacts.from_json(_get(d, "matte", ""), total_frames=n),
            sigma=_float(d.get("sigma"), "sigma", none=True),
            params=_dict(_get(d, "params", ""), "params"),
            timings_s=_dict(d.get("timings_s") or {}, "timings_s"),
            files=_dict(d.get("files") or {}, "files"),
            gif=None if gif is None else GifFacts.from_json(gif),
        )
