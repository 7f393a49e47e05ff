"""The gallery's frames zips are made once (issue 15): a site built again reuses an earlier zip of unchanged files."""

from __future__ import annotations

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
