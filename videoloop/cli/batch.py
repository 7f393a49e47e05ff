"""``videoloop batch``: a whole footage archive into library entries, on a Dask cluster."""

from __future__ import annotations

import inspect
import json
import re
import shlex
import sys
from pathlib import Path

import click

from ..batch import BatchConfig, batch_status, glob_regex, require_dask, run_batch
from ..errors import InputUnreadable
from ..library import EntryMeta
from ..pipeline import FindConfig
from .find import build_config
from .find import find as find_command
from .options import json_option, quiet_option

__all__ = ["batch", "find_config_from_options"]

EPILOG = """\b
Examples:
  videoloop batch footage/ --library lib/                 # a local Dask cluster sized to this machine
  videoloop batch footage/ --library lib/ --scheduler tcp://host:8786
  videoloop batch footage/ --library lib/ --glob '**/*-nm-*.avi' --tag casia --find-option --gait=biped
  videoloop batch footage/ --library lib/ --find-option '--matte chroma' --find-option max-seam=2
  videoloop batch --status lib/                           # what is done, failed, pending
"""

#: ``find`` options that are not find settings: the batch decides where results go.
_NOT_FIND_SETTINGS = {"output": "--output", "force": "--force", "as_json": "--json", "quiet": "--quiet"}


def find_config_from_options(values) -> object:
    """``--find-option`` values -> a FindConfig, parsed by ``videoloop find``'s own options.

    Each value is split like a shell would (``'--max-seam 2'``); ``name=value``
    is taken as ``--name=value``. Every ``find`` setting is accepted (``--matte``,
    ``--key``, ``--background``, ``--min-length`` ...); ``--export`` is refused
    (the library makes its standard exports), as are ``--output``, ``--force``,
    ``--json`` and ``--quiet``.
    """
    from click.core import ParameterSource

    args = []
    for value in values:
        for token in shlex.split(value):
            if not token.startswith("-") and re.match(r"[a-z][a-z-]*=", token):
                token = "--" + token
            args.append(token)
    if not args:
        return FindConfig()
    try:
        ctx = find_command.make_context("find", ["-", *args])
    except click.UsageError as err:
        raise click.BadParameter(err.format_message(), param_hint="--find-option") from None
    params = ctx.params
    for name, flag in (*_NOT_FIND_SETTINGS.items(), ("exports", "--export")):
        if ctx.get_parameter_source(name) == ParameterSource.COMMANDLINE:
            raise click.BadParameter(
                f"{flag} is not a find setting; batch files every good loop with the library's exports",
                param_hint="--find-option",
            )
    wanted = inspect.signature(build_config).parameters
    try:
        return build_config(**{k: v for k, v in params.items() if k in wanted})
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="--find-option") from err


def _duration(seconds) -> str:
    if seconds is None:
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def counts_line(c) -> str:
    """``12 added, 1 in library, 5 skipped, 3 no loop, 2 failed, 4 running, 10 pending``."""
    bits = [f"{c.added} added"]
    if c.in_library:
        bits.append(f"{c.in_library} in library")
    bits += [f"{c.skipped} skipped", f"{c.no_loop} no loop", f"{c.failed} failed"]
    if c.running:
        bits.append(f"{c.running} running")
    if c.pending is not None:
        bits.append(f"{c.pending} pending")
    return ", ".join(bits)


class BatchProgress:
    """Progress on stderr: a bar redrawn in place on a terminal, plain lines otherwise.

    On a terminal, failures are printed as lines above the bar; elsewhere
    every clip gets a line. Nothing when quiet.
    """

    def __init__(self, *, quiet: bool, tty: bool | None = None):
        self.quiet = quiet
        self.tty = sys.stderr.isatty() if tty is None else tty
        self._width = 0

    def _line(self, text: str) -> None:
        self._clear()
        click.echo(text, err=True)

    def _clear(self) -> None:
        if self.tty and self._width:
            sys.stderr.write("\r" + " " * self._width + "\r")
            self._width = 0

    def _bar(self, c) -> None:
        total = c.total or 0
        finished = c.done + c.skipped + c.no_loop + c.failed
        frac = finished / total if total else 0.0
        filled = int(round(24 * frac))
        text = f"\rbatch [{'#' * filled}{'.' * (24 - filled)}] {finished}/{total or '?'}: {counts_line(c)}"
        text += f", ETA {_duration(c.eta_s)}" if c.eta_s is not None else ""
        pad = max(0, self._width - len(text))
        sys.stderr.write(text + " " * pad)
        sys.stderr.flush()
        self._width = len(text)

    def __call__(self, event) -> None:
        if self.quiet:
            return
        if event.kind in ("start", "gallery"):
            self._line(f"videoloop batch: {event.message}")
            if self.tty and event.kind == "start":
                self._bar(event.counts)
        elif event.kind == "clip":
            rec = event.record
            if not self.tty or rec["status"] in ("failed", "error"):
                self._line(clip_line(rec, event.counts))
            if self.tty:
                self._bar(event.counts)
        elif event.kind == "end":
            self._clear()


