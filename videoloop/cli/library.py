"""``videoloop library``: file loops and mocap clips in a motion library, browse it."""

from __future__ import annotations

import json
from pathlib import Path

import click

from .options import InputPath, Progress, force_option, is_bvh, json_option, quiet_option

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
  videoloop library gallery -o site/ --force
  VIDEOLOOP_LIBRARY=~/studio-library videoloop library list
"""


def _lib(ctx: click.Context):
    from ..library import Library

    return Library(ctx.obj["library"])


def _num(v, spec=".2f") -> str:
    return format(v, spec) if isinstance(v, (int, float)) else "?"


def _warn_problems(problems, *, quiet: bool) -> None:
    if quiet:
        return
    for p in problems:
        click.echo(f"videoloop: warning: skipped damaged entry {p.folder.name}: {p.reason}", err=True)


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
@click.argument("source", type=click.Path(path_type=Path))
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
    from ..library import EntryMeta, add_bvh, add_clip, add_loop_folder

    lib = _lib(ctx)
    if not source.exists() and not any(c in str(source) for c in "%*"):
        from ..errors import InputUnreadable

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
            entry = add_loop_folder(lib, source, meta, progress=progress)
        else:
            from ..pipeline import FindConfig
            from .find import build_config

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
                    align=defaults.align,
                    margin=defaults.margin_frac,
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
            f"added {entry.kind} entry {entry.id!r} to {lib.root}/ ({', '.join(sorted(entry.files))})",
            err=True,
        )


LIST_EPILOG = """\b
Examples:
  videoloop library list
  videoloop library list --motion walk --subject child
  videoloop library list --tag slow --json
"""


@library.command(name="list", epilog=LIST_EPILOG)
@click.option("--motion", help="Only this motion.")
@click.option("--subject", help="Only this subject class.")
@click.option("--tag", "tags", multiple=True, help="Only entries with this tag (repeatable: all must match).")
@click.option("--kind", type=click.Choice(["loop", "mocap"]), help="Only video loops or mocap clips.")
@json_option
@quiet_option
@click.pass_context
def list_(ctx, motion, subject, tags, kind, as_json, quiet):
    """List the entries (damaged ones are reported on stderr and skipped) and the style presets."""
    from ..library.entry import slugify

    lib = _lib(ctx)
    scan = lib.scan()
    chosen = scan.filter(
        kind=kind,
        subject=subject and slugify(subject),
        motion=motion and slugify(motion),
        tags=tuple(slugify(t) for t in tags),
    )
    styles = lib.styles()
    _warn_problems(scan.problems, quiet=quiet or as_json)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "library": str(lib.root),
                    "entries": [e.summary() for e in chosen],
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
            f"no entries{' match' if (motion or subject or tags or kind) else ''} in {lib.root}/", err=True
        )
    for e in chosen:
        s = e.summary()
        if e.kind == "loop":
            what = f"{s['loop_frames']} frames, {_num(s['seconds'])} s, seam {_num(s['seam_ratio'])}"
        else:
            what = f"BVH {s['total_frames']} frames at {_num(s['fps'], 'g')} fps"
            if s["loop_frames"]:
                what += f", cycle {s['loop_frames']}"
            if s["style"]:
                what += f", style {s['style']}"
        tags_txt = f"  [{', '.join(e.tags)}]" if e.tags else ""
        click.echo(f"{e.id:<32} {e.kind:<5} {e.subject:<8} {e.motion:<8} {what}  {e.title}{tags_txt}")
    for s in styles:
        detail = f"damaged: {s.problem}" if s.problem else s.describe()
        click.echo(f"style {s.name:<26} {detail}")


@library.command(
    epilog="\b\nExamples:\n  videoloop library show female-walk\n  videoloop library show female-walk --json"
)
@click.argument("entry_id")
@json_option
@click.pass_context
def show(ctx, entry_id, as_json):
    """Show one entry: its facts and files."""
    from ..library.gallery import facts_rows

    entry = _lib(ctx).get(entry_id)
    if as_json:
        click.echo(json.dumps({**entry.data, "folder": str(entry.folder)}, indent=1))
        return
    click.echo(f"{entry.title}  ({entry.id}, {'video loop' if entry.kind == 'loop' else 'mocap clip'})")
    if entry.tags:
        click.echo(f"  tags: {', '.join(entry.tags)}")
    for label, value in facts_rows(entry):
        click.echo(f"  {label + ':':<14} {value}")
    if entry.data.get("notes"):
        click.echo(f"  notes: {entry.data['notes']}")
    click.echo(f"  folder: {entry.folder}")
    for role, rel in sorted(entry.files.items()):
        click.echo(f"    {role:<15} {rel}")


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
    """Copy entry ENTRY_ID's folder (entry.json and all its files) to the new folder DEST."""
    out = _lib(ctx).export(entry_id, dest, force=force)
    if not quiet:
        click.echo(f"wrote {out}/", err=True)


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
@force_option
@json_option
@quiet_option
@click.pass_context
def gallery(ctx, output, force, as_json, quiet):
    """Write a static gallery site (works from file://, no server, no network)."""
    from ..library import build_gallery

    lib = _lib(ctx)
    dest = output or lib.root / "site"
    progress = Progress(quiet=quiet or as_json)
    try:
        info = build_gallery(lib, dest, force=force, progress=progress)
    finally:
        progress.done()
    _warn_problems(info.skipped, quiet=quiet or as_json)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "site": str(info.folder),
                    "index": str(info.index),
                    "entries": list(info.entries),
                    "problems": [p.as_dict() for p in info.skipped],
                    "styles": list(info.styles),
                },
                indent=1,
            )
        )
    elif not quiet:
        click.echo(f"wrote {info.index} ({len(info.entries)} entries)", err=True)
