"""The heat map: its title wraps instead of being clipped on small clips, and its axes have frame ticks."""

from __future__ import annotations

import types

import numpy as np
import pytest

from videoloop.export.similarity_map import (
    _caption,
    _text_strip,
    load_font,
    render_similarity_map,
    tick_step,
    wrap_text,
)


def fake_result(n, *, first=100, band=False):
    rng = np.random.default_rng(0)
    idx = np.arange(n)
    dp = np.abs(np.subtract.outer(idx, idx) % 6 - 3).astype(np.float32) + rng.random((n, n), np.float32) * 0.1
    loop = types.SimpleNamespace(start=first + 1, stop=first + n - 3, length=n - 3, seam_ratio=0.42)
    period = types.SimpleNamespace(
        profile=[np.nan, 1.0, 0.5, 0.2, 0.6, 1.0][: min(6, n)], minima=[3], period_frames=3
    )
    return types.SimpleNamespace(
        track=types.SimpleNamespace(usable=[True] * n),
        frames=list(range(first, first + n)),
        dp=None if band else dp,
        dp_lags=dp[:, :6] if band else None,
        loop=loop,
        good=True,
        selection=types.SimpleNamespace(alternatives=[], period=period),
    )


def ink(region):
    return (np.abs(region.astype(int) - 20).sum(axis=-1) > 120).sum()


def head_height(result, width):
    font = load_font(13)
    lines = [part for line in _caption(result, True) for part in wrap_text(line, width - 12, font)]
    return 8 + 17 * len(lines)


def test_title_wraps_instead_of_being_clipped():
    result = fake_result(8)
    result.good = False  # the longer caption ("(not good)")
    image = render_similarity_map(result)
    head = image[: head_height(result, image.shape[1])]
    assert ink(head[:, -5:]) == 0  # nothing runs off the right edge
    # on a narrow strip the lines wrap at spaces and keep every word
    font = load_font(13)
    lines = _caption(result, True)
    wrapped = [part for line in lines for part in wrap_text(line, 300, font)]
    assert len(wrapped) > len(lines) and " ".join(wrapped).split() == " ".join(lines).split()
    strip = _text_strip(lines, 312, font)
    assert strip.shape[0] == 8 + 17 * len(wrapped) and ink(strip[:, -5:]) == 0


@pytest.mark.parametrize("band", [False, True])
def test_axes_have_frame_ticks(band):
    n = 600 if band else 40  # the band is drawn one column a frame (for long clips)
    result = fake_result(n, first=100, band=band)
    image = render_similarity_map(result)
    body = image[head_height(result, image.shape[1]) :]
    left = body[:-150, :40]  # the tick labels down the side, on the dark margin
    assert (np.abs(left.astype(int) - 20).sum(axis=-1) == 0).mean() > 0.7
    rows = np.flatnonzero((np.abs(left.astype(int) - 20).sum(axis=-1) > 120).any(axis=1))
    assert rows.size > 40 and rows.max() - rows.min() > 200  # labels spread down the whole side
    # and across, in the strip under the map (above the lag profile's 120 px)
    under = body[-120 - 30 : -120, 44:]
    assert (np.abs(under.astype(int) - 20).sum(axis=-1) == 0).mean() > 0.7
    cols = np.flatnonzero((np.abs(under.astype(int) - 20).sum(axis=-1) > 120).any(axis=0))
    assert cols.size > 20 and cols.max() - cols.min() > 300


def test_tick_step():
    assert [tick_step(s) for s in (5, 11, 40, 100, 354, 1000, 4000)] == [1, 2, 5, 20, 50, 200, 500]
