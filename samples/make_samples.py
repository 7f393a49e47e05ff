"""Write the committed sample clips of ``samples/`` (deterministic).

Run ``python -m samples.make_samples`` to (re)write them, or
``python -m samples.make_samples --check`` to regenerate them in a temporary
folder and verify that the committed files decode to the documented frame
counts and sizes and still match what the generator makes.

Every clip is H.264 (yuv420p) in MP4, encoded single-threaded with fixed
settings through PyAV, so the same library versions give the same bytes.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import av
import numpy as np
from PIL import Image

from videoloop.fsutil import atomic_file

from .synthetic import WalkerSpec, iter_walker, render_background, render_nonperiodic

__all__ = [
    "Sample",
    "SAMPLES",
    "SAMPLES_DIR",
    "write_h264",
    "sample_frames",
    "make_samples",
    "check_samples",
    "read_video_info",
    "main",
]

SAMPLES_DIR = Path(__file__).resolve().parent

_CROSSING = WalkerSpec(
    width=320,
    height=240,
    n_frames=100,
    period_frames=24,
    mode="cross",
    direction=-1,
    background="green",
    figure_height_frac=0.45,
    stride_frac=0.72,
    start_x_frac=1.0,
    seed=1,
)


@dataclass(frozen=True)
class Sample:
    """One committed sample clip and its known answer.

    Attributes
    ----------
    name : str
        File name inside ``samples/``.
    fps : int
    n_frames, width, height : int
    period_frames : float or None
        True full-cycle period; None for the clip with nothing periodic.
    spec : WalkerSpec or None
        The walker it renders (render it again for the ground-truth alpha);
        None for ``noise.mp4`` (made by :func:`render_nonperiodic` with
        ``nonperiodic_seed``).
    plate : str or None
        File name of the clean background plate written beside it.
    nonperiodic_seed : int
    """

    name: str
    fps: int
    n_frames: int
    width: int
    height: int
    period_frames: float | None
    spec: WalkerSpec | None
    plate: str | None = None
    nonperiodic_seed: int = 0


def _walker_sample(name: str, spec: WalkerSpec, fps: int, plate: str | None = None) -> Sample:
    return Sample(name, fps, spec.n_frames, spec.width, spec.height, float(spec.period_frames), spec, plate)


SAMPLES: tuple[Sample, ...] = (
    _walker_sample("walker_green.mp4", _CROSSING, 25),
    _walker_sample(
        "walker_textured.mp4",
        dataclasses.replace(_CROSSING, background="textured"),
        25,
        plate="walker_textured_plate.png",
    ),
    _walker_sample(
        "walker_inplace.mp4",
        WalkerSpec(
            width=320,
            height=240,
            n_frames=96,
            period_frames=30,
            mode="in_place",
            direction=1,
            background="green",
            figure_height_frac=0.6,
            seed=2,
        ),
        30,
    ),
    Sample("noise.mp4", 25, 80, 320, 240, None, None, nonperiodic_seed=3),
)


def sample_frames(sample: Sample) -> Iterator[np.ndarray]:
    """The frames of a sample clip before encoding, one ``(H, W, 3)`` uint8 array at a time."""
    if sample.spec is not None:
        for item in iter_walker(sample.spec):
            yield item.frame
    else:
        yield from render_nonperiodic(sample.width, sample.height, sample.n_frames, sample.nonperiodic_seed)


def write_h264(
    path: Path, frames: Iterable[np.ndarray], *, fps: int, crf: int = 18, preset: str = "slow"
) -> int:
    """Encode RGB frames to an H.264 yuv420p MP4 with fixed settings (one thread).

    x264's output may still differ slightly from one run to the next on
    this machine (seen on the ``shaky`` footage class): tests on these clips
    assert with margins, not exact bytes.

    Parameters
    ----------
    path : Path
        Output file (written directly; wrap in :func:`atomic_file`).
    frames : iterable of (H, W, 3) ndarray of uint8
    fps : int
    crf : int
        x264 constant rate factor (lower is better quality, bigger file).
    preset : str
        x264 preset (``veryfast`` for test clips that only need to decode).

    Returns
    -------
    int
        Number of frames written.
    """
    count = 0
    with av.open(str(path), "w", format="mp4") as container:
        stream = container.add_stream("libx264", rate=fps)
        stream.pix_fmt = "yuv420p"
        stream.codec_context.thread_count = 1
        stream.options = {"crf": str(crf), "preset": preset, "threads": "1"}
        for frame in frames:
            if count == 0:
                stream.height, stream.width = frame.shape[:2]
            video = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
            for packet in stream.encode(video):
                container.mux(packet)
            count += 1
        for packet in stream.encode():
            container.mux(packet)
    return count


def make_samples(out_dir: Path = SAMPLES_DIR, *, force: bool = True) -> list[Path]:
    """Write every sample clip (and plate) into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir = Path(out_dir)
    written = []
    for sample in SAMPLES:
        with atomic_file(out_dir / sample.name, force=force) as tmp:
            write_h264(tmp, sample_frames(sample), fps=sample.fps)
        written.append(out_dir / sample.name)
        if sample.plate is not None:
            with atomic_file(out_dir / sample.plate, force=force) as tmp:
                Image.fromarray(render_background(sample.spec)).save(tmp, format="PNG", optimize=True)
            written.append(out_dir / sample.plate)
    for path in written:
        path.chmod(0o644)  # committed files: readable by all, like any checkout
    return written


