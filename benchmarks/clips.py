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


def ensure_clip(spec: ClipSpec, *, log=print) -> Path:
    """Path of the clip, rendering and encoding it first when not cached."""
    import av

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
