"""Import a videoloop loop into Blender: an image plane playing the loop forever.

Made by videoloop for the image sequence in this folder. Like Blender's own
"Import Images as Planes", it adds one plane of the images' aspect to the
current scene, standing upright (facing -Y) with the subject's feet on the
ground and its centre line through the object's origin, textured with the
image sequence as an animated, cyclic texture with alpha; and it sets the
scene's frame range and frame rate to the loop's. Nothing else in the scene
is changed (a camera is added only when the scene has none). New names never
replace old ones: importing twice gives "loop" and "loop.001".

Where: at the 3D cursor (or --location X,Y,Z). When the plane would stand
inside an object already there (the startup scene's cube), it is moved
along +X until it is clear (--overlap keeps it where it is).

Run it
  - headless:        blender -b --python import_loop.py -- [options] [--save out.blend]
  - in a scene:      blender scene.blend --python import_loop.py -- [options]
  - or open it in Blender's Text Editor and press "Run Script" (the defaults).
Options after "--":
  --frames DIR                       the images' folder (default: this script's folder)
  --height H | --dpi N | --dpbu N    size: H units tall (default: the kit's, 2), or N pixels
                                     per inch, or N pixels per Blender unit
  --location X,Y,Z                   where the feet stand (default: the 3D cursor)
  --overlap                          stay there even inside another object
  --face-camera                      turn about Z to face the scene camera (Locked Track)
  --shader emission|principled|shadeless
                                     emission (default): the image as it is, unlit;
                                     principled: lit by the scene; shadeless: the image
                                     as it is to the camera, a diffuse card to light
  --alpha blend|clip|hashed          blend (default), clip (hard edge at 0.5), hashed
  --name NAME                        object name (default: the loop's)
  --save FILE.blend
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
 'pivot_x': 45,
 'plane_height': 2.0,
 'plane_height_cm': 200.0,
 'scene_start': 1,
 'source_frames': [28,
                   29,
                   30,
                   31,
                   32,
                   33,
                   34,
                   35,
                   36,
                   37,
                   38,
                   39,
                   40,
                   41,
                   42,
                   43,
                   44,
                   45,
                   46,
                   47,
                   48,
                   49,
                   50,
                   51],
 'width': 90}

SHADERS = ("emission", "principled", "shadeless")
ALPHA_MODES = ("blend", "clip", "hashed")
INCH_M = 0.0254


def parse_args(argv=None):
    """The options after "--" as a dict (see the module docstring); ValueError on a bad one."""
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    opts = {"shader": "emission", "alpha": "blend", "face_camera": False, "overlap": False}
    valued = {"--frames": "frames", "--save": "save", "--height": "height", "--dpi": "dpi",
              "--dpbu": "dpbu", "--location": "location", "--shader": "shader", "--alpha": "alpha",
              "--name": "name"}
    it = iter(argv)
    for arg in it:
        if arg in ("--face-camera", "--overlap"):
            opts[arg[2:].replace("-", "_")] = True
        elif arg in valued:
            try:
                opts[valued[arg]] = next(it)
            except StopIteration:
                raise ValueError("%s needs a value" % arg) from None
        else:
            raise ValueError("unknown option %r (see the top of import_loop.py)" % arg)
    for key in ("height", "dpi", "dpbu"):
        if key in opts:
            opts[key] = float(opts[key])
            if not opts[key] > 0:
                raise ValueError("--%s must be > 0, got %r" % (key, opts[key]))
    if sum(key in opts for key in ("height", "dpi", "dpbu")) > 1:
        raise ValueError("give one of --height, --dpi, --dpbu")
    if "location" in opts:
        parts = opts["location"].split(",")
        if len(parts) != 3:
            raise ValueError("--location expects X,Y,Z, got %r" % opts["location"])
        opts["location"] = tuple(float(p) for p in parts)
    if opts["shader"] not in SHADERS:
        raise ValueError("--shader: one of %s, got %r" % ("|".join(SHADERS), opts["shader"]))
    if opts["alpha"] not in ALPHA_MODES:
        raise ValueError("--alpha: one of %s, got %r" % ("|".join(ALPHA_MODES), opts["alpha"]))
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


def plane_height(scene, height=None, dpi=None, dpbu=None):
    """The plane's height in Blender units, as "Import Images as Planes" sizes it."""
    if dpi is not None:
        unit = scene.unit_settings.scale_length or 1.0
        return CONFIG["height"] / dpi * INCH_M / unit
    if dpbu is not None:
        return CONFIG["height"] / dpbu
    return CONFIG["plane_height"] if height is None else height


