"""``videoloop find walk.bvh --joint-map FILE``: a skeleton no family names, found with a map."""

from __future__ import annotations

import json

import pytest

from tests.conftest import SAMPLES
from tests.test_skeletons import _odd
from videoloop.cli import main
from videoloop.mocap import write_bvh
from videoloop.mocap.synth import synthetic_walk

MAPPING = {
    "left_foot": "jnt15",
    "right_foot": "jnt19",
    "left_hand": "jnt08",
    "right_hand": "jnt12",
    "head": "jnt04",
    "neck": ["jnt03"],
    "left_toe": "jnt16",
    "right_toe": "jnt20",
}


def _main(args, capsys):
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in args])
    out = capsys.readouterr()
    return e.value.code, out.out, out.err


@pytest.fixture
def joint_map(tmp_path):
    jm = tmp_path / "joints.json"
    jm.write_text(json.dumps(MAPPING))
    return jm


def test_find_takes_a_joint_map_for_a_bvh(tmp_path, joint_map, capsys):
    bvh = write_bvh(_odd(synthetic_walk(n_strides=4, stride_frames=36).motion), tmp_path / "odd.bvh")
    code, _, err = _main(["find", bvh, "-o", tmp_path / "a.loop"], capsys)
    assert code == 4 and "--joint-map" in err and len(err.splitlines()) == 1
    code, out, err = _main(
        ["find", bvh, "-o", tmp_path / "b.loop", "--joint-map", joint_map, "--json"], capsys
    )
    assert code == 0, err
    loop = json.loads(out)["loop"]
    assert abs(loop["length"] - 36) <= 1 and loop["good"]
    # the report keeps the map, so exports draw the figure again without it
    assert json.loads((tmp_path / "b.loop" / "report.json").read_text())["params"]["joint_map"] == MAPPING
    code, _, err = _main(["export", tmp_path / "b.loop", "--plate", "-o", tmp_path / "out"], capsys)
    assert code == 0, err
    assert (tmp_path / "out" / "plate.png").stat().st_size > 1000


def test_a_joint_map_for_a_video_is_bad_usage(tmp_path, joint_map, capsys):
    args = ["find", SAMPLES / "walker_green.mp4", "-o", tmp_path / "v.loop", "--joint-map", joint_map]
    code, _, err = _main(args, capsys)
    assert code == 2 and "BVH" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "v.loop").exists()
