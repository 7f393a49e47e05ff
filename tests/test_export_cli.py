"""``videoloop export`` / ``splice`` / ``composite`` end to end on the committed sample clip."""

from __future__ import annotations

import json
import shutil

import av
import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from tests.conftest import SAMPLES, write_sequence
from videoloop.cli import cli
from videoloop.export import inspect_gif
from videoloop.export.composite import Sprite, render_composite, sprite_position
from videoloop.export.run import LoopFrames
from videoloop.export.splice import splice_loops

WALKER = SAMPLES / "walker_green.mp4"  # 25 fps, period 24, walks left at 3.25 px/frame


def run(*args):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    return result


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A copy of the sample and the loop found in it."""
    root = tmp_path_factory.mktemp("walk")
    clip = root / "walker.mp4"
    shutil.copy(WALKER, clip)
    res = run("find", clip, "-o", root / "walker.loop", "-q")
    assert res.exit_code == 0, res.output
    return root / "walker.loop"


def decode(path):
    with av.open(str(path)) as c:
        return [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]


def test_export_everything_thinned_from_contact(walk, tmp_path):
    out = tmp_path / "out"
    res = run(
        "export",
        walk,
        "--plate",
        "--gif",
        "--movie",
        "--frames",
        "--rotoscope",
        "--every",
        "2",
        "--start-at",
        "contact",
        "--repeat",
        "2",
        "--style",
        "clean",
        "--cell-height",
        "120",
        "-o",
        out,
        "--json",
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    report = json.loads((walk / "report.json").read_text())
    loop = report["loop"]
    assert loop["length"] == 24
    n = 12
    assert len(doc["source_frames"]) == n and doc["fps"] == pytest.approx(12.5)
    assert set(doc["source_frames"]) <= set(range(loop["start"], loop["stop"] + 1))
    # GIF: 12 frames, forever, one cycle lasts the loop's 0.96 s
    g = inspect_gif(out / "loop.gif")
    assert g.n_frames == n and g.loop_count == 0 and g.local_palettes == 0
    assert abs(sum(g.delays_ms) / 1000 - 0.96) <= 0.0096
    # plate: 12 cells, labelled
    assert doc["outputs"]["plate"]["cells"] == n
    with Image.open(out / "plate.png") as im:
        assert im.size == (doc["outputs"]["plate"]["width"], doc["outputs"]["plate"]["height"])
    assert (out / "plate.pdf").read_bytes()[:5] == b"%PDF-"
    # movie: decodes to 2 x 12 frames of even size
    frames = decode(out / "loop.mp4")
    assert len(frames) == 2 * n and frames[0].shape[0] % 2 == 0 and frames[0].shape[1] % 2 == 0
    # frames: real alpha, feet on the recorded ground line in every image
    meta = json.loads((out / "frames" / "loop.json").read_text())
    assert meta["n_frames"] == n and meta["ground_line"] == report["crop"]["ground_line"]
    assert meta["source_frames"] == doc["source_frames"]
    for k in (1, n):
        rgba = cv2.imread(str(out / "frames" / f"loop.{k:04d}.png"), cv2.IMREAD_UNCHANGED)
        a = rgba[..., 3]
        assert a.min() == 0 and a.max() == 255
        lowest = np.flatnonzero((a > 128).any(axis=1)).max() + 1
        assert abs(lowest - meta["ground_line"]) <= 2
    assert (out / "rotoscope" / "import_loop.py").exists() and (out / "rotoscope" / "loop.0012.png").exists()


def test_export_refuses_existing_and_needs_something(walk, tmp_path):
    out = tmp_path / "o"
    assert run("export", walk, "--gif", "-o", out, "-q").exit_code == 0
    # its own earlier output is replaced (exports.json knows it); a file the user put there is not
    assert run("export", walk, "--gif", "-o", out, "-q").exit_code == 0
    (out / "loop.gif").write_bytes(b"GIF89a mine")
    from videoloop.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["export", str(walk), "--gif", "-o", str(out), "-q"])
    assert exc.value.code == 6
    assert run("export", walk, "--gif", "-o", out, "-q", "--force").exit_code == 0
    assert run("export", walk, "-o", out).exit_code == 2


def test_export_says_when_the_source_moved(walk, tmp_path, capsys):
    from videoloop.cli import main

    moved_loop = tmp_path / "moved.loop"
    moved_loop.mkdir()
    report = json.loads((walk / "report.json").read_text())
    clip = report["source"]["path"]
    report["source"]["path"] = str(tmp_path / "gone" / "walker.mp4")
    (moved_loop / "report.json").write_text(json.dumps(report))
    with pytest.raises(SystemExit) as exc:
        main(["export", str(moved_loop), "--gif", "-o", str(tmp_path / "x")])
    assert exc.value.code == 4 and "moved" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    res = run("export", moved_loop, "--gif", "-o", tmp_path / "x", "--source", clip, "-q")
    assert res.exit_code == 0 and (tmp_path / "x" / "loop.gif").exists()


def test_export_transparent_movie_is_webm_with_alpha(walk, tmp_path):
    res = run("export", walk, "--movie", "--background", "transparent", "-o", tmp_path, "--json")
    assert res.exit_code == 0, res.output
    movie = json.loads(res.output)["outputs"]["movie"]
    assert movie["path"].endswith(".webm") and movie["alpha"] and movie["pix_fmt"] == "yuva420p"
    with av.open(movie["path"]) as c:
        assert c.streams.video[0].metadata.get("alpha_mode") == "1"
        assert sum(1 for _ in c.decode(video=0)) == 24


# ---- splice -------------------------------------------------------------------------------------


def _figure(t, n, *, h=90, w=60, g=84):
    """A pole with a hand circling once per cycle: every phase looks different."""
    f = np.zeros((h, w, 4), np.uint8)
    ph = 2 * np.pi * t / n
    cv2.line(f, (30, g - 70), (30, g - 1), (200, 80, 40, 255), 6)
    cv2.circle(f, (int(30 + 18 * np.cos(ph)), int(g - 45 + 18 * np.sin(ph))), 5, (40, 200, 90, 255), -1)
    return f


def test_splice_joins_matching_phases_with_smooth_seams():
    n = 20
    a = LoopFrames(tuple(_figure(t, n) for t in range(n)), tuple(range(100, 100 + n)), 25.0, 84, 30)
    b = LoopFrames(tuple(_figure(t + 7, n) for t in range(n)), tuple(range(500, 500 + n)), 25.0, 84, 30)
    sp = splice_loops(a, b)
    ab, ba = sp.seams
    # after A[p] comes B[q] showing phase p+1: q + 7 = p + 1 (mod n); likewise back
    assert (ab.to_position + 7) % n == (ab.from_position + 1) % n
    assert ba.to_position % n == (ba.from_position + 1 + 7) % n
    assert ab.seam_ratio < 0.05 and ba.seam_ratio < 0.05
    assert len(sp.takes) == len(sp.a_positions) + len(sp.b_positions) > n  # a longer loop
    # a broken take (B reversed in time) cannot be joined as smoothly
    rev = LoopFrames(tuple(_figure(-t, n) for t in range(n)), b.source_frames, 25.0, 84, 30)
    worse = splice_loops(a, rev).seams
    assert min(s.seam_ratio for s in worse) > 0.3


@pytest.fixture(scope="module")
def second_take(tmp_path_factory):
    """Another take of the walk: other noise, smaller in frame, starting elsewhere."""
    from samples.synthetic import WalkerSpec, render_walker

    root = tmp_path_factory.mktemp("take2")
    spec = WalkerSpec(n_frames=80, seed=7, figure_height_frac=0.5, start_x_frac=0.9)
    write_sequence(root / "frames", render_walker(spec).frames)
    res = run("find", root / "frames", "--fps", "25", "-o", root / "take2.loop", "-q")
    assert res.exit_code == 0, res.output
    return root / "take2.loop"


def test_splice_command_reports_both_seams(walk, second_take, tmp_path):
    res = run("splice", walk, second_take, "-o", tmp_path / "ab.loop", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert len(doc["seams"]) == 2 and all(0 <= s["seam_ratio"] < 2.0 for s in doc["seams"])
    assert doc["b_scale"] == pytest.approx(0.45 / 0.5, rel=0.05)  # B scaled to A's subject height
    assert doc["length"] == len(doc["a_frames"]) + len(doc["b_frames"]) >= 24
    meta = json.loads((tmp_path / "ab.loop" / "frames" / "loop.json").read_text())
    assert meta["n_frames"] == doc["length"] and meta["takes"].count("b") == len(doc["b_frames"])
    assert inspect_gif(tmp_path / "ab.loop" / "loop.gif").n_frames == doc["length"]


# ---- composite ----------------------------------------------------------------------------------


def test_render_composite_moves_sprites_and_orders_by_depth():
    bg = np.full((60, 200, 3), 50, np.uint8)
    red = np.zeros((20, 10, 4), np.uint8)
    red[:, :] = (255, 0, 0, 255)
    blue = red.copy()
    blue[..., :3] = (0, 0, 255)
    near = Sprite(frames=(red,), fps=25, ground_line=20, pivot_x=5, at=(50, 50), travel=2.0)
    far = Sprite(frames=(blue,), fps=25, ground_line=20, pivot_x=5, at=(60, 45), travel=0.0)
    frames = list(render_composite(bg, [near, far], n_frames=10, fps=25))
    assert len(frames) == 10
    for t, f in enumerate(frames):
        cols = np.flatnonzero((f[..., 0] == 255).any(axis=0))
        x, _ = sprite_position(near, t)
        assert cols.min() == round(x - 5) or (t == 0 and cols.min() == 45)
    # where they overlap at t=0, the near (lower) sprite is on top
    assert tuple(frames[0][35, 52]) == (255, 0, 0)


def test_composite_walker_crosses_at_its_ground_speed(walk, tmp_path):
    bg = np.zeros((240, 480, 3), np.uint8)
    bg[:] = (70, 110, 160)
    Image.fromarray(bg).save(tmp_path / "bg.png")
    res = run(
        "composite",
        "--background",
        tmp_path / "bg.png",
        walk,
        "--at",
        "400,220",
        "--travel",
        "auto",
        "-o",
        tmp_path / "scene.mp4",
        "--duration",
        "2",
        "--json",
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["frames"] == 50 and (doc["width"], doc["height"]) == (480, 240)
    assert doc["sprites"][0]["travel_px_per_frame"] == pytest.approx(-3.25, abs=0.05)
    frames = decode(tmp_path / "scene.mp4")
    assert len(frames) == 50
    # the walker's centre over time: a straight line at -3.25 px/frame through x = 400
    xs = []
    for f in frames:
        fg = np.abs(f.astype(int) - bg.astype(int)).sum(axis=2) > 60
        cols = np.flatnonzero(fg.any(axis=0))
        xs.append((cols.min() + cols.max()) / 2)
    slope, intercept = np.polyfit(np.arange(50), xs, 1)
    assert slope == pytest.approx(-3.25, abs=0.15)
    assert intercept == pytest.approx(400, abs=12)


def test_a_loop_folder_moved_with_its_clip_finds_it(tmp_path):
    from pathlib import Path

    shot = tmp_path / "shoot"
    (shot / "footage").mkdir(parents=True)
    shutil.copy(SAMPLES / "walker_green.mp4", shot / "footage" / "walk.mp4")
    res = run("find", shot / "footage" / "walk.mp4", "-o", shot / "walk.loop", "-q")
    assert res.exit_code == 0
    report = json.loads((shot / "walk.loop" / "report.json").read_text())
    assert report["source"]["relative_path"] == "footage/walk.mp4"
    # the whole shoot folder moves (another disk, another machine)
    moved = shutil.move(str(shot), str(tmp_path / "elsewhere"))
    res = run("export", Path(moved) / "walk.loop", "--gif", "-o", tmp_path / "out", "-q")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "out" / "loop.gif").exists()
    # a different clip under that name is not taken for it
    from videoloop.errors import InputUnreadable

    shutil.copy(SAMPLES / "walker_inplace.mp4", Path(moved) / "footage" / "walk.mp4")
    with pytest.raises(InputUnreadable, match="not there"):
        run("export", Path(moved) / "walk.loop", "--gif", "-o", tmp_path / "out2", "-q")
    assert not (tmp_path / "out2").exists()
