"""A long BVH capture: exports draw only the loop's frames, never every frame before them.

The timing of ``videoloop find`` on a 100 000-frame capture is in
``benchmarks/limits.py`` (a measurement, not a unit test).
"""

from __future__ import annotations

import numpy as np

from videoloop.mocap.bvh import read_bvh, write_bvh
from videoloop.mocap.find import MOCAP_RENDER, iter_mocap_rgba
from videoloop.mocap.render import render_layout, render_rgba
from videoloop.mocap.synth import synthetic_walk


def test_chosen_frames_are_drawn_as_the_whole_render_draws_them(tmp_path):
    motion = synthetic_walk(n_strides=1.5).motion
    path = write_bvh(motion, tmp_path / "walk.bvh")
    read = read_bvh(path)
    layout = render_layout(read, config=MOCAP_RENDER)
    whole = list(render_rgba(read, config=MOCAP_RENDER, layout=layout))
    wanted = [40, 3, 40, 17]
    got = list(iter_mocap_rgba(path, wanted))
    assert [i for i, _ in got] == wanted
    for i, image in got:
        np.testing.assert_array_equal(image, whole[i])


def test_render_rgba_draws_only_the_frames_asked_for():
    motion = synthetic_walk(n_strides=1).motion
    images = list(render_rgba(motion, config=MOCAP_RENDER, frames=[5, 2]))
    whole = list(render_rgba(motion, config=MOCAP_RENDER))
    assert len(images) == 2
    np.testing.assert_array_equal(images[0], whole[5])
    np.testing.assert_array_equal(images[1], whole[2])


def test_an_export_draws_only_the_wanted_frames(tmp_path, monkeypatch):
    """Counts the images drawn: drawing every frame up to the loop (the old way) fails."""
    import videoloop.mocap.find as find_mod

    motion = synthetic_walk(n_strides=1.5).motion
    path = write_bvh(motion, tmp_path / "walk.bvh")
    drawn = []
    real = find_mod.render_rgba

    def counting(*args, **kwargs):
        for image in real(*args, **kwargs):
            drawn.append(image)
            yield image

    monkeypatch.setattr(find_mod, "render_rgba", counting)
    got = list(iter_mocap_rgba(path, [40, 3, 40, 17]))
    assert [i for i, _ in got] == [40, 3, 40, 17]
    assert len(drawn) == 3  # frames 3, 17 and 40, each once
