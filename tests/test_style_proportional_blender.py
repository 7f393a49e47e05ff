"""The Blender add-on in real Blender (``blender -b``): apply a library preset to an imported BVH armature.

The add-on's sliders drive ``videoloop style embed``; the bones of the
armature must end where videoloop's own embedding of the same preset puts
the joints (BVH axes (x, y, z) are Blender's (x, -z, y) after the importer's
default axis conversion).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from videoloop.mocap import find_body, forward_kinematics, read_bvh, write_bvh
from videoloop.mocap.synth import synthetic_walk
from videoloop.style.proportional import (
    ProportionalPreset,
    blender_addon,
    embed_proportional,
    learn_proportional,
    save_proportional,
)

BLENDER = shutil.which("blender")
pytestmark = pytest.mark.skipif(BLENDER is None, reason="blender not installed")
BANDAI = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"

DRIVER = r"""
import importlib.util, json, sys
import bpy
args = json.loads(sys.argv[sys.argv.index("--") + 1])
spec = importlib.util.spec_from_file_location("videoloop_styles", args["addon"])
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
mod.register()
bpy.ops.import_anim.bvh(filepath=args["bvh"], rotate_mode="NATIVE", update_scene_fps=True,
                        update_scene_duration=True)
obj = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
bpy.context.view_layer.objects.active = obj
obj.select_set(True)
s = bpy.context.scene.videoloop_styles
s.library, s.command = args["library"], args["command"]
bpy.ops.videoloop.refresh_styles()
for item in s.styles:
    item.weight = args["weights"].get(item.name, 0.0)
def positions():
    out = []
    for f in args["frames"]:
        bpy.context.scene.frame_set(f + 1)
        out.append([list(obj.matrix_world @ obj.pose.bones[n].head) for n in args["joints"]])
    return out
before = positions()
result = bpy.ops.videoloop.apply_styles()
after = positions()
bpy.ops.videoloop.reset_styles()
reset = positions()
json.dump({"result": list(result), "styles": [[i.name, i.method, i.weight] for i in s.styles],
           "message": s.message, "before": before, "after": after, "reset": reset,
           "action": obj.animation_data.action.name}, open(args["out"], "w"))
"""


def _bvh_to_blender(p):
    p = np.asarray(p)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("blender")
    lib = tmp / "lib"
    if (BANDAI / "dataset-1_walk_normal_001.bvh").exists():
        walk = read_bvh(BANDAI / "dataset-1_walk_normal_001.bvh")
        preset = learn_proportional(walk, read_bvh(BANDAI / "dataset-1_walk_sad_001.bvh"), name="sad")
        src = BANDAI / "dataset-1_walk_normal_001.bvh"
    else:  # a synthetic walk and a made-up preset
        walk = synthetic_walk(n_strides=4).motion
        p = learn_proportional(walk, walk, name="sad")
        styled = {f: p.neutral[f] - np.array([0, 0.04] + [0] * 13) for f in p.neutral}
        rot = {
            f: r + np.array([0, 15.0, 0])[None, None, :] * (np.arange(5) == 1)[None, :, None]
            for f, r in p.rotations.items()
        }
        preset = ProportionalPreset("sad", p.neutral, styled, rot, p.phases, p.timing)
        src = write_bvh(walk, tmp / "walk.bvh")
    save_proportional(preset, lib / "styles" / "sad.json")
    return tmp, lib, walk, preset, src


def test_addon_helpers_outside_blender(tmp_path):
    cmd = blender_addon.embed_command(
        "python -m videoloop", "a.bvh", "b.bvh", "lib", {"sad": 0.5, "x": 0}, 0.8
    )
    assert cmd[:5] == ["python", "-m", "videoloop", "style", "embed"]
    assert "--style" in cmd and "sad=0.5" in cmd and "x=0" not in cmd
    (tmp_path / "styles").mkdir()
    (tmp_path / "styles" / "bad.json").write_text("{")
    (tmp_path / "styles" / "sad.json").write_text(
        json.dumps({"method": "proportional", "conceptual": {"styled": {"pose": "A"}}})
    )
    assert blender_addon.list_library(str(tmp_path)) == [
        {"name": "sad", "method": "proportional", "pose": "A"}
    ]


def test_apply_a_preset_in_blender(case):
    tmp, lib, walk, preset, src = case
    body = find_body(walk.skeleton)
    joints = [
        body.hips,
        body.head,
        body.left_arm.hand,
        body.right_arm.hand,
        body.left_leg.foot,
        body.right_leg.foot,
    ]
    names = [walk.skeleton.names[j] for j in joints]
    expected = embed_proportional(walk, [(preset, 0.8)])
    frames = [int(f) for f in np.linspace(10, min(walk.n_frames, expected.n_frames) - 10, 12)]
    args = {
        "addon": blender_addon.__file__,
        "bvh": str(src),
        "library": str(lib),
        "command": f"{sys.executable} -m videoloop",
        "weights": {"sad": 0.8},
        "frames": frames,
        "joints": names,
        "out": str(tmp / "result.json"),
    }
    (tmp / "driver.py").write_text(DRIVER)
    run = subprocess.run(
        [BLENDER, "-b", "--factory-startup", "--python", str(tmp / "driver.py"), "--", json.dumps(args)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert (tmp / "result.json").exists(), run.stdout[-2000:] + run.stderr[-2000:]
    res = json.loads((tmp / "result.json").read_text())
    assert res["result"] == ["FINISHED"], res["message"]
    assert res["styles"] == [["sad", "proportional", pytest.approx(0.8)]]
    Pw = forward_kinematics(walk).positions
    ll = float(np.median(np.linalg.norm(Pw[:, body.left_leg.upper] - Pw[:, body.left_leg.foot], axis=1)))
    before, after, reset = (np.array(res[k]) for k in ("before", "after", "reset"))
    P0 = _bvh_to_blender(forward_kinematics(walk).positions[frames][:, joints])
    P1 = _bvh_to_blender(forward_kinematics(expected).positions[frames][:, joints])
    assert np.abs(before - P0).max() < 0.005 * ll  # the import is the walk
    moved = np.linalg.norm(after - before, axis=-1).max()
    assert moved > 0.05 * ll  # the preset moved the bones ...
    assert np.abs(after - P1).max() < 0.01 * ll  # ... where the library puts them
    assert np.abs(reset - before).max() < 1e-6 * ll  # Reset brings the unstyled walk back


def test_axis_conversion_turns_the_whole_motion():
    from videoloop.mocap import format_bvh, parse_bvh

    walk = synthetic_walk(n_strides=1).motion
    M = np.array(blender_addon.BLENDER_TO_BVH)
    turned = parse_bvh(blender_addon.blender_to_bvh_axes(format_bvh(walk)))
    P0, P1 = forward_kinematics(walk).positions, forward_kinematics(turned).positions
    assert np.abs(P1 - P0 @ M.T).max() < 1e-4
    assert not np.allclose(P1, P0, atol=1.0)


def test_cli_writes_the_addon(tmp_path):
    from click.testing import CliRunner

    from videoloop.cli import cli

    out = tmp_path / "videoloop_styles.py"
    r = CliRunner().invoke(cli, ["style", "blender-addon", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_text() == Path(blender_addon.__file__).read_text()
    assert "bl_info" in out.read_text()
