"""Cycles through H.264: compression must not lose a cycle, halve a stride or call the subject still.

The synthetic jumping jack (``samples.footage``, true cycle 20 frames) comes
within 2 px of the top edge with its hands. Compressed, the matte's blurred
edge touches the top in the arms-up frames of every cycle, and the noise that
every distance shares lifts the cycle's minimum toward the frame-to-frame
step (both with the ringing rule off: with it, on by default for compressed
sources, the halo hardly reaches the top; ``tests/test_matte_ringing.py``).
Before these were handled, x264 encodes gave an 8- or 10-frame "cycle"
(no 20-frame window fitted between the edge frames) or the right loop marked
"the subject hardly changes"; which one varied from encode to encode.

A walker in place (``inplace_black``, ``inplace_white``: a 26-frame stride of
two 13-frame steps) is told from a one-repeat motion by its legs swapped: the
profile at a step is above that at a stride. Compression lifts both by the
same noise, so the ratio that used to decide shrank below its threshold and
some encodes gave the 13-frame step as the loop; the odd and even multiples
of the step now decide together.
"""

from __future__ import annotations

import pytest

from samples.footage import make_footage
from samples.make_samples import write_h264
from videoloop.matte import MatteConfig
from videoloop.pipeline import FindConfig, find_loop


@pytest.fixture(scope="module")
def jack():
    return make_footage("jumping_jack")


@pytest.mark.parametrize(("preset", "crf"), [("slow", 23), ("veryfast", 28)])
def test_a_compressed_jumping_jack_gives_its_whole_cycle(jack, tmp_path, preset, crf):
    path = tmp_path / f"jack-{preset}-{crf}.mp4"
    write_h264(path, jack.frames, fps=int(jack.fps), crf=crf, preset=preset)
    # with the ringing rule off, as before it: the halo reaches the top, a cut side
    for matte in (MatteConfig(ringing_frac=0.0), MatteConfig()):
        res = find_loop(str(path), FindConfig(matte=matte))
        assert res.loop is not None
        assert abs(res.loop.length - jack.period_frames) <= 1, res.selection.period.choice
        assert res.good, res.selection.verdict
        if matte.ringing_frac == 0.0:
            assert "top" in res.track.cut_sides


@pytest.mark.parametrize(
    ("name", "preset", "crf"), [("inplace_black", "slow", 23), ("inplace_white", "slow", 28)]
)
def test_a_compressed_walker_in_place_gives_its_stride_not_a_step(tmp_path, name, preset, crf):
    clip = make_footage(name)
    path = tmp_path / f"{name}-{preset}-{crf}.mp4"
    write_h264(path, clip.frames, fps=int(clip.fps), crf=crf, preset=preset)
    res = find_loop(str(path), FindConfig())
    assert res.loop is not None and res.good, res.selection.verdict
    assert res.loop.length % clip.period_frames == 0 or abs(res.loop.length - clip.period_frames) <= 1, (
        res.selection.period.choice
    )
    assert res.selection.period.period_frames == clip.period_frames


def test_the_encode_survey_counts_whole_cycles_only():
    from evaluation.encodes import is_right

    assert is_right(26, True, 26.0) and is_right(48, True, 24.0) and is_right(47, True, 24.0)
    assert not is_right(13, True, 26.0)  # a step of a stride
    assert not is_right(20, False, 20.0) and not is_right(None, True, 20.0)
