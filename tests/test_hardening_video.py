"""Hardening, video inputs: containers that cannot seek, rotation tags, names that look like patterns,
image headers that claim huge sizes, absurd ``--fps`` and over-long names (issue 13)."""

import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_OK, EXIT_USAGE

pytestmark = pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="needs ffmpeg")

CLIP = SAMPLES / "walker_green.mp4"


def cli(args, capsys):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err and len(err) < 400


def ffmpeg(*args):
    subprocess.run(["ffmpeg", "-v", "error", "-y", *map(str, args)], check=True)


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    root = tmp_path_factory.mktemp("containers")
    out = {}
    out["h264"] = root / "raw.h264"
    ffmpeg("-i", CLIP, "-c:v", "libx264", "-bsf:v", "h264_mp4toannexb", "-f", "h264", out["h264"])
    out["ts"] = root / "clip.ts"
    ffmpeg("-i", CLIP, "-c", "copy", "-f", "mpegts", out["ts"])
    out["mts"] = root / "clip.mts"
    shutil.copy(out["ts"], out["mts"])
    out["mpg"] = root / "clip.mpg"
    ffmpeg("-i", CLIP, "-c:v", "mpeg2video", "-q:v", "3", out["mpg"])
    # a phone clip: pixels stored sideways (turned a quarter counter-clockwise), tagged to be shown
    # turned back clockwise (rotate=-90), as phones write them
    out["rotated"] = root / "phone.mp4"
    sideways = root / "sideways.mp4"
    ffmpeg("-i", CLIP, "-vf", "transpose=2", "-c:v", "libx264", "-crf", "12", sideways)
    ffmpeg("-i", sideways, "-c", "copy", "-metadata:s:v", "rotate=-90", out["rotated"])
    return out


@pytest.mark.parametrize("kind", ["h264", "ts", "mts", "mpg"])
def test_streams_without_reliable_seeking_are_read(clips, kind):
    """Raw .h264 (seek not permitted) and program/transport streams (seek lands beside the frame)
    were refused as "damaged" or crashed; their frames are read by counting, equal to ffmpeg's."""
    from videoloop.source import open_source

    with open_source(clips[kind]) as src:
        assert src.info.n_frames == 100
        got = src.read_frames([60, 5, 61])
    with open_source(CLIP) as ref:
        want = ref.read_frames([60, 5, 61])
    # the same picture (re-encoded: close, not equal); a frame off by one would differ by far more
    assert np.abs(got.astype(int) - want).mean() < 6
    with open_source(CLIP) as ref:
        off_by_one = ref.read_frames([61, 6, 62])
    assert np.abs(got.astype(int) - want).mean() < np.abs(got.astype(int) - off_by_one).mean()


def test_find_on_a_transport_stream_succeeds(clips, tmp_path, capsys):
    code, _, err = cli(["find", clips["ts"], "-o", tmp_path / "ts.loop", "-q"], capsys)
    assert code == EXIT_OK, err
    assert (tmp_path / "ts.loop" / "report.json").is_file()


def test_rotation_tag_is_applied(clips):
    """A clip tagged rotate=-90 is analysed upright: frames as ffmpeg shows them (autorotated)."""
    from videoloop.source import open_source

    with open_source(clips["rotated"]) as src:
        assert (src.info.width, src.info.height) == (320, 240)  # the stored pixels are 240x320
        frame = src.read_frames([30])[0]
        small = src.read_frames([30], max_side=160)[0]
    with open_source(CLIP) as ref:
        upright = ref.read_frames([30])[0]
    assert frame.shape == upright.shape
    assert np.abs(frame.astype(int) - upright).mean() < 4
    assert small.shape == (120, 160, 3)


def test_find_on_a_rotated_phone_clip_is_good(clips, tmp_path, capsys):
    code, _, err = cli(["find", clips["rotated"], "-o", tmp_path / "p.loop", "-q"], capsys)
    assert code == EXIT_OK, err


@pytest.mark.parametrize("name", ["walk[1].mp4", "100%walk.mp4", "take?.mp4", "a*b.mp4"])
def test_existing_file_with_pattern_characters_is_a_file(tmp_path, capsys, name):
    clip = tmp_path / name
    shutil.copy(CLIP, clip)
    code, _, err = cli(["find", clip, "-o", tmp_path / "w.loop", "-q"], capsys)
    assert code == EXIT_OK, err
    code, _, err = cli(["export", tmp_path / "w.loop", "--gif", "--force"], capsys)
    assert code == EXIT_OK, err


def _png_claiming(w: int, h: int) -> bytes:
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def test_image_sequence_claiming_60000_square_is_refused(tmp_path, capsys):
    seq = tmp_path / "seq"
    seq.mkdir()
    for i in range(3):
        (seq / f"{i:04d}.png").write_bytes(_png_claiming(60000, 60000))
    code, _, err = cli(["find", seq, "-o", tmp_path / "s.loop", "-q"], capsys)
    assert code == EXIT_INPUT and one_line(err), err
    assert "60000x60000" in err or "header claims" in err


def test_background_plate_claiming_60000_square_is_refused(tmp_path, capsys):
    plate = tmp_path / "plate.png"
    plate.write_bytes(_png_claiming(60000, 60000))
    code, _, err = cli(["find", CLIP, "--background", plate, "-o", tmp_path / "b.loop", "-q"], capsys)
    assert code == EXIT_INPUT and one_line(err), err
    assert not (tmp_path / "b.loop").exists()


def test_export_background_image_claiming_60000_square_is_refused(tmp_path, capsys):
    plate = tmp_path / "bg.png"
    plate.write_bytes(_png_claiming(60000, 60000))
    code, _, err = cli(["find", CLIP, "-o", tmp_path / "e.loop", "-q"], capsys)
    assert code == EXIT_OK, err
    code, _, err = cli(["export", tmp_path / "e.loop", "--gif", "--force", "--background", plate], capsys)
    assert code == EXIT_INPUT and one_line(err), err


@pytest.mark.parametrize("fps", ["1e308", "100000", "0.001"])
def test_absurd_fps_is_a_usage_error(tmp_path, capsys, fps):
    code, _, err = cli(["find", CLIP, "--fps", fps, "-o", tmp_path / "f.loop", "-q"], capsys)
    assert code == EXIT_USAGE and "0.01..10000" in err and "Traceback" not in err, err


def test_over_long_names_are_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    long = "a" * 300
    code, _, err = cli(["find", CLIP, "-o", long + ".loop", "-q"], capsys)
    assert code == EXIT_USAGE and one_line(err) and "too long" in err, err
    code, _, err = cli(["find", long + ".mp4"], capsys)
    assert code in (EXIT_USAGE, EXIT_INPUT) and one_line(err), err
