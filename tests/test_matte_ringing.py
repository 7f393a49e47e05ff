"""Compression ringing round a backdrop-matted subject: gated for compressed sources, left alone for lossless ones.

H.264 rings beside the skin-on-black edges of the synthetic jumping jack by
a fraction of their contrast; without the gate its backdrop matte turned the
ringing opaque (dark blotches round every limb in the GIF).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from samples.footage import make_footage
from samples.make_samples import write_h264
from videoloop.matte import MatteConfig
from videoloop.pipeline import FindConfig, find_loop
from videoloop.report import LoopReport, Report
from videoloop.reread import refit_matte
from videoloop.source import open_source


@pytest.fixture(scope="module")
def jack():
    return make_footage("jumping_jack")


@pytest.fixture(scope="module")
def jack_h264(jack, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ringing") / "jack.mp4"
    write_h264(path, jack.frames, fps=int(jack.fps), crf=23, preset="medium")
    return path


def _alpha_mse(path: Path, clip, config: FindConfig) -> tuple[float, float]:
    res = find_loop(str(path), config)
    with open_source(str(path), fps=config.fps) as src:
        frames = [f for _, f in src.iter_frames()]
    truth = np.asarray(clip.alpha, np.float32)
    mse = float(np.mean([np.mean((res.matte.alpha(f) - truth[k]) ** 2) for k, f in enumerate(frames)]))
    return mse, res.matte.config.ringing_frac


def test_the_ringing_round_a_compressed_subject_is_background(jack, jack_h264):
    gated, frac = _alpha_mse(jack_h264, jack, FindConfig())
    assert frac == MatteConfig.RINGING_FRAC  # decided for an H.264 source
    # 0.0157 without the gate, 0.0010 with it, in the encode measured (evaluation/README.md)
    assert gated < 0.004
    ungated, _ = _alpha_mse(jack_h264, jack, FindConfig(matte=MatteConfig(ringing_frac=0.0)))
    assert ungated > 3 * gated


def test_a_lossless_source_keeps_every_faint_part(tmp_path):
    # dark clothes on a dark wall: beside the hands the gate would take them for ringing
    clip = make_footage("blink", n_frames=30)
    folder = tmp_path / "blink"
    folder.mkdir()
    for i, f in enumerate(clip.frames):
        cv2.imwrite(str(folder / f"f{i:04d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    with open_source(str(folder), fps=25) as src:
        assert src.lossless
    res = find_loop(str(folder), FindConfig(fps=25))
    assert res.matte.config.ringing_frac == 0.0
    # the rule forced on costs this class's faint parts (0.0019 -> 0.0031 over 96 frames)
    kept, _ = _alpha_mse(folder, clip, FindConfig(fps=25))
    lost, _ = _alpha_mse(
        folder, clip, FindConfig(fps=25, matte=MatteConfig(ringing_frac=MatteConfig.RINGING_FRAC))
    )
    assert lost > 1.2 * kept
    # the report keeps the setting asked for (auto), which an export decides again by the source
    assert res.to_report().params["matte"]["ringing_frac"] is None
    assert refit_matte(LoopReport(tmp_path / "r.json", res.to_report()), folder).config.ringing_frac == 0.0


def test_lossy_and_lossless_sources(tmp_path, jack_h264):
    with open_source(str(jack_h264)) as src:
        assert not src.lossless
    jpgs = tmp_path / "jpg"
    jpgs.mkdir()
    for i in range(3):
        cv2.imwrite(str(jpgs / f"f{i}.jpg"), np.full((16, 16, 3), 40 * i, np.uint8))
    with open_source(str(jpgs), fps=25) as src:
        assert not src.lossless


def test_a_report_from_before_the_gate_is_exported_without_it(tmp_path, jack_h264):
    res = find_loop(str(jack_h264), FindConfig())
    doc = res.to_report().to_json()
    now = refit_matte(LoopReport(tmp_path / "r.json", Report.from_json(doc)), jack_h264)
    assert now.config.ringing_frac == MatteConfig.RINGING_FRAC
    del doc["params"]["matte"]["ringing_frac"]
    old = refit_matte(LoopReport(tmp_path / "r.json", Report.from_json(doc)), jack_h264)
    assert old.config.ringing_frac == 0.0
    with pytest.raises(ValueError, match="ringing_frac"):
        MatteConfig(ringing_frac=0.9)


def test_windowed_mattes_gate_as_the_whole_frame_does(tmp_path):
    """The analysis pass's windows (ScanConfig: speed only) give the whole-frame mattes' boxes with the gate on."""
    from videoloop.scan import ScanConfig

    clip = make_footage("inplace_black", n_frames=40)  # a small figure: matted in windows
    path = tmp_path / "walker.mp4"
    write_h264(path, clip.frames, fps=int(clip.fps), crf=23, preset="medium")
    windowed = find_loop(str(path), FindConfig(scan=ScanConfig(keep_clip_bytes=0)))
    whole = find_loop(str(path), FindConfig(scan=ScanConfig(keep_clip_bytes=0, max_window_area=0.0)))
    assert windowed.matte.config.ringing_frac > 0
    assert windowed.track.boxes == whole.track.boxes


def test_a_backdrop_mattes_edge_pixels_are_unmixed_from_the_backdrop():
    from videoloop.matte import fit_matte

    clip = make_footage("inplace_black", n_frames=12)
    model = fit_matte(clip.frames, MatteConfig(method="backdrop"))
    stage = np.median(model._background.image.reshape(-1, 3), axis=0)
    # a white square on the stage, its one-pixel rim half covered: a 50/50 mix of white and stage
    frame = np.broadcast_to(stage.astype(np.uint8), clip.frames[0].shape).copy()
    alpha = np.zeros(frame.shape[:2], np.float32)
    alpha[100:140, 150:190], frame[100:140, 150:190] = 0.5, (0.5 * (255 + stage)).astype(np.uint8)
    alpha[101:139, 151:189], frame[101:139, 151:189] = 1.0, 255
    out = model.unspill(frame, alpha)
    assert out[100, 170].min() >= 250  # the rim is the square's own white, not grey
    assert (out[alpha == 1.0] == 255).all() and (out[alpha == 0.0] == frame[alpha == 0.0]).all()
