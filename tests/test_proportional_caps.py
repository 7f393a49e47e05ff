"""Proportional presets have the keyframe presets' timing.ratio cap (0.1 .. 10, stated once)."""

from __future__ import annotations

import json

import pytest

from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_OK, EXIT_USAGE
from videoloop.mocap.bvh import write_bvh
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.preset import TIMING_RATIO_RANGE
from videoloop.style.proportional import learn_proportional, proportional_to_dict
from videoloop.style.proportional.learn import Timing


def _cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


@pytest.fixture(scope="module")
def walks(tmp_path_factory):
    root = tmp_path_factory.mktemp("pcaps")
    n = synthetic_walk(n_strides=4, stride_frames=36).motion
    slow = synthetic_walk(n_strides=4, stride_frames=72).motion  # steps twice as long: ratio 2
    write_bvh(n, root / "n.bvh")
    d = proportional_to_dict(learn_proportional(n, slow, name="slow"))
    assert d["timing"]["ratio"] == pytest.approx(2.0, rel=0.05)
    return root, d


def test_the_cap_is_stated_once():
    assert TIMING_RATIO_RANGE is Timing.RATIO_RANGE == (0.1, 10.0)


@pytest.mark.parametrize("factor", [1e6, 1e-6])
def test_a_proportional_preset_beyond_the_cap_is_refused(walks, tmp_path, capsys, factor):
    # a styled step a million times as long would resample the walk to a million times its length
    root, d = walks
    d = json.loads(json.dumps(d))
    d["timing"]["styled_step_s"] = d["timing"]["neutral_step_s"] * factor
    preset = tmp_path / "p.json"
    preset.write_text(json.dumps(d))
    code, _, err = _cli(
        ["style", "embed", root / "n.bvh", "--style", preset, "-o", tmp_path / "s.bvh"], capsys
    )
    assert code == EXIT_INPUT and err.count("\n") == 1 and "timing.ratio must be in 0.1..10" in err, err
    assert not (tmp_path / "s.bvh").exists()


def test_a_blend_beyond_the_cap_is_refused_unless_not_retimed(walks, tmp_path, capsys):
    root, d = walks
    preset = tmp_path / "slow.json"
    preset.write_text(json.dumps(d))
    args = ["style", "embed", root / "n.bvh", "--style", f"{preset}=4", "-o", tmp_path / "s.bvh"]  # 2^4 = 16
    code, _, err = _cli(args, capsys)
    assert code == EXIT_USAGE and "blended step-duration ratio" in err and "must be in 0.1..10" in err, err
    assert not (tmp_path / "s.bvh").exists()
    code, _, err = _cli([*args, "--no-retime", "-q"], capsys)
    assert code == EXIT_OK, err
