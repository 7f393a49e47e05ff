"""Reading footage: video files, GIFs and image sequences.

:func:`open_source` opens anything ffmpeg reads (mp4, mov, avi, webm, ogg,
gif, ... through PyAV), an image-sequence folder, or a printf pattern
(``frames/%04d.png``). Frames are streamed as ``(H, W, 3)`` uint8 RGB, the
only place where a decoder's layout is converted.

Frame counts are counted, not trusted from container metadata: opening a
video demuxes it once (no decoding) to count its packets and learn each
frame's timestamp, so that chosen frames can be read again by index with a
seek; :meth:`Source.iter_frames` counts the frames it actually decodes and
:attr:`Source.decoded_frames` tells it afterwards.

Trimming (``start``/``end``) restricts which frames are yielded; indices stay
those of the whole clip, so a report always names source frames.
"""

from __future__ import annotations

import dataclasses
import glob
import os
import re
from collections.abc import Iterable, Iterator
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from .errors import BadOption, InputUnreadable
from .inputs import FPS_RANGE  # stated once, in the base layer (the report checks the same range)

__all__ = [
    "VideoInfo",
    "Source",
    "open_source",
    "load_plate",
    "check_image_size",
    "IMAGE_SUFFIXES",
    "DEFAULT_IMAGE_FPS",
    "FPS_RANGE",
    "MAX_IMAGE_PIXELS",
]

_FRAME_THREADING_MAX_PIXELS = 3840 * 2160
#: Re-reading skips ahead by seeking when that saves decoding more than this
#: many frames (a seek flushes the decoder and its frame threads).
_SEEK_SAVES = 12
#: Containers whose timestamps cannot be trusted for seeking (raw elementary
#: streams have none; MPEG program and transport streams seek by byte and land
#: before or after the target): their frames are read by decoding from the top
#: and counting, never by seeking.
_SEQUENTIAL_FORMATS = frozenset(
    {"h264", "hevc", "vvc", "mpegvideo", "m4v", "h261", "h263", "vc1", "cavsvideo", "mpegts", "mpeg"}
)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".exr", ".webp")
#: Of those, the ones stored without loss (a WebP may be either: taken as lossy).
LOSSLESS_IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp", ".exr")
#: Video codecs (FFmpeg's names) that store frames without loss; a GIF's palette has no ringing either.
LOSSLESS_CODECS = frozenset(
    {
        "png",
        "apng",
        "gif",
        "ffv1",
        "huffyuv",
        "ffvhuff",
        "utvideo",
        "rawvideo",
        "qtrle",
        "magicyuv",
        "tiff",
        "zlib",
    }
)
DEFAULT_IMAGE_FPS = 24.0
#: Largest image accepted (pixels, read from its header before decoding: a
#: 200-byte PNG may claim 60000x60000, 10 GB decoded): 100 M, e.g. 12000x8000.
MAX_IMAGE_PIXELS = 100_000_000


@dataclasses.dataclass(frozen=True)
class VideoInfo:
    """Facts about a source.

    Attributes
    ----------
    path : str
        What was opened (a file, a folder or a printf pattern).
    kind : {'video', 'gif', 'images'}
    n_frames : int
        Frames in the whole clip (counted packets or files, not metadata).
    fps : float
        Frame rate; for a GIF with varying delays, frames / total duration.
    width, height : int
        Frame size in pixels.
    frame_delays_s : tuple of float or None
        Per-frame display times, for GIFs whose delays vary.
    fps_assumed : bool
        True when the source has no rate of its own (image sequence without
        ``fps``) and :data:`DEFAULT_IMAGE_FPS` was used.
    """

    path: str
    kind: str
    n_frames: int
    fps: float
    width: int
    height: int
    frame_delays_s: tuple[float, ...] | None = None
    fps_assumed: bool = False

    @property
    def duration_s(self) -> float:
        if self.frame_delays_s:
            return float(sum(self.frame_delays_s))
        return self.n_frames / self.fps


