"""``videoloop survey``: perceptual studies of styled walks and loops."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import click

from ..errors import InputUnreadable
from ..fsutil import check_writable_target
from ..mocap.render import RenderConfig
from ..survey.analysis import AnalysisConfig, analyse
from ..survey.create import CreateConfig, create_study, parse_clip_spec
from ..survey.deps import require
from ..survey.export import answers_csv, write_answers_csv
from ..survey.report import report_json, write_report
from ..survey.server import ServeConfig, serve_study
from ..survey.store import open_store
from ..survey.study import ANGARE_CHOICES, Question, forced_choice, load_study, paper_scales, sliders
from .options import InputPath, force_option, json_option, quiet_option

__all__ = ["survey"]

_DB_HELP = "Answers database: a SQLite file or postgresql://user@host/db (default STUDY/answers.sqlite)."


@click.group(
    epilog="""\b
Examples:
  videoloop survey create study1 --clip neutral.bvh --clip sad.bvh:intended=sad,source=neutral.bvh
  videoloop survey serve study1
  videoloop survey report study1 -o study1-report/
  videoloop survey export study1 --csv answers.csv
"""
)
def survey() -> None:
    """Perceptual studies: a questionnaire server for styled motions, and the papers' analyses."""


def _size(ctx, param, value):
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", value)
    if not m or int(m.group(1)) < 16 or int(m.group(2)) < 16 or int(m.group(1)) % 2 or int(m.group(2)) % 2:
        raise click.BadParameter(f"{value!r} is not WIDTHxHEIGHT, both even and >= 16 (e.g. 480x360)")
    lo, hi = RenderConfig.SIZE_RANGE  # checked here, before any clip is read
    if not (lo <= int(m.group(1)) <= hi and lo <= int(m.group(2)) <= hi):
        raise click.BadParameter(f"{value!r}: width and height must be in {lo}..{hi}")
    return int(m.group(1)), int(m.group(2))


def _text(path: Path) -> str:

    try:
        text = path.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as err:
        raise InputUnreadable(path, f"cannot read the text ({err})") from None
    if not text:
        raise InputUnreadable(path, "is empty")
    return text


def _questions(scales: bool, use_sliders: bool, choice: str | None, questions_file: Path | None) -> tuple:

    if questions_file is not None:
        try:
            data = json.loads(questions_file.read_text(encoding="utf-8"))
            return tuple(
                Question(
                    id=q["id"],
                    kind=q["kind"],
                    left=q.get("left", ""),
                    right=q.get("right", ""),
                    steps=q.get("steps", 5),
                    description=q.get("description", ""),
                    options=tuple(q.get("options", ())),
                )
                for q in data
            )
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, TypeError, KeyError, ValueError) as err:
            raise InputUnreadable(questions_file, f"not a list of questions ({err})") from None
    out = list(paper_scales()) if scales else []
    if use_sliders:
        out += list(sliders())
    if choice:
        options = (
            ANGARE_CHOICES if choice == "angare" else [o.strip() for o in choice.split(",") if o.strip()]
        )
        out.append(forced_choice(options))
    if not out:
        raise click.UsageError(
            "no questions: keep the paper's scales, or add --sliders, --choice or --questions"
        )
    return tuple(out)


@survey.command(
    epilog="""\b
Examples:
  videoloop survey create study1 --clip neutral.bvh --clip sad_recipe.bvh:intended=sad \\
      --clip old_embed.bvh:intended=elderly,source=neutral.bvh
  videoloop survey create study2 --clip library:walker-on-a-green-screen --choice angare --no-scales
  videoloop survey create study3 --clip a.bvh --clip b.bvh:intended=sad,source=a.bvh --sliders
"""
)
@click.argument("study", type=click.Path(path_type=Path))
@click.option(
    "--clip",
    "clips",
    multiple=True,
    required=True,
    metavar="PATH[:intended=S,source=P,id=I]",
    help="A stimulus: a .bvh walk, a movie, or library:ENTRY_ID; its intended style and the clip it was "
    "modified from. Repeat for each clip.",
)
@click.option("--title", default=None, help="The study's name shown to participants (default: the folder's).")
@click.option(
    "--scales/--no-scales", default=True, show_default=True, help="The paper's six five-step scales."
)
@click.option("--sliders", "use_sliders", is_flag=True, help="Add a 'not X - X' slider per description.")
@click.option(
    "--choice", default=None, metavar="angare|A,B,...", help="Add a forced choice among these styles."
)
@click.option(
    "--questions",
    "questions_file",
    type=InputPath("file"),
    default=None,
    help="A JSON list of questions instead (kind bipolar/slider/choice, as in study.json).",
)
@click.option(
    "--size", default="480x360", callback=_size, show_default=True, help="Size of rendered BVH walks."
)
@click.option(
    "--camera",
    type=click.Choice(["fixed", "follow"]),
    default="fixed",
    show_default=True,
    help="BVH walks: a fixed view of the whole walk (the paper's), or following the hips (walking in place).",
)
@click.option(
    "--library", type=click.Path(path_type=Path), default=None, help="Library for library:ID clips."
)
@click.option(
    "--consent",
    "consent_file",
    type=InputPath("file"),
    default=None,
    help="A text file: the consent page's text.",
)
@click.option(
    "--instructions",
    "instructions_file",
    type=InputPath("file"),
    default=None,
    help="A text file: the instructions shown before the first clip.",
)
@force_option
@quiet_option
def create(
    study,
    clips,
    title,
    scales,
    use_sliders,
    choice,
    questions_file,
    size,
    camera,
    library,
    consent_file,
    instructions_file,
    force,
    quiet,
):
    """Make the study folder STUDY: the clips encoded for the browser (MP4 and WebM) and study.json."""

    try:
        specs = [parse_clip_spec(c) for c in clips]
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="--clip") from None
    questions = _questions(scales, use_sliders, choice, questions_file)
    name = title if title is not None else study.resolve().name
    try:
        texts = {
            key: _text(path)
            for key, path in (("consent", consent_file), ("instructions", instructions_file))
            if path
        }
        config = CreateConfig(
            name=name,
            questions=questions,
            width=size[0],
            height=size[1],
            camera=camera,
            library=library,
            **texts,
        )
        say = None if quiet else (lambda line: click.echo(line, err=True))
        made = create_study(study, specs, config=config, force=force, progress=say)
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    if not quiet:
        click.echo(f"wrote {study}/: {len(made.clips)} clips, {len(made.questions)} questions")
        click.echo(f"serve it with: videoloop survey serve {study}")


