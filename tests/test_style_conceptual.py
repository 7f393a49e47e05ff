"""The four-pose conceptual model: read from the paper, calibrated on its own examples."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from videoloop.mocap.synth import synthetic_walk
from videoloop.style.proportional.conceptual import ConceptualConfig, calibrate, classify_walk

ROOT = Path(__file__).resolve().parents[1]
BANDAI = ROOT / ".." / "shared" / "data" / "mocap" / "bandai-namco-1"


def _posed(spine=0.0, chest=0.0, neck=0.0):
    """The synthetic walker with its Spine, Chest and Neck bent forward by so many degrees."""
    m = synthetic_walk(n_strides=2).motion
    vals = m.values.copy()
    for joint, deg in (("Spine", spine), ("Chest", chest), ("Neck", neck)):
        vals[:, m.skeleton.column(m.skeleton.index(joint), "Xrotation")] = deg
    return m.replace(values=vals)


@pytest.mark.parametrize(
    "bends, pose",
    [
        ({"neck": 25.0}, "A"),  # the neck bent forward: a 'C', led by the head
        ({"spine": 10.0, "chest": 10.0}, "A"),  # hunched
        ({"spine": 6.0, "chest": -10.0}, "B"),  # trunk carried forward from the pelvis, chest out: the chest
        ({"spine": 1.2, "chest": -3.0}, "C"),  # upright and arched: the abdomen
        ({"spine": -6.0}, "D"),  # leaning back: the pelvis
    ],
)
def test_synthetic_postures(bends, pose):
    c = classify_walk(_posed(**bends))
    assert c.pose == pose, c.describe()


def test_thresholds_are_ordered():
    with pytest.raises(ValueError, match="pelvis_lean_deg"):
        ConceptualConfig(chest_lean_deg=0.0, pelvis_lean_deg=1.0)


@pytest.mark.skipif(not BANDAI.exists(), reason="shared Bandai takes not present")
def test_calibrated_on_the_papers_examples():
    sys.path.insert(0, str(ROOT / "evaluation"))
    from conceptual_poses import classify_takes, paper_examples

    cal, used = calibrate(paper_examples()), ConceptualConfig()
    for name in ("c_bend_deg", "chest_lean_deg", "pelvis_lean_deg"):
        assert getattr(cal, name) == pytest.approx(getattr(used, name), abs=0.05), name
    rows = {r["take"]: r for r in classify_takes()}
    misses = {t for t, r in rows.items() if r["paper"] is not None and r["pose"] != r["paper"]}
    # chimpira (arrogance, D in the paper) walks hunched with the head jutting; proud_001 leans back
    assert misses == {"chimpira_001", "chimpira_002", "proud_001"}
    assert rows["sad_001"]["pose"] == "A" and rows["proud_002"]["pose"] == "B"  # were C and D by eye
