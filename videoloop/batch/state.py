"""What a batch has done, kept in the library: ``LIBRARY/batch/state.jsonl``.

One JSON line per finished clip, appended (``O_APPEND``) and ``fsync``-ed
before the batch moves on, so a crash loses at most the clip being written
and never tears an earlier line (a torn last line is ignored on reading).
Records are keyed by the clip's **source fingerprint** (size and a hash of
its head and tail, as the library's entries record it) and the **options
hash** (of the ``find`` settings that differ from the defaults,
:func:`params_hash`); the last record of a key wins. One batch at a time may write a library's state (a file lock).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
from pathlib import Path

from ..errors import EXIT_INPUT, EXIT_NO_SUBJECT, OutputRefused
from ..pipeline import FindConfig
from ..report import source_fingerprint

__all__ = [
    "STATE_DIR",
    "STATE_FILE",
    "FINAL_STATUSES",
    "BatchState",
    "clip_fingerprint",
    "options_hash",
    "params_hash",
    "is_final",
    "read_records",
]

STATE_DIR = "batch"
STATE_FILE = "state.jsonl"
_LOCK_FILE = ".lock"
#: Statuses a rerun does not redo: filed, found already filed, no good loop.
FINAL_STATUSES = ("added", "in-library", "no-loop")
#: Failures that are the input's own (unreadable, no subject): redone only with ``retry_failed``.
_INPUT_FAILURES = (EXIT_INPUT, EXIT_NO_SUBJECT)


def _leaves(obj, prefix=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{prefix}{k}.")
    else:
        yield prefix.rstrip("."), obj


def params_hash(params: dict) -> str:
    """A short hash of the settings in a ``FindConfig.params()`` dict that differ from ``find``'s defaults.

    Only the settings this version of videoloop has and that differ from its
    defaults count, compared after a JSON round trip: so the same dict read
    back from a ``report.json`` hashes the same, and a report written by
    another version (with a setting more or less) still matches when its
    settings are the defaults.
    """

    defaults = dict(_leaves(json.loads(json.dumps(FindConfig().params(), default=repr))))
    given = dict(_leaves(json.loads(json.dumps(params, allow_nan=True, default=repr))))
    changed = sorted((k, v) for k, v in given.items() if k in defaults and v != defaults[k])
    text = json.dumps(changed, allow_nan=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def options_hash(config) -> str:
    """The options hash of a :class:`~videoloop.pipeline.FindConfig` (:func:`params_hash` of its ``params``)."""
    return params_hash(config.params())


def clip_fingerprint(clip) -> str:
    """The fingerprint the library's entries record for this clip's source.

    Videos and image folders: ``SIZE:SHA`` with the size and head/tail hash of
    :func:`videoloop.report.source_fingerprint`; BVH files: ``bvh:SIZE:SHA``
    with the SHA-256 of the whole file (what ``add_bvh`` records).
    """
    if clip.kind == "bvh":
        h = hashlib.sha256()
        size = 0
        with open(clip.path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
                size += len(block)
        return f"bvh:{size}:{h.hexdigest()}"

    fp = source_fingerprint(clip.path)
    return f"{fp['size_bytes']}:{fp['sha256_head_tail']}"


def entry_fingerprint(entry) -> str | None:
    """The fingerprint of a library entry's source (as :func:`clip_fingerprint` makes it), or None."""
    src = entry.data.get("source") or {}
    size = src.get("size_bytes")
    if entry.kind == "mocap" and src.get("sha256"):
        return f"bvh:{size}:{src['sha256']}"
    if src.get("sha256_head_tail"):
        return f"{size}:{src['sha256_head_tail']}"
    return None


def is_final(record: dict, *, retry_failed: bool = False) -> bool:
    """Whether a rerun leaves this clip alone.

    Added, already in the library, and no-good-loop answers are final; so
    are failures of the input itself (exit 4 unreadable, 5 no subject) unless
    ``retry_failed``. Anything else (a lost worker, a full disk, an internal
    error) is redone.
    """
    status = record.get("status")
    if status in FINAL_STATUSES:
        return True
    return status == "failed" and not retry_failed and record.get("exit_code") in _INPUT_FAILURES


def read_records(path):
    """The records of a state file, in order (torn or damaged lines skipped)."""
    try:
        fh = open(path, "rb")
    except FileNotFoundError:
        return
    with fh:
        for raw in fh:
            try:
                rec = json.loads(raw)
            except ValueError:
                continue
            if isinstance(rec, dict) and "key" in rec:
                yield rec


class BatchState:
    """The state file of one library, opened for one batch (a context manager).

    Parameters
    ----------
    library_root : str or Path

    Attributes
    ----------
    by_key : dict
        ``fingerprint|options`` -> the last record's ``(status, exit_code, entry)``.
    by_stat : dict
        ``(path, size, mtime_ns, options)`` -> key: lets a rerun skip a done
        clip without reading it.
    """

    def __init__(self, library_root):
        self.folder = Path(library_root) / STATE_DIR
        self.path = self.folder / STATE_FILE
        self.by_key: dict = {}
        self.by_stat: dict = {}
        self._fd = None
        self._lock_fd = None

    def __enter__(self) -> BatchState:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._lock_fd = os.open(self.folder / _LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise OutputRefused(self.folder, f"cannot write the batch state ({err.strerror or err})") from err
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(self._lock_fd)
            self._lock_fd = None
            if err.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise OutputRefused(
                    self.folder, "another videoloop batch is running on this library; wait for it"
                ) from None
            raise
        for rec in read_records(self.path):
            self._remember(rec)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        size = os.fstat(self._fd).st_size
        if size:
            with open(self.path, "rb") as fh:
                fh.seek(size - 1)
                if fh.read(1) != b"\n":  # a torn last line: start ours on a fresh one
                    os.write(self._fd, b"\n")
        return self

    def __exit__(self, *exc) -> None:
        with contextlib.suppress(OSError):
            if self._fd is not None:
                os.close(self._fd)
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
                os.close(self._lock_fd)
        self._fd = self._lock_fd = None

    def _remember(self, rec: dict) -> None:
        key = rec["key"]
        self.by_key[key] = (rec.get("status"), rec.get("exit_code"), rec.get("entry"))
        if rec.get("source") and rec.get("size") is not None and rec.get("mtime_ns") is not None:
            self.by_stat[(rec["source"], rec["size"], rec["mtime_ns"], rec.get("options"))] = key

    def lookup(self, key: str) -> dict | None:
        """The last record's status fields for a key, or None."""
        got = self.by_key.get(key)
        if got is None:
            return None
        return {"status": got[0], "exit_code": got[1], "entry": got[2]}

    def append(self, record: dict) -> None:
        """Append one record durably (written and fsync-ed before returning)."""
        if self._fd is None:
            raise RuntimeError("the state is not open")
        line = (json.dumps(record, allow_nan=False, default=str) + "\n").encode()
        try:
            os.write(self._fd, line)
            os.fsync(self._fd)
        except OSError as err:
            raise OutputRefused(self.path, f"cannot write the batch state ({err.strerror or err})") from err
        self._remember(record)
