"""The batch itself: walk the archive, run ``find`` on Dask workers, file the results here.

The client (this process) walks the archive lazily, skips what the state or
the library says is done, and keeps at most ``window`` tasks in flight
(Dask futures, ``retries=``, ``as_completed``). Each finished task is filed
in the library by the client alone (:func:`videoloop.library.add_loop_folder`
/ :func:`~videoloop.library.add_bvh`, under the library's own lock), then
recorded in the state file, then in the run's summary. So only one process
writes the library, a worker that dies mid-clip leaves nothing in it, and a
crash between filing and recording is caught on the rerun by the entry's
source fingerprint.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import re
import tempfile
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

from ..errors import EXIT_INPUT, BadOption, InputUnreadable, VideoloopError
from ..library import EntryMeta, Library, add_bvh, add_loop_folder, build_gallery
from ..pipeline import FindConfig
from .archive import Clip, count_clips, walk_archive
from .cluster import connect, require_dask
from .state import BatchState, clip_fingerprint, entry_fingerprint, is_final, options_hash, params_hash
from .summary import RunFiles, utc_now
from .task import ClipOutcome, find_clip, unpack_loop_folder

__all__ = ["BatchConfig", "BatchCounts", "BatchEvent", "BatchResult", "run_batch", "GALLERY_DIR"]

#: The gallery the batch rebuilds at its end (where ``videoloop library gallery`` writes it).
GALLERY_DIR = "site"
#: Exit code recorded for a task that raised something else than a user's failure.
EXIT_TASK_ERROR = 1


@dataclasses.dataclass(frozen=True)
class BatchConfig:
    """Everything that shapes a batch run.

    Attributes
    ----------
    find : videoloop.FindConfig or None
        The ``find`` settings for every clip (None: ``find``'s defaults).
    subject, motion : str
        Catalogue fields of the new entries.
    tags : tuple of str
        Tags of the new entries.
    glob : str, optional
        Only clips whose path in the archive matches (see
        :func:`~videoloop.batch.archive.glob_regex`).
    scheduler : str, optional
        An existing Dask scheduler (``tcp://host:8786``); else a local cluster.
    workers : int, optional
        Local cluster: worker processes (default: one per core).
    memory_limit : str or int
        Local cluster: each worker's limit (``'auto'``: memory / workers, at
        most 4 GiB; or ``'2GiB'``, bytes). A worker over 95 % is restarted.
    retries : int
        Times a task is retried after raising, and times its worker may die
        under it, before the clip is recorded as an error.
    window : int, optional
        Tasks in flight at once (default 4 per worker thread, at least 8).
    retry_failed : bool
        Redo clips that failed through their own fault (exit 4, 5).
    gallery : bool
        Rebuild ``LIBRARY/site`` at the end when something was added.
    count_first : bool
        Count the archive's clips first (for pending counts and the ETA).
    """

    find: object = None
    subject: str = "other"
    motion: str = "walk"
    tags: tuple = ()
    glob: str | None = None
    scheduler: str | None = None
    workers: int | None = None
    memory_limit: object = "auto"
    retries: int = 2
    window: int | None = None
    retry_failed: bool = False
    gallery: bool = True
    count_first: bool = True

    #: Caps checked before the cluster starts (``--workers 1000000`` would start a million processes):
    #: worker processes, retries per clip, tasks in flight.
    MAX_WORKERS: ClassVar[int] = 256
    MAX_RETRIES: ClassVar[int] = 100
    MAX_WINDOW: ClassVar[int] = 100_000

    def __post_init__(self):
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers!r}")
        if self.retries < 0:
            raise ValueError(f"retries must be >= 0, got {self.retries!r}")
        if self.window is not None and self.window < 1:
            raise ValueError(f"window must be >= 1, got {self.window!r}")
        for option, value, top in (
            ("--workers", self.workers, self.MAX_WORKERS),
            ("--retries", self.retries, self.MAX_RETRIES),
            ("--window", self.window, self.MAX_WINDOW),
        ):
            if value is not None and value > top:
                raise BadOption(f"{option} must be at most {top}, got {value!r}")
        if isinstance(self.tags, str):
            raise TypeError("tags: expected a sequence of str, not one str")


@dataclasses.dataclass(frozen=True)
class BatchCounts:
    """Where a run stands.

    Attributes
    ----------
    total : int or None
        Clips in the archive (None when not counted).
    added, in_library, skipped, no_loop, failed, running : int
        Filed now; found already filed (not by an earlier batch); done by an
        earlier run; no good loop; failed or errored; in flight.
    elapsed_s : float
    eta_s : float or None
    """

    total: int | None = None
    added: int = 0
    in_library: int = 0
    skipped: int = 0
    no_loop: int = 0
    failed: int = 0
    running: int = 0
    elapsed_s: float = 0.0
    eta_s: float | None = None

    @property
    def done(self) -> int:
        return self.added + self.in_library

    @property
    def pending(self) -> int | None:
        if self.total is None:
            return None
        return max(0, self.total - self.done - self.skipped - self.no_loop - self.failed - self.running)

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d.update(done=self.done, pending=self.pending)
        return d


@dataclasses.dataclass(frozen=True)
class BatchEvent:
    """What :func:`run_batch` tells its ``on_event`` callback.

    Attributes
    ----------
    kind : {'start', 'clip', 'gallery', 'end'}
    counts : BatchCounts
    record : dict or None
        For ``clip``: the clip's summary line.
    message : str
    """

    kind: str
    counts: BatchCounts
    record: dict | None = None
    message: str = ""


@dataclasses.dataclass(frozen=True)
class BatchResult:
    """What a run did.

    Attributes
    ----------
    counts : BatchCounts
    run_dir : Path
        ``LIBRARY/batch/runs/<stamp>`` with ``summary.csv``, ``summary.jsonl``, ``run.json``.
    gallery : Path or None
        The rebuilt gallery's ``index.html`` (None when not rebuilt).
    cluster : ClusterInfo
    """

    counts: BatchCounts
    run_dir: Path
    gallery: Path | None
    cluster: object

    @property
    def summary_csv(self) -> Path:
        return self.run_dir / "summary.csv"

    @property
    def summary_jsonl(self) -> Path:
        return self.run_dir / "summary.jsonl"


class _Tally:
    """The mutable counts behind the frozen :class:`BatchCounts` snapshots."""

    def __init__(self, total):
        self.c = {"added": 0, "in_library": 0, "skipped": 0, "no_loop": 0, "failed": 0}
        self.total = total
        self.t0 = time.perf_counter()
        self.t_first = None
        self.worked = 0  # clips that went through a worker

    def add(self, status: str) -> None:
        field = {"added": "added", "in-library": "in_library", "skipped": "skipped", "no-loop": "no_loop"}
        self.c[field.get(status, "failed")] += 1

    def snapshot(self, running: int) -> BatchCounts:
        now = time.perf_counter()
        counts = BatchCounts(total=self.total, running=running, elapsed_s=now - self.t0, **self.c)
        eta = None
        if self.worked and self.t_first is not None and counts.pending is not None:
            rate = self.worked / max(now - self.t_first, 1e-6)
            eta = (counts.pending + running) / rate
        return dataclasses.replace(counts, eta_s=eta)


def _library_index(library) -> dict:
    """Source fingerprint -> {options hash or '*' (mocap): entry id} of the library's entries."""
    known: dict = {}
    for entry in library.scan().entries:
        fp = entry_fingerprint(entry)
        if fp is None:
            continue
        opts = "*"
        if entry.kind != "mocap":
            report = entry.file("report")
            try:
                params = json.loads(report.read_text(encoding="utf-8")).get("params")
            except (OSError, ValueError, AttributeError):
                continue
            if not isinstance(params, dict):
                continue
            opts = params_hash(params)
        known.setdefault(fp, {})[opts] = entry.id
    return known


def _task_key(clip: Clip) -> str:
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", clip.rel)[-60:].strip("-") or "clip"
    return f"videoloop-find-{slug}-{uuid.uuid4().hex[:8]}"


def _one_line(text: str) -> str:
    text = " ".join(str(text).split())
    return text[:300]


def _error_outcome(err: BaseException, *, memory_limit) -> ClipOutcome:
    name = type(err).__name__
    if name == "KilledWorker":
        limit = f" (memory limit {memory_limit / 1024**3:.1f} GiB?)" if memory_limit else ""
        reason = f"the workers running it kept dying{limit}; Dask gave up on it; rerun to try again"
    else:
        reason = f"{name}: {_one_line(err)}"
    return ClipOutcome("error", EXIT_TASK_ERROR, _one_line(reason))


def _file(library, clip: Clip, outcome: ClipOutcome, meta):
    """File a good outcome in the library (this process only); the new Entry."""

    if clip.kind == "bvh":
        return add_bvh(library, clip.path, meta)
    with tempfile.TemporaryDirectory(prefix="videoloop-batch-") as tmp:
        folder = unpack_loop_folder(outcome.payload, tmp)
        return add_loop_folder(library, folder, meta)


def _record(run_id, clip, key, fp, opts, st, outcome: ClipOutcome, **extra) -> dict:
    return {
        "v": 1,
        "run": run_id,
        "time": utc_now(),
        "key": key,
        "fingerprint": fp,
        "options": opts,
        "source": clip.path,
        "rel": clip.rel,
        "kind": clip.kind,
        "size": None if st is None else st.st_size,
        "mtime_ns": None if st is None else st.st_mtime_ns,
        "status": outcome.status,
        "exit_code": outcome.exit_code,
        "reason": outcome.reason,
        "entry": None,
        "loop_length": outcome.loop_length,
        "seam_ratio": outcome.seam_ratio,
        "matte": outcome.matte,
        "frames": outcome.frames,
        "seconds": round(outcome.seconds, 3),
        "worker": outcome.worker,
        **extra,
    }


def run_batch(
    archive, library, config: BatchConfig = BatchConfig(), *, on_event: Callable | None = None
) -> BatchResult:
    """Turn every clip of ``archive`` into a library entry, on Dask workers.

    Parameters
    ----------
    archive : str or Path
        A folder of footage: videos, image-sequence folders, BVH files, at any depth.
    library : str or Path
        The library folder (created when needed).
    config : BatchConfig
    on_event : callable(BatchEvent), optional
        Progress: called at the start, after each clip, and at the end.

    Returns
    -------
    BatchResult

    Raises
    ------
    DaskMissing
        Dask is not installed (exit code 2).
    InputUnreadable
        The archive is not a folder, or the scheduler cannot be reached.
    OutputRefused
        The library is not writable, or another batch runs on it.
    """

    require_dask()
    archive = Path(archive)
    if not archive.is_dir():
        raise InputUnreadable(archive, "is not a folder; give the folder that holds the footage")
    lib = Library(library)
    find_cfg = config.find if config.find is not None else FindConfig()
    meta = EntryMeta(subject=config.subject, motion=config.motion, tags=tuple(config.tags))
    walk_kw = {"glob": config.glob, "exclude": [lib.root]}
    total = count_clips(archive, **walk_kw) if config.count_first else None
    opts = options_hash(find_cfg)
    header = {
        "archive": str(archive.resolve()),
        "glob": config.glob,
        "options": opts,
        "params": find_cfg.params(),
        "subject": meta.subject,
        "motion": meta.motion,
        "tags": list(meta.tags),
        "total": total,
    }
    with BatchState(lib.root) as state, RunFiles(state.folder, header) as files:
        job = _Run(
            lib, state, files, config, find_cfg=find_cfg, opts=opts, meta=meta, total=total, on_event=on_event
        )
        try:
            info = job.drive(archive, walk_kw)
            gallery = job.rebuild_gallery()
        except BaseException:
            files.finish(job.tally.snapshot(0).as_dict(), interrupted=True)
            # an interrupt that landed in an entry's own cleanup leaves its staging folder
            with contextlib.suppress(OSError):
                lib.remove_abandoned_staging()
            raise
        files.finish(job.tally.snapshot(0).as_dict(), interrupted=False)
    counts = job.tally.snapshot(0)
    job.emit(BatchEvent("end", counts, message=str(files.folder)))
    return BatchResult(counts=counts, run_dir=files.folder, gallery=gallery, cluster=info)


class _Run:
    """One run's moving parts: the client-side loop, the library, the state, the summary."""

    def __init__(self, lib, state, files, config, *, find_cfg, opts, meta, total, on_event):
        self.lib, self.state, self.files, self.config = lib, state, files, config
        self.find_cfg, self.opts, self.meta = find_cfg, opts, meta
        self.tally = _Tally(total)
        self.emit = on_event or (lambda event: None)
        self.known = _library_index(lib)
        self.in_flight: dict = {}

    def finish(self, clip, key, fp, st, outcome, *, write_state=True, **extra) -> None:
        """Record one clip: the state (durably) first, then the summary, then progress."""
        record = _record(self.files.folder.name, clip, key, fp, self.opts, st, outcome, **extra)
        if write_state:
            self.state.append(record)
        self.files.write(record)
        self.tally.add(record["status"])
        self.emit(BatchEvent("clip", self.tally.snapshot(len(self.in_flight)), record=record))

    def candidates(self, archive, walk_kw):
        """The clips to submit, lazily; the others are recorded on the way."""
        for clip in walk_archive(archive, **walk_kw):
            kind, key, fp, st, detail = _triage(
                clip, self.state, self.known, self.opts, self.config.retry_failed
            )
            if kind == "submit":
                yield clip, key, fp, st
            elif kind == "skip":
                reason = f"done in an earlier run ({detail['status']}"
                reason += f", entry {detail['entry']})" if detail.get("entry") else ")"
                outcome = ClipOutcome("skipped", detail.get("exit_code") or 0, reason)
                self.finish(clip, key, fp, st, outcome, write_state=False, entry=detail.get("entry"))
            elif kind == "in-library":
                outcome = ClipOutcome("in-library", 0, f"already in the library as {detail}")
                self.finish(clip, key, fp, st, outcome, entry=detail)
            else:  # unreadable before any work
                self.finish(clip, key, fp, st, ClipOutcome("failed", EXIT_INPUT, detail))

    def drive(self, archive, walk_kw):
        """Submit a window of tasks, settle each as it completes, refill; the ClusterInfo."""
        import distributed

        cfg = self.config
        with connect(
            scheduler=cfg.scheduler, workers=cfg.workers, memory_limit=cfg.memory_limit, retries=cfg.retries
        ) as (client, info):
            self.emit(BatchEvent("start", self.tally.snapshot(0), message=_start_message(info)))
            window = cfg.window or max(8, 4 * max(1, info.threads))
            todo = self.candidates(archive, walk_kw)
            ac = distributed.as_completed(loop=client.loop)

            def refill():
                for clip, key, fp, st in todo:
                    fut = client.submit(
                        find_clip, clip, self.find_cfg, key=_task_key(clip), retries=cfg.retries, pure=False
                    )
                    self.in_flight[fut.key] = (fut, clip, key, fp, st)
                    if self.tally.t_first is None:
                        self.tally.t_first = time.perf_counter()
                    ac.add(fut)
                    if len(self.in_flight) >= window:
                        return

            try:
                refill()
                for fut in ac:
                    _, clip, key, fp, st = self.in_flight.pop(fut.key)
                    try:
                        outcome = fut.result()
                    except Exception as err:  # raised in the task (after its retries), or a lost worker
                        outcome = _error_outcome(err, memory_limit=info.memory_limit)
                    fut.release()
                    self.tally.worked += 1
                    self.settle(clip, key, fp, st, outcome)
                    refill()
            finally:
                if self.in_flight:  # interrupted: drop what is still queued or running
                    with contextlib.suppress(Exception):
                        client.cancel([v[0] for v in self.in_flight.values()], force=True)
                    self.in_flight.clear()
        return info

    def settle(self, clip, key, fp, st, outcome: ClipOutcome) -> None:
        """File a good outcome (unless the same source is already filed), then record it."""
        slot = "*" if clip.kind == "bvh" else self.opts
        if outcome.status != "good":
            self.finish(clip, key, fp, st, dataclasses.replace(outcome, payload=None))
            return
        already = self.known.get(fp, {}).get(slot)
        if already is not None:  # the same footage twice in the archive
            dup = dataclasses.replace(
                outcome, status="in-library", payload=None, reason=f"same source as {already}"
            )
            self.finish(clip, key, fp, st, dup, entry=already)
            return
        t0 = time.perf_counter()
        try:
            entry = _file(self.lib, clip, outcome, self.meta)
        except VideoloopError as err:
            failed = dataclasses.replace(
                outcome, status="failed", exit_code=err.exit_code, reason=_one_line(err), payload=None
            )
            self.finish(clip, key, fp, st, failed)
            return
        except Exception as err:
            # a bug while filing this clip: recorded (redone on a rerun), the batch goes on
            reason = _one_line(f"internal error while filing: {type(err).__name__}: {err}")
            error = dataclasses.replace(
                outcome, status="error", exit_code=EXIT_TASK_ERROR, reason=reason, payload=None
            )
            self.finish(clip, key, fp, st, error)
            return
        self.known.setdefault(fp, {})[slot] = entry.id
        added = dataclasses.replace(outcome, status="added", payload=None)
        self.finish(clip, key, fp, st, added, entry=entry.id, add_seconds=round(time.perf_counter() - t0, 3))

    def rebuild_gallery(self):
        """Rebuild ``LIBRARY/site`` once, when something was added (or it is missing); its index."""

        site = self.lib.root / GALLERY_DIR
        counts = self.tally.snapshot(0)
        if not self.config.gallery or not (counts.added or not (site / "index.html").exists()):
            return None
        if not self.lib.scan().entries:
            return None
        self.emit(BatchEvent("gallery", counts, message=f"rebuilding the gallery {site}"))
        return build_gallery(self.lib, site, force=True).index


def _start_message(info) -> str:
    where = "a local Dask cluster" if info.local else f"the Dask cluster at {info.scheduler}"
    mem = f", {info.memory_limit / 1024**3:.1f} GiB each" if info.memory_limit else ""
    plural = "s" if info.workers != 1 else ""
    text = f"running on {where}: {info.workers} worker{plural}, {info.threads} threads{mem}"
    if info.dashboard:
        text += f"; dashboard {info.dashboard}"
    return text


def _triage(clip: Clip, state, known: dict, opts: str, retry_failed: bool):
    """What to do with one clip: ``(kind, key, fingerprint, stat, detail)``.

    kind is ``skip`` (detail: the earlier record), ``in-library`` (detail:
    the entry id), ``unreadable`` (detail: the reason) or ``submit``.
    """
    try:
        st = os.stat(clip.path)
    except OSError as err:
        return "unreadable", f"path:{clip.path}|{opts}", None, None, f"{clip.path}: cannot read ({err})"
    key = state.by_stat.get((clip.path, st.st_size, st.st_mtime_ns, opts))
    if key is not None:
        prev = state.lookup(key)
        if prev is not None and is_final(prev, retry_failed=retry_failed):
            return "skip", key, key.split("|")[0], st, prev
    try:
        fp = clip_fingerprint(clip)
    except OSError as err:
        return "unreadable", f"path:{clip.path}|{opts}", None, st, f"{clip.path}: cannot read ({err})"
    key = f"{fp}|{opts}"
    prev = state.lookup(key)
    if prev is not None and is_final(prev, retry_failed=retry_failed):
        return "skip", key, fp, st, prev
    filed = known.get(fp, {})
    entry_id = filed.get("*" if clip.kind == "bvh" else opts)
    if entry_id is not None:
        return "in-library", key, fp, st, entry_id
    return "submit", key, fp, st, None