def _scaled_size(width: int, height: int, max_side: int | None) -> tuple[int, int]:
    if max_side is None or max(width, height) <= max_side:
        return width, height
    scale = max_side / max(width, height)
    return max(1, round(width * scale)), max(1, round(height * scale))


def _resize(frame: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if (frame.shape[1], frame.shape[0]) == size:
        return frame
    return cv2.resize(frame, size, interpolation=cv2.INTER_AREA)


class Source:
    """An opened clip. Use :func:`open_source`; use it as a context manager.

    Attributes
    ----------
    deblock : bool
        Decode with the codec's in-loop deblocking filter (H.264, HEVC; the
        default). Set it False before reading to skip the filter, as video
        thumbnailers do: about a third less decoding work on H.264, but the
        decoder's reference frames then differ from the encoder's and the
        error grows until the next keyframe (on the shared cockatoo clip, 3
        grey levels on average at 400 px, 75 at worst; ``python -m
        evaluation.deblock``). Frames stay deterministic: one reached by
        seeking equals the same frame decoded on from the clip's start.
    """

    def __init__(self, info: VideoInfo, *, start: int, end: int):
        self.info = info
        self.start = start
        self.end = end  # inclusive
        self.decoded_frames: int | None = None
        self.deblock = True
        #: Whether the frames are stored without loss (PNG, TIFF, FFV1, a GIF's palette...): such
        #: frames have no compression ringing (:attr:`videoloop.matte.MatteConfig.ringing_frac`).
        self.lossless = False

    # -- subclasses provide _iter_all and _iter_sorted ---------------------
    def _iter_all(self, size: tuple[int, int]) -> Iterator[tuple[int, np.ndarray]]:
        raise NotImplementedError

    def _iter_sorted(self, indices: list[int], size: tuple[int, int]) -> Iterator[tuple[int, np.ndarray]]:
        """The decodable frames among sorted `indices`, in order (a frame that cannot be decoded is skipped)."""
        raise NotImplementedError

    def _read_sorted(self, indices: list[int], size: tuple[int, int]) -> dict[int, np.ndarray]:
        return dict(self._iter_sorted(indices, size))

    def close(self) -> None:
        pass

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def indices(self) -> range:
        """The frame indices inside the trim range."""
        return range(self.start, self.end + 1)

    def size_for(self, max_side: int | None) -> tuple[int, int]:
        """``(width, height)`` of frames yielded with ``max_side``."""
        return _scaled_size(self.info.width, self.info.height, max_side)

    def iter_frames(
        self, *, max_side: int | None = None, prefetch: int = 0
    ) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(index, frame)`` for every frame in the trim range.

        Parameters
        ----------
        max_side : int, optional
            Downscale (area interpolation) so the longer side is at most this.
        prefetch : int
            Decode up to this many frames ahead in a background thread, so that
            decoding overlaps the caller's work (0: decode in the caller's thread).

        Yields
        ------
        index : int
            0-based index in the whole clip.
        frame : (H, W, 3) ndarray of uint8
            RGB.
        """
        size = self.size_for(max_side)
        count = 0
        frames = self._iter_all(size) if prefetch <= 0 else prefetched(self._iter_all(size), prefetch)
        for index, frame in frames:
            count += 1
            if index < self.start:
                continue
            if index > self.end:
                break
            yield index, frame
        else:
            self.decoded_frames = count

    def keyframe_indices(self) -> np.ndarray:
        """The frames that decode on their own (every frame of an image sequence)."""
        return np.arange(self.info.n_frames)

    def spread_indices(self, k: int) -> list[int]:
        """``k`` (or fewer) evenly spaced frame indices of the trim range."""
        idx = np.array(list(self.indices))
        return sorted(set(idx[np.linspace(0, idx.size - 1, min(k, idx.size)).round().astype(int)].tolist()))

    def enough_samples(self, k: int) -> int:
        """How many keyframe samples stand in for ``k`` spread frames."""
        return min(len(self.indices), max(8, k // 4))

    def keyframe_samples(self, k: int, *, max_side: int | None = None) -> dict[int, np.ndarray]:
        """The keyframes nearest ``k`` evenly spaced positions (image sequences: those frames).

        Each costs one keyframe decode; a clip with few keyframes gives few.
        """
        return self._keyframes_near(self.spread_indices(k), self.size_for(max_side))

    def _keyframes_near(self, targets, size) -> dict[int, np.ndarray]:
        return self._read_sorted(list(targets), size)

    def read_available(self, indices: Iterable[int], *, max_side: int | None = None) -> dict[int, np.ndarray]:
        """Read chosen frames again, skipping any that cannot be decoded (a damaged tail).

        Returns
        -------
        dict of int to (H, W, 3) ndarray of uint8
        """
        wanted = sorted({int(i) for i in indices if 0 <= int(i) < self.info.n_frames})
        return self._read_sorted(wanted, self.size_for(max_side))

    def read_frames(self, indices: Iterable[int], *, max_side: int | None = None) -> np.ndarray:
        """Read chosen frames again, in the order given.

        Returns
        -------
        (K, H, W, 3) ndarray of uint8
        """
        wanted = [int(i) for i in indices]
        for i in wanted:
            if not 0 <= i < self.info.n_frames:
                raise ValueError(f"frame index {i!r} outside 0..{self.info.n_frames - 1}")
        size = self.size_for(max_side)
        got = self._read_sorted(sorted(set(wanted)), size)
        missing = [i for i in wanted if i not in got]
        if missing:
            raise InputUnreadable(
                self.info.path, f"frames {missing[:5]} could not be decoded again; is the file damaged?"
            )
        if not wanted:
            return np.zeros((0, size[1], size[0], 3), np.uint8)
        return np.stack([got[i] for i in wanted])

    def iter_selected(
        self, indices: Iterable[int], *, max_side: int | None = None
    ) -> Iterator[tuple[int, np.ndarray]]:
        """Read chosen frames again one at a time, in the order given.

        Each ascending run of `indices` is decoded in one pass (one seek, and
        another wherever a keyframe lets it skip a gap), so a loop's frames
        stream without sitting in memory together; a run that goes backwards
        starts a new pass.

        Yields
        ------
        index : int
        frame : (H, W, 3) ndarray of uint8

        Raises
        ------
        ValueError
            An index outside the clip.
        InputUnreadable
            A frame that cannot be decoded again (a damaged file).
        """
        wanted = [int(i) for i in indices]
        for i in wanted:
            if not 0 <= i < self.info.n_frames:
                raise ValueError(f"frame index {i!r} outside 0..{self.info.n_frames - 1}")
        size = self.size_for(max_side)
        k = 0
        while k < len(wanted):
            end = k + 1
            while end < len(wanted) and wanted[end] >= wanted[end - 1]:
                end += 1
            run = wanted[k:end]  # ascending; a frame may be asked for twice in a row
            pos = 0
            for index, frame in self._iter_sorted(sorted(set(run)), size):
                if index != run[pos]:
                    break  # run[pos] was skipped: it cannot be decoded
                while pos < len(run) and run[pos] == index:
                    yield index, frame
                    pos += 1
                if pos == len(run):
                    break
            if pos < len(run):
                raise InputUnreadable(
                    self.info.path, f"frame {run[pos]} could not be decoded again; is the file damaged?"
                )
            k = end


def prefetched(iterator, depth: int):
    """Run ``iterator`` in a daemon thread, ``depth`` items ahead; errors re-raised here."""
    import queue
    import threading

    q: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()
    done = object()

    def work():
        try:
            for item in iterator:
                while not stop.is_set():
                    try:
                        q.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    break
            q.put((done, None))
        except BaseException as err:  # handed to the consumer
            q.put((done, err))
        finally:
            close = getattr(iterator, "close", None)
            if close is not None and stop.is_set():
                try:
                    close()
                except Exception:
                    pass

    thread = threading.Thread(target=work, name="videoloop-decode", daemon=True)
    thread.start()
    try:
        while True:
            item = q.get()
            if item[0] is done:
                if item[1] is not None:
                    raise item[1]
                return
            yield item
    finally:
        stop.set()
        while thread.is_alive():
            try:
                q.get_nowait()
            except queue.Empty:
                thread.join(timeout=0.05)


# ---------------------------------------------------------------- video files
#: :meth:`_VideoSource._keyframes_near` splits its keyframes between two readers from twice this many.
_MIN_SEEKS_A_READER = 4


class _VideoSource(Source):
    def __init__(self, path: Path, *, fps: float | None, start: int | None, end: int | None):
        import av

        self._path = path
        try:
            container = av.open(str(path))
        except Exception as err:  # PyAV raises many kinds; all mean "cannot read"
            raise InputUnreadable(path, f"not a readable video ({_short(err)})") from err
        try:
            if not container.streams.video:
                raise InputUnreadable(path, "contains no video stream")
            stream = container.streams.video[0]
            pts: list[int] = []
            key_pts: list[int] = []
            try:
                for packet in container.demux(stream):
                    if packet.size == 0:
                        continue
                    pts.append(packet.pts if packet.pts is not None else (packet.dts or 0))
                    if packet.is_keyframe:
                        key_pts.append(pts[-1])
            except Exception as err:
                if not pts:
                    raise InputUnreadable(path, f"cannot be demuxed ({_short(err)})") from err
            width, height = stream.codec_context.width, stream.codec_context.height
            time_base = stream.time_base or Fraction(1, 1000)
            rate = stream.average_rate or stream.guessed_rate
            codec = stream.codec_context.name
            is_gif = codec == "gif"
            sequential = container.format.name in _SEQUENTIAL_FORMATS or len(set(pts)) < len(pts)
        finally:
            container.close()
        if not pts or not width or not height:
            raise InputUnreadable(path, "has no video frames")
        self._sequential = sequential
        if sequential:  # frames are named by their place in decoding order
            pts, key_pts = list(range(len(pts))), []
        self._pts = np.array(sorted(pts), dtype=np.int64)
        self._key_pts = np.array(sorted(key_pts), dtype=np.int64)
        self._key_index = np.searchsorted(self._pts, self._key_pts)  # keyframes as frame indices
        n = len(self._pts)
        delays = None
        if is_gif:
            delays_arr = _gif_delays(path, n)
            if not np.allclose(delays_arr, delays_arr[0], atol=1e-3):
                delays = tuple(float(x) for x in delays_arr)
            native_fps = n / float(delays_arr.sum())
        else:
            native_fps = float(rate) if rate else 0.0
        if fps is None and native_fps <= 0:
            raise InputUnreadable(path, "has no frame rate; give one with --fps")
        # a phone clip stores its pixels sideways and a display matrix saying how to turn
        # them: frames are handed out upright (turned by a multiple of 90 degrees)
        self._quarter_turns = _quarter_turns(path)
        if self._quarter_turns % 2:
            width, height = height, width
        info = VideoInfo(
            path=str(path),
            kind="gif" if is_gif else "video",
            n_frames=n,
            fps=float(fps) if fps else native_fps,
            width=int(width),
            height=int(height),
            frame_delays_s=delays,
        )
        s, e = _trim(info, start, end)
        super().__init__(info, start=s, end=e)
        self._time_base = time_base
        self.lossless = codec in LOSSLESS_CODECS

    def _open_stream(self, *, single: bool = False):
        import av

        container = av.open(str(self._path))
        stream = container.streams.video[0]
        # frame threading keeps several decoded frames in flight: fine up to
        # 4K, too much memory beyond (an 8K frame is 50 MB); slices otherwise.
        # Single frames after a seek: frame threading would decode several
        # before handing out the first.
        big = self.info.width * self.info.height > _FRAME_THREADING_MAX_PIXELS
        stream.thread_type = "SLICE" if big or single else "AUTO"
        if not self.deblock:
            # the codec's in-loop deblocking filter skipped (H.264, HEVC; other codecs have none
            # or ignore it), as thumbnailers do: a third or more of H.264's decoding work
            stream.codec_context.options = {"skip_loop_filter": "all"}
        return container, stream

    def _to_rgb(self, frame, size: tuple[int, int]) -> np.ndarray:
        if self._quarter_turns:
            stored = size if self._quarter_turns % 2 == 0 else (size[1], size[0])
            return np.ascontiguousarray(np.rot90(self._stored_rgb(frame, stored), self._quarter_turns))
        return self._stored_rgb(frame, size)

    @staticmethod
    def _stored_rgb(frame, size: tuple[int, int]) -> np.ndarray:
        if (frame.width, frame.height) == size:
            return frame.to_ndarray(format="rgb24")
        return frame.to_ndarray(format="rgb24", width=size[0], height=size[1], interpolation="AREA")

    def _iter_counted(self, wanted=None):
        """(index, frame) decoding from the top and counting (no seek), up to the last wanted."""
        container, stream = self._open_stream()
        try:
            last = None if wanted is None else max(wanted)
            for i, frame in enumerate(self._decode(container, stream)):
                if last is not None and i > last:
                    break
                if wanted is None or i in wanted:
                    yield i, frame
        finally:
            container.close()

    def _iter_all(self, size):
        if self._sequential:
            for i, frame in self._iter_counted():
                if i >= self.start:
                    yield i, self._to_rgb(frame, size)
            return
        container, stream = self._open_stream()
        try:
            seeking = self.start > 0
            if seeking:
                container.seek(int(self._pts[self.start]), stream=stream, backward=True, any_frame=False)
            counter = -1
            for frame in self._decode(container, stream):
                i = self._index_of(frame.pts)
                if i is None:
                    if seeking and counter < 0:
                        # timestamps do not name frames: decode from the top and count
                        container.close()
                        container, stream = self._open_stream()
                        seeking = False
                        for j, f in enumerate(self._decode(container, stream)):
                            yield j, self._to_rgb(f, size)
                        return
                    i = counter + 1
                counter = i
                if i >= self.start:
                    yield i, self._to_rgb(frame, size)
        finally:
            container.close()

    def keyframe_indices(self) -> np.ndarray:
        return self._key_index.copy()

    def _keyframes_near(self, targets, size) -> dict[int, np.ndarray]:
        got: dict[int, np.ndarray] = {}
        if len(targets) < 2 or self._sequential:
            return got
        # a backward seek lands on the keyframe at or before the target: seek
        # to each such keyframe once (a clip with few keyframes has many
        # targets per keyframe)
        seeks = [int(self._pts[t]) for t in targets]
        if len(self._key_pts):
            at = np.searchsorted(self._key_pts, seeks, side="right") - 1
            seeks = sorted({int(self._key_pts[k]) if k >= 0 else s for k, s in zip(at, seeks)})
        # each keyframe is decoded alone on one thread (a single slice): two readers side by side
        parts = (
            [seeks]
            if len(seeks) < 2 * _MIN_SEEKS_A_READER
            else [seeks[: len(seeks) // 2], seeks[len(seeks) // 2 :]]
        )
        if len(parts) == 1 or (os.cpu_count() or 1) < 2:
            return self._keyframes_at(seeks, size)
        import concurrent.futures

        with concurrent.futures.ThreadPoolExecutor(len(parts), thread_name_prefix="videoloop-keys") as pool:
            for part in pool.map(lambda p: self._keyframes_at(p, size), parts):
                for i, frame in part.items():
                    got.setdefault(i, frame)
        return got

    def _keyframes_at(self, seeks: list[int], size) -> dict[int, np.ndarray]:
        """The first frame at or after each seek position (a keyframe's pts), in order."""
        got: dict[int, np.ndarray] = {}
        container, stream = self._open_stream(single=True)
        try:
            for pts in seeks:
                container.seek(pts, stream=stream, backward=True, any_frame=False)
                frame = self._lone_keyframe(container, stream)
                if frame is None:  # not a keyframe decodable alone: decode on to the first frame
                    container.seek(pts, stream=stream, backward=True, any_frame=False)
                    frame = next(iter(self._decode(container, stream)), None)
                i = None if frame is None else self._index_of(frame.pts)
                if i is not None and self.start <= i <= self.end and i not in got:
                    got[i] = self._to_rgb(frame, size)
        finally:
            container.close()
        return got

    @staticmethod
    def _lone_keyframe(container, stream):
        """The keyframe a seek landed on, decoded from its packet alone (None when that gives none).

        The decoder holds a frame back until it has seen the frames reordered
        before it: draining it after the keyframe's packet hands the keyframe
        out at once, instead of after decoding two or three frames more (half
        the pilot frames' decoding at 1080p; the same pixels).
        """
        ctx = stream.codec_context
        try:
            for packet in container.demux(stream):
                if packet.size == 0:
                    continue
                if not packet.is_keyframe:
                    return None
                frames = [*ctx.decode(packet), *ctx.decode(None)]
                return frames[0] if frames else None
        except Exception:  # a damaged packet: the caller decodes on as before
            return None
        finally:
            ctx.flush_buffers()
        return None

    def _seek_is_shorter(self, at: int, target: int) -> bool:
        """Whether seeking beats decoding on from frame `at` to frame `target`.

        A seek lands on the keyframe at or before `target`; it wins when that
        keyframe is more than ``_SEEK_SAVES`` frames past `at` (a seek flushes
        the decoder, which costs about that many frames). Without keyframe
        flags, gaps over 300 frames seek.
        """
        if not len(self._key_index):
            return target - at > 300
        k = int(np.searchsorted(self._key_index, target, side="right")) - 1
        return k >= 0 and int(self._key_index[k]) - at > _SEEK_SAVES

    def _index_of(self, pts) -> int | None:
        if pts is None:
            return None
        i = int(np.searchsorted(self._pts, pts))
        if i < len(self._pts) and self._pts[i] == pts:
            return i
        return None

    def _decode(self, container, stream):
        try:
            yield from container.decode(stream)
        except Exception:  # a damaged tail: stop where decoding stops (decoded_frames tells)
            return

    def _iter_sorted(self, indices, size):
        if not indices:
            return
        if self._sequential:
            for i, frame in self._iter_counted(set(indices)):
                yield i, self._to_rgb(frame, size)
            return
        pending = list(indices)  # sorted; consumed from the front
        container, stream = self._open_stream()
        try:
            while pending:
                first = pending[0]
                # one seek per run: a contiguous loop is read in one go; across a
                # gap it seeks again when a keyframe in the gap makes that shorter
                container.seek(int(self._pts[first]), stream=stream, backward=True, any_frame=False)
                for frame in self._decode(container, stream):
                    i = self._index_of(frame.pts)
                    if i is None:
                        continue
                    while pending and pending[0] < i:
                        pending.pop(0)  # passed without a match: not decodable
                    if pending and pending[0] == i:
                        pending.pop(0)
                        yield i, self._to_rgb(frame, size)
                    if not pending or self._seek_is_shorter(i, pending[0]):
                        break
                else:
                    break  # the stream ended
                if pending and pending[0] == first:
                    break  # seeking did not reach it
        finally:
            container.close()


# ------------------------------------------------------------ image sequences
_NUM = re.compile(r"(\d+)(?!.*\d)")


class _ImageSource(Source):
    def __init__(self, files: list[Path], label: str, *, fps, start, end):
        if not files:
            raise InputUnreadable(label, "no images found (looked for " + ", ".join(IMAGE_SUFFIXES) + ")")
        self._files = files
        first = self._load(files[0])
        height, width = first.shape[:2]
        info = VideoInfo(
            path=label,
            kind="images",
            n_frames=len(files),
            fps=float(fps) if fps else DEFAULT_IMAGE_FPS,
            width=width,
            height=height,
            fps_assumed=fps is None,
        )
        s, e = _trim(info, start, end)
        super().__init__(info, start=s, end=e)
        self.lossless = all(f.suffix.lower() in LOSSLESS_IMAGE_SUFFIXES for f in files)

    def _load(self, path: Path) -> np.ndarray:
        check_image_size(path)
        data = np.fromfile(str(path), dtype=np.uint8)
        img = _imdecode(data, cv2.IMREAD_UNCHANGED)
        if img is None:
            raise InputUnreadable(path, "not a readable image")
        if img.dtype != np.uint8:
            img = img.astype(np.float32) * (
                255.0 / np.iinfo(img.dtype).max if img.dtype.kind == "u" else 255.0
            )
            img = np.clip(img, 0, 255).astype(np.uint8)
        if img.ndim == 2:
            return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
        if img.shape[2] == 4:
            return cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def _frame(self, i: int, size) -> np.ndarray:
        img = self._load(self._files[i])
        if img.shape[:2] != (self.info.height, self.info.width):
            raise InputUnreadable(
                self._files[i],
                f"is {img.shape[1]}x{img.shape[0]} but the sequence is "
                f"{self.info.width}x{self.info.height}; all images must have one size",
            )
        return _resize(img, size)

    def _iter_all(self, size):
        for i in range(len(self._files)):
            if i < self.start:
                continue
            yield i, self._frame(i, size)

    def _iter_sorted(self, indices, size):
        for i in indices:
            yield i, self._frame(i, size)


def _natural_key(path: Path):
    m = _NUM.search(path.stem)
    return (int(m.group(1)) if m else -1, path.name)


def _check_numbering(files: list[Path], label: str) -> None:
    numbers = [_NUM.search(f.stem) for f in files]
    if all(numbers):
        values = [int(m.group(1)) for m in numbers]
        gaps = [b for a, b in zip(values, values[1:]) if b != a + 1]
        if gaps:
            missing = values[values.index(gaps[0]) - 1] + 1
            raise InputUnreadable(label, f"image number {missing} is missing from the sequence")


def _images_from_folder(folder: Path) -> list[Path]:
    files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES]
    files.sort(key=_natural_key)
    return files


