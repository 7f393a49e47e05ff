"""``composite --wrap`` (sprites re-enter on the other side) and the output's length (--duration/--frames/--cycles)."""

from __future__ import annotations

import shutil

import av
import click
import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.export.composite import Sprite, render_composite, sprite_position, write_composite


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


def block(h=10, w=20):
    f = np.zeros((h, w, 4), np.uint8)
    f[:, :] = (255, 0, 0, 255)
    return (f,)


def red_columns(frame):
    red = (frame[..., 0] > 200) & (frame[..., 1] < 60)
    return np.flatnonzero(red.any(axis=0))


def test_wrapped_sprite_reenters_on_the_other_side():
    bg = np.zeros((40, 100, 3), np.uint8)
    kw = dict(frames=block(), fps=25.0, ground_line=10, pivot_x=10, at=(50.0, 30.0), travel=10.0)
    plain = list(render_composite(bg, [Sprite(**kw)], n_frames=12, fps=25.0))
    wrapped = list(render_composite(bg, [Sprite(**kw, wrap=True)], n_frames=12, fps=25.0))
    # t = 7: x = 120, left edge 110: wholly off the right side; wrapped, its left edge is 110 - 120 = -10
    assert red_columns(plain[7]).size == 0
    assert red_columns(wrapped[7]).tolist() == list(range(0, 10))
    assert red_columns(wrapped[2]).tolist() == red_columns(plain[2]).tolist() == list(range(60, 80))
    # half out on the right it is not drawn on the left yet (it re-enters once it has left)
    assert red_columns(wrapped[5]).tolist() == list(range(90, 100))
    # leftwards too, and the path's period is the scene's width plus the sprite's
    left = Sprite(**{**kw, "travel": -12.0}, wrap=True)
    xs = [sprite_position(left, t, scene_width=100)[0] for t in range(0, 30)]
    assert all(-20 <= x - 10 < 100 for x in xs) and xs[10] == pytest.approx(50.0)  # -70 wraps by 120


def test_write_composite_length_in_frames(tmp_path):
    bg = np.zeros((40, 100, 3), np.uint8)
    sprite = Sprite(frames=block(), fps=25.0, ground_line=10, pivot_x=10, at=(50.0, 30.0))
    info = write_composite(bg, [sprite], tmp_path / "a.mp4", fps=25.0, n_frames=17)
    assert info["frames"] == 17
    with pytest.raises(ValueError, match="give one"):
        write_composite(bg, [sprite], tmp_path / "b.mp4", fps=25.0, n_frames=5, duration_s=1.0)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    root = tmp_path_factory.mktemp("walk")
    clip = root / "walker.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    assert run("find", clip, "-o", root / "walk.loop", "-q").exit_code == 0
    cv2.imwrite(str(root / "bg.png"), np.full((160, 320, 3), 200, np.uint8))
    return root / "walk.loop", root / "bg.png"


def frame_count(path):
    with av.open(str(path)) as c:
        return sum(1 for _ in c.decode(video=0))


def test_cli_wrap_and_lengths(walk, tmp_path):
    loop, bg = walk
    # the sample walks left at ~3.3 px/frame: from x=40, it leaves the 320 px scene within 60 frames
    out = tmp_path / "wrap.mp4"
    args = ("composite", "--background", bg, loop, "--at", "40,150", "--travel", "auto")
    res = run(*args, "--wrap", "--frames", "90", "-o", out)
    assert res.exit_code == 0, res.output
    assert frame_count(out) == 90
    with av.open(str(out)) as c:
        last = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)][-1].astype(int)
    assert (np.abs(last - 200).sum(axis=2) > 60).sum() > 200  # the walker is back in view
    res = run(*args, "--frames", "90", "-o", tmp_path / "nowrap.mp4")
    with av.open(str(tmp_path / "nowrap.mp4")) as c:
        last = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)][-1].astype(int)
    assert (np.abs(last - 200).sum(axis=2) > 60).sum() < 20  # without --wrap it has walked off
    res = run("composite", "--background", bg, loop, "--at", "160,150", "--travel", "0", "--cycles", "2",
              "-o", tmp_path / "two.gif")  # fmt: skip
    assert res.exit_code == 0 and "48 frames" in res.output, res.output
    for extra in ([], ["--frames", "5", "--duration", "1"]):
        res = run("composite", "--background", bg, loop, "--at", "160,150", *extra, "-o", tmp_path / "x.mp4")
        assert res.exit_code == 2 and "one of --duration, --frames, --cycles" in res.output
