"""benchmarks.cpu_shares: perf's per-library samples grouped as the README's CPU table reads them."""

from __future__ import annotations

import shutil

from benchmarks import cpu_shares

REPORT = """# To display the perf.data header info, please use --header/--header-only options.
#
# Samples: 12K of event 'cpu-clock:pppH'
#
# Overhead  Shared Object
# ........  .................................................
#
    32.68%  libavcodec-6f073685.so.62.28.103
    13.85%  _multiarray_umath.cpython-311-x86_64-linux-gnu.so
    13.25%  libswscale-31d35fbf.so.9.5.103
    12.34%  libpython3.11.so.1.0
     9.70%  cv2.abi3.so
     7.90%  [kernel.kallsyms]
     5.73%  libc.so.6
     2.57%  libscipy_openblas64_-32a4b2a6.so
     0.58%  libavutil-cba138de.so.60.26.103
     0.29%  ld-linux-x86-64.so.2
     0.12%  frame.abi3.so
"""


def test_groups_sum_the_libraries_of_each_kind():
    shares = cpu_shares.shares_from_report(REPORT)
    assert shares == {
        "decoder": 32.68,
        "numpy": 13.85,
        "scaler": 13.25,
        "python": 12.34,
        "opencv": 9.7,
        "kernel": 7.9,
        "libc": 6.02,  # libc and the dynamic loader
        "blas": 2.57,
        "other": 0.7,  # libavutil and PyAV's own modules
    }
    assert abs(sum(shares.values()) - 99.01) < 1e-6


def test_header_lines_are_not_counted():
    assert cpu_shares.shares_from_report("# 50.00%  libavcodec.so\n") == {}


def test_without_perf_it_says_so_and_exits_2(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert cpu_shares.main([str(tmp_path / "clip.mp4")]) == 2
    assert "needs perf" in capsys.readouterr().err


def test_cpu_seconds_from_the_clock_event_or_the_sample_count():
    clock = "# Samples: 12K of event 'cpu-clock:pppH'\n# Event count (approx.): 24367000000\n"
    assert cpu_shares.cpu_seconds(clock, 999) == 24.367
    cycles = "# Samples: 12K of event 'cycles:P'\n# Event count (approx.): 99999\n"
    assert cpu_shares.cpu_seconds(cycles, 1000) == 12.0
    assert cpu_shares.cpu_seconds("no header", 1000) == 0.0


def test_the_timeline_counts_cores_busy_and_the_main_thread_apart():
    main = [(7, 10.0 + t / 1000) for t in range(300)]  # the first sample's thread, busy 0.3 s
    decoder = [(8, 10.1 + t / 1000) for t in range(100)]  # a second core in the middle bin
    bins = cpu_shares.busy_timeline(decoder + main, freq=1000)
    assert [b[0] for b in bins] == [0.0, 0.1, 0.2]
    assert [b[1] for b in bins] == [1.0, 2.0, 1.0]
    assert [b[2] for b in bins] == [1.0, 1.0, 1.0]
    assert cpu_shares.busy_timeline([], freq=1000) == []
