"""The Blender import script's options, run headless in real Blender: size, place, face, shade, alpha.

One Blender process builds the plane once per option set (calling the script's
``build``) in a fresh empty scene and renders it with Cycles from a camera of
known framing; a second runs the script from its command line in the startup
scene (with its cube, camera and light), twice, to check placement, facing
and names. The option parser is tested in plain Python with a stand-in bpy.
"""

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

from videoloop.export.rotoscope import write_rotoscope

H, W, GROUND, N, PIVOT = 80, 48, 74, 6, 24
COLOUR = (40, 200, 90)
needs_blender = pytest.mark.skipif(shutil.which("blender") is None, reason="Blender is not installed")


def frames(n=N):
    """A bar rows 20..GROUND (54 px of 80), columns 12..36, feet on GROUND, a soft left band."""
    out = []
    for t in range(n):
        f = np.zeros((H, W, 4), np.uint8)
        f[20:GROUND, 12 + t : 36, :3] = COLOUR
        f[20:GROUND, 12 + t : 36, 3] = 255
        f[20:GROUND, 12 + t : 18 + t, 3] = 100  # a band of partial alpha: blend keeps it, clip drops it
        out.append(f)
    return out


@pytest.fixture(scope="module")
def kit(tmp_path_factory):
    return write_rotoscope(
        frames(),
        tmp_path_factory.mktemp("kit") / "rotoscope",
        fps=25,
        ground_line=GROUND,
        pivot_x=PIVOT,
        source_frames=range(N),
    )


def _load_script(kit, monkeypatch):
    bpy = types.ModuleType("bpy")
    monkeypatch.setitem(sys.modules, "bpy", bpy)
    namespace = {"__name__": "import_loop", "__file__": str(kit.blender_script)}
    exec(compile(kit.blender_script.read_text(), str(kit.blender_script), "exec"), namespace)
    return namespace


def test_option_parser(kit, monkeypatch):
    parse = _load_script(kit, monkeypatch)["parse_args"]
    opts = parse(
        "--height 1.8 --location 1,2,0 --face-camera --shader principled --alpha clip --save a.blend".split()
    )
    assert opts["height"] == 1.8 and opts["location"] == (1.0, 2.0, 0.0) and opts["face_camera"]
    assert (opts["shader"], opts["alpha"], opts["save"], opts["overlap"]) == (
        "principled",
        "clip",
        "a.blend",
        False,
    )
    assert parse([]) == {"shader": "emission", "alpha": "blend", "face_camera": False, "overlap": False}
    assert parse(["--dpi", "300", "--overlap"])["dpi"] == 300.0
    for bad in (
        ["--height", "1", "--dpi", "2"],
        ["--height", "0"],
        ["--shader", "toon"],
        ["--alpha", "opaque"],
        ["--location", "1,2"],
        ["--bogus"],
        ["--height"],
    ):
        with pytest.raises(ValueError):
            parse(bad)


_BUILDS = r"""
import bpy, json, runpy, sys
out = sys.argv[sys.argv.index("--") + 1]
mod = runpy.run_path(SCRIPT, run_name="import_loop")
CASES = json.loads(CASES_JSON)
results = {}
for key, options in CASES.items():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj = mod["build"](None, **options)
    mat = obj.data.materials[0]
    zs = [v.co.z for v in obj.data.vertices]
    xs = [v.co.x for v in obj.data.vertices]
    results[key] = dict(
        name=obj.name, height=max(zs) - min(zs), width=max(xs) - min(xs), zmin=min(zs),
        location=list(obj.location), blend_method=mat.blend_method, shadow_method=mat.shadow_method,
        nodes=sorted(n.type for n in mat.node_tree.nodes), camera=sc.camera.name,
    )
    # a camera of known framing: orthographic, 3 units tall, looking at the feet from -Y
    cam = bpy.data.objects.new("probe", bpy.data.cameras.new("probe"))
    cam.data.type = "ORTHO"; cam.data.ortho_scale = 3.0
    cam.location = (obj.location.x, obj.location.y - 10.0, obj.location.z + 1.0)
    cam.rotation_euler = (1.5707963267948966, 0.0, 0.0)
    sc.collection.objects.link(cam); sc.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.rotation_euler = (1.5707963267948966, 0.0, 0.0); sun.data.energy = 1.0
    sc.collection.objects.link(sun)
    sc.render.resolution_x = sc.render.resolution_y = 120
    sc.render.film_transparent = True
    sc.render.engine = "CYCLES"; sc.cycles.samples = 4; sc.cycles.device = "CPU"
    sc.cycles.use_denoising = False; sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "PNG"; sc.render.image_settings.color_mode = "RGBA"
    sc.frame_set(1)
    sc.render.filepath = "%s/%s.png" % (out, key)
    bpy.ops.render.render(write_still=True)
print("VLJSON" + json.dumps(results))
"""

