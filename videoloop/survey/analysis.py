"""The papers' analyses of a study's answers, with confidence intervals and tests.

Scores (Lehtonen & Takala, Fig. 5): a bipolar answer ``v`` on a scale
``left .. right`` of ``2h + 1`` steps scores ``left`` with ``2 max(0, -v) / h``
and ``right`` with ``2 max(0, v) / h``; a slider ``0..100`` scores its
description ``2 v / 100``. Each description's score is thus 0-2.

- **Confusion matrix**: rows are the descriptions, columns the intended styles
  (originals by style; modified clips as ``style (modified)``; each neutral
  original its own column ``neutral: <clip>``); a cell is the mean score
  over every answer to the column's clips.
- **Difference of scores** (Fig. 6): per modified clip, the mean over
  participants who saw both of (score of the modified clip - score of its
  source), with a Wilcoxon signed-rank test of each difference and Holm's
  correction over the table.
- **Factor analysis** (Fig. 8): maximum likelihood, two factors, varimax, over
  the rated items (one row per participant and clip); and the items'
  correlations, with the pairs of descriptions that go together.
- **Recognition rates** (Angare & De Martino, Table 1): the share of
  forced-choice answers naming the intended style, with an exact binomial test
  against chance.

Every mean carries a percentile bootstrap interval over participants (whole
participants are resampled, so their answers stay together).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

__all__ = [
    "AnalysisConfig",
    "Matrix",
    "FactorResult",
    "Recognition",
    "SurveyResult",
    "analyse",
    "answer_arrays",
]


@dataclasses.dataclass(frozen=True)
class AnalysisConfig:
    """Settings of :func:`analyse`.

    Parameters
    ----------
    n_boot : int
        Bootstrap resamples of the participants (0: no intervals).
    ci : float
        Coverage of the intervals.
    seed : int
        Seed of the resampling (results are reproducible).
    n_factors : int
        Common factors (the paper's two).
    rotation : {'varimax', 'quartimax', None}
    redundant_r : float
        ``|r|`` from which two items are listed as redundant.
    alpha : float
        Level at which a (Holm-corrected) difference is marked.
    """

    n_boot: int = 2000
    ci: float = 0.95
    seed: int = 0
    n_factors: int = 2
    rotation: str | None = "varimax"
    redundant_r: float = 0.6
    alpha: float = 0.05

    def __post_init__(self):
        if self.n_boot < 0:
            raise ValueError(f"n_boot: must be >= 0, got {self.n_boot!r}")
        if not 0 < self.ci < 1:
            raise ValueError(f"ci: must be in (0, 1), got {self.ci!r}")
        if self.n_factors < 1:
            raise ValueError(f"n_factors: must be >= 1, got {self.n_factors!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class Matrix:
    """A table of means with intervals.

    Attributes
    ----------
    rows, cols : tuple of str
    mean, low, high : (R, C) ndarray of float64
        NaN where there is no answer (no interval without resampling).
    n : (C,) ndarray of int
        Answers (confusion) or participants (differences) behind each column.
    marked : (R, C) ndarray of bool
        The intended style's cell.
    p, p_holm : (R, C) ndarray of float64 or None
        The paired test's p-values, raw and Holm-corrected (differences only).
    """

    rows: tuple
    cols: tuple
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n: np.ndarray
    marked: np.ndarray
    p: np.ndarray | None = None
    p_holm: np.ndarray | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class FactorResult:
    """Maximum-likelihood common factors of the rated items.

    Attributes
    ----------
    items : tuple of str
    loadings : (I, F) ndarray of float64
    uniquenesses : (I,) ndarray of float64
    poles : tuple of (str, str)
        Each item's left and right description (a slider's left is ``''``).
    n : int
        Rows (answers) used.
    correlations : (I, I) ndarray of float64
    redundant : tuple of (str, str, float)
        Description pairs that go together (``|r| >= redundant_r``).
    note : str
        Why no factors were estimated ("" when they were).
    """

    items: tuple
    loadings: np.ndarray | None
    uniquenesses: np.ndarray | None
    poles: tuple
    n: int
    correlations: np.ndarray
    redundant: tuple
    note: str = ""


@dataclasses.dataclass(frozen=True, eq=False)
class Recognition:
    """Forced-choice answers to one question.

    Attributes
    ----------
    question : str
    options : tuple of str
    groups : tuple of str
        The intended styles (as the confusion matrix's columns).
    intended : tuple of str
        Each group's intended style.
    shares : (G, O) ndarray of float64
        Share of each group's answers naming each option.
    counts : (G,) ndarray of int
    rate, low, high : (G,) ndarray of float64
        Share naming the intended style (NaN when it is not an option) and its interval.
    p_chance : (G,) ndarray of float64
        Exact binomial test of ``rate`` against ``1 / len(options)`` (one-sided).
    """

    question: str
    options: tuple
    groups: tuple
    intended: tuple
    shares: np.ndarray
    counts: np.ndarray
    rate: np.ndarray
    low: np.ndarray
    high: np.ndarray
    p_chance: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class SurveyResult:
    """Everything :func:`analyse` found."""

    n_participants: int
    n_complete: int
    n_answers: int
    descriptions: tuple
    confusion: Matrix
    differences: Matrix | None
    factors: FactorResult | None
    recognition: tuple
    config: AnalysisConfig


def answer_arrays(study, answers):
    """The answers as one array per question.

    Parameters
    ----------
    study : Study
    answers : iterable of (token, clip, question, value, ...)

    Returns
    -------
    tokens : tuple of str
        Participants with at least one answer, sorted.
    values : dict of str -> (P, C) ndarray of float64
        Per question, NaN where not answered; columns in the study's clip order.
    """
    clip_index = {c.id: k for k, c in enumerate(study.clips)}
    known = {q.id for q in study.questions}
    rows = [a for a in answers if a[1] in clip_index and a[2] in known]
    tokens = tuple(sorted({a[0] for a in rows}))
    tok_index = {t: k for k, t in enumerate(tokens)}
    values = {q.id: np.full((len(tokens), len(study.clips)), np.nan) for q in study.questions}
    for token, clip, question, value, *_ in rows:
        values[question][tok_index[token], clip_index[clip]] = float(value)
    return tokens, values


def description_scores(study, values) -> dict:
    """Each description's 0-2 score, ``(P, C)`` arrays keyed by description."""
    scores = {}
    for q in study.questions:
        v = values[q.id]
        if q.kind == "bipolar":
            scores[q.left] = 2.0 * np.maximum(0.0, -v) / q.half
            scores[q.right] = 2.0 * np.maximum(0.0, v) / q.half
        elif q.kind == "slider":
            scores[q.descriptions()[0]] = 2.0 * v / 100.0
    return scores


def _groups(study):
    """Columns of the confusion matrix: (label, intended, clip indices), originals first."""
    labels: dict = {}
    for k, c in enumerate(study.clips):
        if c.source is None and c.intended == "neutral":
            label = f"neutral: {c.id}"
        else:
            label = c.intended if c.source is None else f"{c.intended} (modified)"
        labels.setdefault(label, (c.intended, c.source is not None, []))[2].append(k)
    ordered = sorted(labels.items(), key=lambda kv: kv[1][1])  # stable: originals, then modified
    return [(label, intended, tuple(idx)) for label, (intended, _, idx) in ordered]


def _boot_index(n: int, config: AnalysisConfig, rng) -> np.ndarray:
    return rng.integers(0, n, size=(config.n_boot, n)) if config.n_boot and n else np.zeros((0, n), int)


def _interval(samples: np.ndarray, ci: float) -> tuple:
    """Percentile interval over axis 0, NaN-aware; NaN when there are no samples."""
    if samples.shape[0] == 0:
        nan = np.full(samples.shape[1:], np.nan)
        return nan, nan
    q = (1 - ci) / 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns stay NaN
        return np.nanquantile(samples, q, axis=0), np.nanquantile(samples, 1 - q, axis=0)


def _ratio(num, den):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)


