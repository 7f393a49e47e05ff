"""videoloop survey: the study definition, the analyses on known answers, the store and the CLI."""

from __future__ import annotations

import csv
import json
import sqlite3

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("starlette")
pytest.importorskip("sklearn")

from videoloop.cli import cli  # noqa: E402
from videoloop.survey import (  # noqa: E402
    PAPER_SCALES,
    AnalysisConfig,
    Clip,
    Question,
    Study,
    analyse,
    answers_csv,
    forced_choice,
    paper_scales,
    parse_clip_spec,
)
from videoloop.survey.analysis import holm  # noqa: E402
from videoloop.survey.store import AnswerStore, StudyMismatch  # noqa: E402


def _clip(cid, intended="neutral", source=None, n=0):
    return Clip(cid, f"{n:02d}" + "ab" * 4, f"{cid}.bvh", "bvh", intended, source)


@pytest.fixture(scope="module")
def known():
    """Two scales, a neutral walk, its sad modification and an acted happy walk; three participants."""
    qs = (
        Question("sad-happy", "bipolar", left="sad", right="happy"),
        Question("weak-strong", "bipolar", left="weak", right="strong"),
    )
    study = Study(
        "known",
        qs + (forced_choice(("sad", "happy", "neutral")),),
        (_clip("n", n=1), _clip("s", "sad", "n", n=2), _clip("h", "happy", n=3)),
    )
    # participant: clip -> (sad-happy, weak-strong, choice index)
    table = {
        "p1": {"n": (0, 1, 2), "s": (-2, -1, 0), "h": (2, 0, 1)},
        "p2": {"n": (1, 0, 2), "s": (-1, 0, 0), "h": (1, 2, 0)},
        "p3": {"n": (-1, 0, 1), "s": (-2, -2, 2), "h": (2, 1, 1)},
    }
    answers = [
        (p, c, q, float(v), "t")
        for p, row in table.items()
        for c, vals in row.items()
        for q, v in zip(("sad-happy", "weak-strong", "characteristic"), vals)
    ]
    return study, answers


def test_confusion_matrix_equals_hand_computed(known):
    study, answers = known
    r = analyse(study, answers, config=AnalysisConfig(n_boot=200, seed=1))
    c = r.confusion
    assert c.rows == ("sad", "happy", "weak", "strong")
    assert c.cols == ("neutral: n", "happy", "sad (modified)")  # originals first, neutral its own column
    # by hand: sad score = max(0, -v); neutral clip sad-happy answers 0, 1, -1 -> sad 0,0,1 -> 1/3
    expected = np.array(
        [
            [1 / 3, 0.0, 5 / 3],  # sad: n (0,0,1), h (0,0,0), s (2,1,2)
            [1 / 3, 5 / 3, 0.0],  # happy: n (0,1,0), h (2,1,2), s 0
            [0.0, 0.0, 1.0],  # weak: n (0,0,0), h (0,0,0), s (1,0,2)
            [1 / 3, 1.0, 0.0],  # strong: n (1,0,0), h (0,2,1), s 0
        ]
    )
    np.testing.assert_allclose(c.mean, expected, atol=1e-12)
    assert c.n.tolist() == [3, 3, 3]
    assert c.marked.tolist() == [[False, False, True], [False, True, False], [False] * 3, [False] * 3]
    assert np.all(c.low <= c.mean + 1e-12) and np.all(c.mean <= c.high + 1e-12)


def test_differences_and_paired_test_equal_hand_computed(known):
    study, answers = known
    d = analyse(study, answers, config=AnalysisConfig(n_boot=200)).differences
    assert d.cols == ("s (sad)",)
    # sad: s - n per participant = (2-0, 1-0, 2-1) = (2, 1, 1) -> 4/3; happy: (0-0, 0-1, 0-0) -> -1/3
    np.testing.assert_allclose(d.mean[:, 0], [4 / 3, -1 / 3, 1.0, -1 / 3], atol=1e-12)
    assert d.n.tolist() == [3]
    # sad differences (2, 1, 1): tied magnitudes -> normal approximation; all positive so p < 0.25
    assert 0.05 < d.p[0, 0] < 0.25
    np.testing.assert_allclose(d.p_holm[:, 0], holm(d.p[:, 0]))