CASES = {
    "emission_blend": {"height": 1.5},
    "emission_clip": {"height": 1.5, "alpha": "clip"},
    "shadeless_hashed": {"height": 1.5, "shader": "shadeless", "alpha": "hashed"},
    "principled_blend": {"height": 1.5, "shader": "principled"},
    "dpi": {"dpi": 40.0},  # 80 px at 40 px/inch: 2 inches = 0.0508 m
    "dpbu": {"dpbu": 40.0},  # 80 px at 40 px/unit: 2 units
    "located": {"height": 1.0, "location": (2.0, 1.0, 0.5), "name": "walker"},
}


@pytest.fixture(scope="module")
def built(kit, tmp_path_factory):
    if shutil.which("blender") is None:
        pytest.skip("Blender is not installed")
    out = tmp_path_factory.mktemp("renders")
    script = out / "builds.py"
    script.write_text(
        _BUILDS.replace("SCRIPT", repr(str(kit.blender_script))).replace(
            "CASES_JSON", repr(json.dumps(CASES))
        )
    )
    proc = subprocess.run(
        [
            "blender",
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python",
            str(script),
            "--",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    info = json.loads(proc.stdout.split("VLJSON", 1)[1].splitlines()[0])
    renders = {
        k: cv2.cvtColor(cv2.imread(str(out / f"{k}.png"), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2RGBA)
        for k in CASES
    }
    return info, renders


def _rows(alpha):
    rows = np.flatnonzero((alpha > 128).any(axis=1))
    return rows.min(), rows.max() + 1


@needs_blender
def test_sizes_by_height_dpi_and_dpbu(built):
    info, renders = built
    assert info["emission_blend"]["height"] == pytest.approx(1.5, abs=1e-5)
    assert info["emission_blend"]["width"] == pytest.approx(1.5 * W / H, abs=1e-5)
    assert info["dpi"]["height"] == pytest.approx(H / 40 * 0.0254, abs=1e-6)
    assert info["dpbu"]["height"] == pytest.approx(2.0, abs=1e-6)
    # the render at 1.5 units: 120 px over 3 units; the bar is 54/80 of the plane = 1.0125 units
    top, bottom = _rows(renders["emission_blend"][..., 3])
    assert bottom - top == pytest.approx(54 / 80 * 1.5 * 40, abs=1.5)
    assert bottom == pytest.approx(60 + 40 * 1.0, abs=1.5)  # feet at z = 0: 1 unit below the camera centre


@needs_blender
def test_located_and_named(built):
    info, renders = built
    assert info["located"]["location"] == pytest.approx([2.0, 1.0, 0.5])
    assert info["located"]["name"] == "walker" and info["located"]["camera"] == "walker_camera"
    top, bottom = _rows(renders["located"][..., 3])
    assert bottom == pytest.approx(60 + 40 * 1.0, abs=1.5)  # the probe camera follows the location


@needs_blender
def test_shaders_and_alpha_modes(built):
    info, renders = built
    assert info["emission_blend"]["blend_method"] == "BLEND"
    assert info["emission_clip"]["blend_method"] == "CLIP"
    assert info["shadeless_hashed"]["blend_method"] == "HASHED"
    assert info["shadeless_hashed"]["shadow_method"] == "HASHED"
    assert "BSDF_PRINCIPLED" in info["principled_blend"]["nodes"]
    assert {"LIGHT_PATH", "BSDF_DIFFUSE", "EMISSION"} <= set(info["shadeless_hashed"]["nodes"])
    assert "EMISSION" not in info["principled_blend"]["nodes"]
    inside = (slice(65, 95), slice(55, 66))  # well inside the bar on the render (rows 60-100, cols 51-69)
    for key in ("emission_blend", "shadeless_hashed"):  # unlit: the image's own colour
        rgb = renders[key][inside][..., :3].reshape(-1, 3).mean(axis=0)
        assert np.abs(rgb - COLOUR).max() < 6, (key, rgb)
    lit = renders["principled_blend"][inside][..., :3].reshape(-1, 3).mean(axis=0)
    assert lit[1] > lit[0] and lit[1] > lit[2] and 40 < lit[1] < 0.85 * COLOUR[1]  # green, lit by a dim sun
    # the soft left column: blended (partial alpha) vs clipped (none: 100/255 < 0.5)
    blend_a, clip_a = renders["emission_blend"][..., 3], renders["emission_clip"][..., 3]
    band = (slice(65, 95), slice(52, 54))  # the soft band, 6 texels = 4.5 px wide at the left
    assert np.abs(blend_a[band].astype(int) - 100).max() < 25
    assert clip_a[band].max() < 10 and clip_a[65:95, 57:66].min() > 245


_STARTUP_INSPECT = r"""
import bpy, json, math, sys
import os
out = os.environ["VL_OUT"]
sc = bpy.context.scene
bpy.context.view_layer.update()
def bounds(o):
    cs = [o.matrix_world @ __import__("mathutils").Vector(c) for c in o.bound_box]
    return [[min(c[i] for c in cs) for i in range(3)], [max(c[i] for c in cs) for i in range(3)]]
planes = [o for o in bpy.data.objects if "videoloop_source_frames" in o]
info = dict(objects=sorted(o.name for o in bpy.data.objects), camera=sc.camera.name,
            cube=bounds(bpy.data.objects["Cube"]), cube_location=list(bpy.data.objects["Cube"].location),
            planes={})
for o in planes:
    normal = o.matrix_world.to_3x3() @ __import__("mathutils").Vector((0, -1, 0))
    to_cam = sc.camera.matrix_world.translation - o.matrix_world.translation
    info["planes"][o.name] = dict(bounds=bounds(o), normal=list(normal), to_camera=list(to_cam),
                                  constraints=[c.type for c in o.constraints],
                                  height=o.dimensions.z, materials=[m.name for m in o.data.materials])
sc.render.engine = "CYCLES"; sc.cycles.samples = 4; sc.cycles.device = "CPU"; sc.cycles.use_denoising = False
sc.render.resolution_x, sc.render.resolution_y = 192, 108
sc.render.image_settings.file_format = "PNG"; sc.view_settings.view_transform = "Standard"
sc.render.filepath = out + "/startup.png"
bpy.ops.render.render(write_still=True)
print("VLJSON" + json.dumps(info))
"""


@needs_blender
def test_startup_scene_command_line(kit, tmp_path):
    """In the startup scene: clear of the cube, camera-facing, and a second import gets new names."""
    saved = tmp_path / "walk.blend"
    inspect = tmp_path / "inspect.py"
    inspect.write_text(_STARTUP_INSPECT)
    first = subprocess.run(
        ["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(kit.blender_script),
         "--", "--height", "1.8", "--face-camera", "--save", str(saved)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert first.returncode == 0 and saved.is_file(), first.stdout[-2000:] + first.stderr[-2000:]
    assert "moved" in first.stdout
    second = subprocess.run(
        ["blender", "-b", str(saved), "--python-exit-code", "1", "--python", str(kit.blender_script),
         "--python", str(inspect)],
        capture_output=True, text=True, timeout=120, env={**os.environ, "VL_OUT": str(tmp_path)},
    )  # fmt: skip
    assert second.returncode == 0, second.stdout[-2000:] + second.stderr[-2000:]
    info = json.loads(second.stdout.split("VLJSON", 1)[1].splitlines()[0])
    assert {"Cube", "Camera", "Light", "loop", "loop.001"} <= set(info["objects"])
    assert info["camera"] == "Camera" and "loop_camera" not in info["objects"]  # the scene's own camera
    assert info["cube_location"] == [0.0, 0.0, 0.0]
    first_plane, second_plane = info["planes"]["loop"], info["planes"]["loop.001"]
    assert first_plane["materials"] != second_plane["materials"]
    assert first_plane["height"] == pytest.approx(1.8, abs=1e-4)

    def overlap(a, b):
        return all(a[0][i] < b[1][i] - 1e-4 and b[0][i] < a[1][i] - 1e-4 for i in range(3))

    assert not overlap(first_plane["bounds"], info["cube"])
    assert not overlap(second_plane["bounds"], info["cube"])
    assert not overlap(second_plane["bounds"], first_plane["bounds"])
    # camera-facing: upright (normal horizontal), turned toward the camera about Z
    assert first_plane["constraints"] == ["LOCKED_TRACK"] and second_plane["constraints"] == []
    nx, ny, nz = first_plane["normal"]
    cx, cy, _ = first_plane["to_camera"]
    assert abs(nz) < 1e-6
    angle = math.degrees(math.atan2(nx * cy - ny * cx, nx * cx + ny * cy))
    assert abs(angle) < 0.5
    render = cv2.cvtColor(cv2.imread(str(tmp_path / "startup.png")), cv2.COLOR_BGR2RGB).astype(int)
    green = (render[..., 1] > 150) & (render[..., 0] < 90) & (render[..., 2] < 130)
    assert green.sum() > 200  # the plane's bar is in the startup camera's view


@needs_blender
def test_bad_option_exits_2(kit):
    proc = subprocess.run(
        ["blender", "-b", "--factory-startup", "--python", str(kit.blender_script), "--", "--shader", "toon"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and "--shader" in proc.stderr
