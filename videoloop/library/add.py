"""Filing things in a library: a clip (find + exports), a find folder, a BVH clip.

Each ``add_*`` builds the whole entry in a staging folder, then
:meth:`Library.commit` picks a free id and renames it into place under the
library's lock, so concurrent adds never clash and a killed add leaves
nothing a reader would see.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

from ..errors import InputUnreadable, NoLoopFound
from .assets import add_standard_exports, bvh_facts, loop_facts, mocap_cycle, write_mocap_preview
from .entry import Entry, check_slug
from .store import Library

__all__ = ["EntryMeta", "add_clip", "add_loop_folder", "add_bvh", "report_digest"]


@dataclasses.dataclass(frozen=True)
class EntryMeta:
    """The catalogue fields of a new entry (normalised on creation).

    Attributes
    ----------
    subject : str
        Subject class (``male``, ``female``, ``child``, ``animal`` ... any slug).
    motion : str
        ``walk``, ``run``, ``hop``, ``jump``, ``carry`` ... (any slug).
    title : str or None
        Free text; default made from subject, motion and the source's name.
    tags : tuple of str
        Slugs (normalised, duplicates dropped).
    notes : str
    style : str or None
        Mocap style preset name (``neutral``, ...).
    actor : str or None
        The performer.

    Examples
    --------
    >>> EntryMeta(subject="Female", motion="walk", tags=("Slow", "slow", "side view")).tags
    ('slow', 'side-view')
    """

    subject: str
    motion: str
    title: str | None = None
    tags: tuple = ()
    notes: str = ""
    style: str | None = None
    actor: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "subject", check_slug(self.subject, name="subject"))
        object.__setattr__(self, "motion", check_slug(self.motion, name="motion"))
        if isinstance(self.tags, str):
            raise TypeError("tags: expected a sequence of str, not one str")
        tags = []
        for t in self.tags:
            slug = check_slug(t, name="tags")
            if slug not in tags:
                tags.append(slug)
        object.__setattr__(self, "tags", tuple(tags))
        if self.style is not None:
            object.__setattr__(self, "style", check_slug(self.style, name="style"))
        if self.title is not None and not self.title.strip():
            raise ValueError(f"title: must not be blank, got {self.title!r}")
        if not isinstance(self.notes, str):
            raise TypeError(f"notes: expected str, got {type(self.notes).__name__}")

    def title_for(self, source_name: str) -> str:
        if self.title is not None:
            return self.title.strip()
        head = self.motion if self.subject == "other" else f"{self.subject} {self.motion}"
        if self.style:
            head += f", {self.style}"
        return f"{head[:1].upper()}{head[1:]} ({Path(source_name).stem})"

    def fields(self, source_name: str) -> dict:
        return {
            "title": self.title_for(source_name),
            "subject": self.subject,
            "motion": self.motion,
            "style": self.style,
            "actor": self.actor,
            "tags": list(self.tags),
            "notes": self.notes,
        }


def report_digest(report: dict) -> dict:
    """The parts of a loop report an entry keeps inline (the rest is in report.json)."""
    period = report.get("period") or None
    return {
        "version": report.get("version"),
        "tool": report.get("tool"),
        "created": report.get("created"),
        "summary": report.get("summary"),
        "period": None
        if period is None
        else {k: period.get(k) for k in ("frames", "step_frames", "choice", "gait")},
        "usable": report.get("usable"),
        "crop": report.get("crop"),
        "matte": {"method": (report.get("matte") or {}).get("method")},
        "thresholds": report.get("thresholds"),
        "alternatives": report.get("alternatives", [])[:3],
    }


def _source_facts(report: dict) -> dict:
    src = dict(report["source"])
    src.pop("frame_delays_s", None)
    return src


def _file_loop(library: Library, staged_loop: Path, meta: EntryMeta, *, progress=None) -> Entry:
    report = json.loads((staged_loop / "report.json").read_text())
    loop = report.get("loop")
    if not loop or not loop.get("good"):
        ratio = loop.get("seam_ratio") if loop else None
        why = report.get("verdict") or "the loop is not good"
        raise NoLoopFound(
            ratio,
            (report.get("thresholds") or {}).get("max_seam", float("nan")),
            f"{why}; only good loops are filed in the library",
        )
    name = report["source"].get("name") or Path(report["source"].get("path", "clip")).name
    title = meta.title_for(name)
    done = add_standard_exports(staged_loop, title=title, progress=progress)
    fields = meta.fields(name)
    entry_meta = {
        "kind": "loop",
        **fields,
        "source": _source_facts(report),
        "loop": loop_facts(report),
        "report": report_digest(report),
        "files": done.files,
        "skipped_exports": list(done.skipped),
    }
    return library.commit(staged_loop, entry_meta, wanted_id=fields["title"])


def add_clip(library: Library, source, meta: EntryMeta, *, config=None, progress=None) -> Entry:
    """Run ``find`` on a clip, make the standard exports and file the result.

    Parameters
    ----------
    library : Library
    source : str or Path
        A video, image folder or pattern (as for ``videoloop find``).
    meta : EntryMeta
    config : videoloop.pipeline.FindConfig, optional
    progress : callable(stage, done, total), optional

    Returns
    -------
    Entry

    Raises
    ------
    NoLoopFound
        The clip has no good loop (nothing is filed).
    InputUnreadable, NoSubjectFound, OutputRefused
    """
    from ..export.loop_folder import write_loop_folder
    from ..pipeline import FindConfig, find_loop

    result = find_loop(source, config if config is not None else FindConfig(), progress=progress)
    if not result.good:
        raise NoLoopFound(
            result.loop.seam_ratio if result.loop else None,
            result.selection.max_seam,
            f"{result.selection.verdict}; only good loops are filed in the library",
        )
    with library.staging() as staging:
        loop_dir = staging / "entry"
        write_loop_folder(result, loop_dir, progress=progress)
        return _file_loop(library, loop_dir, meta, progress=progress)


def add_loop_folder(library: Library, loop_dir, meta: EntryMeta, *, progress=None) -> Entry:
    """File an existing ``find`` folder (copied; the original is left as it is)."""
    from ..report import load_report

    loop_dir = Path(loop_dir)
    load_report(loop_dir)  # raises InputUnreadable when missing or damaged
    with library.staging() as staging:
        staged = staging / "entry"
        shutil.copytree(loop_dir, staged, ignore=shutil.ignore_patterns(".*"))
        for stale in ("plate.png", "loop.mp4", "rotoscope", "entry.json"):
            p = staged / stale
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
        return _file_loop(library, staged, meta, progress=progress)


def add_bvh(library: Library, path, meta: EntryMeta, *, preview: bool = True) -> Entry:
    """File a motion-capture clip: the BVH file, its facts, its walk cycle, a preview GIF.

    The cycle (``entry.json`` ``mocap.cycle``, null when none is found) is
    chosen by :func:`videoloop.mocap.gait.walk_cycle`; the preview GIF plays
    it (see :func:`~videoloop.library.assets.write_mocap_preview`).

    Raises
    ------
    InputUnreadable
        The file is not a readable BVH.
    """
    path = Path(path)
    facts, motion = bvh_facts(path)
    if motion.n_frames < 1:
        raise InputUnreadable(path, "has no frames")
    style_file = library.styles_dir / f"{meta.style}.json" if meta.style else None
    with library.staging() as staging:
        staged = staging / "entry"
        staged.mkdir()
        bvh_name = check_slug(path.stem, name="path") + ".bvh"
        shutil.copyfile(path, staged / bvh_name)
        files = {"bvh": bvh_name}
        cycle = mocap_cycle(motion)
        extra = {"cycle": cycle}
        if preview:
            extra["preview"] = write_mocap_preview(motion, staged / "preview.gif", cycle=cycle)
            files["gif"] = "preview.gif"
        fields = meta.fields(path.name)
        entry_meta = {
            "kind": "mocap",
            **fields,
            "source": facts,
            "loop": None,
            "mocap": {
                "style_preset": f"styles/{style_file.name}" if style_file and style_file.is_file() else None,
                **extra,
            },
            "files": files,
        }
        return library.commit(staged, entry_meta, wanted_id=fields["title"])
