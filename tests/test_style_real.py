"""Embedding styles learned from the Bandai Namco walks (skipped when ../shared/data is absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

from videoloop.mocap import read_bvh
from videoloop.mocap.gait import analyse_gait
from videoloop.mocap.pose import mean_posture, posture_gap
from videoloop.style import embed, learn

BANDAI = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"
pytestmark = pytest.mark.skipif(
    not (BANDAI / "dataset-1_walk_normal_001.bvh").exists(),
    reason="Bandai Namco walks not present in ../shared/data",
)


def _read(name):
    return read_bvh(BANDAI / f"dataset-1_walk_{name}.bvh")


@pytest.mark.parametrize("style", ["old", "tired"])
def test_embedding_closes_half_the_ceiling_and_follows_the_timing(style):
    n, s1, s2 = _read("normal_001"), _read(f"{style}_001"), _read(f"{style}_002")
    out = embed(n, learn(n, s1, name=style))
    pn, p1, p2, pe = (mean_posture(m) for m in (n, s1, s2, out))
    closed = posture_gap(pn, p2) - posture_gap(pe, p2)
    ceiling = posture_gap(pn, p2) - posture_gap(p1, p2)
    assert ceiling > 2.0 and closed >= 0.5 * ceiling
    step_out, step_s1 = analyse_gait(out).step_frames, analyse_gait(s1).step_frames
    assert abs(step_out - step_s1) <= 1.5
