"""``survey export``: every answer as one CSV row."""

from __future__ import annotations

import csv
import io

from ..fsutil import atomic_file

__all__ = ["ANSWER_COLUMNS", "answers_csv", "write_answers_csv"]

ANSWER_COLUMNS = (
    "participant",
    "clip",
    "intended",
    "source",
    "question",
    "kind",
    "value",
    "label",
    "answered_at",
)


def _label(question, value: float) -> str:
    if question.kind == "choice":
        k = int(value)
        return question.options[k] if 0 <= k < len(question.options) else ""
    if question.kind == "bipolar":
        if value == 0:
            return "middle"
        return f"{question.left if value < 0 else question.right} {abs(int(value))}"
    return f"{question.description} {value:g}/100"


def answers_csv(study, answers) -> str:
    """The answers as CSV text (``ANSWER_COLUMNS``; rows sorted by participant, clip, question).

    Examples
    --------
    >>> from videoloop.survey.study import Study, Clip, paper_scales
    >>> study = Study("s", paper_scales()[:1], (Clip("a", "00000000aa", "a.bvh", "bvh", "sad"),))
    >>> print(answers_csv(study, [("p1", "a", "sad-happy", -2.0, "2026-01-01T00:00:00")]).splitlines()[1])
    p1,a,sad,,sad-happy,bipolar,-2,sad 2,2026-01-01T00:00:00
    """
    clips = {c.id: c for c in study.clips}
    questions = {q.id: q for q in study.questions}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(ANSWER_COLUMNS)
    for token, clip, question, value, answered_at in answers:
        c, q = clips.get(clip), questions.get(question)
        if c is None or q is None:
            continue
        value = float(value)
        w.writerow(
            [
                token,
                clip,
                c.intended,
                c.source or "",
                question,
                q.kind,
                f"{value:g}",
                _label(q, value),
                answered_at,
            ]
        )
    return buf.getvalue()


def write_answers_csv(study, answers, dest, *, force: bool = False):
    """Write :func:`answers_csv` to ``dest`` (atomically; refused if it exists without ``force``)."""
    with atomic_file(dest, force=force) as tmp:
        tmp.write_text(answers_csv(study, answers), encoding="utf-8")
    return dest
