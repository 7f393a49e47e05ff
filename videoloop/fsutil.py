"""Writing outputs so that nothing is lost.

Every output (a folder or a file) is written to a temporary sibling and moved
into place only when complete. An existing output is never replaced without
``force=True``; with it, the old output is removed only after the new one is
complete. Failures (an exception, Ctrl-C, a full disk) remove the temporary
and leave the earlier output untouched.

``force`` replaces only an output of our own kind: a folder videoloop wrote
(it holds the :data:`MARKER` file, or one of the files earlier versions
wrote, such as ``report.json``, ``loop.json``, ``entry.json``, ``index.html``,
or is empty), or a regular file with the suffix being written. Never the input
itself, a folder holding the input, a device, FIFO or socket, or a folder
that is not ours. A temporary left by a killed run (``.NAME.tmp-*``) is
removed by the next run writing ``NAME`` once its owner process is gone.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import socket
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from .errors import OutputRefused

__all__ = [
    "atomic_dir",
    "atomic_file",
    "check_writable_target",
    "MARKER",
    "clean_stale_temporaries",
    "new_temporary",
]

#: An empty file in every folder videoloop writes: what ``--force`` may replace.
MARKER = ".videoloop"
#: Files that mark a folder written by earlier versions (before the marker).
_OURS = ("report.json", "loop.json", "entry.json", "index.json", "study.json", "index.html", "splice.json")
#: Owner file in a temporary folder: ``host pid``.
_OWNER = ".videoloop-owner"
#: A temporary whose owner cannot be told is stale after this many seconds.
STALE_AFTER_S = 24 * 3600


def check_writable_target(dest: Path, *, force: bool, inputs=()) -> None:
    """Refuse ``dest`` early: it exists without ``force``, is not ours to replace, or cannot be written.

    Parameters
    ----------
    dest : Path
    force : bool
        Replace an existing output of our own kind.
    inputs : iterable of path, optional
        What the command reads: never replaced, nor a folder that holds one.

    Raises
    ------
    OutputRefused
    """
    dest = Path(dest)
    _refuse_inputs(dest, inputs)
    if dest.is_symlink() or dest.exists():
        if not force:
            raise OutputRefused(dest, "already exists; use --force to replace it")
        _refuse_foreign(dest)
    parent = dest.parent if str(dest.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise OutputRefused(dest, f"{parent} is not a folder")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputRefused(dest, f"{probe} is not writable")


def _refuse_inputs(dest: Path, inputs) -> None:
    target = dest.absolute()
    for item in inputs or ():
        # an image pattern names many files, none of them the output; a file
        # whose name only looks like one (100%walk.mp4) is still a file
        if item is None or (("%" in str(item) or "*" in str(item)) and not Path(item).exists()):
            continue
        src = Path(item).absolute()
        same = False
        with contextlib.suppress(OSError):
            same = dest.exists() and src.exists() and os.path.samefile(dest, src)
        if same or src == target or target in src.parents:
            raise OutputRefused(dest, f"is the input {Path(item).name!r} (or holds it); it is never replaced")


def _refuse_foreign(dest: Path) -> None:
    """``--force`` replaces our own outputs only."""
    if dest.is_symlink():
        raise OutputRefused(dest, "is a symbolic link; not replaced (remove it yourself)")
    mode = dest.lstat().st_mode
    if stat.S_ISDIR(mode):
        names = set(os.listdir(dest))
        if names and MARKER not in names and not names & set(_OURS):
            raise OutputRefused(
                dest, "is a folder videoloop did not write; not replaced (remove it yourself)"
            )
        return
    if not stat.S_ISREG(mode):
        raise OutputRefused(dest, "is a device or special file; never replaced")


def _check_same_kind(dest: Path, *, folder: bool, suffix: str) -> None:
    if not (dest.exists() and not dest.is_symlink()):
        return
    if folder and not dest.is_dir():
        raise OutputRefused(dest, "is a file; a folder would replace it (remove it yourself)")
    if not folder:
        if dest.is_dir():
            raise OutputRefused(dest, "is a folder; a file would replace it (remove it yourself)")
        if suffix and dest.suffix.lower() != suffix.lower():
            raise OutputRefused(dest, f"is not a {suffix} file; not replaced (remove it yourself)")


def clean_stale_temporaries(dest: Path) -> list[Path]:
    """Remove ``.NAME.tmp-*`` / ``.NAME.old-*`` siblings of `dest` left by killed runs.

    A temporary folder names its owner (host and pid); it is stale once that
    process is gone. Anything else of that name is stale after
    :data:`STALE_AFTER_S`. Returns what was removed.
    """
    dest = Path(dest)
    parent = dest.parent if str(dest.parent) else Path(".")
    removed = []
    try:
        names = os.listdir(parent)
    except OSError:
        return removed
    stem = dest.stem
    prefixes = (f".{dest.name}.tmp-", f".{dest.name}.old-", f".{stem}.tmp-")
    for name in names:
        if not name.startswith(prefixes):
            continue
        path = parent / name
        if _owner_alive(path):
            continue
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()
            removed.append(path)
        except OSError:
            continue
    return removed


def _owner_alive(path: Path) -> bool:
    owner = path / _OWNER
    try:
        host, pid = owner.read_text().split()
    except (OSError, ValueError):
        try:
            return time.time() - path.lstat().st_mtime < STALE_AFTER_S
        except OSError:
            return True
    if host != socket.gethostname():
        return time.time() - path.lstat().st_mtime < STALE_AFTER_S
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, ValueError):
        return True
    return True


def _os_error(dest: Path, err: OSError) -> OutputRefused:
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        return OutputRefused(dest, "disk full while writing; nothing was changed")
    if err.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return OutputRefused(dest, "not writable")
    return OutputRefused(dest, f"cannot write ({err.strerror or err})")


def _replace(tmp: Path, dest: Path, *, force: bool) -> None:
    if dest.exists() or dest.is_symlink():
        if not force:
            raise OutputRefused(dest, "already exists; use --force to replace it")
        trash = Path(tempfile.mkdtemp(prefix=f".{dest.name}.old-", dir=dest.parent))
        old = trash / dest.name
        os.replace(dest, old)
        try:
            os.replace(tmp, dest)
        except OSError:
            os.replace(old, dest)
            raise
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.replace(tmp, dest)


def new_temporary(
    parent: Path, prefix: str, suffix: str, made: list, *, folder: bool, mode: int | None = None
) -> Path:
    """Create ``parent/PREFIX<random>SUFFIX`` (a folder or an empty file) that no one else has.

    Its path goes into `made` before it is created, so that the caller can
    remove it whatever interrupts the creation (``tempfile.mkstemp`` returns
    the name only after the file exists: a SIGTERM in between left it
    behind). The mode is an ordinary output's, or `mode`, the umask applied.
    """
    for _ in range(100):
        path = parent / f"{prefix}{secrets.token_hex(4)}{suffix}"
        if path.exists():
            continue
        made.append(path)
        try:
            if folder:
                os.mkdir(path, 0o777 if mode is None else mode)
            else:
                os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666 if mode is None else mode))
        except FileExistsError:  # taken meanwhile by another run: not ours to remove
            made.remove(path)
            continue
        return path
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(parent / prefix))


@contextlib.contextmanager
def atomic_dir(dest, *, force: bool = False, inputs=()) -> Iterator[Path]:
    """Yield a temporary folder that becomes ``dest`` when the block completes.

    The folder gets the :data:`MARKER` file, so that a later ``--force`` knows it is ours.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_dir(root / "out.loop") as tmp:
    ...     _ = (tmp / "report.json").write_text("{}")
    >>> sorted(p.name for p in root.iterdir())
    ['out.loop']
    """
    dest = Path(dest)
    check_writable_target(dest, force=force, inputs=inputs)
    _check_same_kind(dest, folder=True, suffix="")
    made: list[Path] = []
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        clean_stale_temporaries(dest)
        tmp = new_temporary(dest.parent, f".{dest.name}.tmp-", "", made, folder=True)
        (tmp / _OWNER).write_text(f"{socket.gethostname()} {os.getpid()}\n")
        (tmp / MARKER).write_text("")
    except BaseException as err:
        for path in made:  # a signal just after the folder was made must not leave it behind
            shutil.rmtree(path, ignore_errors=True)
        if isinstance(err, OSError):
            raise _os_error(dest, err) from err
        raise
    try:
        yield tmp
        (tmp / _OWNER).unlink(missing_ok=True)
        _replace(tmp, dest, force=force)
    except OSError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _os_error(dest, err) from err
    except OutputRefused as err:
        shutil.rmtree(tmp, ignore_errors=True)
        if str(tmp) in err.path:  # a nested output inside this one: name what the user asked for
            raise OutputRefused(dest, err.reason) from err
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(dest, *, force: bool = False, suffix: str | None = None, inputs=()) -> Iterator[Path]:
    """Yield a temporary file path (same folder, same suffix) that becomes ``dest``.

    The caller writes the file at the yielded path; it is moved into place
    when the block completes and removed if the block fails. ``force``
    replaces a regular file with the same suffix only.
    """
    dest = Path(dest)
    check_writable_target(dest, force=force, inputs=inputs)
    _check_same_kind(dest, folder=False, suffix=dest.suffix)
    made: list[Path] = []
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        clean_stale_temporaries(dest)
        suffix = suffix if suffix is not None else dest.suffix
        tmp = new_temporary(dest.parent, f".{dest.stem}.tmp-", suffix, made, folder=False)
    except BaseException as err:
        for path in made:  # a signal just after the file was made must not leave it behind
            path.unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise _os_error(dest, err) from err
        raise
    try:
        yield tmp
        if dest.exists() and not force:
            raise OutputRefused(dest, "already exists; use --force to replace it")
        os.replace(tmp, dest)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise _os_error(dest, err) from err
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
