"""An entry's frames zip for the gallery, made once and shared by every site (issue 15).

The zip holds the entry's frames folder (the RGBA PNG sequence, its sidecar
and the rotoscope scripts), PNGs stored as they are. Its comment is a key of
what it was made from (each file's name, size, modification time and mode,
and the zip's root folder), so a zip built earlier from the same files is
recognised without reading them. A site being built links, instead of
writing a zip again, the first such zip it finds (:func:`publish_frames_zip`):

- in the site it replaces (``--force``),
- in the library's own site ``LIBRARY/site``, when another site is built.

A zip is reused only when its comment is the key and its members are the
listed files by name and size, and only when no link lies on the way to it.
It is published as a hard link (no bytes on disk), a copy only across file
systems. A hard link is a file like any other: a site copied or moved
elsewhere holds the zip's bytes itself, so its downloads keep working.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import os
import shutil
import stat
import zipfile
from pathlib import Path

from .safeio import open_regular, special_kind

__all__ = [
    "Unreadable",
    "link_or_copy",
    "publish_frames_files",
    "publish_frames_zip",
    "zip_key",
    "zip_listing",
]


class Unreadable(Exception):
    """An entry's file could not be read (it vanished, or became a link): skip the entry."""


def link_or_copy(src: Path, dst: Path) -> None:
    """Publish the regular file ``src`` at ``dst`` (a hard link where possible).

    Raises ``Unreadable`` when ``src`` cannot be read (gone, a link, a FIFO);
    OSError when ``dst`` cannot be written (a full disk).
    """
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        pass
    else:
        if stat.S_ISREG(os.lstat(dst).st_mode):
            return
        os.unlink(dst)  # src was a link or a special file: never published
    try:
        fd = open_regular(src, what=str(src))
    except (OSError, ValueError) as err:
        raise Unreadable(str(err)) from None
    with os.fdopen(fd, "rb") as fin, open(dst, "wb") as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)


def zip_listing(folder: Path, warn) -> list[tuple[Path, os.stat_result]]:
    """The regular files a frames zip holds, in zip order, with their ``lstat``.

    Links and special files are left out and named through ``warn``; hidden
    names are left out silently.
    """
    listing = []
    for root, dirs, names in os.walk(folder):  # never descends into a link to a folder
        links = sorted(d for d in dirs if os.path.islink(os.path.join(root, d)))
        dirs[:] = sorted(d for d in dirs if d not in links and not d.startswith("."))
        for name in sorted(names) + links:
            if name.startswith("."):
                continue
            path = Path(root) / name
            try:
                st = os.lstat(path)
            except OSError as err:
                raise Unreadable(f"{path}: {err.strerror or err}") from None
            if not stat.S_ISREG(st.st_mode):
                warn(f"{path}: {special_kind(st.st_mode)}; left out of the zip (links are not followed)")
                continue
            listing.append((path, st))
    return listing


def zip_key(folder: Path, listing, arcroot: str) -> bytes:
    """The zip's comment: what it was made from (names, sizes, times, modes), to reuse it unchanged."""
    digest = hashlib.sha256(arcroot.encode())
    for path, st in listing:
        rel = path.relative_to(folder).as_posix()
        digest.update(f"\0{rel}\0{st.st_size}\0{st.st_mtime_ns}\0{st.st_mode}".encode())
    return b"videoloop frames " + digest.hexdigest().encode()


def _members(folder: Path, listing, arcroot: str) -> list[tuple[str, int]]:
    return [(f"{arcroot}/{path.relative_to(folder).as_posix()}", st.st_size) for path, st in listing]


def _unlinked(path: Path) -> bool:
    """Whether ``path`` names itself: no link on the way to it (nor the file itself a link)."""
    return os.path.realpath(path) == os.path.abspath(path)


def reusable(candidate: Path, key: bytes, members: list) -> bool:
    """Whether ``candidate`` is a zip made from the same files: its comment the key, its members theirs.

    Never follows a link, never blocks on a FIFO; anything unreadable is simply not reused.
    """
    try:
        if not _unlinked(candidate):
            return False
        fd = open_regular(candidate, what=str(candidate))
    except (OSError, ValueError):
        return False
    try:
        with os.fdopen(fd, "rb") as fh, zipfile.ZipFile(fh) as zf:
            return zf.comment == key and [(i.filename, i.file_size) for i in zf.infolist()] == members
    except (OSError, zipfile.BadZipFile, ValueError, EOFError):
        return False


def _write_zip(folder: Path, dest: Path, listing, arcroot: str, key: bytes, warn) -> None:
    with zipfile.ZipFile(dest, "w") as zf:
        zf.comment = key
        for path, _ in listing:
            try:
                fd = open_regular(path, what=str(path))
            except ValueError:  # it became a link or a special file since it was listed
                warn(
                    f"{path}: {special_kind(os.lstat(path).st_mode)}; left out of the zip (links are not followed)"
                )
                continue
            except OSError as err:
                raise Unreadable(f"{path}: {err.strerror or err}") from None
            st = os.fstat(fd)
            info = zipfile.ZipInfo(
                f"{arcroot}/{path.relative_to(folder).as_posix()}",
                date_time=_dt.datetime.fromtimestamp(max(st.st_mtime, 315532800)).timetuple()[:6],
            )
            info.external_attr = (st.st_mode & 0xFFFF) << 16
            info.compress_type = zipfile.ZIP_STORED if path.suffix.lower() == ".png" else zipfile.ZIP_DEFLATED
            with os.fdopen(fd, "rb") as fin, zf.open(info, "w", force_zip64=st.st_size > 1 << 31) as out:
                shutil.copyfileobj(fin, out, 1 << 20)


def publish_frames_zip(folder: Path, dest: Path, arcroot: str, warn, candidates=()) -> str:
    """Publish the zip of ``folder``'s regular files at ``dest``: an earlier one linked, else written.

    Parameters
    ----------
    folder : Path
        The entry's frames folder. Links and special files in it are left
        out and named through ``warn`` (each time, reused or not).
    dest : Path
        The zip to create.
    arcroot : str
        The folder the zip's members lie in (``<id>-frames``).
    warn : callable(str)
    candidates : iterable of Path
        Zips built earlier (the site being replaced, the library's site), in
        order of preference; the first made from the same files is linked.

    Returns
    -------
    str
        ``"linked"`` (an earlier zip published again: a hard link, or a copy
        across file systems) or ``"written"``.

    Raises
    ------
    Unreadable
        A listed file vanished while it was read.
    OSError
        ``dest`` could not be written (a full disk).
    """
    listing = zip_listing(folder, warn)
    key = zip_key(folder, listing, arcroot)
    members = _members(folder, listing, arcroot)
    for candidate in candidates:
        if reusable(candidate, key, members):
            try:
                link_or_copy(candidate, dest)
            except Unreadable:  # it went away since: make our own
                continue
            return "linked"
    _write_zip(folder, dest, listing, arcroot, key, warn)
    return "written"


def publish_frames_files(folder: Path, dest: Path, warn) -> str:
    """Publish ``folder``'s regular files one by one under ``dest`` (hard links where possible).

    The same files a zip would hold (:func:`zip_listing`: links and special
    files left out and named through ``warn``, hidden names left out).

    Returns
    -------
    str
        ``"files"``.

    Raises
    ------
    Unreadable
        A listed file vanished, or became a link, while it was published.
    OSError
        ``dest`` could not be written (a full disk).
    """
    for path, _st in zip_listing(folder, warn):
        link_or_copy(path, dest / path.relative_to(folder))
    return "files"
