"""The gallery's frames zips are made once (issue 15): a site built again reuses an earlier zip of unchanged files."""

from __future__ import annotations

import io
import os
import shutil
import zipfile
from pathlib import Path

import pytest

from videoloop.library import Library, build_gallery

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def lib(tmp_path):
    folder = tmp_path / "lib"
    shutil.copytree(ROOT / "library", folder, ignore=shutil.ignore_patterns(".lock", "site"))
    return Library(folder)


def _zips(site: Path) -> dict:
    return {p.parent.name: p for p in (site / "entries").glob("*/*-frames.zip")}


def test_a_rebuilt_site_reuses_the_zip_of_unchanged_frames_and_remakes_a_changed_one(lib, tmp_path):
    site = tmp_path / "site"
    build_gallery(lib, site)
    first = _zips(site)
    assert first, "the shipped library has loop entries with frames"
    before = {k: (p.stat().st_ino, p.read_bytes()) for k, p in first.items()}
    entry = next(iter(first))
    frames = lib.get(entry).file("frames")
    png = sorted(frames.glob("*.png"))[0]
    data = png.read_bytes()
    png.write_bytes(data)  # the same bytes, a new time: the zip is made again
    os.utime(png, ns=(png.stat().st_atime_ns, png.stat().st_mtime_ns + 10**9))
    build_gallery(lib, site, force=True)
    again = _zips(site)
    assert set(again) == set(first)
    for k, p in again.items():
        ino, content = before[k]
        if k == entry:
            assert p.stat().st_ino != ino  # remade
        else:
            assert p.stat().st_ino == ino and p.read_bytes() == content  # the earlier zip, linked
        with zipfile.ZipFile(p) as zf:
            assert zf.testzip() is None and zf.comment.startswith(b"videoloop frames ")
            names = [i.filename for i in zf.infolist()]
        frames_k = lib.get(k).file("frames")
        want = sorted(
            q.relative_to(frames_k).as_posix()
            for q in frames_k.rglob("*")
            if q.is_file() and not q.name.startswith(".")
        )
        assert sorted(n.split("/", 1)[1] for n in names) == want


def test_an_earlier_zip_that_was_changed_is_not_reused(lib, tmp_path):
    site = tmp_path / "site"
    build_gallery(lib, site)
    k, z = next(iter(_zips(site).items()))
    with zipfile.ZipFile(z, "a") as zf:  # someone added a file to the published zip
        zf.writestr(f"{k}-frames/extra.txt", "x")
    build_gallery(lib, site, force=True)
    with zipfile.ZipFile(_zips(site)[k]) as zf:
        assert not any(n.endswith("extra.txt") for n in zf.namelist())


