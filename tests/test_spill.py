"""Spill removal on fine detail: lit skin near the edge loses its olive cast, clothes keep their colours."""

from __future__ import annotations

import numpy as np
import pytest

from videoloop.matte.chroma import EDGE_SPILL_FRAC, unspill
from videoloop.matte.colour import KeyAxes

SCREEN = (30, 200, 40)
SKIN = (150, 105, 80)
TEAL = (40, 150, 170)
YELLOW = (220, 205, 40)
SPILL_G = 35  # green light the screen throws on what stands near it


def _scene():
    """A subject 200 px tall: a skin block with a thin finger, a teal and a yellow patch inside.

    Returns the frame, its alpha, the true (spill-free) colours and the masks of the finger,
    the patches' interiors and a teal strip at the edge.
    """
    h, w = 260, 200
    frame = np.empty((h, w, 3), np.float32)
    frame[:] = SCREEN
    alpha = np.zeros((h, w), np.float32)
    truth = frame.copy()
    body = np.zeros((h, w), bool)
    body[30:230, 40:140] = True
    finger = np.zeros((h, w), bool)
    finger[120:180, 140:144] = True  # 4 px wide (2 % of the height), sticking out to the right
    teal_edge = np.zeros((h, w), bool)
    teal_edge[40:60, 40:44] = True  # a cool colour along the silhouette's edge
    teal_in = np.zeros((h, w), bool)
    teal_in[60:110, 70:110] = True
    yellow_in = np.zeros((h, w), bool)
    yellow_in[150:200, 70:110] = True
    for mask, colour in (
        (body, SKIN),
        (finger, SKIN),
        (teal_edge, TEAL),
        (teal_in, TEAL),
        (yellow_in, YELLOW),
    ):
        truth[mask] = colour
    alpha[body | finger] = 1.0
    lit = truth.copy()
    # the screen's light reaches the finger and the rim, not deep inside
    rim = (body | finger) & ~_eroded(body | finger, 6)
    lit[rim, 1] += SPILL_G
    frame = np.where(alpha[..., None] > 0, lit, frame)
    return (
        np.clip(frame, 0, 255).astype(np.uint8),
        alpha,
        truth,
        {"finger": finger, "teal_edge": teal_edge, "teal_in": teal_in, "yellow_in": yellow_in},
    )


def _eroded(mask, r):
    import cv2

    return cv2.erode(mask.astype(np.uint8), np.ones((2 * r + 1, 2 * r + 1), np.uint8)).astype(bool)


@pytest.fixture(scope="module")
def scene():
    frame, alpha, truth, masks = _scene()
    out = unspill(frame, alpha, KeyAxes(SCREEN)).astype(np.float32)
    return frame, out, truth, masks


def test_lit_finger_loses_its_olive_cast(scene):
    frame, out, truth, masks = scene
    f = masks["finger"]
    # before: G 140 against R 150, an olive-yellow the gentle G <= max(R, B) limit does not touch
    assert np.abs(frame[f].astype(np.float32) - truth[f]).max() >= SPILL_G
    # the limit lowers G to (R + B) / 2 = 115 at most, 10 above the skin's own: most of the 35 goes
    g_err = np.abs(out[f, 1] - truth[f, 1])
    assert g_err.mean() < 0.4 * SPILL_G, g_err.mean()
    # red and blue are the finger's own
    assert np.abs(out[f][:, [0, 2]] - truth[f][:, [0, 2]]).max() <= 1.0


def test_clothes_inside_keep_their_colours(scene):
    _, out, truth, masks = scene
    for name in ("teal_in", "yellow_in"):
        m = masks[name]
        assert np.abs(out[m] - truth[m]).max() <= 1.0, name


def test_cool_colour_at_the_edge_is_not_shifted(scene):
    _, out, truth, masks = scene
    m = masks["teal_edge"]
    # teal under green light: G rose by 35 but stays under B, so only the gentle limit applies
    assert np.abs(out[m][:, [0, 2]] - truth[m][:, [0, 2]]).max() <= 1.0
    assert (out[m, 1] >= truth[m, 1] - 1.0).all()


def test_edge_band_scales_with_the_subject():
    """The same scene at twice the size keeps the finger's correction (the band is a fraction of height)."""
    frame, alpha, truth, masks = _scene()
    big = np.repeat(np.repeat(frame, 2, 0), 2, 1)
    big_a = np.repeat(np.repeat(alpha, 2, 0), 2, 1)
    big_t = np.repeat(np.repeat(truth, 2, 0), 2, 1)
    f = np.repeat(np.repeat(masks["finger"], 2, 0), 2, 1)
    out = unspill(big, big_a, KeyAxes(SCREEN)).astype(np.float32)
    assert EDGE_SPILL_FRAC * 400 * 0.75 >= 5  # a 10 px finger is inside the band's full-strength part
    assert np.abs(out[f, 1] - big_t[f, 1]).mean() < 0.4 * SPILL_G
