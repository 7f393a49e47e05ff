"""`videoloop find` end to end: outputs, report, exit codes, real clips."""

import json
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import SAMPLES, shared, write_sequence
from videoloop.errors import EXIT_INPUT, EXIT_NO_LOOP, EXIT_NO_SUBJECT, EXIT_OUTPUT, EXIT_USAGE
from videoloop.report import load_report


def run(args, cwd):
    """Run the CLI in a real subprocess (start-up, signals, exit codes) and return (exit code, stdout, stderr)."""
    proc = subprocess.run(
        [sys.executable, "-m", "videoloop", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture(scope="module")
def walker_loop(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("find")
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4")], cwd)
    return cwd, code, out, err


def test_find_writes_the_loop_folder(walker_loop):
    cwd, code, out, err = walker_loop
    assert code == 0, err
    folder = cwd / "walker_green.loop"
    assert sorted(p.name for p in folder.iterdir()) == [
        ".videoloop",
        "loop.gif",
        "report.json",
        "similarity.png",
    ]  # frames/ on request (--frames), tested below
    assert (
        "Total frames: 100, best frames:" in out and "range: 23" in out and "wrote walker_green.loop/" in out
    )
    report = load_report(folder)
    loop = report.data["loop"]
    assert loop["length"] == 24 and loop["good"] and loop["seam_ratio"] <= 1.2
    assert report.data["period"]["frames"] == 24 and report.data["period"]["step_frames"] == 12
    assert "stride" in report.data["period"]["choice"]
    assert "frames" not in report.data["files"]
    assert report.data["matte"]["method"] == "chroma"
    assert report.data["source"]["total_frames"] == 100
    for key in ("version", "source", "loop", "alternatives", "usable", "track", "crop", "matte", "params"):
        assert key in report.data
    assert len(report.report.track.frames) == 100 and report.report.track.usable[0] is False
    timings = report.data["timings_s"]
    assert 0 < timings["export"] and 0 < timings["matte_track_thumbnails"] < timings["total"]


def test_find_frames_writes_the_full_resolution_crops_too(walker_loop):
    cwd, *_ = walker_loop
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", "f.loop", "--frames", "-q"], cwd)
    assert code == 0, err
    folder = cwd / "f.loop"
    report = load_report(folder)
    assert report.data["files"]["frames"] == "frames/"
    pngs = sorted((folder / "frames").glob("loop.*.png"))
    assert len(pngs) == 24 and json.loads((folder / "frames" / "loop.json").read_text())["n_frames"] == 24
    # a 320x240 clip's crops are smaller than the preview: the GIF is made from the same crops either way
    assert (folder / "loop.gif").read_bytes() == (cwd / "walker_green.loop" / "loop.gif").read_bytes()
    code, out, err = run(
        ["find", str(SAMPLES / "walker_green.mp4"), "-o", "e.loop", "--export", "frames"], cwd
    )
    assert code == 0, err
    assert len(list((cwd / "e.loop" / "frames").glob("loop.*.png"))) == 24


def test_json_output_and_refusal_without_force(walker_loop):
    cwd, *_ = walker_loop
    before = (cwd / "walker_green.loop" / "report.json").read_bytes()
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4")], cwd)
    assert code == EXIT_OUTPUT and "already exists" in err and "Traceback" not in err
    assert (cwd / "walker_green.loop" / "report.json").read_bytes() == before
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", "again.loop", "--json"], cwd)
    assert code == 0
    assert json.loads(out)["loop"]["length"] == 24


@pytest.mark.parametrize("case", ["missing", "empty", "random", "text", "emptydir"])
def test_unreadable_input_is_one_line_exit_4(tmp_path, case):
    target = (
        tmp_path
        / {
            "missing": "nope.mp4",
            "empty": "empty.mp4",
            "random": "random.mp4",
            "text": "notes.avi",
            "emptydir": "frames",
        }[case]
    )
    if case == "empty":
        target.write_bytes(b"")
    elif case == "random":
        target.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    elif case == "text":
        target.write_text("this is not a video\n" * 20)
    elif case == "emptydir":
        target.mkdir()
    code, out, err = run(["find", str(target)], tmp_path)
    assert code == EXIT_INPUT
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not any(p.name.endswith(".loop") or ".tmp-" in p.name for p in tmp_path.iterdir())


def test_no_subject_exit_5(tmp_path):
    frames = np.zeros((30, 120, 160, 3), np.uint8)
    frames[..., 1] = 190
    frames[..., 0] = 30
    code, out, err = run(
        ["find", str(write_sequence(tmp_path / "empty_screen", frames)), "--fps", "25"], tmp_path
    )
    assert code == EXIT_NO_SUBJECT and "no subject" in err


def test_nothing_periodic_exit_3_report_written(tmp_path):
    code, out, err = run(["find", str(SAMPLES / "noise.mp4"), "-o", "n.loop"], tmp_path)
    assert code == EXIT_NO_LOOP and "no good loop" in err
    report = json.loads((tmp_path / "n.loop" / "report.json").read_text())
    assert report["loop"] is None or report["loop"]["good"] is False
    assert not (tmp_path / "n.loop" / "loop.gif").exists()


def test_bad_usage_exit_2(tmp_path):
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "--min-length", "abc"], tmp_path)
    assert code == EXIT_USAGE and "Traceback" not in err
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "--start", "500"], tmp_path)
    assert code == EXIT_USAGE and "start" in err


