"""``survey report``: the analyses as heat-map PNGs, CSV tables, an HTML page and ``report.json``.

Files of the report folder:

====================  ==========================================================
``index.html``        every table with its intervals and the pictures
``confusion.png``     intended (columns) vs perceived (rows) styles, 0-2
``confusion.csv``     the matrix as in the paper (wide: one row per description)
``confusion_ci.csv``  long form: row, column, mean, low, high, n
``differences.*``     modified - source per description (when the study has pairs); the CSV adds the
                      Wilcoxon p and Holm's p
``factors.png``       the loadings plane; ``loadings.csv`` the loadings and uniquenesses
``correlations.png``  the rated items' correlations; ``correlations.csv``
``recognition*.csv``  forced-choice recognition rates and the shares of every option; PNG heat maps
``report.json``       all the numbers
====================  ==========================================================
"""

from __future__ import annotations

import base64
import csv
import io
import json
from pathlib import Path

import numpy as np

from ..fsutil import atomic_dir
from .analysis import SurveyResult
from .plots import heatmap_image, loadings_image

__all__ = ["report_images", "report_html", "report_json", "write_report"]


def _num(x, digits: int = 4):
    return None if x is None or not np.isfinite(x) else round(float(x), digits)


def report_images(result: SurveyResult) -> dict:
    """The report's pictures, ``name -> PIL image``."""
    c = result.confusion
    ci = f"95% bootstrap intervals over participants ({result.config.n_boot} resamples); outlined: intended"
    images = {
        "confusion.png": heatmap_image(
            c.mean,
            rows=c.rows,
            cols=c.cols,
            title=f"Perceived (rows) vs intended (columns): mean score 0-2, {result.n_participants} participants",
            vmin=0,
            vmax=2,
            marked=c.marked,
            low=c.low,
            high=c.high,
            note=ci,
        )
    }
    d = result.differences
    if d is not None:
        images["differences.png"] = heatmap_image(
            d.mean,
            rows=d.rows,
            cols=d.cols,
            title="Difference of scores, modified - source (max change 2)",
            vmin=-2,
            vmax=2,
            diverging=True,
            marked=d.marked,
            low=d.low,
            high=d.high,
            stars=d.p_holm < result.config.alpha,
            note=f"* Wilcoxon signed-rank, Holm-corrected p < {result.config.alpha:g}",
        )
    fr = result.factors
    if fr is not None:
        images["correlations.png"] = heatmap_image(
            fr.correlations,
            rows=fr.items,
            cols=fr.items,
            title=f"Correlations of the rated items ({fr.n} answers)",
            vmin=-1,
            vmax=1,
            diverging=True,
        )
        if fr.loadings is not None:
            images["factors.png"] = loadings_image(
                fr.loadings,
                fr.poles,
                title=f"ML factor loadings ({fr.loadings.shape[1]} factors, {fr.n} answers)",
            )
    for rec in result.recognition:
        images[f"recognition-{rec.question}.png"] = heatmap_image(
            rec.shares,
            rows=rec.groups,
            cols=rec.options,
            title=f"Forced choice '{rec.question}': share of answers per option",
            vmin=0,
            vmax=1,
            marked=np.array([[o == i for o in rec.options] for i in rec.intended], bool),
        )
    return images


def _matrix_json(m) -> dict:
    out = {
        "rows": list(m.rows),
        "cols": list(m.cols),
        "mean": [[_num(x) for x in row] for row in m.mean],
        "low": [[_num(x) for x in row] for row in m.low],
        "high": [[_num(x) for x in row] for row in m.high],
        "n": [int(x) for x in m.n],
        "marked": m.marked.tolist(),
    }
    if m.p is not None:
        out["p"] = [[_num(x, 6) for x in row] for row in m.p]
        out["p_holm"] = [[_num(x, 6) for x in row] for row in m.p_holm]
    return out


def report_json(study, result: SurveyResult) -> dict:
    """All the numbers of ``result`` as JSON-ready values."""
    fr = result.factors
    return {
        "schema": "videoloop.survey.report",
        "version": 1,
        "study": study.name,
        "study_version": study.study_version,
        "participants": result.n_participants,
        "complete_participants": result.n_complete,
        "answers": result.n_answers,
        "bootstrap": {"resamples": result.config.n_boot, "ci": result.config.ci, "seed": result.config.seed},
        "confusion": _matrix_json(result.confusion),
        "differences": None if result.differences is None else _matrix_json(result.differences),
        "factors": None
        if fr is None
        else {
            "items": list(fr.items),
            "n": fr.n,
            "loadings": None if fr.loadings is None else [[_num(x) for x in row] for row in fr.loadings],
            "uniquenesses": None if fr.uniquenesses is None else [_num(x) for x in fr.uniquenesses],
            "correlations": [[_num(x) for x in row] for row in fr.correlations],
            "redundant": [{"a": a, "b": b, "r": _num(r)} for a, b, r in fr.redundant],
            "note": fr.note,
        },
        "recognition": [
            {
                "question": r.question,
                "options": list(r.options),
                "groups": list(r.groups),
                "answers": [int(x) for x in r.counts],
                "rate": [_num(x) for x in r.rate],
                "low": [_num(x) for x in r.low],
                "high": [_num(x) for x in r.high],
                "p_chance": [_num(x, 6) for x in r.p_chance],
                "shares": [[_num(x) for x in row] for row in r.shares],
            }
            for r in result.recognition
        ],
    }