def clip_line(rec: dict, counts=None) -> str:
    """One clip's plain progress line."""
    where = ""
    if counts is not None and counts.total:
        finished = counts.done + counts.skipped + counts.no_loop + counts.failed
        where = f"[{finished}/{counts.total}] "
    text = f"{where}{rec['status']}: {rec['rel']}"
    if rec.get("entry") and rec["status"] != "skipped":
        text += f" -> {rec['entry']}"
    if rec.get("loop_length") and rec["status"] in ("added", "no-loop"):
        ratio = rec.get("seam_ratio")
        text += f" ({rec['loop_length']} frames, seam ratio {ratio:.2f})" if ratio is not None else ""
    if rec["status"] in ("failed", "error", "no-loop", "skipped") and rec.get("reason"):
        code = f"exit {rec['exit_code']}: " if rec["status"] in ("failed", "error") else ""
        text += f": {code}{rec['reason']}"
    return text


def _print_status(st) -> None:
    click.echo(f"library {st.library}: {st.clips} clips recorded")
    click.echo(
        f"  done     {st.done:5d}  ({st.added} added by batches, {st.in_library} already in the library)"
    )
    click.echo(f"  no loop  {st.no_loop:5d}")
    codes = ", ".join(f"exit {k}: {v}" for k, v in st.by_exit_code.items())
    click.echo(f"  failed   {st.failed:5d}" + (f"  ({codes})" if codes else ""))
    if st.pending is None:
        click.echo("  pending      ?  (no archive of a recorded run to compare with)")
    else:
        click.echo(f"  pending  {st.pending:5d}  (of {st.last_run['archive']}, what a rerun would do)")
    if st.failures:
        click.echo("failed:")
        for f in st.failures:
            click.echo(f"  {f['rel']}: exit {f['exit_code']}: {f['reason']}")
        if st.failed > len(st.failures):
            click.echo(f"  ... and {st.failed - len(st.failures)} more (see the state file)")


