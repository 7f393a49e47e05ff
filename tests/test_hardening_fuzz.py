"""Hardening: hypothesis fuzzing of report.json, style presets and a splice's frames/loop.json,
THROUGH THE CLI. Whatever one field becomes, the command ends with a documented exit code, at most one
line on stderr (never a traceback or an internal error), and its inputs untouched (issue 13)."""

import json
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import SAMPLES
from videoloop.cli import main
from videoloop.errors import EXIT_INPUT, EXIT_NO_LOOP, EXIT_OK, EXIT_OUTPUT, EXIT_USAGE
from videoloop.mocap.bvh import format_bvh
from videoloop.mocap.synth import synthetic_walk

DOCUMENTED = {EXIT_OK, EXIT_USAGE, EXIT_NO_LOOP, EXIT_INPUT, EXIT_OUTPUT}
FUZZ = settings(
    derandomize=True,
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

_leaf = (
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.sampled_from([0, -1, 1, 2**31, 10**9, 1e308, -1e308, 1e-300, 0.5])
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12)
    | st.sampled_from(["<img src=x onerror=alert(1)>", "../../etc/passwd", "/dev/zero", "abc", ""])
)
_json = st.recursive(
    _leaf,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)


def _paths(node, prefix=()):
    """Every key path in a JSON tree (lists: their first items only)."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node[:2]):
            yield from _paths(v, (*prefix, i))


def _mutate(tree, path, value, drop):
    if not path:
        return value
    node = tree
    for key in path[:-1]:
        node = node[key]
    if drop and isinstance(node, dict):
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return tree


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, err


def check(code, err):
    assert code in DOCUMENTED, err  # 1 would be an internal error: a bug
    assert "Traceback" not in err and "internal error" not in err, err
    if code == EXIT_USAGE:  # click's usage errors: "Usage:", "Try ...", "Error: <one line>"
        assert err.strip().splitlines()[-1].startswith("Error:"), err
    elif code != EXIT_OK:
        assert err.count("\n") == 1 and len(err) < 1000, err


def _digest(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    clip = root / "walk.mp4"
    shutil.copy(SAMPLES / "walker_green.mp4", clip)
    for args in (
        ["find", clip, "-o", root / "walk.loop", "-q"],
        [
            "splice",
            root / "walk.loop",
            root / "walk.loop",
            "-o",
            root / "spliced.loop",
            "--max-seam",
            "50",
            "-q",
        ],
    ):
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in args])
        assert exc.value.code == EXIT_OK
    (root / "n.bvh").write_text(format_bvh(synthetic_walk(n_strides=2).motion))
    (root / "o.bvh").write_text(format_bvh(synthetic_walk(n_strides=2, lean_deg=15, stride_frames=40).motion))
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "style",
                "learn",
                str(root / "n.bvh"),
                str(root / "o.bvh"),
                "--name",
                "old",
                "--library",
                str(root / "lib"),
                "-q",
            ]
        )
    assert exc.value.code == EXIT_OK
    return root


def _choose_path(data, tree):
    paths = sorted(set(_paths(tree)), key=repr)
    return data.draw(st.sampled_from(paths), label="path")


@FUZZ
@given(data=st.data(), value=_json, drop=st.booleans())
def test_fuzz_report_through_export(made, capsys, data, value, drop):
    tree = json.loads((made / "walk.loop" / "report.json").read_text())
    path = _choose_path(data, tree)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "walk.loop"
        shutil.copytree(made / "walk.loop", folder)
        (folder / "report.json").write_text(json.dumps(_mutate(tree, path, value, drop)))
        before, clip = _digest(folder), (made / "walk.mp4").read_bytes()
        code, err = run(["export", folder, "--gif", "-o", Path(tmp) / "out"], capsys)
        check(code, err)
        assert _digest(folder) == before and (made / "walk.mp4").read_bytes() == clip
        if code != EXIT_OK:
            assert not (Path(tmp) / "out" / "loop.gif").exists()


@FUZZ
@given(data=st.data(), value=_json, drop=st.booleans())
def test_fuzz_preset_through_style_embed(made, capsys, data, value, drop):
    tree = json.loads((made / "lib" / "styles" / "old.json").read_text())
    path = _choose_path(data, tree)
    with tempfile.TemporaryDirectory() as tmp:
        preset = Path(tmp) / "p.json"
        preset.write_text(json.dumps(_mutate(tree, path, value, drop)))
        before, walk = preset.read_bytes(), (made / "n.bvh").read_bytes()
        code, err = run(
            ["style", "embed", made / "n.bvh", "--style", preset, "-o", Path(tmp) / "s.bvh"], capsys
        )
        check(code, err)
        assert preset.read_bytes() == before and (made / "n.bvh").read_bytes() == walk
        if code != EXIT_OK:
            assert not (Path(tmp) / "s.bvh").exists()


@FUZZ
@given(data=st.data(), value=_json, drop=st.booleans())
def test_fuzz_loop_json_through_export(made, capsys, data, value, drop):
    tree = json.loads((made / "spliced.loop" / "frames" / "loop.json").read_text())
    path = _choose_path(data, tree)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "spliced.loop"
        shutil.copytree(made / "spliced.loop", folder)
        (folder / "frames" / "loop.json").write_text(json.dumps(_mutate(tree, path, value, drop)))
        before = _digest(folder)
        code, err = run(["export", folder, "--gif", "-o", Path(tmp) / "out"], capsys)
        check(code, err)
        assert _digest(folder) == before
