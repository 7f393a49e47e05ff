"""Decoding without the deblocking filter: deterministic, and used only where it changes nothing that matters."""

from __future__ import annotations

import json

import av
import numpy as np
import pytest

from samples.synthetic import WalkerSpec, iter_walker
from videoloop.pipeline import FindConfig, find_loop
from videoloop.source import _VideoSource, open_source


def _encode(path, background: str, n: int = 120):
    """A walker in H.264 with a keyframe every 10 frames (so find reaches its pilots by seeking)."""
    spec = WalkerSpec(
        width=320, height=240, n_frames=n, period_frames=20, mode="in_place", background=background
    )
    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=25)
        stream.width, stream.height, stream.pix_fmt = 320, 240, "yuv420p"
        stream.options = {
            "crf": "32",
            "g": "10",
            "keyint_min": "10",
            "sc_threshold": "0",
            "preset": "veryfast",
        }
        for f in iter_walker(spec):
            for packet in stream.encode(av.VideoFrame.from_ndarray(f.frame)):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    d = tmp_path_factory.mktemp("deblock")
    return {"green": _encode(d / "green.mp4", "green"), "textured": _encode(d / "textured.mp4", "textured")}


def test_skipping_the_filter_changes_pixels_but_seeking_gives_the_same_frames(clips):
    frames = {}
    for deblock in (True, False):
        with open_source(clips["textured"]) as src:
            src.deblock = deblock
            frames[deblock] = dict(src.iter_frames())
            wanted = [3, 17, 18, 41, 77, 119]
            sought = src.read_frames(wanted)
            keys = src.keyframe_samples(6)
        for i, f in zip(wanted, sought):
            assert np.array_equal(f, frames[deblock][i]), (deblock, i)
        assert keys and all(np.array_equal(f, frames[deblock][i]) for i, f in keys.items())
    diff = [np.abs(frames[True][i].astype(int) - frames[False][i]).max() for i in frames[True]]
    assert max(diff) > 0  # the filter really was skipped


def _decodes(monkeypatch):
    """Record ``deblock`` at each stream the source opens."""
    seen = []
    original = _VideoSource._open_stream

    def spy(self, *, single=False):
        seen.append((single, self.deblock))
        return original(self, single=single)

    monkeypatch.setattr(_VideoSource, "_open_stream", spy)
    return seen


def test_auto_skips_it_for_a_chroma_key_only_and_never_for_the_pilots(clips, monkeypatch):
    seen = _decodes(monkeypatch)
    green = find_loop(clips["green"], FindConfig(deblock=None))
    assert green.matte.method == "chroma"
    assert green.deblocked is False and green.config.params()["deblock"] is None  # asked: auto
    pilots, analysis = seen[0], seen[-1]
    assert pilots == (True, True)  # keyframes, one at a time, deblocked: an export refits on them
    assert analysis == (False, False)  # the analysis pass streams without it
    seen.clear()
    textured = find_loop(clips["textured"], FindConfig(deblock=None))
    assert textured.matte.method != "chroma"
    assert textured.deblocked is True
    assert all(deblock for _, deblock in seen)


def test_the_chroma_loop_is_the_same_either_way(clips):
    both = [find_loop(clips["green"], FindConfig(deblock=d)) for d in (True, False)]
    assert {r.loop.length for r in both} == {both[0].loop.length}
    assert abs(both[0].loop.seam_ratio - both[1].loop.seam_ratio) < 0.1


def test_auto_keeps_it_when_the_pilots_needed_decoding(clips, monkeypatch, tmp_path):
    """Too few keyframes: the clip may be kept from the pilots' decode (with the filter) or streamed
    again, by the scan's speed settings; both keep the filter, so the result is the same."""
    from videoloop.scan import ScanConfig

    few = tmp_path / "few.mp4"
    _encode(few, "green", n=60)  # 6 keyframes: too few for 40 pilots
    kept = find_loop(few, FindConfig(deblock=None))
    streamed = find_loop(few, FindConfig(deblock=None, scan=ScanConfig(keep_clip_bytes=0)))
    assert kept.matte.method == "chroma" and kept.deblocked and streamed.deblocked
    assert kept.loop == streamed.loop
    assert np.array_equal(kept.dp_lags, streamed.dp_lags, equal_nan=True)


def test_the_cli_option_is_recorded(clips, tmp_path):
    from click.testing import CliRunner

    from videoloop.cli import cli

    out = tmp_path / "green.loop"
    result = CliRunner().invoke(
        cli, ["find", str(clips["green"]), "-o", str(out), "-q", "--deblock", "auto"], catch_exceptions=False
    )
    assert result.exit_code in (0, 3), result.output
    assert json.loads((out / "report.json").read_text())["params"]["deblock"] is None  # asked: auto
    out2 = tmp_path / "green-off.loop"
    result = CliRunner().invoke(
        cli, ["find", str(clips["green"]), "-o", str(out2), "-q", "--deblock", "off"], catch_exceptions=False
    )
    assert result.exit_code in (0, 3), result.output
    assert json.loads((out2 / "report.json").read_text())["params"]["deblock"] is False
