"""Import a videoloop loop into Blender: an image plane playing the loop forever.

Made by videoloop for the image sequence in this folder. It builds a plane of
the images' aspect, standing upright (facing -Y) with the subject's feet on
the ground (z = 0) and its centre line at x = 0, textured with the image
sequence as an animated, alpha-blended, cyclic texture; and it sets the
scene's frame range and frame rate to the loop's. Nothing else in the scene
is changed (a camera is added only when the scene has none).

Run it
  - headless:        blender -b --python import_loop.py -- [--save out.blend]
  - in a scene:      blender scene.blend --python import_loop.py
  - or open it in Blender's Text Editor and press "Run Script".
Options after "--": --frames DIR (the images' folder; default: this script's
folder, then the folder it was exported to), --save FILE.blend.
"""

import os
import sys

import bpy

CONFIG = {'files': ['loop.0001.png',
           'loop.0002.png',
           'loop.0003.png',
           'loop.0004.png',
           'loop.0005.png',
           'loop.0006.png',
           'loop.0007.png',
           'loop.0008.png',
           'loop.0009.png',
           'loop.0010.png',
           'loop.0011.png',
           'loop.0012.png',
           'loop.0013.png',
           'loop.0014.png',
           'loop.0015.png',
           'loop.0016.png',
           'loop.0017.png',
           'loop.0018.png',
           'loop.0019.png',
           'loop.0020.png',
           'loop.0021.png',
           'loop.0022.png',
           'loop.0023.png',
           'loop.0024.png'],
 'first_number': 1,
 'fps': 25.0,
 'fps_base': 1.0,
 'fps_int': 25,
 'ground_line': 117,
 'height': 126,
 'n_frames': 24,
 'name': 'loop',
 'pivot_x': 39,
 'plane_height': 2.0,
 'plane_height_cm': 200.0,
 'scene_start': 1,
 'source_frames': [54,
                   55,
                   56,
                   57,
                   58,
                   59,
                   60,
                   61,
                   62,
                   63,
                   64,
                   65,
                   66,
                   67,
                   68,
                   69,
                   70,
                   71,
                   72,
                   73,
                   74,
                   75,
                   76,
                   77],
 'width': 78}


def _args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    opts = {}
    for key in ("--frames", "--save"):
        if key in argv and argv.index(key) + 1 < len(argv):
            opts[key] = argv[argv.index(key) + 1]
    return opts


def find_folder(explicit=None):
    """The folder holding the images: --frames, this script's folder, or its text block's."""
    candidates = [explicit]
    try:
        candidates.append(os.path.dirname(os.path.abspath(__file__)))
    except NameError:
        pass
    for text in bpy.data.texts:
        if text.filepath:
            candidates.append(os.path.dirname(bpy.path.abspath(text.filepath)))
    for folder in candidates:
        if folder and os.path.isfile(os.path.join(folder, CONFIG["files"][0])):
            return folder
    raise FileNotFoundError(
        "cannot find %s; pass the folder with: blender --python import_loop.py -- --frames DIR"
        % CONFIG["files"][0]
    )


def _plane_mesh(name):
    w, h = CONFIG["width"], CONFIG["height"]
    s = CONFIG["plane_height"] / float(h)
    x0, x1 = -CONFIG["pivot_x"] * s, (w - CONFIG["pivot_x"]) * s
    z0, z1 = -(h - CONFIG["ground_line"]) * s, CONFIG["ground_line"] * s
    mesh = bpy.data.meshes.new(name + "_plane")
    mesh.from_pydata([(x0, 0.0, z0), (x1, 0.0, z0), (x1, 0.0, z1), (x0, 0.0, z1)], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new(name="UVMap")
    for loop, co in zip(mesh.loops, [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]):
        uv.data[loop.index].uv = co
    mesh.update()
    return mesh


def _material(name, image):
    mat = bpy.data.materials.new(name + "_loop")
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    tex = nodes.new("ShaderNodeTexImage")
    tex.name = tex.label = "videoloop sequence"
    tex.image = image
    user = tex.image_user
    user.frame_duration = CONFIG["n_frames"]
    user.frame_start = CONFIG["scene_start"]
    user.frame_offset = CONFIG["first_number"] - 1
    user.use_cyclic = True
    user.use_auto_refresh = True
    emit = nodes.new("ShaderNodeEmission")
    clear = nodes.new("ShaderNodeBsdfTransparent")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(tex.outputs["Color"], emit.inputs["Color"])
    links.new(tex.outputs["Alpha"], mix.inputs["Fac"])
    links.new(clear.outputs["BSDF"], mix.inputs[1])
    links.new(emit.outputs["Emission"], mix.inputs[2])
    links.new(mix.outputs["Shader"], out.inputs["Surface"])
    for node, x in ((tex, -600), (emit, -300), (clear, -300), (mix, -100), (out, 100)):
        node.location = (x, 300 if node is clear else 0)
    if hasattr(mat, "surface_render_method"):  # Blender 4.2+
        mat.surface_render_method = "BLENDED"
    if hasattr(mat, "blend_method"):
        try:
            mat.blend_method = "BLEND"
        except TypeError:
            pass
    if hasattr(mat, "shadow_method"):
        mat.shadow_method = "CLIP"
    return mat


def _set_scene(scene):
    scene.frame_start = CONFIG["scene_start"]
    scene.frame_end = CONFIG["scene_start"] + CONFIG["n_frames"] - 1
    scene.render.fps = CONFIG["fps_int"]
    scene.render.fps_base = CONFIG["fps_base"]
    scene.frame_set(scene.frame_start)


def _camera(scene, obj):
    if scene.camera is not None:
        return
    cam_data = bpy.data.cameras.new(CONFIG["name"] + "_camera")
    cam_data.type = "ORTHO"
    s = CONFIG["plane_height"] / float(CONFIG["height"])
    cam_data.ortho_scale = max(CONFIG["width"], CONFIG["height"]) * s
    cam = bpy.data.objects.new(CONFIG["name"] + "_camera", cam_data)
    centre_x = (CONFIG["width"] / 2.0 - CONFIG["pivot_x"]) * s
    centre_z = (CONFIG["ground_line"] - CONFIG["height"] / 2.0) * s
    cam.location = (centre_x, -10.0, centre_z)
    cam.rotation_euler = (1.5707963267948966, 0.0, 0.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x = CONFIG["width"]
    scene.render.resolution_y = CONFIG["height"]
    scene.render.film_transparent = True


def build(folder=None):
    """Create the loop plane in the current scene and return the object."""
    folder = find_folder(folder)
    scene = bpy.context.scene
    name = CONFIG["name"]
    image = bpy.data.images.load(os.path.join(folder, CONFIG["files"][0]), check_existing=True)
    image.name = name + "_sequence"
    image.source = "SEQUENCE"
    image.alpha_mode = "STRAIGHT"
    obj = bpy.data.objects.new(name, _plane_mesh(name))
    obj.data.materials.append(_material(name, image))
    obj["videoloop_source_frames"] = CONFIG["source_frames"]
    scene.collection.objects.link(obj)
    _set_scene(scene)
    _camera(scene, obj)
    return obj


if __name__ == "__main__":
    _opts = _args()
    _obj = build(_opts.get("--frames"))
    print("videoloop: built %r: %d frames at %.3f fps, cyclic" % (
        _obj.name, CONFIG["n_frames"], CONFIG["fps_int"] / CONFIG["fps_base"]))
    if "--save" in _opts:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(_opts["--save"]))