def test_report_files_hold_the_hand_computed_numbers(known, tmp_path):
    from videoloop.survey import write_report

    study, answers = known
    out = write_report(study, analyse(study, answers, config=AnalysisConfig(n_boot=100)), tmp_path / "r")
    rows = list(csv.reader((out / "confusion.csv").read_text().splitlines()))
    assert rows[0] == ["description", "neutral: n", "happy", "sad (modified)"]
    assert rows[1] == ["sad", "0.3333", "0.0000", "1.6667"] and rows[4] == [
        "strong",
        "0.3333",
        "1.0000",
        "0.0000",
    ]
    diff = {
        (r["description"], r["modified"]): r
        for r in csv.DictReader((out / "differences.csv").read_text().splitlines())
    }
    assert (
        diff[("sad", "s (sad)")]["mean_difference"] == "1.3333"
        and diff[("sad", "s (sad)")]["n_participants"] == "3"
    )
    rec = list(csv.DictReader((out / "recognition-characteristic.csv").read_text().splitlines()))
    assert [r["recognition_rate"] for r in rec] == ["0.6667"] * 3
    rep = json.loads((out / "report.json").read_text())
    assert rep["confusion"]["mean"][0] == [0.3333, 0.0, 1.6667] and rep["participants"] == 3
    from PIL import Image

    with Image.open(out / "confusion.png") as im:
        assert im.width > 300 and im.height > 200


def test_wilcoxon_exact_on_distinct_differences():
    from videoloop.survey.analysis import _wilcoxon

    # five positive distinct differences: exact two-sided p = 2 / 2**5
    assert _wilcoxon(np.array([1.0, 2.0, 3.0, 4.0, 5.0])) == pytest.approx(2 / 32)
    assert _wilcoxon(np.zeros(4)) == 1.0
    assert np.isnan(_wilcoxon(np.array([np.nan])))


def test_recognition_rates_equal_hand_computed(known):
    study, answers = known
    (rec,) = analyse(study, answers, config=AnalysisConfig(n_boot=300)).recognition
    assert rec.groups == ("neutral: n", "happy", "sad (modified)")
    assert rec.intended == ("neutral", "happy", "sad")
    # neutral chosen by p1, p2 (index 2) of 3; happy by p1, p3 of 3; sad by p1, p2 of 3
    np.testing.assert_allclose(rec.rate, [2 / 3, 2 / 3, 2 / 3])
    np.testing.assert_allclose(rec.shares[1], [1 / 3, 2 / 3, 0.0])
    from scipy.stats import binomtest

    assert rec.p_chance[0] == pytest.approx(binomtest(2, 3, 1 / 3, alternative="greater").pvalue)
    assert np.all((rec.low <= rec.rate) & (rec.rate <= rec.high))


def test_bootstrap_interval_collapses_when_participants_agree():
    study = Study("s", paper_scales()[:1], (_clip("a", "sad"),))
    answers = [(f"p{k}", "a", "sad-happy", -1.0) for k in range(6)]
    c = analyse(study, answers, config=AnalysisConfig(n_boot=100)).confusion
    assert c.low[0, 0] == c.high[0, 0] == c.mean[0, 0] == 1.0
    answers[0] = ("p0", "a", "sad-happy", -2.0)
    c = analyse(study, answers, config=AnalysisConfig(n_boot=400)).confusion
    assert c.low[0, 0] < c.mean[0, 0] < c.high[0, 0]
    assert c.low[0, 0] >= 1.0 and c.high[0, 0] <= 2.0


