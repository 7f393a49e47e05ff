"""``survey create``: a study folder with its stimuli encoded for the browser.

BVH walks are drawn with :mod:`videoloop.mocap.render` (capsule limbs and a
head disc, no face or hands, as the paper's figure), from a fixed camera (or one
following the hips), all
at one scale so that no figure looks bigger than another, on a plain
background. Video loops (a library entry's movie, or a movie file) are used as
they are: the MP4 is copied and a WebM encoded from its frames.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import os
import re
import secrets
import shutil
from pathlib import Path

from ..errors import InputUnreadable
from ..export import write_movie
from ..fsutil import atomic_dir
from ..inputs import check_input
from ..library import Library, resolve_library
from ..mocap import read_bvh
from ..mocap.render import RenderConfig, render_layout, render_rgba
from .study import STUDY_FILE, Clip, Study, check_slug, paper_scales, study_to_dict

__all__ = ["ClipSpec", "CreateConfig", "parse_clip_spec", "create_study", "DEFAULT_CONSENT"]

DEFAULT_CONSENT = (
    "This study shows short animations of walking figures and asks how each looks to you. "
    "It takes about ten minutes. Your answers are stored without your name or any contact "
    "details and are used for research only. You may stop at any time; the link of your "
    "session lets you come back and continue."
)
DEFAULT_INSTRUCTIONS = (
    "For each video, rate how well the words describe the character. The middle step is the "
    "default: keep it when neither word fits or you are unsure. You may replay a video, but "
    "watching it once is usually enough."
)
_KEYS = ("intended", "source", "id")


@dataclasses.dataclass(frozen=True)
class ClipSpec:
    """One ``--clip`` as the user gave it: ``PATH[:intended=STYLE,source=PATH_OR_ID,id=ID]``.

    ``PATH`` is a ``.bvh`` walk, a movie (``.mp4``/``.webm``/``.mov``), or
    ``library:ENTRY_ID`` (a loop entry's movie, or a mocap entry's BVH).
    """

    path: str
    intended: str = "neutral"
    source: str | None = None
    id: str | None = None


def parse_clip_spec(text: str) -> ClipSpec:
    """Parse ``PATH[:key=value,...]`` (keys: intended, source, id).

    Raises
    ------
    ValueError
        An empty path, an unknown key, or a bad style name.

    Examples
    --------
    >>> parse_clip_spec("old.bvh:intended=elderly,source=neutral.bvh")
    ClipSpec(path='old.bvh', intended='elderly', source='neutral.bvh', id=None)
    """
    path, opts = text, {}
    head, sep, tail = text.rpartition(":")
    if sep and "=" in tail:
        path = head
        for item in tail.split(","):
            key, eq, value = item.partition("=")
            key = key.strip()
            if not eq or key not in _KEYS:
                raise ValueError(f"clip {text!r}: unknown option {item!r}; use {', '.join(_KEYS)}")
            opts[key] = value.strip()
    if not path:
        raise ValueError(f"clip {text!r}: no path")
    if "intended" in opts:
        check_slug(opts["intended"], name=f"clip {text!r}: intended")
    if "id" in opts:
        check_slug(opts["id"], name=f"clip {text!r}: id")
    return ClipSpec(path=path, **opts)


@dataclasses.dataclass(frozen=True)
class CreateConfig:
    """How a study is made.

    Parameters
    ----------
    name : str
        The study's title (shown to participants; escaped wherever shown).
    questions : tuple of Question
        Default: the paper's six five-step bipolar scales.
    width, height : int
        Size of the rendered BVH stimuli (even; 480x360 by default).
    camera : {'fixed', 'follow'}
        ``'fixed'`` (the paper's): the view frames the whole walk, the figure crosses it;
        ``'follow'``: the hips stay centred (the figure walks in place, drawn larger).
    background : str
        Colour behind the rendered figure.
    crf : int, optional
        Encoder quality (the movie writer's default when None).
    library : Path, optional
        Library for ``library:ID`` clips (default: ``$VIDEOLOOP_LIBRARY`` or ``./library``).
    consent, instructions : str
    """

    name: str
    questions: tuple = paper_scales()
    width: int = 480
    height: int = 360
    camera: str = "fixed"
    background: str = "#3b4048"
    crf: int | None = None
    library: Path | None = None
    consent: str = DEFAULT_CONSENT
    instructions: str = DEFAULT_INSTRUCTIONS

    def __post_init__(self):
        if self.width < 16 or self.height < 16 or self.width % 2 or self.height % 2:
            raise ValueError(f"size: width and height must be even and >= 16, got {self.width}x{self.height}")
        if self.camera not in ("fixed", "follow"):
            raise ValueError(f"camera: must be 'fixed' or 'follow', got {self.camera!r}")


def _clip_id(spec: ClipSpec, taken: set) -> str:
    if spec.id:
        base = spec.id
    else:
        stem = spec.path.split(":", 1)[1] if spec.path.startswith("library:") else Path(spec.path).stem
        base = re.sub(r"[^a-z0-9_-]+", "-", stem.lower()).strip("-_")[:40] or "clip"
    cid, n = base, 2
    while cid in taken:
        cid, n = f"{base}-{n}", n + 1
    if spec.id and cid != spec.id:
        raise ValueError(f"clip id {spec.id!r} is given twice")
    return cid


def _resolve(spec: ClipSpec, library) -> tuple[str, Path]:
    """(kind, file) of a clip: ('bvh', walk.bvh) or ('video', movie)."""
    if spec.path.startswith("library:"):
        lib = Library(resolve_library(library))
        entry = lib.get(spec.path.split(":", 1)[1])
        if entry.kind == "mocap" and entry.file("bvh") is not None:
            return "bvh", entry.file("bvh")
        movie = entry.file("movie")
        if movie is None or not movie.is_file():
            raise InputUnreadable(spec.path, "the library entry has no movie (loop.mp4) to show")
        return "video", movie
    path = check_input(spec.path, kind="file")  # a FIFO, device or socket is refused, not read
    if not path.is_file():
        raise InputUnreadable(path, "no such file")
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        return "bvh", path
    if suffix in (".mp4", ".webm", ".mov", ".mkv", ".avi"):
        return "video", path
    raise InputUnreadable(path, "a clip must be a .bvh walk, a movie, or library:ENTRY_ID")


def _encode_video(movie: Path, folder: Path, key: str, crf) -> tuple[int, float]:
    import av
    import numpy as np

    try:
        with av.open(str(movie)) as container:
            stream = container.streams.video[0]
            fps = float(stream.average_rate or stream.guessed_rate or 25)
            frames = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
    except (av.error.FFmpegError, IndexError, OSError) as err:
        raise InputUnreadable(movie, f"cannot decode the movie ({err})") from None
    if not frames:
        raise InputUnreadable(movie, "the movie has no frames")
    rgba = (np.dstack([f, np.full(f.shape[:2], 255, np.uint8)]) for f in frames)
    if movie.suffix.lower() == ".mp4":
        shutil.copyfile(movie, folder / f"{key}.mp4")
        write_movie(rgba, folder / f"{key}.webm", fps=fps, crf=crf)
    else:
        frames_again = [np.dstack([f, np.full(f.shape[:2], 255, np.uint8)]) for f in frames]
        write_movie(iter(frames_again), folder / f"{key}.mp4", fps=fps, crf=crf)
        write_movie(iter(frames_again), folder / f"{key}.webm", fps=fps, crf=crf)
    return len(frames), fps


def _common_scale(motions, config) -> float:

    rc = RenderConfig(width=config.width, height=config.height, camera=config.camera)
    return min(render_layout(m, config=rc).scale for m in motions)


def _match_source(text: str, specs, ids) -> str:
    for spec, cid in zip(specs, ids):
        if text in (cid, spec.path) or (
            not spec.path.startswith("library:") and Path(spec.path).name == text
        ):
            return cid
    raise ValueError(
        f"source {text!r} is not one of the study's clips (give its path as in --clip, or its id)"
    )


def create_study(dest, clips, *, config: CreateConfig, force: bool = False, progress=None) -> Study:
    """Make the study folder ``dest``: ``study.json``, the encoded media and the private tokens.

    Parameters
    ----------
    dest : str or Path
    clips : sequence of ClipSpec
    config : CreateConfig
    force : bool
        Replace an existing folder (its answers database too).
    progress : callable, optional
        Called with a line of text per clip.

    Returns
    -------
    Study

    Raises
    ------
    ValueError
        No clips, repeated ids, an unknown source.
    InputUnreadable
        A clip that cannot be read.
    OutputRefused
    """

    if not clips:
        raise ValueError("clips: give at least one --clip")
    ids: list[str] = []
    for spec in clips:
        ids.append(_clip_id(spec, set(ids)))
    sources = [None if s.source is None else _match_source(s.source, clips, ids) for s in clips]
    resolved = [_resolve(s, config.library) for s in clips]
    motions = {i: read_bvh(path) for i, (kind, path) in enumerate(resolved) if kind == "bvh"}
    scale = _common_scale(list(motions.values()), config) if motions else None
    rc = RenderConfig(width=config.width, height=config.height, camera=config.camera, scale=scale)
    built = []
    with atomic_dir(dest, force=force) as tmp:
        media = tmp / "media"
        media.mkdir()
        for i, (spec, cid) in enumerate(zip(clips, ids)):
            key = secrets.token_hex(6)
            kind, path = resolved[i]
            if progress:
                progress(f"{cid}: encoding {path.name}")
            if kind == "bvh":
                m = motions[i]
                for suffix in (".mp4", ".webm"):
                    frames = render_rgba(m, config=rc)
                    write_movie(frames, media / f"{key}{suffix}", fps=m.fps, background=config.background)
                n, fps = m.n_frames, m.fps
            else:
                n, fps = _encode_video(path, media, key, config.crf)
            origin = spec.path if spec.path.startswith("library:") else str(Path(spec.path).resolve())
            built.append(
                Clip(
                    id=cid,
                    key=key,
                    origin=origin,
                    kind=kind,
                    intended=spec.intended,
                    source=sources[i],
                    loop=kind == "video",
                    frames=int(n),
                    fps=round(float(fps), 6),
                )
            )
        study = Study(
            name=config.name,
            questions=tuple(config.questions),
            clips=tuple(built),
            consent=config.consent,
            instructions=config.instructions,
            created=_dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
        )
        import json

        (tmp / STUDY_FILE).write_text(json.dumps(study_to_dict(study), indent=1, ensure_ascii=False) + "\n")
        for name in (".admin_token", ".secret"):
            fd = os.open(tmp / name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as fh:
                fh.write(secrets.token_urlsafe(24) + "\n")
    return study