def test_trim_and_pattern(tmp_path):
    from samples.synthetic import WalkerSpec, render_walker

    clip = render_walker(WalkerSpec(period_frames=20, n_frames=90, mode="in_place"))
    write_sequence(tmp_path / "seq", clip.frames)
    code, out, err = run(
        ["find", str(tmp_path / "seq" / "%04d.png"), "--fps", "24", "--start", "10", "--end", "80", "--json"],
        tmp_path,
    )
    assert code == 0, err
    report = json.loads(out)
    assert report["loop"]["length"] == 20
    assert 10 <= report["loop"]["start"] and report["loop"]["stop"] <= 80
    assert report["source"]["trim"] == {"start": 10, "end": 80}


# --- real third-party clips (skipped when ../shared/data is absent) --------
def _find(rel, *args, cwd):
    code, out, err = run(["find", str(shared(rel)), "-o", "r.loop", "--force", *args], cwd)
    report = json.loads((cwd / "r.loop" / "report.json").read_text())
    return code, report


def test_real_izzy90_cycle_and_shadow_outside_box(tmp_path):
    code, report = _find("video/greenscreen/izzy90_INPUT.avi", cwd=tmp_path)
    assert code == 0
    assert 39 <= report["loop"]["length"] <= 42
    # the floor shadow is background: box bottoms stay at the feet, far above
    # the frame bottom, and boxes are no wider than a walking man
    boxes = np.array([b for b in report["track"]["box"] if b])
    heights = boxes[:, 2] - boxes[:, 0]
    widths = boxes[:, 3] - boxes[:, 1]
    assert np.median(widths / heights) < 0.7


def test_real_frostofree_cycle(tmp_path):
    code, report = _find("video/greenscreen/frostofree_greenscreen.mp4", cwd=tmp_path)
    assert code == 0
    n = report["loop"]["length"]
    assert any(abs(n - k * 38.2) <= 1.5 for k in (1, 2, 3, 4, 5))


@pytest.mark.parametrize("plate", [False, True], ids=["median", "plate"])
def test_real_casia_cycle(tmp_path, plate):
    args = ["--background", str(shared("video/casia_b/001-bkgrd-090.avi"))] if plate else []
    code, report = _find("video/casia_b/001-nm-01-090.avi", *args, cwd=tmp_path)
    assert code == 0
    assert 22 <= report["loop"]["length"] <= 26
    # a background learnt from the clip (the per-pixel median or MOG2; auto scores both), never a key
    assert report["matte"]["method"] in ("difference", "mog2")
    # and the walker sizes the crop: no wider than the 320 px source, taller than wide
    crop = report["crop"]
    assert crop["width"] < 320 and crop["height"] > crop["width"]


def test_real_cockatoo_no_good_loop(tmp_path):
    code, report = _find("video/classic/cockatoo.mp4", cwd=tmp_path)
    assert code in (EXIT_NO_LOOP, EXIT_NO_SUBJECT)
    if code == EXIT_NO_LOOP:
        assert report["loop"] is None or not report["loop"]["good"]


def test_find_with_exports(tmp_path):
    code, out, err = run(
        [
            "find",
            str(SAMPLES / "walker_inplace.mp4"),
            "-o",
            "w.loop",
            "--export",
            "plate,movie,rotoscope",
            "-q",
        ],
        tmp_path,
    )
    assert code == 0, err
    names = {p.name for p in (tmp_path / "w.loop").iterdir()}
    assert {"plate.png", "plate.pdf", "loop.mp4", "rotoscope", "loop.gif", "report.json"} <= names
    assert "frames" not in names  # on request: --frames or --export frames
    code, out, err = run(
        ["find", str(SAMPLES / "walker_inplace.mp4"), "-o", "x.loop", "--export", "poster"], tmp_path
    )
    assert code == EXIT_USAGE and "poster" in err
    assert not (tmp_path / "x.loop").exists()