def confusion_matrix(study, scores, *, config: AnalysisConfig, rng) -> Matrix:
    """Mean score of each description (rows) in each intended-style group (columns)."""
    descs = tuple(scores)
    groups = _groups(study)
    S = np.stack([scores[d] for d in descs], axis=1)  # (P, D, C)
    answered = ~np.isnan(S[:, 0, :]) if descs else np.zeros((S.shape[0], S.shape[2]), bool)
    S0 = np.nan_to_num(S)
    sums = np.stack([S0[:, :, list(idx)].sum(axis=2) for _, _, idx in groups], axis=2)  # (P, D, G)
    counts = np.stack([answered[:, list(idx)].sum(axis=1) for _, _, idx in groups], axis=1)  # (P, G)
    mean = _ratio(sums.sum(axis=0), counts.sum(axis=0)[None, :])
    idx = _boot_index(S.shape[0], config, rng)
    boot = _ratio(sums[idx].sum(axis=1), counts[idx].sum(axis=1)[:, None, :])
    low, high = _interval(boot, config.ci)
    marked = np.array([[d == intended for _, intended, _ in groups] for d in descs], bool).reshape(
        len(descs), len(groups)
    )
    return Matrix(
        rows=descs,
        cols=tuple(g[0] for g in groups),
        mean=mean,
        low=low,
        high=high,
        n=counts.sum(axis=0).astype(int),
        marked=marked,
    )