def test_factor_analysis_recovers_two_known_factors():
    # six scales from two latent factors: the first three load on f1, the last three on f2
    rng = np.random.default_rng(3)
    n = 400
    f = rng.normal(size=(n, 2))
    weights = np.array([[0.9, 0], [0.85, 0], [0.8, 0], [0, 0.9], [0, 0.85], [0, 0.8]])
    x = f @ weights.T + 0.35 * rng.normal(size=(n, 6))
    values = np.clip(np.round(x * 1.2), -2, 2)
    study = Study("fa", paper_scales(), tuple(_clip(f"c{k}", n=k) for k in range(n // 20)))
    answers = []
    for row in range(n):
        p, c = divmod(row, n // 20)
        answers += [(f"p{p}", f"c{c}", q.id, values[row, k]) for k, q in enumerate(study.questions)]
    fr = analyse(study, answers, config=AnalysisConfig(n_boot=0)).factors
    assert fr.note == "" and fr.loadings.shape == (6, 2)
    L = np.abs(fr.loadings)
    first = int(np.argmax(L[:3].sum(axis=0)))
    assert np.all(L[:3, first] > 0.6) and np.all(L[3:, first] < 0.3)
    assert np.all(L[3:, 1 - first] > 0.6) and np.all(L[:3, 1 - first] < 0.3)
    # sad-happy and tired-excited go together: sad with tired, happy with excited
    pairs = {(a, b) for a, b, _ in fr.redundant}
    assert ("happy", "excited") in pairs and ("sad", "tired") in pairs
    assert ("happy", "strong") not in pairs


def test_factor_analysis_says_why_not_with_too_few_answers(known):
    study, answers = known
    fr = analyse(study, answers, config=AnalysisConfig(n_boot=0)).factors
    assert fr.loadings is None and "too few" in fr.note


def test_holm():
    np.testing.assert_allclose(holm(np.array([0.01, np.nan, 0.04, 0.03])), [0.03, np.nan, 0.06, 0.06])


def test_question_values_are_checked():
    q = paper_scales()[0]
    assert q.check_value("-2") == -2.0 and q.check_value("2") == 2.0
    for bad in ("3", "-3", "1.5", "abc", "nan", "", "1e9"):
        with pytest.raises(ValueError):
            q.check_value(bad)
    s = Question("happy-slider", "slider", description="happy")
    assert s.check_value("100") == 100.0
    with pytest.raises(ValueError):
        s.check_value("101")
    c = forced_choice(("a", "b"))
    with pytest.raises(ValueError):
        c.check_value("2")


def test_study_validation():
    with pytest.raises(ValueError, match="source"):
        Study("x", paper_scales(), (_clip("a", "sad", "zzz"),))
    with pytest.raises(ValueError, match="unique"):
        Study("x", paper_scales(), (_clip("a"), _clip("a")))
    with pytest.raises(ValueError, match="poles"):
        Question("x", "bipolar", left="a", right="a")
    with pytest.raises(ValueError, match="odd"):
        Question("x", "bipolar", left="a", right="b", steps=4)


def test_clip_spec_parsing():
    assert parse_clip_spec("library:walker-on-a-green-screen").path == "library:walker-on-a-green-screen"
    s = parse_clip_spec("library:x:intended=sad,source=neutral.bvh,id=x2")
    assert (s.path, s.intended, s.source, s.id) == ("library:x", "sad", "neutral.bvh", "x2")
    with pytest.raises(ValueError, match="unknown option"):
        parse_clip_spec("a.bvh:colour=red")
    with pytest.raises(ValueError, match="intended"):
        parse_clip_spec("a.bvh:intended=<b>")


def test_store_commits_each_answer_once_and_refuses_another_study(tmp_path):
    db = tmp_path / "a.sqlite"
    store = AnswerStore(str(db), study_digest="d1", study_name="s")
    store.start("tok" * 6, ["a", "b"])
    assert store.submit("tok" * 6, "a", {"q": 1.0}, n_clips=2) is False
    assert store.submit("tok" * 6, "a", {"q": -1.0}, n_clips=2) is False  # a resubmission replaces
    assert store.submit("tok" * 6, "b", {"q": 2.0}, n_clips=2) is True
    store.close()
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    rows = con.execute("SELECT clip, question, value FROM answers ORDER BY clip").fetchall()
    assert rows == [("a", "q", -1.0), ("b", "q", 2.0)]
    assert con.execute("SELECT finished_at IS NOT NULL FROM participants").fetchone()[0] == 1
    con.close()
    with pytest.raises(StudyMismatch):
        AnswerStore(str(db), study_digest="other", study_name="s")


def test_answers_csv_labels(known):
    study, answers = known
    rows = list(csv.DictReader(answers_csv(study, answers).splitlines()))
    assert len(rows) == len(answers)
    row = next(
        r for r in rows if r["participant"] == "p1" and r["clip"] == "s" and r["question"] == "sad-happy"
    )
    assert (row["intended"], row["source"], row["value"], row["label"]) == ("sad", "n", "-2", "sad 2")
    row = next(
        r for r in rows if r["participant"] == "p3" and r["clip"] == "s" and r["question"] == "characteristic"
    )
    assert row["label"] == "neutral"


# ---------------------------------------------------------------- the command line


@pytest.fixture(scope="module")
def bvh_clips(tmp_path_factory):
    from videoloop.mocap import write_bvh
    from videoloop.mocap.synth import synthetic_walk

    root = tmp_path_factory.mktemp("survey_bvh")
    write_bvh(synthetic_walk(n_strides=1, stride_frames=24).motion, root / "neutral.bvh")
    write_bvh(
        synthetic_walk(n_strides=1, stride_frames=30, lean_deg=18, head_deg=20).motion, root / "sad.bvh"
    )
    return root


@pytest.fixture(scope="module")
def cli_study(bvh_clips):
    study = bvh_clips / "study1"
    consent = bvh_clips / "consent.txt"
    consent.write_text("  We ask <b>nothing</b> personal.\n")
    result = CliRunner().invoke(
        cli,
        [
            "survey",
            "create",
            str(study),
            "--title",
            "<script>alert(1)</script> walks",
            "--clip",
            str(bvh_clips / "neutral.bvh"),
            "--clip",
            f"{bvh_clips / 'sad.bvh'}:intended=sad,source=neutral.bvh",
            "--size",
            "160x120",
            "--choice",
            "sad,happy,neutral",
            "--consent",
            str(consent),
        ],
        catch_exceptions=False,
    )
    assert result.exit_code == 0, result.output
    return study


def test_create_writes_media_and_study(cli_study):
    import av

    data = json.loads((cli_study / "study.json").read_text())
    assert data["schema"] == "videoloop.survey.study" and data["study_version"] == 1
    assert data["consent"] == "We ask <b>nothing</b> personal."
    assert [q["id"] for q in data["questions"]][:6] == [f"{a}-{b}" for a, b in PAPER_SCALES]
    assert len(data["questions"]) == 7 and data["questions"][-1]["kind"] == "choice"
    neutral, sad = data["clips"]
    assert (sad["intended"], sad["source"], neutral["intended"]) == ("sad", "neutral", "neutral")
    for clip in data["clips"]:
        assert clip["key"] not in ("neutral", "sad") and "sad" not in clip["media"]["mp4"]
        for kind, codec in (("mp4", "h264"), ("webm", "vp9")):
            with av.open(str(cli_study / clip["media"][kind])) as f:
                s = f.streams.video[0]
                assert s.codec_context.name == codec and (s.width, s.height) == (160, 120)
                assert sum(1 for _ in f.decode(s)) == clip["frames"]
    assert (cli_study / ".admin_token").stat().st_mode & 0o077 == 0


def test_rendered_figures_share_one_scale(cli_study):
    import av

    def figure_height(path):
        with av.open(str(path)) as f:
            frame = next(f.decode(video=0)).to_ndarray(format="rgb24").astype(int)
        bg = frame[0, 0]
        rows = np.flatnonzero((np.abs(frame - bg).sum(axis=2) > 40).any(axis=1))
        return rows[-1] - rows[0]

    data = json.loads((cli_study / "study.json").read_text())
    h = [figure_height(cli_study / c["media"]["mp4"]) for c in data["clips"]]
    assert h[0] > 40 and abs(h[0] - h[1]) <= 0.25 * h[0]  # the stooped walk is a little shorter, not rescaled


@pytest.mark.parametrize(
    "args, code, text",
    [
        (["--clip", "missing.bvh"], 4, "no such file"),
        (["--clip", "x.bvh:colour=red"], 2, "unknown option"),
    ],
)
def test_create_bad_input_is_one_line(tmp_path, args, code, text):
    from videoloop.cli import main

    with pytest.raises(SystemExit) as exc, _cwd(tmp_path):
        main(["survey", "create", str(tmp_path / "s"), *args])
    assert exc.value.code == code
    assert not (tmp_path / "s").exists()


def test_create_unknown_source_and_existing_folder(bvh_clips, cli_study, capsys):
    from videoloop.cli import main

    with pytest.raises(SystemExit) as exc:
        main(
            [
                "survey",
                "create",
                str(bvh_clips / "s2"),
                "--clip",
                f"{bvh_clips / 'sad.bvh'}:source=nothing.bvh",
            ]
        )
    assert exc.value.code == 2 and "nothing.bvh" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["survey", "create", str(cli_study), "--clip", str(bvh_clips / "sad.bvh")])
    err = capsys.readouterr().err
    assert exc.value.code == 6 and "--force" in err and len(err.strip().splitlines()) == 1


def test_report_and_export_from_the_cli(cli_study, tmp_path, capsys):
    from videoloop.cli import main
    from videoloop.survey import load_study, open_store

    study = load_study(cli_study)
    db = tmp_path / "answers.sqlite"
    store = open_store(db, study=study, folder=cli_study)
    rng = np.random.default_rng(0)
    for p in range(8):
        token = f"participant{p:08d}"
        store.start(token, [c.id for c in study.clips])
        for c in study.clips:
            values = {q.id: float(rng.integers(q.bounds[0], q.bounds[1] + 1)) for q in study.questions}
            store.submit(token, c.id, values, n_clips=2)
    store.close()
    out = tmp_path / "rep"
    with pytest.raises(SystemExit) as exc:
        main(
            ["survey", "report", str(cli_study), "--database", str(db), "-o", str(out), "--bootstrap", "100"]
        )
    assert exc.value.code == 0
    names = {p.name for p in out.iterdir()}
    assert {
        "index.html",
        "confusion.png",
        "confusion.csv",
        "differences.png",
        "differences.csv",
        "report.json",
    } <= names
    assert {"correlations.png", "factors.png", "loadings.csv", "recognition-characteristic.csv"} <= names
    rep = json.loads((out / "report.json").read_text())
    assert rep["participants"] == 8 and rep["answers"] == 8 * 2 * 7
    html = (out / "index.html").read_text()
    assert "<script>alert(1)</script>" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    with pytest.raises(SystemExit) as exc:  # exists: refused without --force
        main(["survey", "report", str(cli_study), "--database", str(db), "-o", str(out)])
    assert exc.value.code == 6
    csv_path = tmp_path / "answers.csv"
    with pytest.raises(SystemExit) as exc:
        main(["survey", "export", str(cli_study), "--database", str(db), "--csv", str(csv_path)])
    assert exc.value.code == 0
    rows = list(csv.DictReader(csv_path.read_text().splitlines()))
    assert len(rows) == 8 * 2 * 7
    with pytest.raises(SystemExit) as exc:
        main(["survey", "export", str(cli_study), "--database", str(db), "--csv", str(csv_path)])
    assert exc.value.code == 6
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:  # no answers yet in the study's own database
        main(["survey", "report", str(cli_study), "-o", str(tmp_path / "r2")])
    assert exc.value.code == 4 and "serve the study first" in capsys.readouterr().err


def _cwd(path):
    import contextlib
    import os

    @contextlib.contextmanager
    def cm():
        old = os.getcwd()
        os.chdir(path)
        try:
            yield
        finally:
            os.chdir(old)

    return cm()


REPO = __import__("pathlib").Path(__file__).resolve().parents[1]
BANDAI = REPO / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"


def test_library_loop_is_used_as_it_is_and_mocap_entry_rendered(tmp_path):
    import av

    from videoloop.library import Library
    from videoloop.survey import CreateConfig, create_study
    from videoloop.survey.create import ClipSpec

    lib = REPO / "library"
    entry = Library(lib).get("walker-on-a-green-screen")
    specs = [ClipSpec("library:walker-on-a-green-screen"), ClipSpec("library:procedural-walk-bvh", "neutral")]
    study = create_study(
        tmp_path / "s", specs, config=CreateConfig(name="lib", width=96, height=72, library=lib)
    )
    loop, walk = study.clips
    assert (loop.kind, loop.loop, walk.kind, walk.loop) == ("video", True, "bvh", False)
    assert (tmp_path / "s" / loop.media["mp4"]).read_bytes() == entry.file("movie").read_bytes()
    with av.open(str(entry.file("movie"))) as f:
        n = sum(1 for _ in f.decode(video=0))
    with av.open(str(tmp_path / "s" / loop.media["webm"])) as f:
        assert sum(1 for _ in f.decode(video=0)) == n == loop.frames
    with av.open(str(tmp_path / "s" / walk.media["webm"])) as f:
        assert f.streams.video[0].width == 96


@pytest.mark.skipif(not BANDAI.is_dir(), reason="Bandai Namco walks not present in ../shared/data")
def test_real_bandai_walks_as_stimuli(tmp_path):
    import av

    from videoloop.cli import main

    normal, sad = BANDAI / "dataset-1_walk_normal_001.bvh", BANDAI / "dataset-1_walk_sad_001.bvh"
    with pytest.raises(SystemExit) as exc:
        main(["survey", "create", str(tmp_path / "s"), "-q", "--camera", "follow", "--size", "160x120",
              "--clip", str(normal), "--clip", f"{sad}:intended=sad,source={normal.name}"])  # fmt: skip
    assert exc.value.code == 0
    data = json.loads((tmp_path / "s" / "study.json").read_text())
    assert [c["frames"] for c in data["clips"]] == [195, 347]  # every frame of each take
    for clip in data["clips"]:
        with av.open(str(tmp_path / "s" / clip["media"]["mp4"])) as f:
            frames = [x.to_ndarray(format="rgb24").astype(int) for x in f.decode(video=0)]
        assert len(frames) == clip["frames"]
        for frame in frames[:: len(frames) // 4]:
            rows = np.flatnonzero((np.abs(frame - frame[0, 0]).sum(axis=2) > 60).any(axis=1))
            assert rows[-1] - rows[0] > 0.6 * 120  # a whole figure, drawn large by the follow camera


def test_values_accepted_exactly_on_the_scale():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    q = paper_scales()[0]

    @settings(derandomize=True, max_examples=100, deadline=None)
    @given(st.one_of(st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True)))
    def check(v):
        ok = float(v) == float(v) and abs(float(v)) != float("inf") and float(v) == int(v) and -2 <= v <= 2
        if ok:
            assert q.check_value(str(v)) == float(v)
        else:
            with pytest.raises(ValueError):
                q.check_value(str(v))

    check()


def test_analysis_does_not_depend_on_participant_names_or_answer_order(known):
    study, answers = known
    renamed = [("z" + a[0][::-1], *a[1:]) for a in reversed(answers)]
    a = analyse(study, answers, config=AnalysisConfig(n_boot=0))
    b = analyse(study, renamed, config=AnalysisConfig(n_boot=0))
    np.testing.assert_array_equal(a.confusion.mean, b.confusion.mean)
    np.testing.assert_array_equal(a.differences.mean, b.differences.mean)
    np.testing.assert_array_equal(a.differences.p, b.differences.p)
    np.testing.assert_array_equal(a.recognition[0].rate, b.recognition[0].rate)