def _images_from_pattern(pattern: str) -> list[Path]:
    m = re.search(r"%0?(\d*)d", pattern)
    if not m:
        return sorted(Path(p) for p in glob.glob(pattern))
    regex = re.escape(pattern[: m.start()]) + r"(\d+)" + re.escape(pattern[m.end() :])
    folder = Path(pattern).parent
    if not folder.is_dir():
        return []
    found = []
    for p in folder.iterdir():
        mm = re.fullmatch(regex, str(p))
        if mm:
            found.append((int(mm.group(1)), p))
    found.sort()
    return [p for _, p in found]


def _trim(info: VideoInfo, start: int | None, end: int | None) -> tuple[int, int]:
    n = info.n_frames
    s = 0 if start is None else int(start)
    e = n - 1 if end is None else int(end)
    if not 0 <= s < n:
        raise BadOption(f"--start {start!r} is outside the clip's frames 0..{n - 1}")
    if not s <= e:
        raise BadOption(f"--end {end!r} is before --start {s!r}")
    return s, min(e, n - 1)


def _gif_delays(path: Path, n: int) -> np.ndarray:
    """Per-frame delays of a GIF in seconds (Pillow reads the real ones, the last included)."""
    from PIL import Image

    delays = []
    with Image.open(path) as im:
        for k in range(getattr(im, "n_frames", 1)):
            im.seek(k)
            delays.append(im.info.get("duration", 100) or 100)
    arr = np.asarray(delays[:n], dtype=np.float64) / 1000.0
    if arr.size < n:
        arr = np.append(arr, np.full(n - arr.size, np.median(arr) if arr.size else 0.1))
    # browsers show delays under 20 ms as 100 ms; keep the file's own numbers
    arr[arr <= 0] = 0.1
    return arr


