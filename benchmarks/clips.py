"""Benchmark clips: synthetic walkers rendered by ``samples.synthetic`` and
encoded with PyAV (libx264, yuv420p), cached under
``~/.cache/videoloop-bench/`` (or ``$VIDEOLOOP_BENCH_CACHE``), keyed by every
parameter that shapes the file. Nothing here is committed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from pathlib import Path

from samples.synthetic import WalkerSpec, iter_walker

__all__ = ["ClipSpec", "cache_dir", "ensure_clip", "FPS", "PERIOD_FRAMES"]

#: Frame rate of every benchmark clip.
FPS = 30
#: Gait period (frames per full stride); non-integer, like real footage.
PERIOD_FRAMES = 31.5
#: Bump when the way clips are written changes (invalidates the cache).
GENERATOR_VERSION = 1
_ENCODER = {"codec": "libx264", "pix_fmt": "yuv420p", "preset": "veryfast", "crf": "20"}


@dataclasses.dataclass(frozen=True)
class ClipSpec:
    """A benchmark clip.

    Parameters
    ----------
    height : int
        720 or 1080 (16:9 width).
    seconds : float
        Duration at :data:`FPS`.
    mode : {'in_place', 'cross'}
        Walking on the spot, or crossing the frame (smaller figure and stride
        so that it stays in view for the whole clip).
    """

    height: int
    seconds: float
    mode: str = "in_place"

    @property
    def width(self) -> int:
        return int(round(self.height * 16 / 9 / 2)) * 2

    @property
    def n_frames(self) -> int:
        return int(round(self.seconds * FPS))

    def walker(self) -> WalkerSpec:
        extra = {}
        if self.mode == "cross":
            # stride ~ 0.12 * height px per cycle: 10 s at 720p travels ~840 px
            extra = dict(figure_height_frac=0.35, stride_frac=0.35)
        return WalkerSpec(
            width=self.width,
            height=self.height,
            n_frames=self.n_frames,
            period_frames=PERIOD_FRAMES,
            mode=self.mode,
            background="green",
            seed=1,
            **extra,
        )

    @property
    def label(self) -> str:
        secs = f"{self.seconds:g}s"
        return f"{self.height}p-{secs}" + ("" if self.mode == "in_place" else f"-{self.mode}")

    def key(self) -> str:
        payload = json.dumps(
            {
                "walker": dataclasses.asdict(self.walker()),
                "fps": FPS,
                "encoder": _ENCODER,
                "v": GENERATOR_VERSION,
            },
            sort_keys=True,
        )
        return hashlib.sha1(payload.encode()).hexdigest()[:12]


def cache_dir() -> Path:
    """The clip cache folder (created)."""
    d = Path(os.environ.get("VIDEOLOOP_BENCH_CACHE", Path.home() / ".cache" / "videoloop-bench"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _wait_for_other_writer(path: Path, log) -> None:
    """Another live process is generating this clip: wait for it rather than render it twice."""
    told = False
    while not path.exists():
        writers = []
        for tmp in path.parent.glob(path.name + ".tmp*.mp4"):
            pid = tmp.name[len(path.name) + 4 : -4]
            if pid.isdigit() and int(pid) != os.getpid() and Path(f"/proc/{pid}").exists():
                writers.append(pid)
        if not writers:
            return
        if not told:
            log(f"  waiting for process {writers[0]} to finish generating {path.name}")
            told = True
        time.sleep(10)


#: ``VIDEOLOOP_BENCH_LONG_BY_COPY=1``: a clip in place longer than 60 s whose length is a
#: multiple of 60 s is the 60 s clip repeated, joined by stream copy (``ffmpeg -f concat -c
#: copy``: the same encoding, frame sizes and keyframes, made in seconds instead of rendering
#: 5400 frames, ~25 min at 1080p on a loaded machine). The walk's phase jumps at each join;
#: the loop is found inside a part. Cached under its own name (``...-bycopy-...``).
LONG_BY_COPY = os.environ.get("VIDEOLOOP_BENCH_LONG_BY_COPY") == "1"


def _by_copy(spec: ClipSpec, log) -> Path | None:
    """The clip as the 60 s clip repeated by stream copy (see :data:`LONG_BY_COPY`), or None."""
    import subprocess

    if not (LONG_BY_COPY and spec.mode == "in_place" and spec.seconds > 60 and spec.seconds % 60 == 0):
        return None
    path = cache_dir() / f"walker-{spec.label}-bycopy-{spec.key()}.mp4"
    if path.exists():
        return path
    part = ensure_clip(ClipSpec(spec.height, 60, spec.mode), log=log)
    listing = path.with_name(path.name + f".{os.getpid()}.txt")
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.mp4")
    listing.write_text(f"file '{part}'\n" * int(spec.seconds // 60))
    try:
        subprocess.run(
            ["ffmpeg", "-v", "error", "-nostdin", "-f", "concat", "-safe", "0", "-i", str(listing)]
            + ["-c", "copy", "-y", str(tmp)],
            check=True,
        )
        os.replace(tmp, path)
    finally:
        listing.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)
    log(f"  made {spec.label} from {part.name} x{int(spec.seconds // 60)} by stream copy")
    return path


def ensure_clip(spec: ClipSpec, *, log=print) -> Path:
    """Path of the clip, rendering and encoding it first when not cached."""
    import av

    copied = _by_copy(spec, log)
    if copied is not None:
        return copied
    path = cache_dir() / f"walker-{spec.label}-{spec.key()}.mp4"
    _wait_for_other_writer(path, log)
    if path.exists():
        return path
    t0 = time.perf_counter()
    log(f"  generating {spec.label} ({spec.n_frames} frames, {spec.width}x{spec.height}) -> {path}")
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.mp4")
    try:
        with av.open(str(tmp), "w") as out:
            stream = out.add_stream(_ENCODER["codec"], rate=FPS)
            stream.width, stream.height = spec.width, spec.height
            stream.pix_fmt = _ENCODER["pix_fmt"]
            stream.options = {"preset": _ENCODER["preset"], "crf": _ENCODER["crf"]}
            for item in iter_walker(spec.walker()):
                frame = av.VideoFrame.from_ndarray(item.frame, format="rgb24")
                for packet in stream.encode(frame):
                    out.mux(packet)
            for packet in stream.encode():
                out.mux(packet)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    log(f"  generated {spec.label} in {time.perf_counter() - t0:.0f} s")
    return path


if __name__ == "__main__":  # pre-generate every clip of a full run
    import sys

    from .run import all_clip_specs

    for s in all_clip_specs(quick="--quick" in sys.argv):
        print(ensure_clip(s))
