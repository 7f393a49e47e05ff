"""``style embed`` says where a proportional preset asked a hand for more than the arm can reach."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from tests.test_style_proportional_real import rescaled
from videoloop.cli import cli
from videoloop.mocap.bvh import write_bvh
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.proportional import learn_proportional, save_proportional


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("reach")
    n = synthetic_walk(n_strides=4).motion
    swing = synthetic_walk(n_strides=4, arm_swing_deg=45.0).motion  # the hands swing much further
    save_proportional(learn_proportional(n, swing, name="swing"), root / "swing.json")
    write_bvh(n, root / "n.bvh")
    write_bvh(rescaled(n, hips=1.0, legs=1.3, arms=0.6), root / "short_arms.bvh")
    return root


def _embed(root, walk):
    args = ["style", "embed", str(root / walk), "--style", str(root / "swing.json"), "--no-retime"]
    r = CliRunner().invoke(cli, [*args, "-o", str(root / f"out_{walk}"), "--force", "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.output)["unreached"]


def test_hands_beyond_reach_are_reported(setup):
    own = _embed(setup, "n.bvh")
    short = _embed(setup, "short_arms.bvh")
    assert own["hands_frames"] == 0 and own["hands_max_arm"] < 1e-3
    assert short["hands_frames"] > 0 and short["hands_max_arm"] > 0.01
    r = CliRunner().invoke(
        cli,
        ["style", "embed", str(setup / "short_arms.bvh"), "--style", str(setup / "swing.json"), "--no-retime"]
        + ["-o", str(setup / "o.bvh"), "--force"],
    )
    assert r.exit_code == 0 and "note: a hand could not reach" in r.output, r.output
