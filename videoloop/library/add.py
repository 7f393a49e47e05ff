"""Filing things in a library: a clip (find + exports), a find folder, a BVH clip.

Each ``add_*`` builds the whole entry in a staging folder, then
:meth:`Library.commit` picks a free id and renames it into place under the
library's lock, so concurrent adds never clash and a killed add leaves
nothing a reader would see.

A loop entry records its source clip (and a difference matte's clean plate)
portably, relative to the library when the clip lies inside or beside it
(:mod:`videoloop.library.sources`), and its ``report.json`` is rewritten to
match, so no path of the machine that filed it is kept for such a clip.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import shutil
from pathlib import Path

from ..errors import InputUnreadable, NoLoopFound, VideoloopError
from ..export.loop_folder import write_loop_folder, write_loop_frames
from ..pipeline import FindConfig, find_loop
from ..report import Report, check_source, load_report, write_report
from ..style.proportional.conceptual import classify_walk
from .assets import add_standard_exports, bvh_facts, loop_facts, mocap_cycle, write_mocap_preview
from .entry import Entry, check_slug
from .safeio import copy_tree, read_json
from .sources import fingerprint, record_location, report_paths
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


def report_digest(report: Report) -> dict:
    """The parts of a loop report an entry keeps inline (the rest is in report.json)."""
    data = report.to_json()
    period = data["period"]
    return {
        "version": data["version"],
        "tool": data["tool"],
        "created": data["created"],
        "summary": data["summary"],
        "period": None
        if period is None
        else {k: period[k] for k in ("frames", "step_frames", "choice", "gait")},
        "usable": data["usable"],
        "crop": data["crop"],
        "matte": {"method": report.matte.method},
        "thresholds": data["thresholds"],
        "alternatives": data["alternatives"][:3],
    }


def _source_facts(report: Report, library: Library, where: str | None) -> dict:
    """The report's source facts, its location recorded for ``library`` (no machine path inside it)."""
    src = report.source.to_json()
    for key in ("frame_delays_s", "path", "relative_path", "library_path"):
        src.pop(key, None)
    if where:
        src.update(record_location(where, library.root))
    return src


def _background_facts(report: Report, library: Library, where: str | None) -> dict | None:
    """Where a difference matte's clean plate is, and its fingerprint (None without one)."""
    if not where:
        return None
    out = {"name": Path(where).name, **record_location(where, library.root)}
    if Path(where).is_file():
        out.update(fingerprint(where))
    return out


def _found(path, beside: Path | None) -> str | None:
    """An absolute path for a path a report records (relative ones are from beside its folder)."""
    if not isinstance(path, str) or not path:
        return None
    p = Path(path)
    if not p.is_absolute():
        if beside is None:
            return None
        p = beside / p
    return os.path.abspath(p)


def _portable_report(folder: Path, report: Report, entry_source: dict, background: dict | None) -> None:
    """Rewrite the staged entry's report.json to name its source and plate as the entry does."""
    path, relative = report_paths(entry_source)
    params = copy.deepcopy(dict(report.params))
    if background is not None:
        params["background_path"] = report_paths(background)[0]
    matte = params.get("matte")
    if isinstance(matte, dict) and isinstance(matte.get("background_name"), str):
        matte["background_name"] = Path(matte["background_name"]).name
    source = dataclasses.replace(report.source, path=path, relative_path=relative)
    write_report(report.replace(source=source, params=params), folder / "report.json")


def _file_loop(
    library: Library,
    staged_loop: Path,
    meta: EntryMeta,
    *,
    progress=None,
    source_at: str | None = None,
    background_at: str | None = None,
) -> Entry:
    report = load_report(staged_loop).report  # checked field by field
    if not report.good:
        why = report.verdict or "the loop is not good"
        raise NoLoopFound(
            None if report.loop is None else report.loop.seam_ratio,
            float("nan") if report.thresholds is None else report.thresholds.max_seam,
            f"{why}; only good loops are filed in the library",
        )
    name = report.source.name
    title = meta.title_for(name)
    done = add_standard_exports(staged_loop, title=title, progress=progress)
    fields = meta.fields(name)
    source = _source_facts(report, library, source_at)
    background = _background_facts(report, library, background_at)
    _portable_report(staged_loop, report, source, background)
    entry_meta = {
        "kind": "loop",
        **fields,
        "source": source,
        "background": background,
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

    result = find_loop(source, config if config is not None else FindConfig(), progress=progress)
    if not result.good:
        raise NoLoopFound(
            result.loop.seam_ratio if result.loop else None,
            result.selection.max_seam,
            f"{result.selection.verdict}; only good loops are filed in the library",
        )
    cfg = result.config
    with library.staging() as staging:
        loop_dir = staging / "entry"
        report = write_loop_folder(result, loop_dir, frames=True, progress=progress)
        return _file_loop(
            library,
            loop_dir,
            meta,
            progress=progress,
            source_at=_found(report.source.path, Path.cwd()),
            background_at=_found(cfg.background_path, Path.cwd()),
        )


def add_loop_folder(library: Library, loop_dir, meta: EntryMeta, *, progress=None, warn=None) -> Entry:
    """File an existing ``find`` folder (copied; the original is left as it is).

    Only its regular files and folders are copied: a link (to a file or a
    folder, anywhere) or a special file is left out and named through
    ``warn`` (one line each). The source clip is looked for as ``videoloop
    export`` does (its recorded path, else beside the folder, checked by
    fingerprint); the entry records it portably either way.

    Raises
    ------
    InputUnreadable
        No readable ``report.json`` (missing, a link, a FIFO, damaged, nested too deeply).
    NoLoopFound
        The report's loop is not good.
    """

    loop_dir = Path(loop_dir)
    try:
        read_json(loop_dir / "report.json", what="report.json")
    except FileNotFoundError:
        raise InputUnreadable(
            loop_dir / "report.json", "no report.json here; run `videoloop find` first"
        ) from None
    except ValueError as err:
        raise InputUnreadable(loop_dir / "report.json", str(err)) from None
    report = load_report(loop_dir)  # raises InputUnreadable when damaged
    beside = loop_dir.absolute().parent
    try:
        source_at = _found(check_source(report), Path.cwd())  # check_source's paths are from here
    except InputUnreadable:  # not there: recorded where the report says, and `list` says it is missing
        source_at = _found(report.source.path, beside)
    background_at = _found(report.report.params.get("background_path"), beside)
    with library.staging() as staging:
        staged = staging / "entry"
        copy_tree(loop_dir, staged, skip=lambda rel: Path(rel).name.startswith("."), warn=warn)
        for stale in ("plate.png", "loop.mp4", "rotoscope", "entry.json"):
            p = staged / stale
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
        good = report.report.loop is not None and report.report.loop.good
        if good and not (staged / "frames").is_dir():
            # `find` writes frames/ only on request (--frames); an entry holds them: made from the clip
            write_loop_frames(load_report(staged), staged / "frames", source=source_at, progress=progress)
        return _file_loop(
            library, staged, meta, progress=progress, source_at=source_at, background_at=background_at
        )


def _conceptual(motion) -> dict | None:
    """The walk's pose in the four-pose conceptual model (issue 16), None for a skeleton that is not a biped's."""

    try:
        return classify_walk(motion).to_dict()
    except (ValueError, VideoloopError):
        return None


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
        extra = {"cycle": cycle, "conceptual": _conceptual(motion)}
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