def test_find_on_a_bvh_walk_reports_the_stride(tmp_path):
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    walk = synthetic_walk(n_strides=4, stride_frames=36)
    write_bvh(walk.motion, tmp_path / "walk.bvh")
    code, out, err = run(
        ["find", str(tmp_path / "walk.bvh"), "-o", "w.loop", "--export", "plate", "--frames"], tmp_path
    )
    assert code == 0, err
    report = json.loads((tmp_path / "w.loop" / "report.json").read_text())
    assert report["source"]["kind"] == "bvh" and report["loop"]["length"] == 36
    assert report["loop"]["seam_ratio"] <= 1.2
    assert len(list((tmp_path / "w.loop" / "frames").glob("loop.*.png"))) == 36
    assert (tmp_path / "w.loop" / "plate.png").exists() and (tmp_path / "w.loop" / "loop.gif").exists()
    # the saved report exports again through the same code
    code, out, err = run(["export", "w.loop", "--gif", "-o", "again", "--every", "2"], tmp_path)
    assert code == 0, err


def test_find_on_a_real_bvh_walk(tmp_path):
    bvh = shared("mocap/bandai-namco-1/dataset-1_walk_normal_001.bvh")
    code, out, err = run(["find", str(bvh), "-o", "b.loop"], tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "b.loop" / "report.json").read_text())
    assert 28 <= report["loop"]["length"] <= 36  # one stride (the feet measure 32 frames)
    assert "stride" in report["period"]["choice"]


def _gif(path, frames, fps=25):
    from PIL import Image

    ims = [Image.fromarray(f) for f in frames]
    ims[0].save(path, save_all=True, append_images=ims[1:], duration=int(1000 / fps), loop=0)


def test_a_gif_that_is_one_cycle_loops_as_a_whole(tmp_path):
    from samples.synthetic import WalkerSpec, render_walker

    clip = render_walker(WalkerSpec(period_frames=20, n_frames=20, mode="in_place"))
    _gif(tmp_path / "cycle.gif", clip.frames)
    code, out, err = run(["find", "cycle.gif", "--json"], tmp_path)
    assert code == 0, err
    loop = json.loads(out)["loop"]
    assert (loop["start"], loop["stop"]) == (0, 19) and loop["kind"].startswith("the whole clip")
    assert loop["seam_ratio"] <= 1.5
    # two thirds of a cycle is no loop: the jump back is far larger than a step
    _gif(tmp_path / "part.gif", clip.frames[:13])
    code, out, err = run(["find", "part.gif", "--json"], tmp_path)
    assert code == 3


def test_real_muybridge_gallop_is_its_own_cycle(tmp_path):
    gif = shared("video/classic/The_Horse_in_Motion-anim.gif")
    code, out, err = run(["find", str(gif), "--matte", "none", "-o", "h.loop", "--export", "plate"], tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "h.loop" / "report.json").read_text())
    assert (
        report["loop"]["length"] == 11
        and report["summary"] == "Total frames: 11, best frames: 10-0, range: 10"
    )
    assert (tmp_path / "h.loop" / "plate.png").exists()


def test_real_newtons_cradle_hints_at_matte_none(tmp_path):
    gif = shared("video/classic/newtonscradle.gif")
    # issue 12: the auto matte scores its candidates, finds none plausible (the
    # swinging balls are no compact subject) and falls back to the whole frame
    code, out, err = run(["find", str(gif), "-o", "c.loop"], tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "c.loop" / "report.json").read_text())
    assert report["matte"]["method"] == "none" and "no matte is plausible" in report["matte"]["picked"]
    assert {c["method"] for c in report["matte"]["candidates"]} >= {"difference", "mog2", "none"}
    assert report["loop"]["length"] == 36
    # as told: the whole frame is the subject and the GIF is its own 36-frame cycle
    code, out, err = run(["find", str(gif), "--matte", "none", "-o", "c.loop", "--force"], tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "c.loop" / "report.json").read_text())
    assert report["loop"]["length"] == 36 and report["loop"]["kind"].startswith("the whole clip")
