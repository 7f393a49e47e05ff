"""A library entry's staging folder never outlives an interrupt (Ctrl-C of a batch client)."""

from __future__ import annotations

import os

import pytest

from videoloop.library import store
from videoloop.library.store import Library


def _hidden(lib: Library) -> list[str]:
    return sorted(p.name for p in lib.entries_dir.iterdir() if p.name.startswith(".staging-"))


def test_an_interrupt_right_after_the_folder_is_made_leaves_nothing(tmp_path, monkeypatch):
    lib = Library(tmp_path / "lib")
    real_open = os.open

    def interrupted(path, *a, **kw):  # the owner file's open: the folder exists, nothing yielded yet
        if str(path).endswith(store._OWNER):
            raise KeyboardInterrupt
        return real_open(path, *a, **kw)

    monkeypatch.setattr(store.os, "open", interrupted)
    with pytest.raises(KeyboardInterrupt), lib.staging():
        pass
    assert _hidden(lib) == []


def test_a_staging_folder_whose_process_is_gone_is_swept_and_a_live_one_kept(tmp_path):
    lib = Library(tmp_path / "lib")
    with lib.staging() as live:
        # what an interrupt during a folder's own cleanup leaves: its owner file, unlocked
        dead = lib.entries_dir / ".staging-dead0001"
        dead.mkdir()
        (dead / store._OWNER).write_text("")
        (dead / "entry").mkdir()
        assert lib.remove_abandoned_staging() == [dead.name]
        assert live.is_dir() and _hidden(lib) == [live.name]
    assert _hidden(lib) == []
