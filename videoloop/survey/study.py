"""A perceptual study: its questions, its clips, and its ``study.json``.

A study is a folder::

    study1/
      study.json        the definition (schema version 1; ``study_version`` is the researcher's)
      media/<key>.mp4   each clip encoded once for the browser (H.264 and VP9)
      media/<key>.webm
      .admin_token      the researcher's token (mode 0600)
      .secret           the key that signs the forms' anti-forgery tokens (0600)
      answers.sqlite    the answers (created by ``survey serve``; WAL mode)

Questions are of three kinds (Lehtonen & Takala, section 4; Angare & De Martino's survey):

==========  ==========================================  ===============================
kind        what the participant sees                   value stored
==========  ==========================================  ===============================
bipolar     ``sad o o o o o happy``, five steps,         integer -2..2 (left pole < 0),
            the middle preselected                      ``-(steps // 2)..steps // 2``
slider      ``not happy ----|---- happy``, continuous   integer 0..100
choice      one of several characteristics              the option's index 0..n-1
==========  ==========================================  ===============================

Clip media are named by a random key, so a participant cannot read the
intended style from a file name.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

from ..errors import InputUnreadable

__all__ = [
    "STUDY_FILE",
    "STUDY_SCHEMA",
    "STUDY_SCHEMA_VERSION",
    "PAPER_SCALES",
    "ANGARE_CHOICES",
    "Question",
    "Clip",
    "Study",
    "paper_scales",
    "sliders",
    "forced_choice",
    "load_study",
    "study_to_dict",
    "study_from_dict",
    "check_slug",
]

STUDY_FILE = "study.json"
STUDY_SCHEMA = "videoloop.survey.study"
STUDY_SCHEMA_VERSION = 1

#: Lehtonen & Takala's six bipolar scales (left pole, right pole).
PAPER_SCALES = (
    ("sad", "happy"),
    ("tired", "excited"),
    ("angry", "relaxed"),
    ("weak", "strong"),
    ("afraid", "confident"),
    ("masculine", "feminine"),
)

#: Angare & De Martino's eight characteristics, and neutral.
ANGARE_CHOICES = ("male", "female", "child", "elderly", "angry", "joyful", "afraid", "sad", "neutral")

_SLUG = re.compile(r"^[a-z0-9][a-z0-9_-]{0,47}$")
KINDS = ("bipolar", "slider", "choice")


def check_slug(value, *, name: str) -> str:
    """``value`` if it is a short lower-case name (letters, digits, ``-``, ``_``).

    Raises
    ------
    ValueError
    """
    if not isinstance(value, str) or not _SLUG.match(value):
        raise ValueError(
            f"{name}: must be 1-48 lower-case letters, digits, '-' or '_' (starting with a letter "
            f"or digit), got {value!r}"
        )
    return value


@dataclasses.dataclass(frozen=True)
class Question:
    """One question asked about every clip.

    Parameters
    ----------
    id : str
        A slug, unique in the study (``'sad-happy'``).
    kind : {'bipolar', 'slider', 'choice'}
    left, right : str
        The poles of a bipolar scale.
    steps : int
        Steps of a bipolar scale (odd, 3-9; the middle is the default).
    description : str
        What a slider rates (``'happy'``: from "not happy" to "happy").
    options : tuple of str
        The characteristics of a forced choice.
    """

    id: str
    kind: str
    left: str = ""
    right: str = ""
    steps: int = 5
    description: str = ""
    options: tuple = ()

    def __post_init__(self):
        check_slug(self.id, name="question id")
        if self.kind not in KINDS:
            raise ValueError(f"question {self.id}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind == "bipolar":
            if not (self.left and self.right) or self.left == self.right:
                raise ValueError(f"question {self.id}: a bipolar scale needs two different poles")
            if not (isinstance(self.steps, int) and 3 <= self.steps <= 9 and self.steps % 2 == 1):
                raise ValueError(f"question {self.id}: steps must be odd, 3-9, got {self.steps!r}")
        if self.kind == "slider" and not self.description:
            raise ValueError(f"question {self.id}: a slider needs a description")
        if self.kind == "choice":
            if len(self.options) < 2 or len(set(self.options)) != len(self.options):
                raise ValueError(f"question {self.id}: a choice needs two or more different options")

    @property
    def half(self) -> int:
        """The largest step of a bipolar scale (2 for five steps)."""
        return self.steps // 2

    def check_value(self, raw) -> float:
        """The value ``raw`` (a form field) as stored, if it is on this question's scale.

        Raises
        ------
        ValueError
            Not a number, not a whole number where one is needed, or off the scale.
        """
        try:
            value = float(raw)
        except (TypeError, ValueError):
            raise ValueError(f"{self.id}: not a number: {str(raw)[:40]!r}") from None
        if not math.isfinite(value) or value != int(value):
            raise ValueError(f"{self.id}: must be a whole number, got {str(raw)[:40]!r}")
        lo, hi = self.bounds
        if not lo <= value <= hi:
            raise ValueError(f"{self.id}: {value:g} is off the scale {lo}..{hi}")
        return float(int(value))

    @property
    def bounds(self) -> tuple[int, int]:
        if self.kind == "bipolar":
            return -self.half, self.half
        if self.kind == "slider":
            return 0, 100
        return 0, len(self.options) - 1

    def descriptions(self) -> tuple:
        """The descriptions this question scores 0-2 (none for a choice)."""
        if self.kind == "bipolar":
            return (self.left, self.right)
        if self.kind == "slider":
            return (f"{self.description} [slider]",)
        return ()


def paper_scales(steps: int = 5) -> tuple:
    """The paper's six bipolar scales as questions."""
    return tuple(Question(f"{a}-{b}", "bipolar", left=a, right=b, steps=steps) for a, b in PAPER_SCALES)


