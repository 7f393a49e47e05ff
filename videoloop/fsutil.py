"""Writing outputs so that nothing is lost.

Every output (a folder or a file) is written to a temporary sibling and moved
into place only when complete. An existing output is never replaced without
``force=True``; with it, the old output is removed only after the new one is
complete. Failures (an exception, Ctrl-C, a full disk) remove the temporary
and leave the earlier output untouched.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import OutputRefused

__all__ = ["atomic_dir", "atomic_file", "check_writable_target"]


def check_writable_target(dest: Path, *, force: bool) -> None:
    """Refuse ``dest`` early when it exists without ``force`` or its parent is not writable.

    Raises
    ------
    OutputRefused
    """
    dest = Path(dest)
    if dest.exists() and not force:
        raise OutputRefused(dest, "already exists; use --force to replace it")
    parent = dest.parent if str(dest.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise OutputRefused(dest, f"{parent} is not a folder")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputRefused(dest, f"{probe} is not writable")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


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


@contextlib.contextmanager
def atomic_dir(dest, *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder that becomes ``dest`` when the block completes.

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
    check_writable_target(dest, force=force)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.tmp-", dir=dest.parent))
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; outputs are ordinary folders
    except OSError as err:
        raise _os_error(dest, err) from err
    try:
        yield tmp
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
def atomic_file(dest, *, force: bool = False, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary file path (same folder, same suffix) that becomes ``dest``.

    The caller writes the file at the yielded path; it is moved into place
    when the block completes and removed if the block fails.
    """
    dest = Path(dest)
    check_writable_target(dest, force=force)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            prefix=f".{dest.stem}.tmp-",
            suffix=suffix if suffix is not None else dest.suffix,
            dir=dest.parent,
        )
        os.close(fd)
        os.chmod(name, 0o666 & ~_umask())  # mkstemp makes it private; outputs are ordinary files
    except OSError as err:
        raise _os_error(dest, err) from err
    tmp = Path(name)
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
