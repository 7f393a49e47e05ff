"""Facts about the machine and the software a run was measured with."""

from __future__ import annotations

import os
import platform
import sys

__all__ = ["machine_facts"]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _mem_total_bytes() -> int | None:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def _blas() -> str:
    import numpy as np

    try:
        cfg = np.show_config(mode="dicts")
        b = cfg.get("Build Dependencies", {}).get("blas", {})
        return f"{b.get('name', '?')} {b.get('version', '')}".strip()
    except Exception:  # older numpy: no dict mode
        return "unknown"


def _version(mod: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(mod)
    except Exception:
        return None


def _source_digest() -> str | None:
    """sha1 of videoloop's *.py files as imported (the code under test changes between runs)."""
    import hashlib
    from pathlib import Path

    try:
        import videoloop
    except ImportError:
        return None
    root = Path(videoloop.__file__).parent
    h = hashlib.sha1()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


def machine_facts() -> dict:
    """CPU, cores, memory, OS and package versions, JSON-able."""
    import av
    import cv2
    import numpy as np

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    return {
        "cpu": _cpu_model(),
        "logical_cpus": os.cpu_count(),
        "usable_cpus": affinity,
        "memory_bytes": _mem_total_bytes(),
        "os": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "blas": _blas(),
        "opencv": cv2.__version__,
        "cv2_threads": cv2.getNumThreads(),
        "av": av.__version__,
        "ffmpeg_libs": {
            k: ".".join(map(str, v)) if isinstance(v, tuple) else str(v)
            for k, v in getattr(av, "library_versions", {}).items()
        },
        "moviepy": _version("moviepy"),
        "psutil": _version("psutil"),
        "videoloop": _version("videoloop"),
        "videoloop_source_sha1": _source_digest(),
    }
