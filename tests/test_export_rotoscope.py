"""Rotoscope kits: RGBA sequence + sidecar, the Blender script run in real Blender, the Maya script on a stub."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import types

import cv2
import numpy as np
import pytest

from videoloop.export.rotoscope import blender_fps, write_rotoscope

H, W, GROUND, N = 80, 48, 74, 12


def frames(n=N):
    """A bar whose height and x position change every frame; feet on GROUND."""
    out = []
    for t in range(n):
        f = np.zeros((H, W, 4), np.uint8)
        x = 4 + 3 * t
        f[20 + t : GROUND, x : x + 6] = (40 + 15 * t, 200, 90, 255)
        out.append(f)
    return out


@pytest.fixture
def kit(tmp_path):
    return write_rotoscope(
        frames(),
        tmp_path / "rotoscope",
        fps=29.97,
        ground_line=GROUND,
        pivot_x=24,
        source_frames=range(100, 100 + N),
        clip="bars",
    )


def test_kit_has_sequence_sidecar_and_scripts(kit):
    names = sorted(p.name for p in kit.folder.iterdir() if not p.name.startswith("."))  # not fsutil's marker
    assert names == sorted(
        [f"loop.{k:04d}.png" for k in range(1, N + 1)]
        + ["loop.json", "import_loop.py", "import_loop_maya.py"]
    )
    meta = json.loads(kit.sidecar.read_text())
    assert meta["clip"] == "bars" and meta["source_frames"] == list(range(100, 100 + N))
    img = cv2.imread(str(kit.folder / "loop.0003.png"), cv2.IMREAD_UNCHANGED)
    assert img.shape == (H, W, 4) and {0, 255} <= set(np.unique(img[..., 3]))
    for script in (kit.blender_script, kit.maya_script):
        compile(script.read_text(), str(script), "exec")  # valid Python after templating


def test_blender_fps():
    assert blender_fps(30) == (30, 1.0)
    fps, base = blender_fps(23.976)
    assert fps == 24 and abs(fps / base - 23.976) < 1e-3
    assert blender_fps(12.5)[0] / blender_fps(12.5)[1] == pytest.approx(12.5)


_INSPECT = r"""
import bpy, json, os, sys
sc = bpy.context.scene
obj = bpy.data.objects["loop"]
mat = obj.data.materials[0]
tex = [n for n in mat.node_tree.nodes if n.type == "TEX_IMAGE"][0]
u = tex.image_user
xs = [v.co.x for v in obj.data.vertices]; zs = [v.co.z for v in obj.data.vertices]
info = dict(version=bpy.app.version_string, objects=sorted(o.name for o in bpy.data.objects),
            frame_duration=u.frame_duration, frame_start=u.frame_start, frame_offset=u.frame_offset,
            cyclic=u.use_cyclic, source=tex.image.source, alpha_mode=tex.image.alpha_mode,
            fps=sc.render.fps, fps_base=sc.render.fps_base, start=sc.frame_start, end=sc.frame_end,
            width=max(xs) - min(xs), height=max(zs) - min(zs), zmin=min(zs), xmin=min(xs),
            alpha_linked=any(l.from_socket.name == "Alpha" for l in mat.node_tree.links))
out = os.environ["VL_OUT"]
sc.render.engine = "CYCLES"
sc.cycles.samples = 1
sc.cycles.device = "CPU"
sc.cycles.use_denoising = False
sc.view_settings.view_transform = "Standard"
sc.render.image_settings.file_format = "PNG"
sc.render.image_settings.color_mode = "RGBA"
for f in RENDER_FRAMES:
    sc.frame_set(f)
    sc.render.filepath = "%s/r%03d.png" % (out, f)
    bpy.ops.render.render(write_still=True)
