"""``videoloop library``: file loops and mocap clips in a motion library, browse it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import click

from ..errors import InputUnreadable
from ..inputs import is_bvh
from ..library import EntryMeta, Library, add_bvh, add_clip, add_loop_folder, build_gallery
from ..library.entry import slugify
from ..library.gallery import facts_rows
from ..library.relink import relink as do_relink
from ..pipeline import FindConfig
from .find import build_config
from .options import InputPath, Progress, SourcePath, force_option, json_option, quiet_option

__all__ = ["library"]

EPILOG = """\b
Examples:
  videoloop library add samples/walker_green.mp4 --subject female --motion walk --tag synthetic
  videoloop library add walk.loop/ --subject child --motion walk --title "Child walk, side"
  videoloop library add walk.bvh --motion walk --style neutral --actor "A. Performer"
  videoloop library list --motion walk --json
  videoloop library show female-walk
  videoloop library export female-walk ~/Desktop/female-walk
  videoloop library remove female-walk
  videoloop library reindex
  videoloop library relink --search /mnt/footage
  videoloop library gallery -o site/ --force
  VIDEOLOOP_LIBRARY=~/studio-library videoloop library list
"""


def _lib(ctx: click.Context):

    return Library(ctx.obj["library"])


def _num(v, spec=".2f") -> str:
    return format(v, spec) if isinstance(v, (int, float)) and not isinstance(v, bool) else "?"


def _safe(text) -> str:
    """Text for the terminal: control and formatting characters (escape sequences, bidi
    overrides, newlines) shown escaped, never sent to the terminal."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in text)


def _warn_problems(problems, *, quiet: bool) -> None:
    if quiet:
        return
    for p in problems:
        click.echo(
            f"videoloop: warning: skipped damaged entry {_safe(p.folder.name)}: {_safe(p.reason)}", err=True
        )


def _warner(quiet: bool):
    def warn(message: str) -> None:
        if not quiet:
            click.echo(f"videoloop: warning: {_safe(message)}", err=True)

    return warn


@click.group(epilog=EPILOG)
@click.option(
    "--library",
    "library_dir",
    type=click.Path(file_okay=False, path_type=Path),
    envvar="VIDEOLOOP_LIBRARY",
    default="library",
    show_default=True,
    show_envvar=True,
    help="The library folder (any folder; created on the first add).",
)
@click.pass_context
def library(ctx, library_dir):
    """A catalogue of loops and motion-capture clips, with a browsable gallery.

    Each entry is a folder LIBRARY/entries/ID/ with entry.json and its files;
    index.json is derived from them (rebuild it with `reindex`).
    """
    ctx.ensure_object(dict)
    ctx.obj["library"] = library_dir


ADD_EPILOG = """\b
Examples:
  videoloop library add clip.mp4 --subject female --motion walk --tag slow --tag side
  videoloop library add clip.mp4 --subject animal --motion run --matte difference --background plate.png
  videoloop library add walk.loop/ --subject male --motion walk
  videoloop library add walk.bvh --motion walk --style neutral --actor "J. Doe"
"""


