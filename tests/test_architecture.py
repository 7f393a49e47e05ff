"""The house's shape: no import circle inside ``videoloop/``, and no module importing a higher layer.

Read from the source with ``ast`` (module-level and in-function imports
alike), so a lazy import cannot hide an upward arrow. The only imports left
out are the ``__getattr__`` bodies of package ``__init__`` files: those are
the documented lazy facades (``videoloop.export`` names ``export_loop``
without importing the reader; ``videoloop`` names ``find_loop``).

The layers, lowest first, are in ``ARCHITECTURE.md``; a new module must be
given one here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "videoloop"

#: Lowest first. A module may import modules of its own layer or lower ones.
#: Prefixes: ``videoloop.matte`` covers ``videoloop.matte.*``.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    (
        "base",
        (
            "videoloop._version",
            "videoloop.errors",
            "videoloop.fsutil",
            "videoloop.inputs",
            "videoloop.locations",
        ),
    ),
    (
        "stages",
        (
            "videoloop.source",
            "videoloop.matte",
            "videoloop.track",
            "videoloop.similarity",
            "videoloop.loop",
        ),
    ),
    (
        "mocap core",
        (
            "videoloop.mocap.conventions",
            "videoloop.mocap.motion",
            "videoloop.mocap.bvh",
            "videoloop.mocap.skeletons",
            "videoloop.mocap.body",
            "videoloop.mocap.pose",
            "videoloop.mocap.gait",
            "videoloop.mocap.feet",
            "videoloop.mocap.ik",
            "videoloop.mocap.synth",
            "videoloop.mocap.walking",
        ),
    ),
    ("writers", ("videoloop.export",)),  # the package's writers; its readers are below
    ("report", ("videoloop.report", "videoloop.mocap.render")),
    ("analysis", ("videoloop.scan", "videoloop.pipeline", "videoloop.mocap.find", "videoloop.mocap")),
    ("reread", ("videoloop.reread",)),
    (
        "delivery",
        (
            "videoloop.export.loop_frames",
            "videoloop.export.run",
            "videoloop.export.loop_folder",
            "videoloop.export.splice",
            "videoloop.export.crossfade",
            "videoloop.analyse",
        ),
    ),
    ("style", ("videoloop.style",)),
    ("library", ("videoloop.library",)),
    ("services", ("videoloop.batch", "videoloop.survey")),
    ("cli", ("videoloop.cli", "videoloop.__main__")),
    ("facade", ("videoloop",)),
]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every ``videoloop`` module `path` imports, resolved to absolute names."""
    tree = ast.parse(path.read_text())
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    skip: set[int] = set()
    if path.name == "__init__.py":
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and node.name == "__getattr__":
                skip |= {id(n) for n in ast.walk(node)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("videoloop"):
                out.add(target)
                # `from . import find` imports the submodule videoloop.cli.find
                for alias in node.names:
                    if (
                        (PACKAGE.parent / (target + "." + alias.name).replace(".", "/"))
                        .with_suffix(".py")
                        .exists()
                    ):
                        out.add(f"{target}.{alias.name}")
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("videoloop")}
    return out


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) - {_module_name(p)} for p in PACKAGE.rglob("*.py")}


def layer_of(module: str) -> int:
    """Index in LAYERS of the longest prefix naming `module`."""
    best, best_len = None, -1
    for k, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = k, len(prefix)
    if best is None:
        raise LookupError(f"{module} has no layer: add it to LAYERS in tests/test_architecture.py")
    return best


def test_every_module_has_a_layer():
    missing = [m for m in _graph() if _safe_layer(m) is None]
    assert not missing, f"modules without a layer (add them to LAYERS): {missing}"


def _safe_layer(module):
    try:
        return layer_of(module)
    except LookupError:
        return None


def test_no_module_imports_a_higher_layer():
    upward = []
    for module, targets in _graph().items():
        mine = _safe_layer(module)
        for target in targets:
            theirs = _safe_layer(target)
            if mine is not None and theirs is not None and theirs > mine:
                upward.append(f"{module} ({LAYERS[mine][0]}) -> {target} ({LAYERS[theirs][0]})")
    assert not upward, "imports of a higher layer:\n" + "\n".join(sorted(upward))


def test_no_import_circle():
    graph = _graph()
    # package __init__ files re-export their own submodules: an edge from a
    # package to its own child is not an arrow between stages
    edges = {m: {t for t in ts if not t.startswith(m + ".")} for m, ts in graph.items()}
    cycle = _find_cycle(edges)
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def _find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if nxt not in edges:
                continue
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if state.get(nxt) is None:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if state.get(node) is None:
            found = visit(node)
            if found:
                return found
    return None


@pytest.mark.parametrize(
    "edges, circle",
    [
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, ["a", "b", "c", "a"]),
        ({"a": {"b"}, "b": {"c"}, "c": set()}, None),
    ],
)
def test_the_circle_finder_finds_circles(edges, circle):
    assert _find_cycle(edges) == circle


def test_the_layer_check_sees_an_upward_import():
    # a stage importing the pipeline is exactly what the check exists for
    assert layer_of("videoloop.pipeline") > layer_of("videoloop.track")
    assert layer_of("videoloop.export.run") > layer_of("videoloop.reread") > layer_of("videoloop.export.gif")
