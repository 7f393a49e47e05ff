"""The gallery: a static site to browse a library, working from ``file://``.

Layout of the site folder::

    index.html                 every entry with its looping preview; filters
    assets/gallery.css, .js    plain CSS and JS (no framework, no network)
    entries/<id>/index.html    the entry: plate, preview, movie, facts, downloads
    entries/<id>/...           copies (hard links where possible) of the assets,
                               <id>-frames.zip (the RGBA sequence, its sidecar
                               and the rotoscope scripts; made once: a site
                               links the zip of the site it replaces, or of
                               the library's own site LIBRARY/site, when it
                               was made from the same files, by name, size,
                               time and mode; see :mod:`.frames_zip`)

The filters (subject, motion, tag) are kept in the URL hash
(``index.html#motion=walk&tag=slow``). Every page sets ``data-ok`` on its
images once loaded (``"0"`` for a broken one, drawn outlined). Damaged
entries are listed as skipped, never fatal. The site is written atomically
(:func:`videoloop.fsutil.atomic_dir`).

Safety: every value shown is escaped (numbers are formatted, never pasted
from the JSON), entries are type-checked when read
(:func:`videoloop.library.entry.entry_from_dict`), and every page carries a
Content-Security-Policy that allows scripts, styles, images and media from
the site's own files only (no inline script, no inline handlers, no
``javascript:`` URLs, no network). Assets are published only when they are
regular files inside the entry: a link or a FIFO in the frames folder is
left out of the zip and named in :attr:`GalleryInfo.warnings`. A file that
vanished from the library while the site was built skips its entry; a
failure to *write* the site (a full disk) is an error, and the earlier site
is left as it was.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import html
import math
import os
import shutil
import stat
from importlib import resources
from pathlib import Path
from urllib.parse import quote

from ..fsutil import atomic_dir
from ..style.modify import POSTURE_PRESETS, RECIPES
from ..style.preset import preset_from_dict, preset_holds
from ..style.proportional.preset import proportional_from_dict
from .entry import Entry, EntryProblem
from .frames_zip import Unreadable as _Unreadable
from .frames_zip import link_or_copy as _link_or_copy
from .frames_zip import publish_frames_files, publish_frames_zip
from .safeio import read_json
from .store import Library, check_outside_library

__all__ = ["GalleryInfo", "build_gallery", "DOWNLOADS", "CSP"]

#: The Content-Security-Policy of every page: the site's own files only, no inline script.
CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; media-src 'self'; "
    "connect-src 'none'; object-src 'none'; base-uri 'none'; form-action 'none'"
)

#: The downloads' item for frames published one by one (``frames_zip=False``).
FRAMES_FILES_LABEL = "PNG sequence, RGBA, with sidecar and rotoscope scripts (one file each)"

#: Download links of an entry page: (files role, label), in page order.
DOWNLOADS = (
    ("gif", "Looping GIF"),
    ("movie", "Movie (MP4)"),
    ("frames_zip", "PNG sequence, RGBA (zip, with sidecar and rotoscope scripts)"),
    ("blender_script", "Blender import script"),
    ("maya_script", "Maya import script"),
    ("plate", "Photo plate (PNG)"),
    ("report", "report.json (the find report)"),
    ("similarity", "Similarity map (PNG)"),
    ("bvh", "BVH motion capture"),
    ("entry", "entry.json (catalogue record)"),
)


@dataclasses.dataclass(frozen=True)
class GalleryInfo:
    """What :func:`build_gallery` wrote.

    Attributes
    ----------
    folder : Path
        The site folder.
    index : Path
        Its ``index.html``.
    entries : tuple of str
        Ids of the entries shown.
    skipped : tuple of EntryProblem
        Damaged entries left out.
    styles : tuple of str
        Style presets listed.
    warnings : tuple of str
        Files left out (links, special files), one line each.
    zips_written, zips_linked : int
        Frames zips written for this site, and zips built earlier (the site
        replaced, the library's site) linked again unchanged.
    """

    folder: Path
    index: Path
    entries: tuple
    skipped: tuple
    styles: tuple
    warnings: tuple = ()
    zips_written: int = 0
    zips_linked: int = 0


def _e(text) -> str:
    return html.escape("" if text is None else str(text), quote=True)


def _size(n: int) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"  # pragma: no cover


def _copy_assets(entry: Entry, out: Path, warn, earlier=(), *, frames_zip: bool = True) -> tuple:
    """Copy what the pages link to; returns (role -> file name in ``out``, how the frames were published).

    ``earlier``: folders of sites built before (the site being replaced, the
    library's own site) whose ``<id>/<id>-frames.zip`` is linked when it was
    made from the same files (:func:`~.frames_zip.publish_frames_zip`).
    ``frames_zip=False``: the frames folder's regular files are published one
    by one instead (hard links: no bytes on the same disk), in ``<id>-frames/``.
    """
    out.mkdir(parents=True, exist_ok=True)
    got, how = {}, None
    for role, rel in entry.files.items():
        if rel.endswith("/"):
            continue
        name = Path(rel).name
        if (out / name).exists():
            name = f"{role}-{name}"
        _link_or_copy(entry.folder / rel, out / name)
        got[role] = name
    frames = entry.file("frames")
    if frames is not None and frames.is_dir() and not frames.is_symlink() and not frames_zip:
        name = f"{entry.id}-frames"
        if (out / name).exists():
            name = f"frames-{name}"
        how = publish_frames_files(frames, out / name, warn)
        got["frames_files"] = name
    elif frames is not None and frames.is_dir() and not frames.is_symlink():
        name = f"{entry.id}-frames.zip"
        how = publish_frames_zip(
            frames, out / name, f"{entry.id}-frames", warn, [e / entry.id / name for e in earlier]
        )
        got["frames_zip"] = name
    _link_or_copy(entry.folder / "entry.json", out / "entry.json")
    got["entry"] = "entry.json"
    return got, how


def _publish_modes(folder: Path) -> None:
    """Give the site's own folders and files the umask's usual modes; hard links are left alone.

    A file hard-linked from the library (or an earlier site) is the library's
    file: changing its mode here would change the library's.
    """
    mask = os.umask(0)
    os.umask(mask)
    for root, _dirs, names in os.walk(folder):
        os.chmod(root, 0o777 & ~mask)
        for name in names:
            path = os.path.join(root, name)
            st = os.lstat(path)
            if stat.S_ISREG(st.st_mode) and st.st_nlink == 1:
                os.chmod(path, 0o666 & ~mask)


def _fmt(v, digits=2) -> str:
    """A number or text for a page: floats to ``digits`` places, ints as ints, None as a dash."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}" if math.isfinite(v) else "–"
    if isinstance(v, int):
        return str(v)
    return str(v)


def facts_rows(entry: Entry) -> list[tuple[str, str]]:
    """The (label, value) facts shown for an entry."""
    d = entry.data
    src = d.get("source") or {}
    rows = [("Subject", d["subject"]), ("Motion", d["motion"])]
    if d.get("style"):
        rows.append(("Style", d["style"]))
    if d.get("actor"):
        rows.append(("Actor", d["actor"]))
    if entry.kind == "loop":
        loop = d.get("loop") or {}
        fps = src.get("fps")
        rows += [
            ("Total frames", _fmt(src.get("total_frames"))),
            ("Best frames", _fmt(loop.get("best_frames"))),
            ("Range", _fmt(loop.get("range"))),
            (
                "Loop length",
                f"{_fmt(loop.get('length'))} frames ({_fmt(loop.get('start'))}..{_fmt(loop.get('stop'))})",
            ),
            ("Frame rate", f"{fps:g} fps" if isinstance(fps, (int, float)) else "–"),
            ("Seconds", f"{_fmt(loop.get('seconds'))} s per cycle"),
            ("Seam ratio", _fmt(loop.get("seam_ratio"))),
            ("Source", f"{_fmt(src.get('name'))}, {_fmt(src.get('width'))}×{_fmt(src.get('height'))}"),
        ]
    else:
        fps = src.get("fps")
        rows += [
            ("Total frames", _fmt(src.get("total_frames"))),
            ("Frame rate", f"{fps:g} fps" if isinstance(fps, (int, float)) else "–"),
            ("Seconds", f"{_fmt(src.get('duration_s'))} s"),
            ("Joints", _fmt(src.get("joints"))),
            ("Channels", _fmt(src.get("channels"))),
            ("Source", _fmt(src.get("name"))),
        ]
        cycle = (d.get("mocap") or {}).get("cycle")
        if cycle:
            rows += [
                (
                    "Cycle",
                    f"{_fmt(cycle.get('length'))} frames ({_fmt(cycle.get('start'))}..{_fmt(cycle.get('stop'))}), "
                    f"{_fmt(cycle.get('seconds'))} s{'' if cycle.get('good') else ' (poor seam)'}",
                ),
                ("Best frames", _fmt(cycle.get("best_frames"))),
                ("Range", _fmt(cycle.get("range"))),
                ("Seam ratio", _fmt(cycle.get("seam_ratio"))),
            ]
    created = str(d.get("created") or "")
    if created.endswith("+00:00"):
        created = created[:16].replace("T", " ") + " UTC"
    rows.append(("Added", created or "–"))
    return rows


def _page(title: str, body: str, *, root: str) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f'<meta http-equiv="Content-Security-Policy" content="{_e(CSP)}">\n'
        '<meta name="referrer" content="no-referrer">\n'
        f'<title>{_e(title)}</title>\n<link rel="stylesheet" href="{root}assets/gallery.css">\n'
        f'</head>\n<body>\n{body}\n<script src="{root}assets/gallery.js"></script>\n</body>\n</html>\n'
    )


def _chips(entry: Entry) -> str:
    items = [f'<li class="kind-{_e(entry.kind)}">{"mocap" if entry.kind == "mocap" else "video loop"}</li>']
    items += [f"<li>{_e(t)}</li>" for t in entry.tags]
    return f'<ul class="chips">{"".join(items)}</ul>'


def _card(entry: Entry, assets: dict) -> str:
    d = entry.data
    preview = assets.get("gif")
    img = (
        f'<img src="entries/{_e(entry.id)}/{_e(preview)}" alt="{_e(entry.title)}: looping preview" loading="lazy">'
        if preview
        else "<span>no preview</span>"
    )
    if entry.kind == "loop":
        loop = d.get("loop") or {}
        meta = f"{d['motion']} · {d['subject']} · {_fmt(loop.get('length'))} frames · {_fmt(loop.get('seconds'))} s"
    else:
        src = d.get("source") or {}
        cycle = (d.get("mocap") or {}).get("cycle")
        meta = f"{d['motion']} · {d['subject']} · BVH {_fmt(src.get('total_frames'))} frames"
        if cycle and cycle.get("good"):
            meta += f" · cycle {_fmt(cycle.get('length'))} frames"
        if d.get("style"):
            meta += f" · {d['style']}"
    meta = _e(meta)
    return (
        f'<li data-id="{_e(entry.id)}" data-kind="{_e(entry.kind)}" data-subject="{_e(d["subject"])}" '
        f'data-motion="{_e(d["motion"])}" data-tags="{_e(" ".join(entry.tags))}">'
        f'<a class="card" href="entries/{_e(entry.id)}/index.html">'
        f'<div class="thumb">{img}</div><div class="text"><h2>{_e(entry.title)}</h2>'
        f'<p class="meta">{meta}</p>{_chips(entry)}</div></a></li>'
    )


def _select(key: str, label: str, values) -> str:
    opts = "".join(f'<option value="{_e(v)}">{_e(v)}</option>' for v in sorted(set(values)))
    return (
        f'<label for="f-{key}">{label}<select id="f-{key}" name="{key}">'
        f'<option value="">all</option>{opts}</select></label>'
    )


def _style_line(style) -> tuple[str | None, str]:
    """``(method, line)`` of a library preset: its method, what it holds, timing, source, licence.

    The file is read again as the library reads it (:func:`~.safeio.read_json`:
    no link, no FIFO, bounded); when that fails the library's own description is kept.
    """

    try:
        d = read_json(style.path, what=style.path.name)
        if not isinstance(d, dict):
            raise ValueError("not an object")
        pr = proportional_from_dict(d) if d.get("method") == "proportional" else preset_from_dict(d)
    except (OSError, ValueError, TypeError, KeyError):
        return None, style.describe()
    method, holds = preset_holds(pr)
    src = pr.source if isinstance(pr.source, dict) else {}
    bits = [f"{method}: {holds}"]
    if pr.timing_ratio is not None:
        bits.append(f"timing x{pr.timing_ratio:.3g}")
    learned = " -> ".join(str((src.get(k) or {}).get("name") or "?") for k in ("neutral", "styled"))
    bits.append(f"learned from {learned}")
    if src.get("licence"):
        bits.append(f"licence: {src.get('licence')}")
    return method, ", ".join(bits)


def _styles_html(styles) -> str:
    """The index's Styles part: the library's presets (both methods), the built-in recipes and postures."""

    rows = []
    for s in styles:
        method, line = (None, "") if s.problem else _style_line(s)
        rows.append(
            f'<li data-method="{_e(method or "")}"><strong>{_e(s.name)}</strong>'
            f"{' – ' + _e(line) if line else ''}"
            f"{' <em>(damaged: ' + _e(s.problem) + ')</em>' if s.problem else ''}</li>"
        )
    presets = (
        f'<ul class="style-presets">{"".join(rows)}</ul>'
        if rows
        else "<p>None yet: <code>videoloop style learn NEUTRAL.bvh STYLED.bvh --name NAME</code> adds one.</p>"
    )
    recipes = "".join(
        f'<tr data-recipe="{_e(name)}"><th scope="row">{_e(name.replace("_", " "))}</th>'
        f"<td>{_e(' '.join(r.letters))}: {_e(r.describe())}</td></tr>"
        for name, r in RECIPES.items()
    )
    postures = "".join(
        f'<tr data-posture="{_e(name)}"><th scope="row">{_e(name)}</th><td>{_e(what)}</td></tr>'
        for name, what in POSTURE_PRESETS.items()
    )
    return (
        '<section class="styles" id="styles"><h2>Styles</h2>'
        "<h3>Style presets in this library</h3>"
        "<p>Keyframe (characteristic mapping) and proportional walk-model presets, for "
        "<code>videoloop style embed WALK.bvh --style NAME</code> and <code>videoloop style editor</code>.</p>"
        f"{presets}"
        "<h3>Procedural recipes (built in)</h3>"
        "<p>The intended styles of Lehtonen &amp; Takala, made from a neutral walk alone: "
        "<code>videoloop style modify WALK.bvh --recipe NAME</code>.</p>"
        f'<table class="facts recipes">{recipes}</table>'
        "<h3>Posture presets (built in)</h3>"
        "<p><code>videoloop style modify WALK.bvh --posture NAME[=SCALE]</code>, on the body's own proportions.</p>"
        f'<table class="facts postures">{postures}</table></section>'
    )


def _index_html(library: Library, shown: list, assets: dict, problems, styles) -> str:
    subjects = [e.subject for e in shown]
    motions = [e.motion for e in shown]
    tags = [t for e in shown for t in e.tags]
    when = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        '<header class="site"><h1>Motion library</h1>'
        f"<p>{len(shown)} entries · cycles of walks, runs, hops and jumps, and motion-capture clips · "
        f"built {when} by videoloop</p></header><main>",
        '<form class="filters" aria-label="Filter entries">',
        _select("subject", "Subject", subjects),
        _select("motion", "Motion", motions),
        _select("tag", "Tag", tags),
        '<button type="reset">Show all</button></form>',
        f'<p id="status" role="status">{len(shown)} of {len(shown)} entries shown</p>',
        '<ul class="cards">',
        *(_card(e, assets[e.id]) for e in shown),
        "</ul>",
    ]
    parts.append(_styles_html(styles))
    if problems:
        rows = "".join(f"<li><code>{_e(p.folder.name)}</code>: {_e(p.reason)}</li>" for p in problems)
        parts.append(f'<section class="problems"><h2>Skipped (damaged) entries</h2><ul>{rows}</ul></section>')
    parts.append("</main>")
    return _page("Motion library", "\n".join(parts), root="")


