"""Perceptual studies of styled motions: a questionnaire server and the papers' analyses.

``create_study`` makes a study folder (stimuli encoded for the browser, ``study.json``),
``make_app`` serves it (Starlette; answers in SQLite WAL or PostgreSQL), ``analyse`` and
``write_report`` do Lehtonen & Takala's and Angare & De Martino's analyses with bootstrap
intervals and paired tests, ``write_answers_csv`` exports every answer.

The server's and the factor analysis' libraries (starlette, uvicorn, jinja2, scikit-learn,
psycopg) are the optional extra ``videoloop[survey]``; they are imported only when used.
"""

from .analysis import AnalysisConfig, Matrix, SurveyResult, analyse
from .create import ClipSpec, CreateConfig, create_study, parse_clip_spec
from .export import answers_csv, write_answers_csv
from .report import write_report
from .server import make_app as _make_app
from .store import AnswerStore, open_store
from .study import (
    ANGARE_CHOICES,
    PAPER_SCALES,
    Clip,
    Question,
    Study,
    forced_choice,
    load_study,
    paper_scales,
    sliders,
)

__all__ = [
    "Study",
    "Question",
    "Clip",
    "PAPER_SCALES",
    "ANGARE_CHOICES",
    "paper_scales",
    "sliders",
    "forced_choice",
    "load_study",
    "ClipSpec",
    "CreateConfig",
    "parse_clip_spec",
    "create_study",
    "AnswerStore",
    "open_store",
    "AnalysisConfig",
    "Matrix",
    "SurveyResult",
    "analyse",
    "write_report",
    "answers_csv",
    "write_answers_csv",
    "make_app",
]


def make_app(folder, *, database=None):
    """The questionnaire's ASGI app (see :func:`videoloop.survey.server.make_app`)."""

    return _make_app(folder, database=database)