def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of the finite p-values (NaN stays NaN).

    Examples
    --------
    >>> holm(np.array([0.01, 0.04, 0.03])).round(3).tolist()
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(p, np.float64)
    out = np.full(p.shape, np.nan)
    flat = p.ravel()
    ok = np.flatnonzero(~np.isnan(flat))
    order = ok[np.argsort(flat[ok], kind="stable")]
    m = len(order)
    adjusted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * flat[order]))
    res = out.ravel()
    res[order] = adjusted
    return res.reshape(p.shape)


def _wilcoxon(d: np.ndarray) -> float:
    from scipy.stats import wilcoxon

    d = d[~np.isnan(d)]
    if len(d) == 0:
        return np.nan
    if np.all(d == 0):
        return 1.0
    nz = np.abs(d[d != 0])
    # exact when it can be (few pairs, no tied magnitudes); else the normal form with scipy's tie
    # correction (scipy's 'auto' would run a permutation test here, seconds per cell)
    exact = len(nz) <= 50 and len(np.unique(nz)) == len(nz)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns that the normal form is rough for few pairs
        return float(wilcoxon(d, zero_method="wilcox", method="exact" if exact else "approx").pvalue)


def difference_matrix(study, scores, *, config: AnalysisConfig, rng) -> Matrix | None:
    """Mean paired difference (modified - source) of each description, per modified clip."""
    descs = tuple(scores)
    pairs = [(k, study.clips.index(study.clip(c.source))) for k, c in enumerate(study.clips) if c.source]
    if not pairs or not descs:
        return None
    S = np.stack([scores[d] for d in descs], axis=1)  # (P, D, C)
    D = np.stack([S[:, :, m] - S[:, :, s] for m, s in pairs], axis=2)  # (P, D, M), NaN unless both seen
    ok = ~np.isnan(D[:, 0, :])
    D0 = np.nan_to_num(D)
    mean = _ratio(D0.sum(axis=0), ok.sum(axis=0)[None, :])
    idx = _boot_index(S.shape[0], config, rng)
    boot = _ratio(D0[idx].sum(axis=1), ok[idx].sum(axis=1)[:, None, :])
    low, high = _interval(boot, config.ci)
    p = np.array([[_wilcoxon(D[:, r, m]) for m in range(len(pairs))] for r in range(len(descs))])
    cols = tuple(f"{study.clips[m].id} ({study.clips[m].intended})" for m, _ in pairs)
    marked = np.array([[d == study.clips[m].intended for m, _ in pairs] for d in descs], bool)
    return Matrix(descs, cols, mean, low, high, ok.sum(axis=0).astype(int), marked, p, holm(p))


def _items(study, values):
    items, poles, cols = [], [], []
    for q in study.questions:
        if q.kind == "bipolar":
            items.append(q.id)
            poles.append((q.left, q.right))
            cols.append(values[q.id].ravel())
        elif q.kind == "slider":
            items.append(q.id)
            poles.append(("", q.descriptions()[0]))
            cols.append(values[q.id].ravel())
    if not items:
        return (), (), np.zeros((0, 0))
    X = np.stack(cols, axis=1)
    return tuple(items), tuple(poles), X[~np.isnan(X).any(axis=1)]


def _redundant(items, poles, r, threshold) -> tuple:
    out = []
    for i in range(len(items)):
        for j in range(i + 1, len(items)):
            if np.isfinite(r[i, j]) and abs(r[i, j]) >= threshold:
                (a, b), (c, d) = poles[i], poles[j]
                same = [(b, d), (a, c)] if r[i, j] > 0 else [(b, c), (a, d)]
                for x, y in same:
                    if x and y:
                        out.append((x, y, float(r[i, j])))
    return tuple(out)