def check_image_size(path) -> None:
    """Refuse an image whose header claims more than :data:`MAX_IMAGE_PIXELS` (before decoding it).

    Raises
    ------
    InputUnreadable
    """
    from PIL import Image

    try:
        with Image.open(path) as im:
            w, h = im.size
    except Image.DecompressionBombError:
        raise InputUnreadable(path, f"its header claims more than {MAX_IMAGE_PIXELS:,} pixels") from None
    except Exception:  # not an image Pillow knows (EXR): the decoder checks it
        return
    if w * h > MAX_IMAGE_PIXELS:
        raise InputUnreadable(path, f"its header claims {w}x{h} pixels, more than {MAX_IMAGE_PIXELS:,}")


def _imdecode(data: np.ndarray, flags: int):
    """``cv2.imdecode``, None for anything it refuses (OpenCV's own size limit included)."""
    if not data.size:
        return None
    try:
        return cv2.imdecode(data, flags)
    except cv2.error:
        return None


def _quarter_turns(path: Path) -> int:
    """Counter-clockwise quarter turns that show a clip's frames upright (its display matrix).

    The rotation is read from the first decoded frame (PyAV hands the stream's
    display matrix to each frame); a clip without one gives 0.
    """
    import av

    try:
        with av.open(str(path)) as container:
            for frame in container.decode(video=0):
                return int(round(float(getattr(frame, "rotation", 0) or 0) / 90.0)) % 4
    except Exception:  # no decodable frame: the reading itself will say so
        return 0
    return 0


