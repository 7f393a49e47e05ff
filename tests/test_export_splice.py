"""Splices that say when their seams are not good (exit 3) and write a report the other commands read."""

from __future__ import annotations

import json
import shutil
import subprocess

import click
import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from tests.conftest import SAMPLES, write_sequence
from videoloop.cli import main
from videoloop.export.run import LoopFrames, _splice_line
from videoloop.export.splice import (
    SpliceConfig,
    cross_distances,
    is_splice,
    loop_features,
    read_spliced,
    splice_loops,
)
from videoloop.report import load_report


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def _videoloop(args):
    """``videoloop`` as the console script runs it (errors -> one line + exit code)."""
    main(list(args))


def run(*args):
    return CliRunner().invoke(_videoloop, [str(a) for a in args], catch_exceptions=False)


def _figure(t, n, *, wobble=0.0, seed=0, h=90, w=60, g=84):
    """A pole with a hand circling once per cycle; ``wobble`` jitters it (a noisier take)."""
    f = np.zeros((h, w, 4), np.uint8)
    ph = 2 * np.pi * t / n
    jitter = np.random.default_rng(seed * 1000 + t).normal(0, wobble, 2) if wobble else (0, 0)
    cv2.line(f, (30, g - 70), (30, g - 1), (200, 80, 40, 255), 6)
    centre = (int(30 + 18 * np.cos(ph) + jitter[0]), int(g - 45 + 18 * np.sin(ph) + jitter[1]))
    cv2.circle(f, centre, 5, (40, 200, 90, 255), -1)
    return f


def test_seam_ratio_is_over_the_smoother_takes_step_and_verdict():
    n = 20
    a = LoopFrames(tuple(_figure(t, n) for t in range(n)), tuple(range(n)), 25.0, 84, 30)
    b = LoopFrames(
        tuple(_figure(t + 5, n, wobble=4, seed=1) for t in range(n)), tuple(range(n)), 25.0, 84, 30
    )
    sp = splice_loops(a, b, config=SpliceConfig(max_seam=1.5))
    fa, fb = loop_features(list(a.frames)), loop_features(list(b.frames))
    _, aa, bb = cross_distances(fa, fb)
    step_a = np.median(np.diagonal(np.roll(aa, -1, axis=1)))
    step_b = np.median(np.diagonal(np.roll(bb, -1, axis=1)))
    assert step_a < step_b  # B is the noisier take
    for seam in sp.seams:
        assert seam.seam_ratio == pytest.approx(seam.distance / step_a, rel=1e-5)
    strict = splice_loops(a, b, config=SpliceConfig(max_seam=0.01))
    assert sp.good is (sp.worst_seam_ratio <= 1.5)
    assert not strict.good and "over the threshold 0.01" in strict.verdict and "seam A" in strict.verdict
    assert strict.as_dict()["good"] is False and strict.as_dict()["verdict"] == strict.verdict


@pytest.fixture(scope="module")
def takes(tmp_path_factory):
    """The sample walk, a second take of it, and another person (dark clothes, another gait)."""
    from samples.synthetic import WalkerSpec, render_walker

    root = tmp_path_factory.mktemp("takes")
    clip = root / "walker.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    out = {}
    assert run("find", clip, "-o", root / "walk.loop", "-q").exit_code == 0
    out["walk"] = root / "walk.loop"
    for name, spec in (
        ("take2", WalkerSpec(n_frames=80, seed=7, figure_height_frac=0.5, start_x_frac=0.9)),
        ("other", WalkerSpec(n_frames=80, seed=3, clothes="dark", period_frames=32, stride_frac=1.0)),
    ):
        write_sequence(root / name, render_walker(spec).frames)
        res = run("find", root / name, "--fps", "25", "-o", root / f"{name}.loop", "-q")
        assert res.exit_code == 0, res.output
        out[name] = root / f"{name}.loop"
    return out


