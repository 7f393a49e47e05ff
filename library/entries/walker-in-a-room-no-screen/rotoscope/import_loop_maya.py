"""Import a videoloop loop into Maya: a free image plane cycling through the sequence.

Made by videoloop for the image sequence in this folder. It creates an image
plane (Y up, centimetres) of the images' aspect with the subject's feet on
the ground (y = 0) and its centre line at x = 0, using the sequence with a
frame extension driven by an expression that cycles it forever, a frame
offset for the first image number, and a frame cache; it sets the playback
range and the time unit to the loop's.

Run it in Maya's Script Editor (Python tab): File > Open Script..., then
Execute; or from Python:
    exec(open('/path/to/import_loop_maya.py').read())
If the images moved, call build('/new/folder').
"""

import os

import maya.cmds as cmds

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
 'width': 90}

_TIME_UNITS = {24.0: "film", 25.0: "pal", 30.0: "ntsc", 48.0: "show", 50.0: "palf", 60.0: "ntscf",
               15.0: "game", 23.976: "23.976fps", 29.97: "29.97fps", 59.94: "59.94fps"}


def find_folder(explicit=None):
    candidates = [explicit]
    try:
        candidates.append(os.path.dirname(os.path.abspath(__file__)))
    except NameError:
        pass
    for folder in candidates:
        if folder and os.path.isfile(os.path.join(folder, CONFIG["files"][0])):
            return folder
    raise RuntimeError("cannot find %s; call build('/folder/with/the/images')" % CONFIG["files"][0])


def _time_unit(fps):
    for rate, unit in _TIME_UNITS.items():
        if abs(rate - fps) < 0.01:
            return unit
    return "%gfps" % round(fps, 3)


def build(folder=None):
    """Create the image plane; return (transform, shape)."""
    folder = find_folder(folder)
    n = CONFIG["n_frames"]
    w, h = CONFIG["width"], CONFIG["height"]
    s = CONFIG["plane_height_cm"] / float(h)
    first = os.path.join(folder, CONFIG["files"][0]).replace("\\", "/")
    transform, shape = cmds.imagePlane(name=CONFIG["name"] + "_plate", fileName=first,
                                       width=w * s, height=h * s, showInAllViews=True)[:2]
    cmds.xform(transform, worldSpace=True,
               translation=((w / 2.0 - CONFIG["pivot_x"]) * s, (CONFIG["ground_line"] - h / 2.0) * s, 0.0))
    cmds.setAttr(shape + ".displayMode", 3)  # RGBA: show the alpha
    cmds.setAttr(shape + ".useFrameExtension", 1)
    cmds.setAttr(shape + ".frameOffset", CONFIG["first_number"] - 1)
    cmds.setAttr(shape + ".frameCache", n)
    # useFrameExtension connects "frameExtension = frame"; replace it with a cycling one
    for node in cmds.listConnections(shape + ".frameExtension", source=True, destination=False) or []:
        if cmds.nodeType(node) == "expression":
            cmds.delete(node)
    start = CONFIG["scene_start"]
    cmds.expression(
        name=CONFIG["name"] + "_cycle", object=shape, alwaysEvaluate=True, unitConversion="all",
        string="frameExtension = (floor(frame) - %d) - %d * floor((floor(frame) - %d) / %d.0) + 1;"
        % (start, n, start, n),
    )
    try:
        cmds.currentUnit(time=_time_unit(CONFIG["fps"]))
    except RuntimeError:
        cmds.warning("videoloop: Maya has no %g fps time unit; set it by hand" % CONFIG["fps"])
    end = start + n - 1
    cmds.playbackOptions(minTime=start, maxTime=end, animationStartTime=start, animationEndTime=end)
    cmds.currentTime(start)
    return transform, shape


if __name__ == "__main__":
    print("videoloop: created %s" % (build(),))