@library.command(epilog=ADD_EPILOG)
@click.argument("source", type=SourcePath())
@click.option(
    "--subject",
    help="Subject class: male, female, child, animal, other ... (required for clips and find folders).",
)
@click.option("--motion", required=True, help="walk, run, hop, jump, carry ...")
@click.option(
    "--title", help="Title (default: subject, motion and the source's name); the id is made from it."
)
@click.option("--tag", "tags", multiple=True, help="A tag (repeatable).")
@click.option("--notes", default="", help="Free-text notes.")
@click.option("--style", help="BVH: the style preset this clip shows (neutral, elderly, sad ...).")
@click.option("--actor", help="BVH: the performer.")
@click.option(
    "--fps", type=click.FloatRange(min=0, min_open=True), help="Clips: frame rate of an image sequence."
)
@click.option("--start", type=click.IntRange(min=0), help="Clips: first frame to use.")
@click.option("--end", type=click.IntRange(min=0), help="Clips: last frame to use (inclusive).")
@click.option(
    "--matte",
    type=click.Choice(["auto", "chroma", "difference", "none"]),
    default="auto",
    show_default=True,
    help="Clips: how to cut the subject out.",
)
@click.option("--key", default="auto", show_default=True, help="Clips: chroma key colour.")
@click.option("--background", type=InputPath(), help="Clips: clean plate for --matte difference.")
@json_option
@quiet_option
@click.pass_context
def add(
    ctx,
    source,
    subject,
    motion,
    title,
    tags,
    notes,
    style,
    actor,
    fps,
    start,
    end,
    matte,
    key,
    background,
    as_json,
    quiet,
):
    """File SOURCE: a clip (runs find and the exports), a find folder (NAME.loop/) or a BVH file.

    Only good loops are filed (exit 3 otherwise, nothing written). Prints the
    new entry's id.
    """

    lib = _lib(ctx)
    if not source.exists() and not any(c in str(source) for c in "%*"):
        raise InputUnreadable(source, "no such file or folder")
    bvh = source.is_file() and is_bvh(source)
    is_loop = source.is_dir() and (source / "report.json").is_file()
    if not bvh and subject is None:
        raise click.UsageError(
            "--subject is required for a clip or a find folder (male, female, child, animal ...)"
        )
    if not bvh and (style or actor):
        raise click.UsageError("--style and --actor are for BVH clips")
    try:
        meta = EntryMeta(
            subject=subject or "other",
            motion=motion,
            title=title,
            tags=tags,
            notes=notes,
            style=style,
            actor=actor,
        )
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    progress = Progress(quiet=quiet or as_json)
    try:
        if bvh:
            entry = add_bvh(lib, source, meta)
        elif is_loop:
            entry = add_loop_folder(lib, source, meta, progress=progress, warn=_warner(quiet or as_json))
        else:
            try:
                # the same defaults as `videoloop find`
                defaults = FindConfig()
                config = build_config(
                    fps=fps,
                    start=start,
                    end=end,
                    matte=matte,
                    key=key,
                    background=background,
                    min_length=None,
                    max_length=None,
                    cycles=defaults.loop.cycles,
                    gait=defaults.loop.gait,
                    max_seam=defaults.loop.max_seam,
                    sigma=None,
                    filter_m=defaults.similarity.filter_m,
                    feature_size=defaults.similarity.features.size,
                    analysis_size=defaults.analysis_size,
                    align=defaults.track.align,
                    margin=defaults.track.margin_frac,
                )
            except ValueError as err:
                raise click.BadParameter(str(err)) from err
            entry = add_clip(lib, str(source), meta, config=config, progress=progress)
    finally:
        progress.done()
    if as_json:
        click.echo(json.dumps(entry.data, indent=1))
    elif not quiet:
        click.echo(entry.id)
        click.echo(
            f"added {entry.kind} entry {entry.id!r} to {_safe(lib.root)}/ ({', '.join(sorted(entry.files))})",
            err=True,
        )


LIST_EPILOG = """\b
Examples:
  videoloop library list
  videoloop library list --motion walk --subject child
  videoloop library list --tag slow --json
"""


def _source_note(statuses) -> str:
    bad = [st for st in statuses if not st.ok]
    if not bad:
        return ""
    words = {"source": "source", "background": "clean plate"}
    return "  " + " ".join(f"[{words.get(st.role, st.role)} {st.state}: {st.recorded}]" for st in bad)


@library.command(name="list", epilog=LIST_EPILOG)
@click.option("--motion", help="Only this motion.")
@click.option("--subject", help="Only this subject class.")
@click.option("--tag", "tags", multiple=True, help="Only entries with this tag (repeatable: all must match).")
@click.option("--kind", type=click.Choice(["loop", "mocap"]), help="Only video loops or mocap clips.")
@json_option
@quiet_option
@click.pass_context
def list_(ctx, motion, subject, tags, kind, as_json, quiet):
    """List the entries (damaged ones are reported on stderr and skipped) and the style presets.

    A loop whose source clip (or clean plate) is not where the entry says is
    marked [source missing: PATH] (or changed: another size); `relink` finds
    moved ones.
    """

    lib = _lib(ctx)
    scan = lib.scan()
    chosen = scan.filter(
        kind=kind,
        subject=subject and slugify(subject),
        motion=motion and slugify(motion),
        tags=tuple(slugify(t) for t in tags),
    )
    styles = lib.styles()
    statuses = {e.id: lib.source_status(e) for e in chosen}
    _warn_problems(scan.problems, quiet=quiet or as_json)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "library": str(lib.root),
                    "entries": [
                        {**e.summary(), "sources": [st.as_dict() for st in statuses[e.id]]} for e in chosen
                    ],
                    "problems": [p.as_dict() for p in scan.problems],
                    "styles": [s.as_dict() for s in styles],
                },
                indent=1,
            )
        )
        return
    if quiet:
        return
    if not chosen:
        click.echo(
            f"no entries{' match' if (motion or subject or tags or kind) else ''} in {_safe(lib.root)}/",
            err=True,
        )
    rows = []
    for e in chosen:
        s = e.summary()
        if e.kind == "loop":
            what = (
                f"{_num(s['loop_frames'], 'd')} frames, {_num(s['seconds'])} s, seam {_num(s['seam_ratio'])}"
            )
        else:
            what = f"BVH {_num(s['total_frames'], 'd')} frames at {_num(s['fps'], 'g')} fps"
            if s["loop_frames"]:
                what += f", cycle {_num(s['loop_frames'], 'd')}"
            if s["style"]:
                what += f", style {s['style']}"
        tags_txt = f"  [{', '.join(e.tags)}]" if e.tags else ""
        rows.append(
            (e.id, e.kind, e.subject, e.motion, what, f"{e.title}{tags_txt}{_source_note(statuses[e.id])}")
        )
    if rows:
        widths = [max(len(_safe(r[k])) for r in rows) for k in range(5)]
        for r in rows:
            cells = [_safe(c).ljust(w) for c, w in zip(r[:5], widths)]
            click.echo(f"{cells[0]}  {cells[1]}  {cells[2]}  {cells[3]}  {cells[4]}  {_safe(r[5])}".rstrip())
    if styles:
        width = max(len(_safe(s.name)) for s in styles)
        for s in styles:
            detail = f"damaged: {s.problem}" if s.problem else s.describe()
            click.echo(f"style {_safe(s.name).ljust(width)}  {_safe(detail)}".rstrip())