def _csv(rows) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _f(x) -> str:
    return "" if x is None or not np.isfinite(x) else f"{float(x):.4f}"


def report_csvs(result: SurveyResult) -> dict:
    """The report's tables, ``name -> CSV text``."""
    out = {}
    c = result.confusion
    out["confusion.csv"] = _csv(
        [["description", *c.cols]] + [[r, *map(_f, c.mean[i])] for i, r in enumerate(c.rows)]
    )
    long = [["description", "intended", "mean", "low", "high", "n_answers", "intended_cell"]]
    for i, r in enumerate(c.rows):
        for j, col in enumerate(c.cols):
            long.append(
                [
                    r,
                    col,
                    _f(c.mean[i, j]),
                    _f(c.low[i, j]),
                    _f(c.high[i, j]),
                    int(c.n[j]),
                    int(c.marked[i, j]),
                ]
            )
    out["confusion_ci.csv"] = _csv(long)
    d = result.differences
    if d is not None:
        rows = [
            [
                "description",
                "modified",
                "mean_difference",
                "low",
                "high",
                "n_participants",
                "p_wilcoxon",
                "p_holm",
            ]
        ]
        for i, r in enumerate(d.rows):
            for j, col in enumerate(d.cols):
                rows.append(
                    [
                        r,
                        col,
                        _f(d.mean[i, j]),
                        _f(d.low[i, j]),
                        _f(d.high[i, j]),
                        int(d.n[j]),
                        _f(d.p[i, j]),
                        _f(d.p_holm[i, j]),
                    ]
                )
        out["differences.csv"] = _csv(rows)
    fr = result.factors
    if fr is not None:
        out["correlations.csv"] = _csv(
            [["item", *fr.items]] + [[it, *map(_f, fr.correlations[i])] for i, it in enumerate(fr.items)]
        )
        if fr.loadings is not None:
            k = fr.loadings.shape[1]
            head = ["item", "left", "right", *[f"factor{f + 1}" for f in range(k)], "uniqueness"]
            out["loadings.csv"] = _csv(
                [head]
                + [
                    [it, *fr.poles[i], *map(_f, fr.loadings[i]), _f(fr.uniquenesses[i])]
                    for i, it in enumerate(fr.items)
                ]
            )
    for r in result.recognition:
        rows = [["intended", "answers", "recognition_rate", "low", "high", "p_vs_chance"]]
        rows += [
            [g, int(r.counts[k]), _f(r.rate[k]), _f(r.low[k]), _f(r.high[k]), _f(r.p_chance[k])]
            for k, g in enumerate(r.groups)
        ]
        out[f"recognition-{r.question}.csv"] = _csv(rows)
        out[f"recognition-{r.question}-shares.csv"] = _csv(
            [["intended", *r.options]] + [[g, *map(_f, r.shares[k])] for k, g in enumerate(r.groups)]
        )
    return out


def _png(image) -> bytes:
    buf = io.BytesIO()
    image.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def report_html(study, result: SurveyResult, *, inline: bool = False, images: dict | None = None) -> str:
    """The report page. ``inline``: pictures as data URIs (the server's live report); else file names."""
    from jinja2 import Environment, PackageLoader, select_autoescape

    env = Environment(
        loader=PackageLoader("videoloop.survey", "templates"), autoescape=select_autoescape(["html"])
    )
    images = report_images(result) if images is None else images
    if inline:
        src = {k: "data:image/png;base64," + base64.b64encode(_png(v)).decode() for k, v in images.items()}
    else:
        src = {k: k for k in images}
    return env.get_template("report.html").render(
        study=study,
        r=result,
        src=src,
        css="/static/survey.css" if inline else "survey.css",
        fmt=_f,
        clips=study.clips,
        np=np,
    )


def write_report(study, result: SurveyResult, dest, *, force: bool = False) -> Path:
    """Write the report folder ``dest`` (atomically; refused if it exists without ``force``)."""
    from importlib.resources import files

    images = report_images(result)
    with atomic_dir(dest, force=force) as tmp:
        for name, image in images.items():
            (tmp / name).write_bytes(_png(image))
        for name, text in report_csvs(result).items():
            (tmp / name).write_text(text, encoding="utf-8")
        (tmp / "report.json").write_text(json.dumps(report_json(study, result), indent=1) + "\n")
        (tmp / "survey.css").write_bytes(
            (files("videoloop.survey") / "templates" / "survey.css").read_bytes()
        )
        (tmp / "index.html").write_text(report_html(study, result, images=images), encoding="utf-8")
    return Path(dest)
