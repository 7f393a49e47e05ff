"""Connecting to Dask: a local cluster sized to this machine, or an existing scheduler.

Dask is an optional dependency (``pip install 'videoloop[batch]'``); it is
imported only here, and only when a batch runs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
from collections.abc import Iterator

from ..errors import EXIT_USAGE, InputUnreadable, VideoloopError

__all__ = ["DaskMissing", "require_dask", "ClusterInfo", "connect", "default_workers", "DEFAULT_MEMORY_CAP"]

#: A local worker's memory limit is the machine's memory shared out, at most this.
DEFAULT_MEMORY_CAP = 4 * 1024**3
_CLOSE_TIMEOUT_S = 20


class DaskMissing(VideoloopError):
    """Dask is not installed (exit code 2)."""

    exit_code = EXIT_USAGE

    def __init__(self, missing: str):
        self.missing = missing
        super().__init__(
            f"videoloop batch needs Dask ({missing} is not installed): pip install 'videoloop[batch]'"
        )


def require_dask():
    """Import ``distributed`` or raise :class:`DaskMissing`."""
    try:
        import dask  # noqa: F401
        import distributed
    except ImportError as err:
        raise DaskMissing(err.name or "dask") from None
    return distributed


def default_workers() -> int:
    """Local workers: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _machine_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return None


def local_memory_limit(limit, workers: int):
    """``'auto'`` -> the machine's memory / workers, at most :data:`DEFAULT_MEMORY_CAP`
    (bytes); anything else is passed to Dask as given (``'2GiB'``, bytes)."""
    if limit != "auto":
        return limit
    total = _machine_memory()
    return DEFAULT_MEMORY_CAP if total is None else min(DEFAULT_MEMORY_CAP, total // workers)


@dataclasses.dataclass(frozen=True)
class ClusterInfo:
    """Where the batch runs.

    Attributes
    ----------
    scheduler : str
        The scheduler's address.
    local : bool
        A cluster started for this batch (closed at its end).
    workers : int
    threads : int
        Worker threads in all (tasks that run at once).
    memory_limit : int or None
        Per worker, bytes (the smallest one's).
    dashboard : str or None
        The Dask dashboard's address (None without ``bokeh``).
    """

    scheduler: str
    local: bool
    workers: int
    threads: int
    memory_limit: int | None
    dashboard: str | None


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


@contextlib.contextmanager
def connect(
    *, scheduler: str | None, workers: int | None, memory_limit, retries: int
) -> Iterator[tuple[object, ClusterInfo]]:
    """A Dask client, with a local cluster when no ``scheduler`` is given.

    The local cluster has ``workers`` worker processes (one thread each, each
    under a Nanny that restarts it when it dies or passes its memory limit),
    binds 127.0.0.1 only, and lets a task's worker die ``retries`` times
    (``distributed.scheduler.allowed-failures``) before giving up on it.

    Yields
    ------
    client : distributed.Client
    info : ClusterInfo
    """
    distributed = require_dask()
    import dask

    cluster = client = None
    settings = {"distributed.scheduler.allowed-failures": int(retries)}
    try:
        with dask.config.set(settings):
            if scheduler:
                try:
                    client = distributed.Client(scheduler, timeout="15s", set_as_default=False)
                except (OSError, TimeoutError, ValueError) as err:
                    raise InputUnreadable(scheduler, f"cannot reach the Dask scheduler ({err})") from None
            else:
                n = workers or default_workers()
                cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    memory_limit=local_memory_limit(memory_limit, n),
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:0",  # a free port, this machine only
                    silence_logs=logging.ERROR,
                )
                client = distributed.Client(cluster, set_as_default=False)
        info = _info(client, local=cluster is not None)
        yield client, info
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=_CLOSE_TIMEOUT_S)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=_CLOSE_TIMEOUT_S)


def _info(client, *, local: bool) -> ClusterInfo:
    sinfo = client.scheduler_info()
    workers = sinfo.get("workers", {})
    limits = [w.get("memory_limit") for w in workers.values() if w.get("memory_limit")]
    dashboard = None
    # the scheduler serves HTTP even without bokeh, but no dashboard then
    if "dashboard" in (sinfo.get("services") or {}):
        with contextlib.suppress(Exception):
            if client.run_on_scheduler(_has_bokeh):
                dashboard = client.dashboard_link
    return ClusterInfo(
        scheduler=str(sinfo.get("address") or client.scheduler.address),
        local=local,
        workers=len(workers),
        threads=sum(int(w.get("nthreads", 1)) for w in workers.values()),
        memory_limit=min(limits) if limits else None,
        dashboard=dashboard,
    )