def sliders(descriptions=None) -> tuple:
    """The paper's proposed improvement: a continuous "not X - X" slider per description."""
    names = descriptions or [d for pair in PAPER_SCALES for d in pair]
    return tuple(Question(f"{d}-slider", "slider", description=d) for d in names)


def forced_choice(options=ANGARE_CHOICES) -> Question:
    """An Angare-style forced choice among ``options``."""
    return Question("characteristic", "choice", options=tuple(options))


@dataclasses.dataclass(frozen=True)
class Clip:
    """One stimulus.

    Parameters
    ----------
    id : str
        A slug shown to the researcher (never to participants).
    key : str
        The random name of its media files.
    origin : str
        Where it came from: a BVH or movie path, or ``library:ID``.
    kind : {'bvh', 'video'}
    intended : str
        The style it is meant to show (``'neutral'`` for originals).
    source : str or None
        The id of the clip it was modified from.
    loop : bool
        Play it looping (a seamless video loop) rather than once.
    frames, fps : int, float
    """

    id: str
    key: str
    origin: str
    kind: str
    intended: str = "neutral"
    source: str | None = None
    loop: bool = False
    frames: int = 0
    fps: float = 0.0

    @property
    def media(self) -> dict:
        return {"mp4": f"media/{self.key}.mp4", "webm": f"media/{self.key}.webm"}


@dataclasses.dataclass(frozen=True)
class Study:
    """A study's definition (what ``study.json`` holds)."""

    name: str
    questions: tuple
    clips: tuple
    study_version: int = 1
    consent: str = ""
    instructions: str = ""
    created: str = ""

    def __post_init__(self):
        if not self.name.strip() or len(self.name) > 200:
            raise ValueError(f"name: must be 1-200 characters, got {self.name!r}")
        if not self.questions:
            raise ValueError("questions: a study needs at least one question")
        if not self.clips:
            raise ValueError("clips: a study needs at least one clip")
        for what, items in (("question", self.questions), ("clip", self.clips)):
            ids = [x.id for x in items]
            dup = sorted({i for i in ids if ids.count(i) > 1})
            if dup:
                raise ValueError(f"{what} ids must be unique; repeated: {', '.join(dup)}")
        descs = [d for q in self.questions for d in q.descriptions()]
        dup = sorted({d for d in descs if descs.count(d) > 1})
        if dup:
            raise ValueError(f"questions: a description may be rated by one question only; repeated: {dup}")
        ids = {c.id for c in self.clips}
        for c in self.clips:
            if c.source is not None and (c.source not in ids or c.source == c.id):
                raise ValueError(f"clip {c.id}: source {c.source!r} is not another clip of the study")

    def clip(self, clip_id: str) -> Clip:
        for c in self.clips:
            if c.id == clip_id:
                return c
        raise KeyError(clip_id)

    def clip_by_key(self, key: str) -> Clip | None:
        for c in self.clips:
            if c.key == key:
                return c
        return None

    def question(self, question_id: str) -> Question:
        for q in self.questions:
            if q.id == question_id:
                return q
        raise KeyError(question_id)

    def digest(self) -> str:
        """A fingerprint of what answers mean: the questions and the clips' identities."""
        import hashlib

        d = study_to_dict(self)
        core = {"questions": d["questions"], "clips": [[c["id"], c["key"]] for c in d["clips"]]}
        return hashlib.sha256(json.dumps(core, sort_keys=True).encode()).hexdigest()[:16]


