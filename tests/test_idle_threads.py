"""The CLI quiets OpenBLAS's and OpenCV's idle threads before either library loads (issue 15)."""

from __future__ import annotations

import os
import subprocess
import sys

from videoloop.cli import IDLE_THREAD_SETTINGS

PROBE = (
    "import sys, os, videoloop.cli\n"
    "assert 'numpy' not in sys.modules and 'cv2' not in sys.modules, 'loaded before the settings'\n"
    "import numpy, cv2\n"
    "print(' '.join(os.environ.get(k, '-') for k in sorted(videoloop.cli.IDLE_THREAD_SETTINGS)))\n"
)


def _probe(env: dict) -> list[str]:
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_set_before_numpy_and_opencv_are_imported():
    env = {k: v for k, v in os.environ.items() if k not in IDLE_THREAD_SETTINGS}
    assert _probe(env) == [IDLE_THREAD_SETTINGS[k] for k in sorted(IDLE_THREAD_SETTINGS)]
    assert IDLE_THREAD_SETTINGS["OPENBLAS_THREAD_TIMEOUT"] == "4"


def test_a_users_own_values_win():
    env = {**os.environ, **dict.fromkeys(IDLE_THREAD_SETTINGS, "7")}
    assert _probe(env) == ["7"] * len(IDLE_THREAD_SETTINGS)