@library.command(
    epilog="\b\nExamples:\n  videoloop library show female-walk\n  videoloop library show female-walk --json"
)
@click.argument("entry_id")
@json_option
@click.pass_context
def show(ctx, entry_id, as_json):
    """Show one entry: its facts, its files and where its source clip is."""

    lib = _lib(ctx)
    entry = lib.get(entry_id)
    statuses = lib.source_status(entry)
    if as_json:
        click.echo(
            json.dumps(
                {**entry.data, "folder": str(entry.folder), "sources": [st.as_dict() for st in statuses]},
                indent=1,
            )
        )
        return
    kind = "video loop" if entry.kind == "loop" else "mocap clip"
    click.echo(f"{_safe(entry.title)}  ({entry.id}, {kind})")
    if entry.tags:
        click.echo(f"  tags: {_safe(', '.join(entry.tags))}")
    for label, value in facts_rows(entry):
        click.echo(f"  {label + ':':<14} {_safe(value)}")
    for st in statuses:
        where = os.path.realpath(st.path) if st.path is not None and st.ok else f"{st.state}: {st.recorded}"
        label = {"source": "Source file", "background": "Clean plate"}.get(st.role, st.role)
        click.echo(f"  {label + ':':<14} {_safe(where)}")
    if entry.data.get("notes"):
        click.echo(f"  notes: {_safe(entry.data['notes'])}")
    click.echo(f"  folder: {_safe(entry.folder)}")
    for role, rel in sorted(entry.files.items()):
        click.echo(f"    {_safe(role):<15} {_safe(rel)}")


@library.command(epilog="\b\nExamples:\n  videoloop library remove female-walk-2")
@click.argument("entry_id")
@quiet_option
@click.pass_context
def remove(ctx, entry_id, quiet):
    """Delete entry ENTRY_ID (its folder and files) from the library."""
    lib = _lib(ctx)
    lib.remove(entry_id)
    if not quiet:
        click.echo(f"removed {entry_id}", err=True)


@library.command(
    epilog="\b\nExamples:\n  videoloop library export female-walk ./female-walk\n"
    "  videoloop library export female-walk /mnt/share/female-walk --force"
)
@click.argument("entry_id")
@click.argument("dest", type=click.Path(path_type=Path))
@force_option
@quiet_option
@click.pass_context
def export(ctx, entry_id, dest, force, quiet):
    """Copy entry ENTRY_ID's folder (entry.json and all its files) to the new folder DEST.

    DEST is then a loop folder that `videoloop export DEST --gif ...` reads:
    its report names the source clip where the library finds it. DEST may
    not be the library, hold it, or lie inside it (exit 6); links and
    special files in the entry are left out, with a warning.
    """
    out = _lib(ctx).export(entry_id, dest, force=force, warn=_warner(quiet))
    if not quiet:
        click.echo(f"wrote {_safe(out)}/", err=True)


@library.command(epilog="\b\nExamples:\n  videoloop library reindex\n  videoloop library reindex --json")
@json_option
@quiet_option
@click.pass_context
def reindex(ctx, as_json, quiet):
    """Rebuild index.json from the entry folders; remove what killed adds left behind."""
    res = _lib(ctx).reindex()
    if as_json:
        click.echo(
            json.dumps(
                {
                    "index": str(res.index),
                    "entries": [e.id for e in res.scan.entries],
                    "problems": [p.as_dict() for p in res.scan.problems],
                    "removed": list(res.removed),
                },
                indent=1,
            )
        )
        return
    _warn_problems(res.scan.problems, quiet=quiet)
    if not quiet:
        click.echo(
            f"indexed {len(res.scan.entries)} entries in {res.index}"
            f"{f'; {len(res.scan.problems)} damaged skipped' if res.scan.problems else ''}"
            f"{f'; removed {len(res.removed)} leftover temporary folders' if res.removed else ''}",
            err=True,
        )