def factor_analysis(study, values, *, config: AnalysisConfig) -> FactorResult | None:
    """Two (``n_factors``) maximum-likelihood common factors of the rated items, and their correlations."""
    items, poles, X = _items(study, values)
    if not items:
        return None
    n = X.shape[0]
    sd = X.std(axis=0) if n else np.zeros(len(items))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.corrcoef(X, rowvar=False) if n > 1 else np.full((len(items), len(items)), np.nan)
    r = np.atleast_2d(r)
    redundant = _redundant(items, poles, r, config.redundant_r)
    note = ""
    if len(items) < config.n_factors + 2:
        note = f"{len(items)} rated items are too few for {config.n_factors} factors"
    elif n <= len(items) + 1:
        note = f"{n} complete answers are too few for factor analysis of {len(items)} items"
    elif np.any(sd == 0):
        flat = ", ".join(i for i, s in zip(items, sd) if s == 0)
        note = f"no variation in {flat}: factor analysis needs every item to vary"
    if note:
        return FactorResult(items, None, None, poles, n, r, redundant, note)
    from sklearn.decomposition import FactorAnalysis

    Z = (X - X.mean(axis=0)) / sd  # on the correlation scale, as Matlab's factoran
    fa = FactorAnalysis(n_components=config.n_factors, rotation=config.rotation, random_state=config.seed)
    try:
        fa.fit(Z)
    except (ValueError, np.linalg.LinAlgError) as err:
        return FactorResult(items, None, None, poles, n, r, redundant, f"factor analysis failed: {err}")
    loadings = np.asarray(fa.components_.T, np.float64)  # (I, F)
    loadings = loadings * np.where(loadings.sum(axis=0) < 0, -1.0, 1.0)  # a factor's sign is arbitrary
    return FactorResult(items, loadings, np.asarray(fa.noise_variance_, np.float64), poles, n, r, redundant)


def recognition(study, values, *, config: AnalysisConfig, rng) -> tuple:
    """Forced-choice shares and recognition rates per intended-style group."""
    from scipy.stats import binomtest

    groups = _groups(study)
    out = []
    for q in study.questions:
        if q.kind != "choice":
            continue
        V = values[q.id]  # (P, C) option index
        n_opt = len(q.options)
        onehot = np.stack([(V == o) for o in range(n_opt)], axis=2).astype(np.float64)  # (P, C, O)
        per = np.stack([onehot[:, list(idx)].sum(axis=1) for _, _, idx in groups], axis=1)  # (P, G, O)
        counts = per.sum(axis=2)  # (P, G)
        shares = _ratio(per.sum(axis=0), counts.sum(axis=0)[:, None])
        target = np.array([q.options.index(i) if i in q.options else -1 for _, i, _ in groups])
        hits = np.stack([per[:, g, t] if t >= 0 else np.zeros(len(V)) for g, t in enumerate(target)], axis=1)
        rate = np.where(target >= 0, _ratio(hits.sum(axis=0), counts.sum(axis=0)), np.nan)
        idx = _boot_index(len(V), config, rng)
        boot = _ratio(hits[idx].sum(axis=1), counts[idx].sum(axis=1))
        boot[:, target < 0] = np.nan
        low, high = _interval(boot, config.ci)
        p = np.array(
            [
                binomtest(int(h), int(c), 1.0 / n_opt, alternative="greater").pvalue
                if t >= 0 and c
                else np.nan
                for h, c, t in zip(hits.sum(axis=0), counts.sum(axis=0), target)
            ]
        )
        out.append(
            Recognition(
                q.id,
                q.options,
                tuple(g[0] for g in groups),
                tuple(g[1] for g in groups),
                shares,
                counts.sum(axis=0).astype(int),
                rate,
                low,
                high,
                p,
            )
        )
    return tuple(out)


def analyse(study, answers, *, config: AnalysisConfig = AnalysisConfig()) -> SurveyResult:
    """All the analyses of ``answers`` (rows ``(token, clip, question, value, ...)``).

    Examples
    --------
    >>> from videoloop.survey.study import Study, Clip, paper_scales
    >>> study = Study("s", paper_scales()[:1], (Clip("a", "00000000aa", "a.bvh", "bvh", "sad"),))
    >>> r = analyse(study, [("p1", "a", "sad-happy", -2), ("p2", "a", "sad-happy", -1)])
    >>> r.confusion.rows, r.confusion.cols, r.confusion.mean[:, 0].tolist()
    (('sad', 'happy'), ('sad',), [1.5, 0.0])
    """
    rng = np.random.default_rng(config.seed)
    tokens, values = answer_arrays(study, answers)
    scores = description_scores(study, values)
    answered = np.zeros((len(tokens), len(study.clips)), bool)
    for v in values.values():
        answered |= ~np.isnan(v)
    return SurveyResult(
        n_participants=len(tokens),
        n_complete=int(answered.all(axis=1).sum()) if len(tokens) else 0,
        n_answers=int(sum(int((~np.isnan(v)).sum()) for v in values.values())),
        descriptions=tuple(scores),
        confusion=confusion_matrix(study, scores, config=config, rng=rng),
        differences=difference_matrix(study, scores, config=config, rng=rng),
        factors=factor_analysis(study, values, config=config),
        recognition=recognition(study, values, config=config, rng=rng),
        config=config,
    )
