"""The Bandai Namco walks (../shared/data): parse, round trip, rigid bones, steps. Skipped when absent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from videoloop.mocap import format_bvh, forward_kinematics, parse_bvh, read_bvh
from videoloop.mocap.gait import analyse_gait
from videoloop.mocap.motion import local_translations

BANDAI = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"
FILES = sorted(BANDAI.glob("dataset-1_walk_*.bvh")) if BANDAI.is_dir() else []

pytestmark = pytest.mark.skipif(len(FILES) != 30, reason="Bandai Namco walks not present in ../shared/data")


@pytest.fixture(scope="module")
def motions():
    return {p.stem.removeprefix("dataset-1_walk_"): read_bvh(p) for p in FILES}


def test_all_30_parse(motions):
    assert len(motions) == 30
    for name, m in motions.items():
        assert m.skeleton.n_joints == 22 and m.skeleton.n_channels == 132, name
        assert m.fps == 30.0 and m.frame_time_s == 0.0333333
        assert m.n_frames >= 31


def test_all_round_trip(motions):
    for name, m in motions.items():
        back = parse_bvh(format_bvh(m))
        assert back.skeleton.same_as(m.skeleton, atol=5e-7 + 1e-9), name
        assert np.abs(back.values - m.values).max() <= 5e-7 + 1e-9, name


def test_bones_keep_their_length_under_fk(motions):
    for name, m in motions.items():
        P = forward_kinematics(m).positions
        t = local_translations(m)
        sk = m.skeleton
        # joints whose position channels move (Hips; the dummy root in normal_002) are not bones
        moving = {j for j in range(sk.n_joints) if np.ptp(t[:, j], axis=0).max() > 1e-6}
        bones = [(j, p) for j, p in enumerate(sk.parents) if p >= 0 and j not in moving]
        assert len(bones) >= 20
        L = np.stack([np.linalg.norm(P[:, j] - P[:, p], axis=-1) for j, p in bones], axis=1)
        assert np.ptp(L, axis=0).max() < 1e-6, name
        # the position channels replace the OFFSET: a reader that adds them doubles the bones
        np.testing.assert_allclose(L[0], [np.linalg.norm(sk.offsets[j]) for j, _ in bones], atol=1e-4)


def test_every_long_walk_has_alternating_steps(motions):
    for name, m in motions.items():
        if name == "normal_002":
            continue
        g = analyse_gait(m)
        assert len(g.steps) >= 8, name
        assert all(a.foot != b.foot for a, b in zip(g.steps, g.steps[1:]) if a.end == b.contact), name
        assert 10 <= g.step_frames <= 30, name
        for s in g.steps:
            assert s.contact <= s.down <= s.passing <= s.up < s.end, (name, s)