@click.command(epilog=EPILOG)
@click.argument("archive", required=False, type=click.Path(path_type=Path))
@click.option(
    "--library",
    "library_dir",
    type=click.Path(file_okay=False, path_type=Path),
    envvar="VIDEOLOOP_LIBRARY",
    default="library",
    show_default=True,
    help="The library to fill (created when needed).",
)
@click.option(
    "--status",
    "status_dir",
    type=click.Path(file_okay=False, path_type=Path),
    metavar="LIBRARY",
    help="Print what the batches of LIBRARY have done, failed and left pending, and exit.",
)
@click.option(
    "--glob", "pattern", metavar="PATTERN", help="Only clips whose path matches, e.g. '**/*-nm-*.avi'."
)
@click.option("--tag", "tags", multiple=True, help="A tag for every new entry (repeatable).")
@click.option("--subject", default="other", show_default=True, help="Subject of the new entries.")
@click.option("--motion", default="walk", show_default=True, help="Motion of the new entries.")
@click.option(
    "--find-option",
    "find_options",
    multiple=True,
    metavar="OPTION",
    help="A `videoloop find` setting for every clip, e.g. --find-option --gait=biped or "
    "--find-option 'max-seam=2' (repeatable).",
)
@click.option("--scheduler", metavar="ADDRESS", help="An existing Dask scheduler, e.g. tcp://host:8786.")
@click.option("--workers", type=click.IntRange(min=1), help="Local cluster: worker processes [one per core].")
@click.option(
    "--memory-limit",
    default="auto",
    show_default=True,
    help="Local cluster: memory per worker, e.g. 2GiB (auto: memory / workers, at most 4 GiB).",
)
@click.option(
    "--retries",
    type=click.IntRange(min=0),
    default=2,
    show_default=True,
    help="Retries of a clip whose task raised or whose worker died.",
)
@click.option("--window", type=click.IntRange(min=1), help="Tasks in flight at once [4 per worker thread].")
@click.option("--retry-failed", is_flag=True, help="Redo clips that failed on their own (exit 4 or 5).")
@click.option("--no-gallery", is_flag=True, help="Do not rebuild LIBRARY/site at the end.")
@json_option
@quiet_option
def batch(
    archive,
    library_dir,
    status_dir,
    pattern,
    tags,
    subject,
    motion,
    find_options,
    scheduler,
    workers,
    memory_limit,
    retries,
    window,
    retry_failed,
    no_gallery,
    as_json,
    quiet,
):
    """Run `find` on every clip of ARCHIVE on Dask workers and file the good loops in the library.

    ARCHIVE is a folder of videos, image-sequence folders and BVH files, at
    any depth. Each clip is one task; the good loops are filed (with the
    library's plate, movie and rotoscope kit), the others recorded with their
    reason and exit code. A rerun skips what is done (same source and
    settings), so an interrupted batch is finished by running it again.
    Needs Dask: pip install 'videoloop[batch]'.
    """
    if status_dir is not None:
        st = batch_status(status_dir)
        if as_json:
            click.echo(json.dumps(st.as_dict(), indent=1, default=str))
        else:
            _print_status(st)
        return 0
    if archive is None:
        raise click.UsageError("give the ARCHIVE folder (or --status LIBRARY)")

    require_dask()
    if memory_limit != "auto":
        from dask.utils import parse_bytes

        try:
            parse_bytes(memory_limit)
        except ValueError:
            raise click.BadParameter(
                f"{memory_limit!r} is not a size: use auto, 2GiB, 1500MB ...", param_hint="--memory-limit"
            ) from None
    if not archive.is_dir():
        raise InputUnreadable(archive, "is not a folder; give the folder that holds the footage")
    find_cfg = find_config_from_options(find_options)
    try:
        config = BatchConfig(
            find=find_cfg,
            subject=subject,
            motion=motion,
            tags=tags,
            glob=pattern,
            scheduler=scheduler,
            workers=workers,
            memory_limit=memory_limit,
            retries=retries,
            window=window,
            retry_failed=retry_failed,
            gallery=not no_gallery,
        )

        EntryMeta(subject=subject, motion=motion, tags=tags)
        if pattern:
            glob_regex(pattern)
    except ValueError as err:
        raise click.BadParameter(str(err)) from err
    progress = BatchProgress(quiet=quiet or as_json)
    result = run_batch(archive, library_dir, config, on_event=progress)
    _report(result, as_json=as_json, quiet=quiet)
    return 0


def _report(result, *, as_json: bool, quiet: bool) -> None:
    c = result.counts
    if c.total == 0:
        click.echo(
            "videoloop batch: warning: no clip found (videos, image folders, BVH) that --glob keeps", err=True
        )
    if as_json:
        out = {
            "counts": c.as_dict(),
            "run_dir": str(result.run_dir),
            "summary_csv": str(result.summary_csv),
            "summary_jsonl": str(result.summary_jsonl),
            "gallery": None if result.gallery is None else str(result.gallery),
            "dashboard": result.cluster.dashboard,
        }
        click.echo(json.dumps(out, indent=1))
        return
    if quiet:
        return
    rate = ""
    worked = c.added + c.no_loop + c.failed
    if worked and c.elapsed_s > 0:
        rate = f" ({worked / c.elapsed_s * 60:.1f} clips/min)"
    click.echo(f"batch: {counts_line(c)} in {_duration(c.elapsed_s)}{rate}")
    click.echo(f"summary: {result.summary_csv} (and summary.jsonl)")
    if result.gallery is not None:
        click.echo(f"gallery: {result.gallery}")