def _frames_files_html(out: Path, name: str) -> str:
    """The downloads' item for frames published as files: each file a link, under a disclosure."""
    files = sorted(p for p in (out / name).rglob("*") if p.is_file())
    total = sum(p.stat().st_size for p in files)
    items = "".join(
        f'<li><a href="{_e(quote(p.relative_to(out).as_posix()))}" download>'
        f"{_e(p.relative_to(out / name).as_posix())}</a> "
        f'<span class="size">{_e(_size(p.stat().st_size))}</span></li>'
        for p in files
    )
    return (
        f'<li class="frame-files"><details><summary>{_e(FRAMES_FILES_LABEL)} '
        f'<span class="size">{_e(name)}/, {len(files)} files, {_e(_size(total))}</span></summary>'
        f'<ul class="downloads">{items}</ul></details></li>'
    )


def _entry_html(entry: Entry, assets: dict, out: Path) -> str:
    d = entry.data
    figs = []
    if "gif" in assets:
        figs.append(
            f'<figure><div class="preview-box"><img src="{_e(assets["gif"])}" '
            f'alt="{_e(entry.title)}: looping preview"></div><figcaption>Looping preview</figcaption></figure>'
        )
    if "movie" in assets:
        figs.append(
            f'<figure><video src="{_e(assets["movie"])}" controls loop muted playsinline '
            f'preload="metadata"></video><figcaption>Movie: the loop repeated</figcaption></figure>'
        )
    facts = "".join(f'<tr><th scope="row">{_e(k)}</th><td>{_e(v)}</td></tr>' for k, v in facts_rows(entry))
    downloads = []
    for role, label in DOWNLOADS:
        if role in assets:
            size = (out / assets[role]).stat().st_size
            downloads.append(
                f'<li><a href="{_e(assets[role])}" download>{_e(label)}</a> '
                f'<span class="size">{_e(assets[role])}, {_e(_size(size))}</span></li>'
            )
    if "frames_files" in assets:
        downloads.insert(
            sum(r in assets for r in ("gif", "movie")), _frames_files_html(out, assets["frames_files"])
        )
    plate = ""
    if "plate" in assets:
        plate = (
            f'<figure class="plate"><img src="{_e(assets["plate"])}" alt="{_e(entry.title)}: photo plate">'
            f"<figcaption>{_e((d.get('loop') or {}).get('summary') or 'Photo plate')}</figcaption></figure>"
        )
    notes = f'<h2>Notes</h2><p class="notes">{_e(d["notes"])}</p>' if d.get("notes") else ""
    body = (
        '<main><nav class="back"><a href="../../index.html">← All entries</a></nav>'
        f'<div class="entry-head"><h1>{_e(entry.title)}</h1>{_chips(entry)}</div>'
        f'<div class="entry-grid"><div>{"".join(figs)}</div>'
        f'<div><h2>Facts</h2><table class="facts">{facts}</table>'
        f'<h2>Downloads</h2><ul class="downloads">{"".join(downloads)}</ul>{notes}</div></div>'
        f"{plate}</main>"
    )
    return _page(f"{entry.title} – motion library", body, root="../../")


