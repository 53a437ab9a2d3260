"""The pipeline runs one way (issue 11): every module of ``dexlang`` belongs to a layer, imports
only its own layer and the ones below it, and no modules import each other in a circle.

The graph is read from the source with :mod:`ast` (every ``import``, at module level or inside a
function, since a lazy import runs too; imports under ``if TYPE_CHECKING:`` are left out, as they
never run).  A stage's ``cli`` module is its command-line front end and belongs to the front ends.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "dexlang"

#: The layers from the bottom up; a module may import its own layer and the ones below.
LAYERS: tuple[tuple[str, frozenset[str]], ...] = (
    # what every stage shares: errors, lines, limits, shown units, colours, the IR and the
    # declarations of sensors and contact models; rotations, box corners and the unit table
    (
        "foundation",
        frozenset(
            {
                "dexlang",
                "errors",
                "source",
                "limits",
                "quantities",
                "resources",
                "paths",
                "colors",
                "compiled",
                "sensors",
                "contacts",
                "plan",
                "rotations",
                "boxes",
                "dimensions",
            }
        ),
    ),
    ("syntax", frozenset({"syntax"})),
    ("motion", frozenset({"motion"})),  # screw motions and time laws: math on IR types
    ("semantics", frozenset({"semantics"})),
    ("compiler", frozenset({"compiler"})),
    ("kinematics", frozenset({"kinematics"})),
    ("forces", frozenset({"forces"})),
    ("insertion", frozenset({"insertion"})),
    ("runtime", frozenset({"runtime"})),
    ("search", frozenset({"grasps", "sweep"})),  # many plans: grasp choice, sweeps
    (
        "front ends",
        frozenset({"cli", "__main__", "output", "completion", "repl", "preview", "lsp", "handview"}),
    ),
)
RANK = {stage: rank for rank, (_, stages) in enumerate(LAYERS) for stage in stages}
LAYER_NAME = [name for name, _ in LAYERS]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _type_checking_only(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and ast.unparse(node.test).split(".")[-1] == "TYPE_CHECKING"


def _imports(name: str, path: Path) -> set[str]:
    """The ``dexlang`` modules ``name`` imports (a ``from pkg import sub`` counts as ``pkg.sub``)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    stack: list[ast.AST] = [ast.parse(path.read_text(encoding="utf-8"))]
    while stack:
        node = stack.pop()
        if _type_checking_only(node):
            stack.extend(getattr(node, "orelse", []))
            continue
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, *([node.module] if node.module else [])])
            for alias in node.names:
                found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base)
        stack.extend(ast.iter_child_nodes(node))
    return {m for m in found if m.split(".")[0] == "dexlang" and m != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def stage(module: str) -> str:
    """The stage a module belongs to: its top-level part of ``dexlang`` (``cli`` for any ``*.cli``)."""
    parts = module.split(".")
    if parts[-1] == "cli":
        return "cli"
    return parts[1] if len(parts) > 1 else "dexlang"


def test_every_module_has_a_layer() -> None:
    unplaced = sorted({stage(m) for m in MODULES} - set(RANK))
    assert unplaced == [], f"place these in LAYERS (tests/test_architecture.py): {unplaced}"


def test_no_stage_imports_a_later_one() -> None:
    upward = sorted(
        f"{m} ({LAYER_NAME[RANK[stage(m)]]}) imports {t} ({LAYER_NAME[RANK[stage(t)]]})"
        for m, targets in GRAPH.items()
        for t in targets
        if stage(m) in RANK and stage(t) in RANK and RANK[stage(t)] > RANK[stage(m)]
    )
    assert upward == []


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """The circles of ``graph``: its strongly connected components of more than one module
    (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []
    for root, children_of_root in graph.items():
        if root in index:
            continue
        work = [(root, iter(sorted(children_of_root)))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next((c for c in children if c in graph), None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    circles.append(sorted(component))
    return circles


def test_no_modules_import_each_other_in_a_circle() -> None:
    # a package's __init__ re-exporting its modules is not a circle: the import goes down
    graph = defaultdict(set)
    for m, targets in GRAPH.items():
        graph[m] = {t for t in targets if not (MODULES[m].name == "__init__.py" and t.startswith(m + "."))}
    assert strongly_connected(dict(graph)) == []


@pytest.mark.parametrize(
    ("graph", "circles"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [["a", "b", "c"]]),
        ({"a": {"b"}, "b": set(), "c": {"b"}}, []),
        ({"a": {"a"}}, []),
        ({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"c"}}, [["a", "b"], ["c", "d"]]),
    ],
)
def test_the_circle_finder_finds_circles(graph: dict[str, set[str]], circles: list[list[str]]) -> None:
    assert sorted(strongly_connected(graph)) == circles


def test_the_graph_sees_lazy_imports_and_skips_type_checking_ones() -> None:
    assert "dexlang.compiler" in GRAPH["dexlang.runtime.cli"]  # imported inside run_run
    assert "dexlang.runtime.executor" not in GRAPH["dexlang.runtime.moves.base"]  # TYPE_CHECKING only
