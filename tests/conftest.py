"""Shared fixtures: synthetic clips written to disk, the shared real data."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED_DATA = ROOT.parent / "shared" / "data"
SAMPLES = ROOT / "samples"


def write_sequence(folder: Path, frames) -> Path:
    """Write frames as a lossless PNG sequence ``0000.png ...``; return the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    for k, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{k:04d}.png"), cv2.cvtColor(np.asarray(f), cv2.COLOR_RGB2BGR))
    return folder


def shared(rel: str) -> Path:
    """A file of ../shared/data, or skip the test when it is absent."""
    p = SHARED_DATA / rel
    if not p.exists():
        pytest.skip(f"shared data not present: {rel}")
    return p


@pytest.fixture
def shared_data():
    return shared