def _plane_mesh(name, size):
    w, h = CONFIG["width"], CONFIG["height"]
    s = size / float(h)
    x0, x1 = -CONFIG["pivot_x"] * s, (w - CONFIG["pivot_x"]) * s
    z0, z1 = -(h - CONFIG["ground_line"]) * s, CONFIG["ground_line"] * s
    mesh = bpy.data.meshes.new(name + "_plane")
    mesh.from_pydata([(x0, 0.0, z0), (x1, 0.0, z0), (x1, 0.0, z1), (x0, 0.0, z1)], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new(name="UVMap")
    for loop, co in zip(mesh.loops, [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]):
        uv.data[loop.index].uv = co
    mesh.update()
    return mesh


def _surface(nodes, links, tex, shader):
    """The opaque part of the material: a node whose first output is the shader."""
    if shader == "principled":
        node = nodes.new("ShaderNodeBsdfPrincipled")
        links.new(tex.outputs["Color"], node.inputs["Base Color"])
        node.inputs["Roughness"].default_value = 1.0
        if "Specular" in node.inputs:
            node.inputs["Specular"].default_value = 0.0
        return node
    emit = nodes.new("ShaderNodeEmission")
    links.new(tex.outputs["Color"], emit.inputs["Color"])
    if shader == "emission":
        return emit
    # shadeless: exactly the image to the camera, a diffuse card to every other ray
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    links.new(tex.outputs["Color"], diffuse.inputs["Color"])
    path = nodes.new("ShaderNodeLightPath")
    mix = nodes.new("ShaderNodeMixShader")
    mix.label = "shadeless"
    links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    links.new(diffuse.outputs["BSDF"], mix.inputs[1])
    links.new(emit.outputs["Emission"], mix.inputs[2])
    return mix


def _material(name, image, shader="emission", alpha="blend"):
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
    surface = _surface(nodes, links, tex, shader)
    coverage = tex.outputs["Alpha"]
    if alpha == "clip":  # the same hard edge in Cycles as EEVEE's alpha clip
        step = nodes.new("ShaderNodeMath")
        step.operation = "GREATER_THAN"
        step.inputs[1].default_value = 0.5
        links.new(coverage, step.inputs[0])
        coverage = step.outputs["Value"]
    clear = nodes.new("ShaderNodeBsdfTransparent")
    mix = nodes.new("ShaderNodeMixShader")
    mix.name = mix.label = "videoloop alpha"
    links.new(coverage, mix.inputs["Fac"])
    links.new(clear.outputs["BSDF"], mix.inputs[1])
    links.new(surface.outputs[0], mix.inputs[2])
    links.new(mix.outputs["Shader"], out.inputs["Surface"])
    for k, node in enumerate(nodes):
        node.location = (-900 + 200 * k, 0 if k % 2 else 250)
    if hasattr(mat, "surface_render_method"):  # Blender 4.2+
        mat.surface_render_method = "BLENDED" if alpha == "blend" else "DITHERED"
    if hasattr(mat, "blend_method"):
        mat.blend_method = {"blend": "BLEND", "clip": "CLIP", "hashed": "HASHED"}[alpha]
        mat.alpha_threshold = 0.5
    if hasattr(mat, "shadow_method"):
        mat.shadow_method = "HASHED" if alpha == "hashed" else "CLIP"
    mat["videoloop_shader"], mat["videoloop_alpha"] = shader, alpha
    return mat


def _set_scene(scene):
    scene.frame_start = CONFIG["scene_start"]
    scene.frame_end = CONFIG["scene_start"] + CONFIG["n_frames"] - 1
    scene.render.fps = CONFIG["fps_int"]
    scene.render.fps_base = CONFIG["fps_base"]
    scene.frame_set(scene.frame_start)


def _bounds(obj):
    """World-space axis-aligned bounds ((xmin, ymin, zmin), (xmax, ymax, zmax)) of an object."""
    corners = [obj.matrix_world @ _vector(c) for c in obj.bound_box]
    return (tuple(min(c[i] for c in corners) for i in range(3)),
            tuple(max(c[i] for c in corners) for i in range(3)))


def _vector(values):
    from mathutils import Vector

    return Vector(values)


def _overlaps(a, b, pad=1e-4):
    return all(a[0][i] < b[1][i] - pad and b[0][i] < a[1][i] - pad for i in range(3))


def _swept(bounds, location, turning):
    """Bounds of a plane that may turn about its vertical axis (``turning``): a cylinder's box."""
    if not turning:
        return bounds
    (x0, y0, z0), (x1, y1, z1) = bounds
    r = max(abs(x0 - location[0]), abs(x1 - location[0]), abs(y0 - location[1]), abs(y1 - location[1]))
    return (location[0] - r, location[1] - r, z0), (location[0] + r, location[1] + r, z1)


def _clear_place(scene, obj, turning=False):
    """Move ``obj`` along +X until its bounds meet no other object's (returns the shift)."""
    others = [_bounds(o) for o in scene.objects
              if o is not obj and o.type in ("MESH", "CURVE", "SURFACE", "META", "FONT")
              and o.visible_get()]
    shift = 0.0
    mine = _swept(_bounds(obj), obj.location, turning)
    width = mine[1][0] - mine[0][0]
    for _ in range(len(others) + 1):
        hit = [b for b in others if _overlaps(mine, b)]
        if not hit:
            break
        step = max(b[1][0] for b in hit) + 0.1 * width - mine[0][0]
        obj.location.x += step
        shift += step
        bpy.context.view_layer.update()
        mine = _swept(_bounds(obj), obj.location, turning)
    return shift


def _camera(scene, obj, size):
    if scene.camera is not None:
        return None
    name = obj.name + "_camera"
    cam_data = bpy.data.cameras.new(name)
    cam_data.type = "ORTHO"
    s = size / float(CONFIG["height"])
    cam_data.ortho_scale = max(CONFIG["width"], CONFIG["height"]) * s
    cam = bpy.data.objects.new(name, cam_data)
    centre_x = (CONFIG["width"] / 2.0 - CONFIG["pivot_x"]) * s
    centre_z = (CONFIG["ground_line"] - CONFIG["height"] / 2.0) * s
    x, y, z = obj.location
    cam.location = (x + centre_x, y - 10.0, z + centre_z)
    cam.rotation_euler = (1.5707963267948966, 0.0, 0.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x = CONFIG["width"]
    scene.render.resolution_y = CONFIG["height"]
    scene.render.film_transparent = True
    return cam


def build(folder=None, *, height=None, dpi=None, dpbu=None, location=None, overlap=False,
          face_camera=False, shader="emission", alpha="blend", name=None, **_ignored):
    """Add the loop plane to the current scene and return the object (see the module docstring)."""
    if shader not in SHADERS:
        raise ValueError("shader: one of %s, got %r" % (SHADERS, shader))
    if alpha not in ALPHA_MODES:
        raise ValueError("alpha: one of %s, got %r" % (ALPHA_MODES, alpha))
    folder = find_folder(folder)
    scene = bpy.context.scene
    name = name or CONFIG["name"]
    size = plane_height(scene, height=height, dpi=dpi, dpbu=dpbu)
    image = bpy.data.images.load(os.path.join(folder, CONFIG["files"][0]), check_existing=True)
    if image.users == 0 or not image.name.startswith(name + "_sequence"):
        image.name = name + "_sequence"
    image.source = "SEQUENCE"
    image.alpha_mode = "STRAIGHT"
    obj = bpy.data.objects.new(name, _plane_mesh(name, size))
    obj.data.materials.append(_material(obj.name, image, shader=shader, alpha=alpha))
    obj["videoloop_source_frames"] = CONFIG["source_frames"]
    obj["videoloop_height"] = size
    obj.location = location if location is not None else tuple(scene.cursor.location)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.update()
    obj["videoloop_shift_x"] = 0.0 if overlap else _clear_place(scene, obj, turning=face_camera)
    _set_scene(scene)
    _camera(scene, obj, size)
    if face_camera:
        track = obj.constraints.new("LOCKED_TRACK")
        track.name = "videoloop face camera"
        track.target = scene.camera
        track.track_axis = "TRACK_NEGATIVE_Y"
        track.lock_axis = "LOCK_Z"
    return obj


if __name__ == "__main__":
    try:
        _opts = parse_args()
    except ValueError as _err:
        print("videoloop import_loop.py: %s" % _err, file=sys.stderr)
        sys.exit(2)
    _obj = build(_opts.get("frames"), **_opts)
    _moved = " (moved %.3g along +X, clear of what was there)" % _obj["videoloop_shift_x"] \
        if _obj["videoloop_shift_x"] else ""
    print("videoloop: built %r at %s, %.3g units tall%s: %d frames at %.3f fps, cyclic" % (
        _obj.name, tuple(round(v, 4) for v in _obj.location), _obj["videoloop_height"], _moved,
        CONFIG["n_frames"], CONFIG["fps_int"] / CONFIG["fps_base"]))
    if "save" in _opts:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(_opts["save"]))
