"""The analysis pass: the windowed matte and the kept short clip give what a plain whole-frame pass gives.

``find`` mattes a window around the last box and looks at the whole frame
only now and then (:class:`videoloop.scan.Analyser`); a short clip with few
keyframes is decoded once and analysed in threads. Both are checked against
the plain pass (every frame matted whole, streamed) on synthetic clips with
a second object flying in far from the walker, where a window that never
looked outside would miss it.
"""

from __future__ import annotations

import numpy as np
import pytest

import videoloop.pipeline as pipeline
from samples.synthetic import WalkerSpec, render_walker
from tests.conftest import SAMPLES, write_sequence
from videoloop.pipeline import FindConfig, find_loop
from videoloop.report import LoopReport
from videoloop.reread import RereadConfig, iter_loop_rgba
from videoloop.scan import ScanConfig, scan_clip
from videoloop.source import open_source

#: Every frame matted whole, streamed: the plain pass the fast ones must equal.
PLAIN = ScanConfig(full_every=0, keep_clip_bytes=0)


def _with_ball(frames, frames_with_ball, *, left: bool):
    """A red ball (12 px) crossing the top of the frame during `frames_with_ball`."""
    out = frames.copy()
    h, w = out.shape[1:3]
    yy, xx = np.mgrid[:h, :w]
    for k, t in enumerate(frames_with_ball):
        cx = (10 + 3 * k) if left else (w - 10 - 3 * k)
        out[t][(yy - 16) ** 2 + (xx - cx) ** 2 <= 36] = (220, 30, 30)
    return out


@pytest.fixture(scope="module", params=["green", "textured"])
def clip_with_ball(request, tmp_path_factory):
    spec = WalkerSpec(
        width=320,
        height=180,
        n_frames=64,
        period_frames=16,
        background=request.param,
        mode="in_place",
        start_x_frac=0.5,
    )
    frames = _with_ball(render_walker(spec).frames, range(20, 29), left=True)
    return write_sequence(tmp_path_factory.mktemp(f"ball-{request.param}"), frames)


def _scan(path, *, full_every: int, buffer_bytes: int):
    cfg = FindConfig(scan=ScanConfig(full_every=full_every, keep_clip_bytes=buffer_bytes))
    with open_source(path) as src:
        model, _, scale, buffered = pipeline._fit_on_pilot(src, cfg)
        scan = scan_clip(
            src,
            model,
            scale,
            analysis_size=cfg.analysis_size,
            alpha_threshold=cfg.track.alpha_threshold,
            config=cfg.scan,
            buffered=buffered,
        )
        scan.kept = buffered is not None
        return scan


def _same(a, b):
    assert a.frames == b.frames
    assert a.boxes == b.boxes
    assert a.areas == b.areas
    for x, y in zip(a.thumbs, b.thumbs):
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x, y)


def test_windowed_matte_gives_the_whole_frame_boxes(clip_with_ball):
    plain = _scan(clip_with_ball, full_every=0, buffer_bytes=0)
    assert plain.full_frames == 64
    # the ball is in the boxes of the frames it flies through
    assert all(plain.boxes[t].top <= 12 for t in range(20, 29))
    assert all(plain.boxes[t].top > 40 for t in (5, 15, 40))
    windowed = _scan(clip_with_ball, full_every=15, buffer_bytes=0)
    _same(plain, windowed)
    assert windowed.full_frames < 40  # the window did most of the work


def test_a_kept_short_clip_analysed_in_threads_gives_the_streamed_result():
    clip = SAMPLES / "walker_green.mp4"
    with open_source(clip) as src:  # few keyframes: the pilots cost a full decode
        assert len(src.keyframe_samples(40)) < src.enough_samples(40)
    streamed = _scan(clip, full_every=0, buffer_bytes=0)
    kept = _scan(clip, full_every=15, buffer_bytes=1 << 30)
    assert kept.kept and not streamed.kept
    _same(streamed, kept)
    assert kept.full_frames >= 2  # each thread's part starts on a whole frame


def test_find_loop_is_the_same_either_way():
    clip = SAMPLES / "walker_inplace.mp4"
    plain = find_loop(clip, FindConfig(scan=PLAIN))
    fast = find_loop(clip)
    assert fast.loop == plain.loop and fast.loop.length == 30
    assert np.array_equal(fast.dp_lags, plain.dp_lags, equal_nan=True)
    assert fast.pilot_frames == plain.pilot_frames


def test_exports_matte_the_crop_window_with_the_whole_frames_result(tmp_path):
    """At 960x540 pieces are labelled on 2x2 blocks: the window must sit on them."""
    import cv2

    spec = WalkerSpec(width=320, height=180, n_frames=48, period_frames=16, background="green", mode="cross")
    frames = [cv2.resize(f, (960, 540), interpolation=cv2.INTER_LINEAR) for f in render_walker(spec).frames]
    folder = write_sequence(tmp_path / "big", frames)
    result = find_loop(folder)
    assert result.good and result.loop.length == 16
    report = LoopReport(path=tmp_path / "report.json", report=result.to_report())
    windowed = dict(iter_loop_rgba(report, model=result.matte))
    # every window too big: whole frames
    whole = dict(iter_loop_rgba(report, model=result.matte, config=RereadConfig(max_window_area=-1.0)))
    assert sorted(windowed) == sorted(whole) == result.loop_frames()
    for k in whole:
        assert np.array_equal(windowed[k], whole[k]), k
        assert windowed[k][..., 3].max() == 255  # the subject is there
