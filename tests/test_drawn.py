"""Drawn animation found over its distinct drawings (issue 12, item 8): synthetic drawn clips with
known answers (:mod:`samples.drawn`), end to end through ``find_loop`` and the report."""

import numpy as np
import pytest

from samples.drawn import DRAWN_CLASSES, make_drawn
from tests.conftest import write_sequence
from videoloop import FindConfig, find_loop
from videoloop.loop import split_drawings
from videoloop.report import Report
from videoloop.scan import glimpse


@pytest.fixture(scope="module")
def found(tmp_path_factory):
    made = {}

    def get(name):
        if name not in made:
            clip = make_drawn(name)
            folder = write_sequence(tmp_path_factory.mktemp(name), clip.frames)
            made[name] = (clip, find_loop(folder, FindConfig(fps=clip.fps)))
        return made[name]

    return get


@pytest.mark.parametrize("name", sorted(DRAWN_CLASSES))
def test_the_loop_is_the_raw_repeat_in_frames_with_its_seam_between_drawings(found, name):
    clip, res = found(name)
    assert res.good, res.selection.verdict
    # twos_56: 56 (five strides of 11.2); pulldown: 45 (two 9-drawing strides of 22.5 frames)
    assert res.loop.length == clip.repeat_frames, res.period.choice
    starts = set(clip.drawing_starts.tolist())
    assert res.loop.start in starts and res.loop.stop + 1 in starts
    # the loop's frames are a true repeat of the source: the frame after it is its first
    a, b = clip.frames[res.loop.start].astype(int), clip.frames[res.loop.stop + 1].astype(int)
    assert np.abs(a - b).max() <= 1
    facts = res.period.drawings
    assert facts["cycle_drawings"] == clip.cycle_drawings and facts["exact"] and facts["raw_repeat"]
    assert facts["loop_frames"] == clip.repeat_frames
    assert facts["cycle_frames"] == pytest.approx(clip.cycle_frames, abs=0.05)
    assert "distinct drawings" in res.period.choice and "drawn on" in res.period.choice


def test_the_report_says_the_cycle_in_drawings_and_in_frames(found):
    clip, res = found("pulldown")
    report = res.to_report().to_json()
    d = report["period"]["drawings"]
    assert d["cycle_drawings"] == 9 and d["loop_drawings"] == 18 and d["loop_frames"] == 45
    assert d["cycle_frames"] == pytest.approx(22.5, abs=0.05)
    assert "raw frames repeat exactly after 2 cycles, 45 frames" in report["period"]["choice"]
    back = Report.from_json(report)
    assert back.period.drawings == d
    # a report written before drawings were analysed reads back without them
    del report["period"]["drawings"]
    assert Report.from_json(report).period.drawings is None


def test_held_frames_and_blends_collapse_to_the_true_drawings():
    clip = make_drawn("mixed_30", n_frames=70)
    got = split_drawings(np.stack([glimpse(f) for f in clip.frames]))
    # the last frame has no neighbour after it to be a blend of
    assert got.keys[got.keys < 69].tolist() == clip.drawing_starts.tolist()
    assert got.blended[:-1].tolist() == clip.blended[:-1].tolist()
    after_pure = ~clip.blended & ~np.concatenate([[True], clip.blended[:-1]])
    assert got.held.tolist() == (after_pure & (np.diff(clip.drawing, prepend=-1) == 0)).tolist()


def test_live_footage_is_not_analysed_as_drawings(tmp_path):
    from samples.footage import make_footage

    clip = make_footage("feet_cut", n_frames=60)
    res = find_loop(write_sequence(tmp_path / "live", clip.frames), FindConfig(fps=25))
    assert res.cadence.drawn_on is None and res.period.drawings is None
    assert "distinct drawings" not in res.period.choice


def test_a_compressed_movie_of_the_run_on_twos_still_loops_on_its_raw_repeat(tmp_path):
    import shutil
    import subprocess

    if shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg not installed")
    clip = make_drawn("twos_56")
    folder = write_sequence(tmp_path / "png", clip.frames)
    movie = tmp_path / "run.mp4"
    subprocess.run(
        ["ffmpeg", "-loglevel", "error", "-framerate", "24", "-i", str(folder / "%04d.png")]
        + ["-c:v", "libx264", "-crf", "23", "-pix_fmt", "yuv420p", str(movie)],
        check=True,
    )
    res = find_loop(movie)
    # h264 noise: held frames and the repeat are no longer bit-exact, only near
    assert res.good and res.loop.length == 56, res.period.choice
    assert res.period.drawings["cycle_drawings"] == 28 and res.period.drawings["exact"]
    assert res.loop.start in set(clip.drawing_starts.tolist())


def test_a_gif_that_keeps_each_drawing_once_loops_on_its_exact_repeat(tmp_path):
    from PIL import Image

    clip = make_drawn("twos_56")
    ims = [Image.fromarray(f) for f in clip.frames]
    # Pillow merges the held frames into one frame with twice the delay: 75 frames, one a drawing
    ims[0].save(tmp_path / "run.gif", save_all=True, append_images=ims[1:], duration=42, loop=0)
    res = find_loop(tmp_path / "run.gif")
    assert res.decoded_frames == 75 and res.cadence.drawn_on is None
    # the drawings repeat exactly after 28; a near repeat at 11 (two strides of 5.6) is not the loop
    assert res.good and res.loop.length == 28, res.period.choice
    assert res.period.choice.startswith("a GIF whose frames repeat exactly")
