"""videoloop styles: a Blender add-on with one slider per style preset of a videoloop library.

Install it in Blender (Edit > Preferences > Add-ons > Install..., this
file; ``videoloop style blender-addon -o FILE`` writes a copy), then in the
3D view's side bar (N), tab *videoloop*: set the library folder, press
*Refresh presets*, move the sliders and press *Apply styles* with a walking
armature active (one imported from BVH, or any armature whose bone names
the videoloop joint finder knows).

*Apply styles* exports the armature's unstyled action as BVH, runs
``videoloop style embed`` with the sliders' weights (the same code and the
same presets as the command line and the browser editor), imports the
result and gives its action to the armature. The unstyled action is kept
(*Reset* brings it back), so applying again starts from the original walk.

Runs inside Blender (3.x, its own Python); outside Blender this module only
defines :data:`bl_info`, :func:`embed_command` and :func:`list_library`, which
the add-on uses. (No ``from __future__ import annotations`` here: Blender reads
the property annotations of its classes as objects.)
"""

import json
import math
import os
import shlex
import subprocess
import tempfile
from pathlib import Path

bl_info = {
    "name": "videoloop styles",
    "author": "videoloop",
    "version": (1, 0, 0),
    "blender": (3, 0, 0),
    "location": "View3D > Sidebar > videoloop",
    "description": "Blend a videoloop library's style presets into the active armature's walk",
    "category": "Animation",
}

try:
    import bpy
except ImportError:  # outside Blender
    bpy = None

#: Blender's BVH importer maps BVH axes (x, y, z) to Blender's (x, -z, y) (forward -Z, up Y); its
#: exporter writes Blender's axes as they are. This turns an exported file back into BVH axes.
BLENDER_TO_BVH = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))


def _matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _transpose(A):
    return [list(r) for r in zip(*A)]


def _rot(axis: int, deg: float):
    """The rotation matrix about axis 0/1/2 by ``deg`` degrees (right-handed)."""
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R[i][i], R[j][j], R[i][j], R[j][i] = c, c, -s, s
    return R


def _euler(R, order: str) -> list:
    """Intrinsic Tait-Bryan angles (degrees, in ``order``) with ``R = R_A R_B R_C``."""
    p, q, r = ("XYZ".index(a) for a in order)
    sign = 1.0 if (p, q, r) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    b = math.asin(max(-1.0, min(1.0, sign * R[p][r])))
    a = math.atan2(-sign * R[q][r], R[r][r])
    c = math.atan2(-sign * R[p][q], R[p][p])
    return [math.degrees(a), math.degrees(b), math.degrees(c)]


def blender_to_bvh_axes(text: str, matrix=BLENDER_TO_BVH) -> str:
    r"""A BVH text with every offset, position and rotation turned by ``matrix`` (a rotation).

    Pure Python (Blender's interpreter may have no numpy). The Euler channels
    keep each joint's order; angles stay continuous (no 360-degree jumps).

    Examples
    --------
    >>> t = "HIERARCHY\nROOT a\n{\nOFFSET 0 1 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    >>> t += "End Site\n{\nOFFSET 0 0 2\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 0 0 0\n"
    >>> print(blender_to_bvh_axes(t).splitlines()[-1])
    1.000000 3.000000 -2.000000 0.000000 0.000000 0.000000
    """
    M = [list(map(float, r)) for r in matrix]
    Mt = _transpose(M)

    def turn(v):
        return [sum(M[i][k] * v[k] for k in range(3)) for i in range(3)]

    lines = text.splitlines()
    out, channels = [], []
    k = 0
    while k < len(lines):
        ln = lines[k]
        tok = ln.split()
        if tok and tok[0] == "OFFSET":
            v = turn([float(x) for x in tok[1:4]])
            out.append(ln[: len(ln) - len(ln.lstrip())] + "OFFSET " + " ".join(f"{x:.6f}" for x in v))
        elif tok and tok[0] == "CHANNELS":
            channels.append(tok[2:])
            out.append(ln)
        elif tok and tok[0] == "MOTION":
            out += lines[k : k + 3]
            k += 3
            break
        else:
            out.append(ln)
        k += 1
    previous = {}
    for ln in lines[k:]:
        if not ln.strip():
            continue
        vals = [float(x) for x in ln.split()]
        col = 0
        for n, chans in enumerate(channels):
            pos = {chans[i][0]: col + i for i, c in enumerate(chans) if c.endswith("position")}
            rot = [i for i, c in enumerate(chans) if c.endswith("rotation")]
            if len(pos) == 3:
                idx = [pos[a] for a in "XYZ"]
                for c, v in zip(idx, turn([vals[c] for c in idx])):
                    vals[c] = v
            if len(rot) == 3:
                order = "".join(chans[i][0] for i in rot)
                R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                for i in rot:
                    R = _matmul(R, _rot("XYZ".index(chans[i][0]), vals[col + i]))
                e = _euler(_matmul(_matmul(M, R), Mt), order)
                if n in previous:  # continuous: the nearest multiple of 360 to the previous frame
                    e = [x + 360.0 * round((p - x) / 360.0) for x, p in zip(e, previous[n])]
                previous[n] = e
                for i, x in zip(rot, e):
                    vals[col + i] = x
            col += len(chans)
        out.append(" ".join(f"{x + 0.0:.6f}" if abs(x) >= 5e-7 else "0.000000" for x in vals))
    return "\n".join(out) + "\n"


