"""Pilot keyframes decoded from their packet alone: the same pixels as decoding the clip through."""

from __future__ import annotations

import av
import numpy as np
import pytest

from videoloop.source import _VideoSource, open_source

#: (codec, container suffix, encoder options): B-frames where the codec has them, a keyframe every 10
CODECS = [
    ("libx264", "mp4", {"g": "10", "bf": "3", "preset": "veryfast"}),
    ("libx265", "mp4", {"x265-params": "keyint=10:min-keyint=10:bframes=3:log-level=error"}),
    ("libvpx-vp9", "webm", {"g": "10", "b": "300k", "deadline": "realtime", "cpu-used": "8"}),
    ("mjpeg", "avi", {}),
]


def _encode(path, codec: str, options: dict, n: int = 60):
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    with av.open(str(path), "w") as out:
        stream = out.add_stream(codec, rate=25)
        stream.width, stream.height = 160, 120
        stream.pix_fmt = "yuvj420p" if codec == "mjpeg" else "yuv420p"
        stream.options = options
        for t in range(n):
            img = np.roll(base, 3 * t, axis=1)  # moving texture: the frames differ
            for packet in stream.encode(av.VideoFrame.from_ndarray(img)):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


@pytest.fixture(scope="module", params=CODECS, ids=[c[0] for c in CODECS])
def clip(request, tmp_path_factory):
    codec, suffix, options = request.param
    if codec not in av.codecs_available:
        pytest.skip(f"{codec} is not in this PyAV")
    return _encode(tmp_path_factory.mktemp("kf") / f"clip.{suffix}", codec, options)


def _lone_calls(monkeypatch):
    calls = []
    original = _VideoSource._lone_keyframe

    def spy(container, stream):
        frame = original(container, stream)
        calls.append(frame is not None)
        return frame

    monkeypatch.setattr(_VideoSource, "_lone_keyframe", staticmethod(spy))
    return calls


def test_keyframes_alone_equal_the_frames_decoded_through(clip, monkeypatch):
    calls = _lone_calls(monkeypatch)
    with open_source(clip) as src:
        through = dict(src.iter_frames())
        got = src.keyframe_samples(24)
    assert len(got) >= 6
    assert calls and all(calls)  # each came from its packet alone
    for i, frame in got.items():
        assert np.array_equal(frame, through[i]), i


def test_when_a_packet_alone_gives_nothing_it_decodes_on(clip, monkeypatch):
    monkeypatch.setattr(_VideoSource, "_lone_keyframe", staticmethod(lambda container, stream: None))
    with open_source(clip) as src:
        through = dict(src.iter_frames())
        got = src.keyframe_samples(24)
    assert len(got) >= 6
    for i, frame in got.items():
        assert np.array_equal(frame, through[i]), i