@survey.command(
    epilog="""\b
Examples:
  videoloop survey serve study1
  videoloop survey serve study1 --host 0.0.0.0 --port 8080
  videoloop survey serve study1 --database postgresql://survey@db.lab/survey
"""
)
@click.argument("study", type=InputPath("folder"))
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to listen on.")
@click.option(
    "--port", default=8000, type=click.IntRange(0, 65535), show_default=True, help="0: any free port."
)
@click.option("--database", default=None, help=_DB_HELP)
@click.option("--access-log", is_flag=True, help="Log every request on stderr.")
def serve(study, host, port, database, access_log):
    """Serve the questionnaire of STUDY; prints the participant URL and the admin URL with its token."""

    require("starlette", "uvicorn", "jinja2")
    if database and database.startswith(("postgresql://", "postgres://")):
        require("psycopg")

    def announce(urls: dict) -> None:
        click.echo(f"participants: {urls['participants']}")
        click.echo(f"admin:        {urls['admin']}")
        click.echo(f"answers:      {urls['database']}")
        sys.stdout.flush()

    config = ServeConfig(host=host, port=port, database=database, access_log=access_log)
    serve_study(study, config=config, announce=announce)


def _load(study, database):

    s = load_study(study)
    if database and database.startswith(("postgresql://", "postgres://")):
        require("psycopg")
    elif database is None and not (Path(study) / "answers.sqlite").exists():
        raise InputUnreadable(Path(study) / "answers.sqlite", "no answers yet (serve the study first)")
    store = open_store(database, study=s, folder=study)
    try:
        return s, store.answers()
    finally:
        store.close()


@survey.command(
    epilog="""\b
Examples:
  videoloop survey report study1 -o study1-report/
  videoloop survey report study1 -o r/ --bootstrap 5000 --seed 7 --force
"""
)
@click.argument("study", type=InputPath("folder"))
@click.option("-o", "--output", type=click.Path(path_type=Path), default=None, help="Default: STUDY/report.")
@click.option("--database", default=None, help=_DB_HELP)
@click.option(
    "--bootstrap", default=2000, type=click.IntRange(0, 100000), show_default=True, help="Resamples."
)
@click.option("--seed", default=0, type=int, show_default=True, help="Seed of the resampling.")
@force_option
@json_option
@quiet_option
def report(study, output, database, bootstrap, seed, force, as_json, quiet):
    """The papers' analyses of STUDY's answers: heat maps (PNG), tables (CSV), index.html, report.json."""

    require("jinja2", "sklearn")
    output = output or Path(study) / "report"
    check_writable_target(output, force=force)
    s, answers = _load(study, database)
    result = analyse(s, answers, config=AnalysisConfig(n_boot=bootstrap, seed=seed))
    write_report(s, result, output, force=force)
    if as_json:
        click.echo(json.dumps(report_json(s, result)))
    elif not quiet:
        click.echo(
            f"wrote {output}/: {result.n_participants} participants ({result.n_complete} complete), "
            f"{result.n_answers} answers"
        )


@survey.command(
    name="export",
    epilog="""\b
Examples:
  videoloop survey export study1 --csv answers.csv
  videoloop survey export study1 --csv - | head
""",
)
@click.argument("study", type=InputPath("folder"))
@click.option("--csv", "csv_path", required=True, help="Where to write the answers ('-': stdout).")
@click.option("--database", default=None, help=_DB_HELP)
@force_option
@quiet_option
def export_answers(study, csv_path, database, force, quiet):
    """Every answer of STUDY as one CSV row (participant, clip, intended, source, question, value, ...)."""

    s, answers = _load(study, database)
    if csv_path == "-":
        click.echo(answers_csv(s, answers), nl=False)
        return
    write_answers_csv(s, answers, Path(csv_path), force=force)
    if not quiet:
        click.echo(f"wrote {csv_path}: {len(answers)} answers")
