"""``videoloop style list``: presets by method with what they hold, recipes and posture presets (text and JSON)."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from videoloop.cli import cli
from videoloop.mocap.synth import synthetic_walk
from videoloop.style import learn, save_preset
from videoloop.style.modify import POSTURE_PRESETS, RECIPES
from videoloop.style.proportional import learn_proportional, save_proportional

OLD_KEYS = {"name", "path", "timing_ratio", "channels", "learned_from", "licence", "error"}


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    lib = tmp_path_factory.mktemp("lib")
    walk = synthetic_walk(n_strides=4, stride_frames=36).motion
    lean = synthetic_walk(n_strides=4, stride_frames=36, lean_deg=10.0).motion
    save_preset(learn(walk, lean, name="lean"), lib / "styles" / "lean.json")
    save_proportional(learn_proportional(walk, lean, name="bent"), lib / "styles" / "bent.json")
    (lib / "styles" / "broken.json").write_text("{not json")
    return lib


def test_text_lists_presets_by_method(library):
    r = CliRunner().invoke(cli, ["style", "list", "--library", str(library)])
    assert r.exit_code == 0, r.output
    lines = {ln.split()[0]: ln for ln in r.output.splitlines() if ln and not ln.startswith(" ")}
    assert "proportional, 5 key poses, 20 variables (15 positions, 5 rotations)" in lines["bent"]
    assert "maps" not in lines["bent"]
    assert "keyframe, " in lines["lean"] and " channel maps" in lines["lean"]
    assert "DAMAGED" in lines["broken"]
    for name in list(RECIPES) + list(POSTURE_PRESETS):
        assert f"  {name} " in r.output


def test_json_has_presets_recipes_and_postures(library):
    r = CliRunner().invoke(cli, ["style", "list", "--library", str(library), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    by_name = {p["name"]: p for p in d["presets"]}
    assert set(by_name) == {"bent", "broken", "lean"}
    for p in d["presets"]:
        assert OLD_KEYS <= set(p)
    assert by_name["bent"]["method"] == "proportional" and by_name["bent"]["channels"] == 20
    assert by_name["bent"]["holds"].startswith("5 key poses, 20 variables")
    assert by_name["lean"]["method"] == "keyframe"
    assert by_name["lean"]["holds"] == f"{by_name['lean']['channels']} channel maps"
    assert by_name["broken"]["error"] and by_name["broken"]["method"] is None
    assert [x["name"] for x in d["recipes"]] == list(RECIPES)
    sad = next(x for x in d["recipes"] if x["name"] == "sad")
    assert sad["letters"] == "BH" and sad["paths_gain"] == 0.5
    assert sad["postures"] == [{"name": "head_down", "scale": 1.0}]
    assert sad["timing"] == {"mode": "none", "amount": 1.0}
    angry = next(x for x in d["recipes"] if x["name"] == "angry")
    assert angry["timing"]["mode"] == "accel" and angry["paths_gain"] == 1.5
    assert {x["name"]: x["what"] for x in d["postures"]} == POSTURE_PRESETS