def build_gallery(
    library: Library, dest, *, force: bool = False, frames_zip: bool = True, progress=None
) -> GalleryInfo:
    """Write the gallery site of a library.

    Parameters
    ----------
    library : Library
    dest : str or Path
        The site folder to create (replaced only with ``force``); never the
        library itself, a folder holding it, or a place inside its entries
        or styles (``LIBRARY/site`` is the default and allowed).
    force : bool
    frames_zip : bool
        Offer each loop's frames folder as one zip (made once and shared, see
        :mod:`.frames_zip`), else as its files one by one, hard-linked (the
        site then costs no frame bytes on the library's disk).
    progress : callable(stage, done, total), optional

    Returns
    -------
    GalleryInfo

    Raises
    ------
    OutputRefused
        ``dest`` exists without ``force``, overlaps the library, or cannot be
        written (a full disk: exit 6; an earlier site is left as it was).
    """
    dest = Path(dest)
    check_outside_library(library, dest, allow=("site",))
    scan = library.scan()
    styles = library.styles()
    entries = sorted(scan.entries, key=lambda e: (e.data.get("created", ""), e.id), reverse=True)
    tpl = resources.files("videoloop.library") / "templates"
    warnings: list[str] = []
    # the site being replaced, then the library's own site, lend their frames zips to
    # entries whose frames have not changed (resolved: no link is followed to one)
    earlier = [Path(os.path.realpath(dest)) / "entries"]
    own = Path(os.path.realpath(library.root)) / "site" / "entries"
    if own != earlier[0]:
        earlier.append(own)
    made = {"written": 0, "linked": 0, "files": 0}
    with atomic_dir(dest, force=force) as tmp:
        (tmp / "assets").mkdir()
        for name in ("gallery.css", "gallery.js"):
            (tmp / "assets" / name).write_text((tpl / name).read_text(encoding="utf-8"), encoding="utf-8")
        assets, shown, problems = {}, [], list(scan.problems)
        for k, entry in enumerate(entries):
            if progress is not None:
                progress("gallery", k, len(entries))
            out = tmp / "entries" / entry.id
            said: list[str] = []
            try:
                assets[entry.id], how = _copy_assets(entry, out, said.append, earlier, frames_zip=frames_zip)
            except _Unreadable as err:  # removed or changed while we read it; writing errors propagate
                shutil.rmtree(out, ignore_errors=True)
                problems.append(EntryProblem(entry.folder, f"cannot read its files ({err})"))
                continue
            warnings.extend(said)
            if how is not None:
                made[how] += 1
            (out / "index.html").write_text(_entry_html(entry, assets[entry.id], out), encoding="utf-8")
            shown.append(entry)
        (tmp / "index.html").write_text(
            _index_html(library, shown, assets, problems, styles), encoding="utf-8"
        )
        _publish_modes(tmp)
    if progress is not None:
        progress("gallery", len(entries), len(entries))
    return GalleryInfo(
        folder=dest,
        index=dest / "index.html",
        entries=tuple(e.id for e in shown),
        skipped=tuple(problems),
        styles=tuple(s.name for s in styles),
        warnings=tuple(warnings),
        zips_written=made["written"],
        zips_linked=made["linked"],
    )
