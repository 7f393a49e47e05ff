"""BVH reading and writing: layouts, exact frame time, round trips, malformed files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from videoloop.errors import InputUnreadable, OutputRefused
from videoloop.mocap import Motion, Skeleton, format_bvh, forward_kinematics, parse_bvh, read_bvh, write_bvh
from videoloop.mocap.synth import synthetic_walk, turning_joint

DATA = Path(__file__).parent / "data"


def test_odd_layout_known_answer():
    # position channels on a child joint replace its OFFSET; the root has only X/Z position
    m = read_bvh(DATA / "odd_layout.bvh")
    assert m.skeleton.names == ("Base", "Slider")
    assert m.skeleton.channels[0] == ("Yrotation", "Xposition", "Zposition")
    assert m.fps == pytest.approx(29.97, abs=1e-3)
    assert m.frame_time_s == 0.0333667
    fk = forward_kinematics(m)
    np.testing.assert_allclose(fk.positions[0], [[10, 2, 20], [10, 9, 20]], atol=1e-9)
    np.testing.assert_allclose(fk.end_sites[0, 1], [12, 9, 20], atol=1e-9)
    np.testing.assert_allclose(fk.positions[1], [[0, 2, 0], [1, 7, 0]], atol=1e-9)
    np.testing.assert_allclose(fk.end_sites[1, 1], [1, 5, 0], atol=1e-9)


def test_turning_joint_one_degree_per_frame():
    m = parse_bvh(format_bvh(turning_joint(n_frames=361)))
    tip = forward_kinematics(m).end_sites[:, 3]
    # Joint1 sits at (0, 10, 0); the chain above it (30 long) turns about Z by t degrees
    t = np.deg2rad(np.arange(361))
    np.testing.assert_allclose(tip[:, 0], -30 * np.sin(t), atol=1e-5)
    np.testing.assert_allclose(tip[:, 1], 10 + 30 * np.cos(t), atol=1e-5)


def test_frame_time_is_kept_exactly(tmp_path):
    m = turning_joint(n_frames=4).replace(frame_time_s=1 / 29.97)
    back = read_bvh(write_bvh(m, tmp_path / "a.bvh"))
    assert back.frame_time_s == m.frame_time_s
    assert back.fps == pytest.approx(29.97, rel=1e-9)
    assert parse_bvh(format_bvh(m).replace(repr(1 / 29.97), "0.0333333")).fps == 30.0


def test_write_keeps_channel_order_and_values(tmp_path):
    m = read_bvh(DATA / "odd_layout.bvh")
    p = write_bvh(m, tmp_path / "odd.bvh")
    back = read_bvh(p)
    assert back.skeleton.channels == m.skeleton.channels
    assert back.skeleton.same_as(m.skeleton)
    np.testing.assert_array_equal(back.values, m.values)
    with pytest.raises(OutputRefused):
        write_bvh(m, p)
    write_bvh(m, p, force=True)


def test_round_trip_walk_to_written_precision():
    m = synthetic_walk(n_strides=2).motion
    for precision in (6, 3):
        back = parse_bvh(format_bvh(m, precision=precision))
        assert np.abs(back.values - m.values).max() <= 0.5 * 10.0**-precision + 1e-12
        again = parse_bvh(format_bvh(back, precision=precision))
        np.testing.assert_array_equal(again.values, back.values)


_CHANNEL_SETS = st.lists(
    st.sampled_from(["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"]),
    unique=True,
    max_size=6,
)


@st.composite
def motions(draw):
    n = draw(st.integers(1, 6))
    parents = [-1]
    for j in range(1, n):  # depth-first order: the parent is the previous joint or one of its ancestors
        chain = [j - 1]
        while parents[chain[-1]] >= 0:
            chain.append(parents[chain[-1]])
        parents.append(draw(st.sampled_from(chain + [-1])))
    offsets = draw(
        st.lists(
            st.lists(st.floats(-100, 100, allow_nan=False), min_size=3, max_size=3), min_size=n, max_size=n
        )
    )
    channels = [tuple(draw(_CHANNEL_SETS)) for _ in range(n)]
    leaf = [j not in parents for j in range(n)]
    ends = [np.array([0.0, 1.0, 2.0]) if leaf[j] and draw(st.booleans()) else None for j in range(n)]
    sk = Skeleton(
        names=tuple(f"j{j}" for j in range(n)),
        parents=tuple(parents),
        offsets=np.array(offsets),
        channels=tuple(channels),
        end_sites=tuple(ends),
    )
    T = draw(st.integers(0, 4))
    seed = draw(st.integers(0, 2**16))
    vals = np.random.default_rng(seed).uniform(-400, 400, size=(T, sk.n_channels))
    ft = draw(st.sampled_from([1 / 30, 0.0333333, 1 / 29.97, 0.008333, 0.1]))
    return Motion(sk, vals, ft)


@settings(derandomize=True, max_examples=60, deadline=None)
@given(motions())
def test_round_trip_any_layout(m):
    back = parse_bvh(format_bvh(m))
    assert back.skeleton.same_as(m.skeleton, atol=5e-7 + 1e-9)
    assert back.skeleton.parents == m.skeleton.parents
    assert back.frame_time_s == m.frame_time_s
    assert np.abs(back.values - m.values).max(initial=0) <= 5e-7 + 1e-9
    if m.n_frames:
        np.testing.assert_allclose(
            forward_kinematics(back).positions, forward_kinematics(m).positions, atol=1e-4
        )


_GOOD = format_bvh(turning_joint(n_frames=3))


def _mutate(text: str, edits) -> str:
    toks = text.split(" ")
    for kind, pos, junk in edits:
        if not toks:
            break
        i = pos % len(toks)
        if kind == 0:
            del toks[i]
        elif kind == 1:
            toks.insert(i, junk)
        else:
            toks[i] = junk
    return " ".join(toks)


@settings(derandomize=True, max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.integers(0, 2),
            st.integers(0, 10_000),
            st.sampled_from(
                [
                    "{",
                    "}",
                    "nan",
                    "x",
                    "-1",
                    "1e999",
                    "JOINT",
                    "MOTION",
                    "\n",
                    "7",
                    "CHANNELS",
                    "Frames:",
                    "End",
                    "0.5",
                    "",
                ]
            ),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_reader_succeeds_or_raises_input_unreadable(edits):
    text = _mutate(_GOOD, edits)
    try:
        with np.errstate(all="ignore"):
            m = parse_bvh(text)
    except InputUnreadable as err:
        assert "line " in str(err)
    except UserWarning:
        pass  # extra frame lines after the declared ones: reported as a warning
    else:
        assert np.isfinite(m.values).all()
        assert m.values.shape == (m.n_frames, m.skeleton.n_channels)


@pytest.mark.parametrize(
    "edit, line, words",
    [
        (lambda t: t.replace("MOTION", "MOTIONS"), None, "no MOTION"),
        (lambda t: t.replace("Frames: 3", "Frames: 4"), 31, "only 3 frame lines"),
        (lambda t: t.replace("Frames: 3", "Frames: 1000000000000"), 27, "not in 0.."),
        (lambda t: t.replace("CHANNELS 3", "CHANNELS 1000000", 1), 9, "not in 0..6"),
        (lambda t: t.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation", 1), 9, "unknown channel"),
        (
            lambda t: t.rstrip("\n").rsplit("\n", 1)[0] + "\n0 0 0 0 0 0 2 0 0 0 0 0 0 0\n",
            31,
            "has 14 values",
        ),
        (
            lambda t: t.rstrip("\n").rsplit("\n", 1)[0] + "\n0 0 0 0 0 0 2 0 0 0 0 0 0 0 zero\n",
            31,
            "'zero' is not",
        ),
        (
            lambda t: t.rstrip("\n").rsplit("\n", 1)[0] + "\n0 0 0 0 0 0 2 0 0 0 0 0 0 0 nan\n",
            31,
            "not finite",
        ),
        (lambda t: t.replace("Frame Time: ", "Frame Time: -"), 28, "must be in 0.0001..100"),
        (lambda t: t.replace("OFFSET 0 10 0", "OFFSET 0 ten 0", 1), 8, "not a number"),
        (lambda t: t.replace("\t}\n", "\n", 1), None, "not closed"),
        (lambda t: "hello\n" + t, 1, "does not start with HIERARCHY"),
        (lambda t: t.replace("Joint2", "Joint1"), 10, "duplicate joint name"),
    ],
)
def test_malformed_files_name_line_and_reason(tmp_path, edit, line, words):
    bad = edit(_GOOD)
    assert bad != _GOOD
    p = tmp_path / "bad.bvh"
    p.write_text(bad)
    with pytest.raises(InputUnreadable) as info:
        read_bvh(p)
    msg = str(info.value)
    assert msg.startswith(str(p))
    assert words in msg
    if line is not None:
        assert f"line {line}:" in msg


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(InputUnreadable, match="no such file"):
        read_bvh(tmp_path / "nope.bvh")
    (tmp_path / "bin.bvh").write_bytes(b"\x00\x01\x02HIERARCHY")
    with pytest.raises(InputUnreadable, match="NUL"):
        read_bvh(tmp_path / "bin.bvh")
    with pytest.raises(InputUnreadable, match="folder"):
        read_bvh(tmp_path)


def test_extra_frame_lines_warn():
    text = _GOOD + "0 " * 15 + "\n"
    with pytest.warns(UserWarning, match="1 frame line"):
        m = parse_bvh(text)
    assert m.n_frames == 3