def _short(err: BaseException) -> str:
    text = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    return text[:160]


def open_source(
    path, *, fps: float | None = None, start: int | None = None, end: int | None = None
) -> Source:
    """Open a clip for streaming.

    Parameters
    ----------
    path : str or Path
        A video file, a GIF, a folder of images, or a printf pattern such as
        ``frames/%04d.png`` (a glob such as ``frames/*.png`` works too).
    fps : float, optional
        Frame rate; required in spirit for image sequences (default
        :data:`DEFAULT_IMAGE_FPS`), overrides a video's own rate.
    start, end : int, optional
        First and last (inclusive) 0-based frame to use.

    Raises
    ------
    InputUnreadable
        The path does not exist, is empty, is not a video, has no frames, or
        an image sequence has mixed sizes or a missing number.
    ValueError
        ``fps``, ``start`` or ``end`` out of range.
    """
    if fps is not None and not (np.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        raise BadOption(f"--fps must be in {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g}, got {fps!r}")
    text = str(path)
    p = Path(text)
    if not p.exists() and ("%" in text or any(c in text for c in "*?[")):  # an existing file is a file
        files = _images_from_pattern(text)
        if not files:
            raise InputUnreadable(text, "no images match this pattern")
        _check_numbering(files, text)
        return _ImageSource(files, text, fps=fps, start=start, end=end)
    if not p.exists():
        raise InputUnreadable(p, "no such file or folder")
    if p.is_dir():
        files = _images_from_folder(p)
        if files:
            _check_numbering(files, text)
        return _ImageSource(files, text, fps=fps, start=start, end=end)
    if p.suffix.lower() in IMAGE_SUFFIXES:
        raise InputUnreadable(p, "is a single image; give the folder or a pattern such as frames/%04d.png")
    if p.stat().st_size == 0:
        raise InputUnreadable(p, "is an empty file")
    if not os.access(p, os.R_OK):
        raise InputUnreadable(p, "is not readable (permissions)")
    return _VideoSource(p, fps=fps, start=start, end=end)


def load_plate(path, *, max_frames: int = 50) -> np.ndarray:
    """A clean plate (the scene with nobody in it) from an image or a clip.

    A clip gives the per-pixel median of up to ``max_frames`` of its frames.

    Returns
    -------
    (H, W, 3) ndarray of uint8
    """
    p = Path(path)
    if not p.exists():
        raise InputUnreadable(p, "no such background plate")
    if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES:
        check_image_size(p)
        data = np.fromfile(str(p), np.uint8)
        img = _imdecode(data, cv2.IMREAD_COLOR)
        if img is None:
            raise InputUnreadable(p, "not a readable image")
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    with open_source(p) as src:
        idx = np.linspace(0, src.info.n_frames - 1, min(max_frames, src.info.n_frames)).round().astype(int)
        frames = src.read_frames(sorted(set(idx.tolist())))
    return np.median(frames, axis=0).astype(np.uint8)
