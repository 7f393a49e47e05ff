"""Hardening: every error is one readable line, whatever the input's name or size (issue 13).

The CLI boundary shortens in one place (``videoloop.errors.one_line``): a path over 200 characters
keeps its start and end with ``...`` between, line breaks and control characters (terminal escapes)
become spaces, and a message over 600 characters is elided in the middle.
"""

from __future__ import annotations

import pytest

from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, MAX_MESSAGE_SHOWN, MAX_PATH_SHOWN, one_line


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, err


def _deep(tmp_path, total: int):
    """A folder path of about `total` characters (each name 200 long, under the 255 limit)."""
    path = tmp_path
    while len(str(path)) < total - 210:
        path = path / ("d" * 200)
    path.mkdir(parents=True)
    return path


def test_a_4000_character_path_is_shortened_to_one_line(tmp_path, capsys):
    clip = _deep(tmp_path, 4000) / "missing_clip.mp4"
    assert len(str(clip)) > 3700
    code, err = cli(["find", clip, "-o", tmp_path / "out.loop"], capsys)
    lines = err.strip().splitlines()
    assert code == EXIT_INPUT and len(lines) == 1, err
    assert len(lines[0]) < 400, len(lines[0])
    assert "..." in lines[0] and "missing_clip.mp4" in lines[0] and str(tmp_path)[:40] in lines[0]


def test_a_1000_joint_bvh_at_a_long_path_is_one_short_line(tmp_path, capsys):
    chain = ["HIERARCHY", "ROOT J0", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for i in range(1, 1000):
        chain += [f"JOINT J{i}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    chain += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * 1000
    chain += ["MOTION", "Frames: 2", "Frame Time: 0.0333333"]
    chain += [" ".join(["0"] * (3 + 3 * 999))] * 2
    path = _deep(tmp_path, 1500) / "chain.bvh"
    path.write_text("\n".join(chain) + "\n")
    for args in (["mocap", "gait", path], ["find", path, "-o", tmp_path / "f.loop", "-q"]):
        code, err = cli(args, capsys)
        lines = err.strip().splitlines()
        assert code == EXIT_INPUT and len(lines) == 1, err
        assert len(lines[0]) < 600 and "J999" not in lines[0], lines[0]


def test_a_name_with_line_breaks_and_escapes_stays_one_line(tmp_path, capsys):
    name = tmp_path / "take\n\x1b[31mred\r.mp4"
    code, err = cli(["find", name, "-o", tmp_path / "o.loop"], capsys)
    assert code == EXIT_INPUT and err.count("\n") == 1 and "\x1b" not in err and "\r" not in err, repr(err)
    assert "take" in err and "red" in err


def test_one_line_keeps_short_messages_as_they_are():
    assert one_line("walk.mp4: no such file or folder") == "walk.mp4: no such file or folder"
    long_word = "x" * (MAX_PATH_SHOWN + 50)
    assert len(one_line(long_word)) == MAX_PATH_SHOWN
    assert len(one_line("word " * 1000)) == MAX_MESSAGE_SHOWN
