"""Bad input, faults and refusals across commands: one line, a documented code, nothing lost."""

import json
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from videoloop.errors import EXIT_INPUT, EXIT_OK, EXIT_OUTPUT


def run(args, cwd):
    proc = subprocess.run(
        [sys.executable, "-m", "videoloop", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    return proc.returncode, proc.stdout, proc.stderr


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


@pytest.fixture(scope="module")
def loop_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("errors")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_inplace.mp4", clip)
    code, out, err = run(["find", str(clip), "-o", "walk.loop", "-q"], root)
    assert code == 0, err
    return root


def _copy_loop(loop_dir, tmp_path):
    dst = tmp_path / "walk.loop"
    shutil.copytree(loop_dir / "walk.loop", dst)
    return dst


@pytest.mark.parametrize("damage", ["not-json", "missing-loop", "outside", "wrong-version", "frames-text"])
def test_export_refuses_a_damaged_report(loop_dir, tmp_path, damage):
    folder = _copy_loop(loop_dir, tmp_path)
    path = folder / "report.json"
    data = json.loads(path.read_text())
    if damage == "not-json":
        path.write_text(path.read_text()[:200])
    else:
        if damage == "missing-loop":
            del data["loop"]
        elif damage == "outside":
            data["loop"]["stop"] = 10_000
        elif damage == "wrong-version":
            data["version"] = 99
        elif damage == "frames-text":
            data["track"] = "nothing"
        path.write_text(json.dumps(data))
    before = sorted(p.name for p in folder.iterdir())
    code, out, err = run(["export", str(folder), "--plate", "-o", str(tmp_path / "out")], tmp_path)
    assert code == EXIT_INPUT and one_line(err), err
    assert "report.json" in err
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in folder.iterdir()) == before


def test_export_notices_a_changed_or_moved_source(loop_dir, tmp_path):
    folder = _copy_loop(loop_dir, tmp_path)
    data = json.loads((folder / "report.json").read_text())
    clip = Path(data["source"]["path"])
    moved = tmp_path / "moved.mp4"
    shutil.copy(clip, moved)
    # moved: point the report at a path that is not there
    data["source"]["path"] = str(tmp_path / "gone.mp4")
    (folder / "report.json").write_text(json.dumps(data))
    code, out, err = run(["export", str(folder), "--gif", "-o", str(tmp_path / "a")], tmp_path)
    assert code == EXIT_INPUT and one_line(err) and "--source" in err
    code, out, err = run(
        ["export", str(folder), "--gif", "-o", str(tmp_path / "a"), "--source", str(moved)], tmp_path
    )
    assert code == EXIT_OK, err
    # changed: another clip in its place
    shutil.copy(SAMPLES / "walker_green.mp4", moved)
    code, out, err = run(
        ["export", str(folder), "--gif", "-o", str(tmp_path / "b"), "--source", str(moved)], tmp_path
    )
    assert code == EXIT_INPUT and one_line(err) and "changed" in err
    assert not (tmp_path / "b").exists()


def test_output_not_writable(tmp_path):
    code, out, err = run(
        ["find", str(SAMPLES / "walker_green.mp4"), "-o", "/sys/videoloop-test.loop"], tmp_path
    )
    assert code == EXIT_OUTPUT and one_line(err)
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    code, out, err = run(["find", str(SAMPLES / "walker_green.mp4"), "-o", str(blocker / "w.loop")], tmp_path)
    assert code == EXIT_OUTPUT and one_line(err) and "not a folder" in err


@pytest.fixture
def tiny_disk(tmp_path):
    """A 300 KB tmpfs (needs root and mount rights; skipped otherwise)."""
    mnt = tmp_path / f"small-{uuid.uuid4().hex[:6]}"
    mnt.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(mnt)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_disk_filling_up_during_a_write(tiny_disk):
    earlier = tiny_disk / "w.loop"
    earlier.mkdir()
    (earlier / "report.json").write_text("{}")
    code, out, err = run(
        # with --frames the folder is well over the 300 KB (without, find's report, map and GIF fit)
        ["find", str(SAMPLES / "walker_green.mp4"), "-o", str(earlier), "--force", "--frames"],
        tiny_disk,
    )
    assert code == EXIT_OUTPUT and one_line(err) and "disk full" in err
    assert sorted(p.name for p in tiny_disk.iterdir()) == ["w.loop"]
    assert (earlier / "report.json").read_text() == "{}"


# --- every command: a missing input is one line and exit 4 ----------------
@pytest.mark.parametrize(
    "args",
    [
        ["find", "nope.mp4"],
        ["find", "nope.bvh"],
        ["export", "nope.loop", "--gif"],
        ["splice", "a.loop", "b.loop", "-o", "ab.loop"],
        [
            "composite",
            "--background",
            "nope.png",
            "nope.loop",
            "--at",
            "1,1",
            "-o",
            "s.mp4",
            "--duration",
            "1",
        ],
        ["library", "add", "nope.mp4", "--subject", "male", "--motion", "walk"],
        ["library", "show", "nope"],
        ["mocap", "info", "nope.bvh"],
        ["mocap", "render", "nope.bvh", "-o", "x.mp4"],
        ["style", "learn", "a.bvh", "b.bvh", "--name", "x", "-o", "p.json"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_missing_input_everywhere(tmp_path, args):
    code, out, err = run(args, tmp_path)
    assert code == EXIT_INPUT and one_line(err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# --- find on awkward footage -------------------------------------------------
def _walker(**spec):
    from samples.synthetic import WalkerSpec, render_walker

    return render_walker(WalkerSpec(**spec))


def _write_mp4(path, frames, fps=25):
    import av

    with av.open(str(path), "w") as c:
        s = c.add_stream("libx264", rate=fps)
        s.height, s.width = frames[0].shape[:2]
        s.pix_fmt = "yuv420p"
        for f in frames:
            for p in s.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                c.mux(p)
        for p in s.encode():
            c.mux(p)


def test_cut_off_and_undecodable_videos(tmp_path):
    clip = _walker(n_frames=60, period_frames=20)
    _write_mp4(tmp_path / "whole.mp4", clip.frames)
    data = (tmp_path / "whole.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(data[: len(data) // 2])  # moov at the end: gone
    code, out, err = run(["find", "cut.mp4"], tmp_path)
    assert code == EXIT_INPUT and one_line(err)
    # a container whose frame data is garbage: nothing decodes
    blob = bytearray(data)
    start = data.find(b"mdat") + 8
    blob[start : start + (len(data) - start) // 1] = bytes(len(blob) - start)
    (tmp_path / "zeros.mp4").write_bytes(bytes(blob))
    code, out, err = run(["find", "zeros.mp4"], tmp_path)
    assert code == EXIT_INPUT and one_line(err), err
    assert not any(p.name.endswith(".loop") for p in tmp_path.iterdir())


@pytest.mark.parametrize("n", [1, 2])
def test_one_or_two_frames_is_no_loop_with_a_report(tmp_path, n):
    from tests.conftest import write_sequence

    clip = _walker(n_frames=40, period_frames=20, mode="in_place")
    write_sequence(tmp_path / "few", clip.frames[:n])
    code, out, err = run(["find", "few", "--fps", "25"], tmp_path)
    assert code == 3 and one_line(err) and "no good loop" in err
    report = json.loads((tmp_path / "few.loop" / "report.json").read_text())
    assert report["loop"] is None and report["source"]["total_frames"] == n


def test_a_gif_of_one_frame(tmp_path):
    from PIL import Image

    clip = _walker(n_frames=1, period_frames=20, mode="in_place")
    Image.fromarray(clip.frames[0]).save(tmp_path / "one.gif")
    code, out, err = run(["find", "one.gif"], tmp_path)
    assert code == 3 and one_line(err)


def test_a_subject_always_cut_by_the_frame_is_framing_not_an_exit(tmp_path):
    """Too tall for the frame: the feet cut off in every frame. That side is the
    framing (issue 12): the frames stay usable, the crop stops there, the report says so."""
    from tests.conftest import write_sequence

    big = _walker(n_frames=30, period_frames=20, mode="in_place", figure_height_frac=1.0, floor_frac=1.0)
    write_sequence(tmp_path / "big", big.frames)
    code, out, err = run(["find", "big", "--fps", "25"], tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "big.loop" / "report.json").read_text())
    assert "bottom" in report["crop"]["cut_sides"]  # the feet are below the frame in every frame
    assert report["loop"]["length"] == 20


def test_malformed_bvh_and_damaged_preset(tmp_path):
    (tmp_path / "bad.bvh").write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition\n}\n")
    for args in (["find", "bad.bvh"], ["mocap", "info", "bad.bvh"]):
        code, out, err = run(args, tmp_path)
        assert code == EXIT_INPUT and one_line(err) and "line" in err, err
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    write_bvh(synthetic_walk(n_strides=2).motion, tmp_path / "walk.bvh")
    (tmp_path / "broken.json").write_text('{"name": "old", "channels": [1, 2')
    code, out, err = run(
        [
            "style",
            "embed",
            "walk.bvh",
            "--style",
            "broken.json",
            "--start",
            "0",
            "--end",
            "20",
            "-o",
            "out.bvh",
        ],
        tmp_path,
    )
    assert code == EXIT_INPUT and one_line(err), err
    assert not (tmp_path / "out.bvh").exists()


# --- fuzzing: the report loader and the image-pattern parser -----------------
from hypothesis import HealthCheck, given, settings  # noqa: E402  (the fuzzing section starts here)
from hypothesis import strategies as st  # noqa: E402

_json = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 10**6) | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=20,
)


@settings(
    derandomize=True,
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    key=st.sampled_from(
        [
            "version",
            "source",
            "loop",
            "alternatives",
            "usable",
            "track",
            "crop",
            "matte",
            "params",
            "compound",
        ]
    ),
    value=_json,
    drop=st.booleans(),
)
def test_fuzz_report_loader(tmp_path, key, value, drop):
    from videoloop.errors import VideoloopError
    from videoloop.report import load_report

    base = json.loads(
        (SAMPLES.parent / "library" / "entries" / "walker-on-a-green-screen" / "report.json").read_text()
    )
    if drop:
        base.pop(key, None)
    else:
        base[key] = value
    path = tmp_path / "report.json"
    path.write_text(json.dumps(base))
    try:
        report = load_report(path)
        report.loop_frames()
        report.crop_plan()
        report.boxes()
    except VideoloopError:
        pass


@settings(
    derandomize=True,
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(pattern=st.text(alphabet="%0123456789dsx*?[]./-_ab", min_size=1, max_size=16))
def test_fuzz_image_pattern(tmp_path, pattern):
    from videoloop.errors import VideoloopError
    from videoloop.source import open_source

    (tmp_path / "seq").mkdir(exist_ok=True)
    try:
        with open_source(str(tmp_path / "seq" / pattern)) as src:
            list(src.iter_frames())
    except VideoloopError:
        pass


# --- every command that writes: an existing output is refused without --force
@pytest.fixture(scope="module")
def walk_bvh(tmp_path_factory):
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    root = tmp_path_factory.mktemp("bvh")
    write_bvh(synthetic_walk(n_strides=2).motion, root / "walk.bvh")
    return root / "walk.bvh"


@pytest.mark.parametrize(
    "case", ["find", "export", "mocap-render", "style-embed", "library-gallery", "library-export"]
)
def test_existing_output_refused_without_force(loop_dir, walk_bvh, tmp_path, case):
    taken = (
        tmp_path
        / {
            "find": "out.loop",
            "export": "out",
            "mocap-render": "w.mp4",
            "style-embed": "o.bvh",
            "library-gallery": "site",
            "library-export": "dest",
        }[case]
    )
    if taken.suffix:
        taken.write_bytes(b"mine")
    else:
        taken.mkdir()
        (taken / "mine.txt").write_text("mine")
    if case == "export":
        # the export folder exists and holds a plate already
        (taken / "plate.png").write_bytes(b"mine")
    library = SAMPLES.parent / "library"
    args = {
        "find": ["find", str(SAMPLES / "walker_inplace.mp4"), "-o", str(taken)],
        "export": ["export", str(loop_dir / "walk.loop"), "--plate", "-o", str(taken)],
        "mocap-render": ["mocap", "render", str(walk_bvh), "-o", str(taken)],
        "style-embed": [
            "style",
            "embed",
            str(walk_bvh),
            "--style",
            str(library / "styles" / "stooped.json"),
            "--start",
            "0",
            "--end",
            "20",
            "-o",
            str(taken),
        ],
        "library-gallery": ["library", "--library", str(library), "gallery", "-o", str(taken)],
        "library-export": [
            "library",
            "--library",
            str(library),
            "export",
            "walker-on-a-green-screen",
            str(taken),
        ],
    }[case]
    before = sorted((p.name, p.read_bytes()) for p in ([taken] if taken.is_file() else taken.iterdir()))
    code, out, err = run(args, tmp_path)
    assert code == EXIT_OUTPUT and one_line(err) and "--force" in err, (code, err)
    after = sorted((p.name, p.read_bytes()) for p in ([taken] if taken.is_file() else taken.iterdir()))
    assert after == before
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]