def _snapshot(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): (p.is_symlink(), p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def test_another_site_links_the_library_sites_zips_and_stays_whole_when_copied(lib, tmp_path):
    """A site outside the library shares the zips of LIBRARY/site (no bytes), leaves the library as it
    was, and its copy elsewhere (hard links become files) keeps every download."""
    own = build_gallery(lib, lib.root / "site")
    assert own.zips_written == len(_zips(lib.root / "site")) and own.zips_linked == 0
    before = _snapshot(lib.root)
    other = tmp_path / "other"
    info = build_gallery(lib, other)
    assert (info.zips_written, info.zips_linked) == (0, own.zips_written)
    assert _snapshot(lib.root) == before  # the library (and its site) untouched
    ours, theirs = _zips(other), _zips(lib.root / "site")
    assert set(ours) == set(theirs)
    for k, p in ours.items():
        assert os.path.samefile(p, theirs[k]) and p.stat().st_nlink == 2
    copy = tmp_path / "copied"
    shutil.copytree(other, copy)  # a copy is files of its own, as on another disk
    shutil.rmtree(other)
    shutil.rmtree(lib.root / "site")
    for k, p in _zips(copy).items():
        assert p.stat().st_nlink == 1
        with zipfile.ZipFile(p) as zf:
            assert zf.testzip() is None
            assert sum(n.endswith(".png") for n in zf.namelist()) == 24
        assert (copy / "entries" / k / "index.html").read_text().count(f'href="{k}-frames.zip" download') == 1


def _forge(site: Path, k: str, payload: bytes) -> Path:
    """A zip carrying the genuine zip's comment and member names and sizes, but other bytes."""
    real = _zips(site)[k]
    forged = real.parent / "forged.zip"
    with zipfile.ZipFile(real) as zin, zipfile.ZipFile(forged, "w") as zout:
        zout.comment = zin.comment
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, (payload * (len(data) // len(payload) + 1))[: len(data)])
    return forged


def test_a_linked_or_changed_zip_in_the_library_site_is_not_reused(lib, tmp_path):
    site = lib.root / "site"
    build_gallery(lib, site)
    k, z = sorted(_zips(site).items())[0]
    genuine = z.read_bytes()
    # a zip with one member more, under the genuine comment: not the same files
    with zipfile.ZipFile(z, "a") as zf:
        zf.comment = zf.comment
        zf.writestr(f"{k}-frames/extra.txt", "x")
    # the other loop's site folder replaced by a link to a folder whose zip is forged (the right
    # comment, member names and sizes, other bytes): no link is followed to a zip
    k2, z2 = sorted(_zips(site).items())[1]
    _forge(site, k2, b"FORGED")
    elsewhere = tmp_path / "elsewhere"
    shutil.move(z2.parent, elsewhere)
    (elsewhere / "forged.zip").replace(elsewhere / z2.name)
    z2.parent.symlink_to(elsewhere, target_is_directory=True)
    info = build_gallery(lib, tmp_path / "other")
    assert (info.zips_written, info.zips_linked) == (2, 0)
    for key, p in _zips(tmp_path / "other").items():
        assert not p.is_symlink() and p.stat().st_nlink == 1
        with zipfile.ZipFile(p) as zf:
            assert not any(n.endswith("extra.txt") for n in zf.namelist())
            assert b"FORGED" not in b"".join(zf.read(n) for n in zf.namelist())
            if key == k:
                assert len(zf.namelist()) == len(zipfile.ZipFile(io.BytesIO(genuine)).namelist())


@pytest.mark.parametrize("frames_zip", [True, False])
def test_a_build_leaves_the_library_files_modes_alone(lib, tmp_path, frames_zip):
    """The site's hard links are the library's files: the site's modes are never set through them."""
    entry = lib.get(next(iter(_loop_ids(lib))))
    private = [entry.folder / "plate.png", sorted(entry.file("frames").glob("*.png"))[0]]
    for p in private:
        p.chmod(0o600)
    modes = {p: p.stat().st_mode for p in (lib.root / "entries").rglob("*")}
    site = tmp_path / "site"
    build_gallery(lib, site, frames_zip=frames_zip)
    assert {p: p.stat().st_mode for p in (lib.root / "entries").rglob("*")} == modes
    mask = os.umask(0)
    os.umask(mask)
    assert (site / "index.html").stat().st_mode & 0o777 == 0o666 & ~mask
    assert (site / "entries").stat().st_mode & 0o777 == 0o777 & ~mask


def _loop_ids(lib) -> list:
    return [e.id for e in lib.scan().entries if e.file("frames") is not None]


def test_a_moved_library_keeps_its_site_and_shares_its_zips_again(lib, tmp_path):
    """Moved (renamed on its disk) or copied with its times (cp -a), a library's own site still
    lends its zips; a plain copy (new times) makes them again rather than trust them."""
    build_gallery(lib, lib.root / "site")
    n = len(_zips(lib.root / "site"))
    moved = tmp_path / "elsewhere" / "lib"
    moved.parent.mkdir()
    shutil.move(lib.root, moved)
    info = build_gallery(Library(moved), tmp_path / "site-a")
    assert (info.zips_written, info.zips_linked) == (0, n)
    kept = tmp_path / "kept-times"
    shutil.copytree(moved, kept)  # copy2: times kept, as cp -a
    info = build_gallery(Library(kept), tmp_path / "site-b")
    assert (info.zips_written, info.zips_linked) == (0, n)
    assert all(
        not os.path.samefile(p, q)
        for p, q in zip(_zips(kept / "site").values(), _zips(moved / "site").values())
    )
    plain = tmp_path / "plain-copy"
    shutil.copytree(moved, plain, copy_function=shutil.copyfile)  # new times, as cp -r
    info = build_gallery(Library(plain), plain / "site", force=True)
    assert (info.zips_written, info.zips_linked) == (n, 0)
    for p in _zips(plain / "site").values():
        with zipfile.ZipFile(p) as zf:
            assert zf.testzip() is None


def test_frames_files_never_follow_a_link_nor_open_a_fifo(lib, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET")
    k = _loop_ids(lib)[0]
    frames = lib.get(k).file("frames")
    (frames / "zz.png").symlink_to(secret)
    (frames / "sub").symlink_to(tmp_path, target_is_directory=True)
    os.mkfifo(frames / "pipe.png")  # opening it for reading would block the build
    info = build_gallery(lib, tmp_path / "site", frames_zip=False)
    assert k in info.entries
    out = tmp_path / "site" / "entries" / k / f"{k}-frames"
    names = {p.name for p in out.rglob("*")}
    assert {"zz.png", "sub", "pipe.png"}.isdisjoint(names) and sum(n.endswith(".png") for n in names) == 24
    assert all(not p.is_symlink() and (p.is_dir() or p.is_file()) for p in (tmp_path / "site").rglob("*"))
    said = " | ".join(info.warnings)
    assert "zz.png: a link" in said and "sub: a link" in said and "pipe.png: a FIFO" in said
    assert b"SECRET" not in b"".join(p.read_bytes() for p in (tmp_path / "site").rglob("*") if p.is_file())