def study_to_dict(study: Study) -> dict:
    """The JSON form of ``study`` (schema version 1)."""

    def question(q: Question) -> dict:
        d = {"id": q.id, "kind": q.kind}
        if q.kind == "bipolar":
            d |= {"left": q.left, "right": q.right, "steps": q.steps}
        elif q.kind == "slider":
            d |= {"description": q.description}
        else:
            d |= {"options": list(q.options)}
        return d

    return {
        "schema": STUDY_SCHEMA,
        "schema_version": STUDY_SCHEMA_VERSION,
        "study_version": study.study_version,
        "name": study.name,
        "created": study.created,
        "consent": study.consent,
        "instructions": study.instructions,
        "questions": [question(q) for q in study.questions],
        "clips": [dataclasses.asdict(c) | {"media": c.media} for c in study.clips],
    }


def study_from_dict(data) -> Study:
    """Parse and validate a ``study.json`` document.

    Raises
    ------
    ValueError
        A wrong schema, a missing or malformed field.
    """
    if not isinstance(data, dict) or data.get("schema") != STUDY_SCHEMA:
        raise ValueError(f"not a videoloop study (schema must be {STUDY_SCHEMA!r})")
    if data.get("schema_version") != STUDY_SCHEMA_VERSION:
        raise ValueError(f"unsupported schema_version {data.get('schema_version')!r} (this is 1)")
    try:
        questions = tuple(
            Question(
                id=q["id"],
                kind=q["kind"],
                left=q.get("left", ""),
                right=q.get("right", ""),
                steps=q.get("steps", 5),
                description=q.get("description", ""),
                options=tuple(q.get("options", ())),
            )
            for q in data["questions"]
        )
        fields = {f.name for f in dataclasses.fields(Clip)}
        clips = []
        for c in data["clips"]:
            clip = Clip(**{k: v for k, v in c.items() if k in fields})
            check_slug(clip.id, name="clip id")
            check_slug(clip.intended, name=f"clip {clip.id}: intended")
            if not re.fullmatch(r"[0-9a-f]{8,32}", clip.key):
                raise ValueError(f"clip {clip.id}: key must be 8-32 hex digits, got {clip.key!r}")
            clips.append(clip)
        version = data.get("study_version", 1)
        if not isinstance(version, int) or version < 1:
            raise ValueError(f"study_version must be a whole number >= 1, got {version!r}")
        return Study(
            name=str(data["name"]),
            questions=questions,
            clips=tuple(clips),
            study_version=version,
            consent=str(data.get("consent", "")),
            instructions=str(data.get("instructions", "")),
            created=str(data.get("created", "")),
        )
    except (KeyError, TypeError) as err:
        raise ValueError(f"malformed study: missing or wrong field {err}") from None


def load_study(folder) -> Study:
    """Read ``folder/study.json``.

    Raises
    ------
    InputUnreadable
        No study there, or a damaged ``study.json``.
    """
    path = Path(folder) / STUDY_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputUnreadable(
            folder, "not a study folder (no study.json); make one with `survey create`"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputUnreadable(path, f"cannot read the study ({err})") from None
    try:
        return study_from_dict(data)
    except ValueError as err:
        raise InputUnreadable(path, str(err)) from None