def read_video_info(path: Path) -> tuple[int, int, int, float]:
    """Decode a whole video: ``(n_frames, width, height, fps)``."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        n = sum(1 for _ in container.decode(stream))
        return n, stream.codec_context.width, stream.codec_context.height, float(stream.average_rate)


def _decode(path: Path) -> np.ndarray:
    with av.open(str(path)) as container:
        return np.stack([f.to_ndarray(format="rgb24") for f in container.decode(video=0)])


def check_samples(samples_dir: Path = SAMPLES_DIR) -> list[str]:
    """Compare the committed samples against the documentation and a fresh render.

    Returns
    -------
    list of str
        Problems found (empty when all is well).
    """
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        make_samples(Path(tmp))
        for sample in SAMPLES:
            committed = Path(samples_dir) / sample.name
            if not committed.exists():
                problems.append(f"{sample.name}: missing; run python -m samples.make_samples")
                continue
            n, w, h, fps = read_video_info(committed)
            if (n, w, h) != (sample.n_frames, sample.width, sample.height) or round(fps) != sample.fps:
                problems.append(
                    f"{sample.name}: {n} frames {w}x{h} @ {fps:g} fps, expected "
                    f"{sample.n_frames} frames {sample.width}x{sample.height} @ {sample.fps}"
                )
                continue
            fresh = Path(tmp) / sample.name
            if fresh.read_bytes() != committed.read_bytes():
                diff = float(np.abs(_decode(fresh).astype(np.int16) - _decode(committed)).mean())
                if diff > 1.0:
                    problems.append(
                        f"{sample.name}: differs from a fresh render "
                        f"(mean |diff| {diff:.2f} grey levels); regenerate it"
                    )
            if sample.plate is not None:
                plate = np.asarray(Image.open(Path(samples_dir) / sample.plate).convert("RGB"))
                if not np.array_equal(plate, render_background(sample.spec)):
                    problems.append(f"{sample.plate}: differs from the generator's clean plate")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m samples.make_samples", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--check", action="store_true", help="verify the committed samples instead of writing"
    )
    parser.add_argument(
        "--out", type=Path, default=SAMPLES_DIR, help="folder to write into (default: samples/)"
    )
    args = parser.parse_args(argv)
    if args.check:
        problems = check_samples(args.out)
        for line in problems:
            print(line, file=sys.stderr)
        print("samples OK" if not problems else f"{len(problems)} problem(s)", file=sys.stderr)
        return 1 if problems else 0
    for path in make_samples(args.out):
        print(f"{path}  {path.stat().st_size / 1024:.0f} KB", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