@library.command(
    epilog="\b\nExamples:\n  videoloop library gallery\n  videoloop library gallery -o site/ --force\n"
    "  xdg-open library/site/index.html"
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False, path_type=Path),
    help="Site folder to write (default LIBRARY/site).",
)
@click.option(
    "--frames-zip/--frames-files",
    default=build_gallery.__kwdefaults__["frames_zip"],
    help="Offer each loop's PNG sequence as one zip (default; made once: a site links the unchanged "
    "zips of the site it replaces or of LIBRARY/site), or as its files one by one, hard-linked "
    "(no zip: no frame bytes on the library's disk).",
)
@force_option
@json_option
@quiet_option
@click.pass_context
def gallery(ctx, output, frames_zip, force, as_json, quiet):
    """Write a static gallery site (works from file://, no server, no network).

    The site may not be the library, hold it, or lie inside its entries or
    styles (exit 6). A full disk is an error (exit 6) and an earlier site is
    left as it was.
    """

    lib = _lib(ctx)
    dest = output or lib.root / "site"
    progress = Progress(quiet=quiet or as_json)
    try:
        info = build_gallery(lib, dest, force=force, frames_zip=frames_zip, progress=progress)
    finally:
        progress.done()
    _warn_problems(info.skipped, quiet=quiet or as_json)
    warn = _warner(quiet or as_json)
    for message in info.warnings:
        warn(message)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "site": str(info.folder),
                    "index": str(info.index),
                    "entries": list(info.entries),
                    "problems": [p.as_dict() for p in info.skipped],
                    "styles": list(info.styles),
                    "warnings": list(info.warnings),
                    "zips": {"written": info.zips_written, "linked": info.zips_linked},
                },
                indent=1,
            )
        )
    elif not quiet:
        click.echo(f"wrote {_safe(info.index)} ({len(info.entries)} entries)", err=True)


RELINK_EPILOG = """\b
Examples:
  videoloop library relink --search /mnt/footage
  videoloop library relink ~/studio-library --search ~/Videos --search /media/usb --dry-run
  videoloop library relink --search . --json
"""


@library.command(epilog=RELINK_EPILOG)
@click.argument(
    "library_arg", metavar="[LIB]", required=False, type=click.Path(file_okay=False, path_type=Path)
)
@click.option(
    "--search",
    "search",
    multiple=True,
    required=True,
    type=click.Path(exists=True, file_okay=False, path_type=Path),
    help="A folder to look in (repeatable; searched recursively, links not followed).",
)
@click.option("--dry-run", is_flag=True, help="Only say what would change.")
@json_option
@quiet_option
@click.pass_context
def relink(ctx, library_arg, search, dry_run, as_json, quiet):
    """Find moved source clips (and clean plates) by fingerprint and record where they are now.

    LIB defaults to --library. Entries whose clip is still where they say are
    left alone; the others are updated atomically under the library's lock.
    Exit 4 when some remain missing or an entry could not be rewritten (the
    others found are still recorded).
    """

    lib = Library(library_arg) if library_arg is not None else _lib(ctx)
    res = do_relink(lib, search, dry_run=dry_run)
    if as_json:
        click.echo(json.dumps(res.as_dict(), indent=1))
    elif not quiet:
        verb = "would relink" if dry_run else "relinked"
        for r in res.relinked:
            click.echo(f"{verb} {r.entry_id} {r.role}: {_safe(r.old)} -> {_safe(r.new)}")
        click.echo(
            f"{len(res.relinked)} {verb}, {res.ok} already in place, {len(res.missing)} not found "
            f"({res.files_checked} files looked at)",
            err=True,
        )
    if res.problems:
        i, why = res.problems[0]
        more = f" (and {len(res.problems) - 1} more)" if len(res.problems) > 1 else ""
        raise InputUnreadable(lib.root / "entries" / i, f"not relinked: {_safe(why)}{more}")
    if res.missing:
        names = ", ".join(f"{i} ({r})" for i, r, _ in res.missing[:5])
        more = f" and {len(res.missing) - 5} more" if len(res.missing) > 5 else ""
        raise InputUnreadable(lib.root, f"not found in the searched folders: {_safe(names)}{more}")