def test_good_splice_writes_a_report_export_and_composite_read(takes, tmp_path):
    spliced = tmp_path / "ab.loop"
    res = run("splice", takes["walk"], takes["take2"], "-o", spliced, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["good"] and doc["verdict"] == "" and doc["worst_seam_ratio"] <= 1.5
    report = load_report(spliced)
    assert is_splice(report) and report.loop.good and report.loop.length == doc["length"]
    assert report.source.total_frames == doc["length"]
    assert report.report.params["splice"]["seams"] == doc["seams"]
    assert (spliced / "loop.gif").is_file()
    loop = read_spliced(report)
    assert len(loop.frames) == doc["length"] and loop.source_frames[: len(doc["a_frames"])] == tuple(
        doc["a_frames"]
    )
    # export reads it (its frames are its own), and so do composite and splice
    res = run(
        "export", spliced, "--plate", "--movie", "--frames", "-o", tmp_path / "out", "--cell-height", "60"
    )
    assert res.exit_code == 0, res.output
    assert len(list((tmp_path / "out" / "frames").glob("loop.*.png"))) == doc["length"]
    assert (tmp_path / "out" / "plate.pdf").is_file()
    # the plate's frame line names each take's source frames and the seams, not "best frames: 46-0"
    a, b = doc["a_frames"], doc["b_frames"]
    want = f"{len(a)} of A from source frame {a[0]} + {len(b)} of B from source frame {b[0]}"
    assert want in _splice_line(report) and f"{doc['seams'][0]['seam_ratio']:.2f}" in _splice_line(report)
    if shutil.which("pdftotext"):
        text = subprocess.run(
            ["pdftotext", str(tmp_path / "out" / "plate.pdf"), "-"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        assert "Spliced:" in " ".join(text.split()) and "best frames" not in text
    cv2.imwrite(str(tmp_path / "bg.png"), np.full((200, 300, 3), 90, np.uint8))
    res = run(
        "composite", "--background", tmp_path / "bg.png", spliced, "--at", "150,180", "--travel", "auto",
        "-o", tmp_path / "scene.mp4", "--duration", "1",
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    res = run("splice", spliced, takes["walk"], "-o", tmp_path / "aba.loop")
    assert res.exit_code in (0, 3) and load_report(tmp_path / "aba.loop").loop.length > 0


def test_splice_of_another_person_exits_3_with_a_verdict(takes, tmp_path):
    spliced = tmp_path / "mixed.loop"
    res = run("splice", takes["walk"], takes["other"], "-o", spliced)
    assert res.exit_code == 3, res.output
    assert "splice not good" in res.output and "over the threshold 1.50" in res.output
    report = load_report(spliced)
    assert report.loop.good is False and report.report.verdict.startswith("seam ")
    assert not (spliced / "loop.gif").exists() and (spliced / "frames" / "loop.json").is_file()
    splice_doc = json.loads((spliced / "splice.json").read_text())
    assert splice_doc["good"] is False and splice_doc["worst_seam_ratio"] > 1.5
    # a higher threshold accepts it, as find's --max-seam does
    res = run("splice", takes["walk"], takes["other"], "-o", spliced, "--force", "--max-seam", "50")
    assert res.exit_code == 0 and (spliced / "loop.gif").is_file()


@pytest.mark.parametrize(
    "damage",
    [
        {"a_frames": 5},
        {"b_frames": ["x"]},
        {"seams": [{"seam_ratio": "abc"}]},
        {"seams": [{"seam_ratio": float("nan")}]},
        {"seams": "no"},
    ],
    ids=["a_frames_int", "b_frames_str", "seam_str", "seam_nan", "seams_str"],
)
def test_damaged_splice_facts_exit_4_before_any_output(takes, tmp_path, damage):
    spliced = tmp_path / "ab.loop"
    assert run("splice", takes["walk"], takes["take2"], "-o", spliced, "-q").exit_code == 0
    doc = json.loads((spliced / "report.json").read_text())
    doc["params"]["splice"].update(damage)
    (spliced / "report.json").write_text(json.dumps(doc))
    res = CliRunner().invoke(_videoloop, ["export", str(spliced), "--plate", "-o", str(tmp_path / "out")])
    assert res.exit_code == 4, res.output
    assert "params.splice is damaged" in res.output and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "plate.png").exists()