print("VLJSON" + json.dumps(info))
"""


@pytest.mark.skipif(shutil.which("blender") is None, reason="Blender is not installed")
def test_blender_script_builds_cyclic_plane_in_real_blender(kit, tmp_path):
    renders = tmp_path / "renders"
    renders.mkdir()
    render_frames = (1, 3, N + 1, N + 3)
    inspect = tmp_path / "inspect.py"
    inspect.write_text(_INSPECT.replace("RENDER_FRAMES", repr(render_frames)))
    # an empty scene without a camera: the script adds an orthographic one framing the plane
    clear = "import bpy; [bpy.data.objects.remove(o) for o in list(bpy.data.objects)]"
    proc = subprocess.run(
        [
            "blender",
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python-expr",
            clear,
            "--python",
            str(kit.blender_script),
            "--python",
            str(inspect),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "VL_OUT": str(renders)},
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    info = json.loads(proc.stdout.split("VLJSON", 1)[1].splitlines()[0])
    print("Blender", info["version"])
    assert "loop" in info["objects"] and "loop_camera" in info["objects"]
    assert info["frame_duration"] == N and info["frame_offset"] == 0 and info["cyclic"]
    assert info["source"] == "SEQUENCE" and info["alpha_mode"] == "STRAIGHT" and info["alpha_linked"]
    assert (info["start"], info["end"]) == (1, N)
    assert info["fps"] / info["fps_base"] == pytest.approx(29.97, abs=1e-3)
    assert info["width"] / info["height"] == pytest.approx(W / H, rel=1e-4)
    assert info["zmin"] == pytest.approx(-(H - GROUND) / H * 2.0, abs=1e-4)  # feet at z = 0
    assert info["xmin"] == pytest.approx(-24 / H * 2.0, abs=1e-4)  # centre line at x = 0
    # the rendered plane shows image k at scene frame k and cycles after N frames
    r = {f: cv2.imread(str(renders / f"r{f:03d}.png"), cv2.IMREAD_UNCHANGED) for f in render_frames}
    assert r[1].shape == (H, W, 4)
    for f in render_frames:
        k = (f - 1) % N
        expect = frames()[k][..., 3] > 128
        got = r[f][..., 3] > 128
        assert (expect != got).mean() < 0.01, f
    assert np.array_equal(r[1], r[N + 1]) and np.array_equal(r[3], r[N + 3])
    assert not np.array_equal(r[1], r[3])


class _Cmds(types.ModuleType):
    """A stand-in for maya.cmds that records calls."""

    def __init__(self):
        super().__init__("maya.cmds")
        self.calls = []

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)

        def call(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return {
                "imagePlane": ["loop_plate", "loop_plateShape"],
                "listConnections": ["expression1"],
                "nodeType": "expression",
            }.get(name)

        return call


def test_maya_script_cycles_the_sequence(kit, monkeypatch):
    cmds = _Cmds()
    maya = types.ModuleType("maya")
    maya.cmds = cmds
    monkeypatch.setitem(sys.modules, "maya", maya)
    monkeypatch.setitem(sys.modules, "maya.cmds", cmds)
    code = kit.maya_script.read_text()
    exec(
        compile(code, str(kit.maya_script), "exec"),
        {"__name__": "__main__", "__file__": str(kit.maya_script)},
    )
    by_name = {}
    for name, args, kwargs in cmds.calls:
        by_name.setdefault(name, []).append((args, kwargs))
    plane_kwargs = by_name["imagePlane"][0][1]
    assert plane_kwargs["fileName"].endswith("loop.0001.png")
    assert plane_kwargs["width"] / plane_kwargs["height"] == pytest.approx(W / H)
    set_attrs = {args[0]: args[1] for args, _ in by_name["setAttr"]}
    assert set_attrs["loop_plateShape.useFrameExtension"] == 1
    assert set_attrs["loop_plateShape.frameOffset"] == 0
    assert set_attrs["loop_plateShape.frameCache"] == N
    assert by_name["delete"][0][0] == ("expression1",)  # Maya's default frame expression replaced
    assert by_name["currentUnit"][0][1] == {"time": "29.97fps"}
    pb = by_name["playbackOptions"][0][1]
    assert (pb["minTime"], pb["maxTime"]) == (1, N)
    # evaluate the cycling expression: frames 1..N show images 1..N, then it starts again
    rhs = by_name["expression"][0][1]["string"].split("=", 1)[1].rstrip(";")
    shown = [eval(rhs.replace("frame", str(f)), {"floor": math.floor}) for f in range(1, 2 * N + 2)]
    assert shown == list(range(1, N + 1)) * 2 + [1]
    tx, ty, _ = by_name["xform"][0][1]["translation"]
    s = 200.0 / H  # plane height 2 m = 200 cm
    assert ty == pytest.approx((GROUND - H / 2) * s) and tx == pytest.approx((W / 2 - 24) * s)