def embed_command(
    command: str, source: str, output: str, library: str, weights: dict, strength: float
) -> list:
    """The ``videoloop style embed`` command line for these weights.

    Examples
    --------
    >>> embed_command("videoloop", "in.bvh", "out.bvh", "lib", {"sad": 0.5, "proud": 0.0}, 1.0)[:6]
    ['videoloop', 'style', 'embed', 'in.bvh', '--style', 'sad=0.5']
    """
    cmd = shlex.split(command) + ["style", "embed", source]
    for name, w in sorted(weights.items()):
        if w != 0:
            cmd += ["--style", f"{name}={w:g}"]
    return cmd + ["--strength", f"{strength:g}", "-o", output, "--library", library, "--force", "--quiet"]


def list_library(library: str) -> list:
    """The presets of ``<library>/styles`` with their method and pose (damaged ones skipped)."""
    out = []
    folder = Path(library) / "styles"
    for p in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not isinstance(d, dict):
            continue
        pose = ((d.get("conceptual") or {}).get("styled") or {}).get("pose", "")
        out.append({"name": p.stem, "method": d.get("method", "keyframe"), "pose": pose or ""})
    return out


if bpy is not None:  # pragma: no cover - exercised in Blender by tests/test_style_blender.py
    from bpy.props import CollectionProperty, FloatProperty, PointerProperty, StringProperty

    class VIDEOLOOP_PG_style(bpy.types.PropertyGroup):
        name: StringProperty()
        method: StringProperty()
        pose: StringProperty()
        weight: FloatProperty(name="Weight", default=0.0, min=-0.5, max=1.5, soft_min=0.0, soft_max=1.0)

    class VIDEOLOOP_PG_settings(bpy.types.PropertyGroup):
        library: StringProperty(name="Library", subtype="DIR_PATH", default="library")
        command: StringProperty(name="Command", default=os.environ.get("VIDEOLOOP_COMMAND", "videoloop"))
        strength: FloatProperty(name="Strength", default=1.0, min=0.0, max=2.0)
        styles: CollectionProperty(type=VIDEOLOOP_PG_style)
        message: StringProperty()

    def _settings(context):
        return context.scene.videoloop_styles

    class VIDEOLOOP_OT_refresh(bpy.types.Operator):
        """Read the presets of the library folder"""

        bl_idname = "videoloop.refresh_styles"
        bl_label = "Refresh presets"

        def execute(self, context):
            s = _settings(context)
            old = {i.name: i.weight for i in s.styles}
            s.styles.clear()
            for p in list_library(bpy.path.abspath(s.library)):
                item = s.styles.add()
                item.name, item.method, item.pose = p["name"], p["method"], p["pose"]
                item.weight = old.get(p["name"], 0.0)
            s.message = f"{len(s.styles)} presets"
            return {"FINISHED"}

    def _unstyled(obj):
        name = obj.get("videoloop_unstyled_action")
        act = bpy.data.actions.get(name) if name else None
        if act is None:
            act = obj.animation_data.action
            act.use_fake_user = True
            obj["videoloop_unstyled_action"] = act.name
        return act

    class VIDEOLOOP_OT_apply(bpy.types.Operator):
        """Blend the presets at the sliders' weights into the active armature's walk"""

        bl_idname = "videoloop.apply_styles"
        bl_label = "Apply styles"

        @classmethod
        def poll(cls, context):
            o = context.active_object
            return o is not None and o.type == "ARMATURE" and o.animation_data and o.animation_data.action

        def execute(self, context):
            s = _settings(context)
            obj = context.active_object
            scene = context.scene
            base = _unstyled(obj)
            weights = {i.name: i.weight for i in s.styles}
            with tempfile.TemporaryDirectory(prefix="videoloop-styles-") as tmp:
                src, dst = os.path.join(tmp, "walk.bvh"), os.path.join(tmp, "styled.bvh")
                obj.animation_data.action = base
                lo, hi = (int(v) for v in base.frame_range)
                bpy.ops.object.mode_set(mode="OBJECT")
                bpy.ops.export_anim.bvh(
                    filepath=src, check_existing=False, frame_start=lo, frame_end=hi, rotate_mode="NATIVE"
                )
                with open(src, encoding="utf-8") as fh:
                    converted = blender_to_bvh_axes(fh.read())
                with open(src, "w", encoding="utf-8") as fh:
                    fh.write(converted)
                if not any(weights.values()):
                    s.message = "all weights 0: the unstyled walk"
                    return {"FINISHED"}
                cmd = embed_command(s.command, src, dst, bpy.path.abspath(s.library), weights, s.strength)
                run = subprocess.run(cmd, capture_output=True, text=True)
                if run.returncode != 0:
                    lines = (run.stderr or run.stdout or "failed").strip().splitlines() or ["failed"]
                    s.message = lines[-1]
                    self.report({"ERROR"}, f"videoloop style embed failed: {s.message}")
                    return {"CANCELLED"}
                before = set(bpy.data.objects)
                bpy.ops.import_anim.bvh(
                    filepath=dst,
                    frame_start=lo,
                    update_scene_fps=False,
                    update_scene_duration=True,
                    rotate_mode="NATIVE",
                )
                new = [o for o in bpy.data.objects if o not in before]
                styled = new[0].animation_data.action
                styled.name = f"{base.name}_styled"
                obj.animation_data.action = styled
                for o in new:
                    data = o.data
                    bpy.data.objects.remove(o, do_unlink=True)
                    if data is not None and data.users == 0:
                        bpy.data.armatures.remove(data)
            bpy.context.view_layer.objects.active = obj
            obj.select_set(True)
            used = ", ".join(f"{k}={v:g}" for k, v in sorted(weights.items()) if v)
            s.message = f"applied {used}"
            scene.frame_end = max(scene.frame_end, int(styled.frame_range[1]))
            return {"FINISHED"}

    class VIDEOLOOP_OT_reset(bpy.types.Operator):
        """Give the armature its unstyled walk back"""

        bl_idname = "videoloop.reset_styles"
        bl_label = "Reset"

        def execute(self, context):
            obj = context.active_object
            name = obj.get("videoloop_unstyled_action") if obj else None
            if name and bpy.data.actions.get(name):
                obj.animation_data.action = bpy.data.actions[name]
            return {"FINISHED"}

    class VIDEOLOOP_PT_styles(bpy.types.Panel):
        bl_label = "videoloop styles"
        bl_space_type = "VIEW_3D"
        bl_region_type = "UI"
        bl_category = "videoloop"

        def draw(self, context):
            s = _settings(context)
            col = self.layout.column()
            col.prop(s, "library")
            col.operator("videoloop.refresh_styles")
            for item in s.styles:
                label = item.name + (f" ({item.method}{', pose ' + item.pose if item.pose else ''})")
                col.prop(item, "weight", text=label, slider=True)
            col.prop(s, "strength", slider=True)
            row = col.row()
            row.operator("videoloop.apply_styles")
            row.operator("videoloop.reset_styles")
            if s.message:
                col.label(text=s.message)

    _CLASSES = (
        VIDEOLOOP_PG_style,
        VIDEOLOOP_PG_settings,
        VIDEOLOOP_OT_refresh,
        VIDEOLOOP_OT_apply,
        VIDEOLOOP_OT_reset,
        VIDEOLOOP_PT_styles,
    )

    def _patch_bvh_importer():
        """Blender builds on Python >= 3.11 ship a BVH importer that opens files with mode 'rU'
        (removed in 3.11); give that module an ``open`` that drops the 'U'."""
        import builtins

        try:
            from io_anim_bvh import import_bvh
        except ImportError:
            return

        def _open(file, mode="r", *args, **kwargs):
            return builtins.open(file, mode.replace("U", ""), *args, **kwargs)

        import_bvh.open = _open

    def register():
        _patch_bvh_importer()
        for c in _CLASSES:
            bpy.utils.register_class(c)
        bpy.types.Scene.videoloop_styles = PointerProperty(type=VIDEOLOOP_PG_settings)

    def unregister():
        del bpy.types.Scene.videoloop_styles
        for c in reversed(_CLASSES):
            bpy.utils.unregister_class(c)
