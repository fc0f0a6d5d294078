"""The package imports downward only (docs/ARCHITECTURE.md).

The import graph of ``src/ringnav`` is read with :mod:`ast`, counting every
import: module level, inside functions and under ``TYPE_CHECKING``. Three
rules are checked: no cycles among ringnav modules, the model packages never
import the layers above them, and ``viz`` never imports ``runner`` or
``studies``.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "ringnav"

#: Packages that hold the models; they sit below everything that runs them.
MODEL_PACKAGES = (
    "references",
    "plants",
    "controllers",
    "sim",
    "sensors",
    "estimation",
    "fleet",
)
#: What the model packages must never import.
ABOVE_MODELS = (
    "scenarios",
    "viz",
    "runner",
    "cli",
    "studies",
    "sweep",
    "benchmark",
    "reproduce",
    "ros2",
    "fleet_run",
)
#: What viz must never import: it takes a Trajectory or typed results.
ABOVE_VIZ = ("runner", "studies", "fleet_run")
#: The explorer page (a driver like the CLI): only the CLI imports it.
EXPLORE = "explore"
#: Not models, but at their level: they never import the layers above the models either.
BESIDE_MODELS = ("runtime", "metrics")


def module_name(path: Path, root: Path) -> str:
    """Dotted name of the module in ``path`` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """Absolute name of the module an ``ImportFrom`` names (relative imports too)."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def imports_of(tree: ast.AST, module: str, is_package: bool, known: Iterable[str]) -> set[str]:
    """Ringnav modules that ``tree`` imports, at any depth of the source."""
    known = set(known)

    def owner(name: str) -> str | None:
        # The longest known module that is ``name`` or contains it.
        while name:
            if name in known:
                return name
            name = name.rpartition(".")[0]
        return None

    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            # ``from ringnav.viz import figures`` imports the submodule;
            # ``from ringnav.viz import plot`` imports the package.
            names = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base
                for alias in node.names
            ]
        else:
            continue
        for name in names:
            target = owner(name)
            if target is not None and target != module:
                found.add(target)
    return found


def import_graph(root: Path = SRC, package: str = PACKAGE) -> dict[str, set[str]]:
    """Map each module of ``package`` to the package modules it imports."""
    files = sorted((root / package).rglob("*.py"))
    names = {module_name(p, root): p for p in files}
    graph: dict[str, set[str]] = {}
    for name, path in names.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[name] = imports_of(tree, name, path.name == "__init__.py", names)
    return graph


def find_cycle(graph: Mapping[str, set[str]]) -> list[str] | None:
    """One import cycle in ``graph`` as a list of modules, or ``None``."""
    white, grey, black = 0, 1, 2
    colour = dict.fromkeys(graph, white)
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = grey
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if colour.get(nxt, black) == grey:
                return [*stack[stack.index(nxt) :], nxt]
            if colour.get(nxt) == white:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        stack.pop()
        colour[node] = black
        return None

    for start in sorted(graph):
        if colour[start] == white:
            cycle = visit(start)
            if cycle:
                return cycle
    return None


def _within(module: str, layer: str) -> bool:
    name = f"{PACKAGE}.{layer}"
    return module == name or module.startswith(name + ".")


def forbidden_edges(
    graph: Mapping[str, set[str]], lower: Iterable[str], upper: Iterable[str]
) -> list[tuple[str, str]]:
    """Edges from a module of a ``lower`` layer to one of an ``upper`` layer."""
    lower, upper = tuple(lower), tuple(upper)
    return sorted(
        (src, dst)
        for src, targets in graph.items()
        if any(_within(src, layer) for layer in lower)
        for dst in targets
        if any(_within(dst, layer) for layer in upper)
    )


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph()


def test_graph_sees_the_package(graph: dict[str, set[str]]) -> None:
    # A sanity check on the parser: known edges are there.
    assert "ringnav.references.vdp" in graph
    assert "ringnav.errors" in graph["ringnav.references.vdp"]
    assert len(graph) > 50


def test_no_import_cycles(graph: dict[str, set[str]]) -> None:
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_models_do_not_import_the_layers_above(graph: dict[str, set[str]]) -> None:
    bad = forbidden_edges(graph, MODEL_PACKAGES, ABOVE_MODELS)
    assert not bad, "model package imports an upper layer: " + ", ".join(
        f"{a} -> {b}" for a, b in bad
    )


def test_runtime_and_metrics_stay_at_the_models_level(graph: dict[str, set[str]]) -> None:
    bad = forbidden_edges(graph, BESIDE_MODELS, ABOVE_MODELS)
    assert not bad, "runtime or metrics imports an upper layer: " + ", ".join(
        f"{a} -> {b}" for a, b in bad
    )


def test_viz_takes_results_not_runners(graph: dict[str, set[str]]) -> None:
    bad = forbidden_edges(graph, ("viz",), ABOVE_VIZ)
    assert not bad, "viz imports runner or studies: " + ", ".join(f"{a} -> {b}" for a, b in bad)


#: The ROS 2 node and robot: a driver layer only the CLI loads (its options: the endpoints).
ROS2_USERS = ("ringnav.cli", "ringnav.cli_options", "ringnav.ros2")


def test_ros2_is_a_driver_only_the_cli_loads(graph: dict[str, set[str]]) -> None:
    users = sorted(
        a
        for a, deps in graph.items()
        if any(d == "ringnav.ros2" or d.startswith("ringnav.ros2.") for d in deps)
        and not any(a == u or a.startswith(u + ".") for u in ROS2_USERS)
    )
    assert not users, "imports ringnav.ros2 (only the CLI may): " + ", ".join(users)
    # the wire contract is plain data: it loads without any optional extra or model
    assert graph["ringnav.ros2.contract"] <= {"ringnav.errors"}


def test_only_the_cli_imports_the_explorer(graph: dict[str, set[str]]) -> None:
    bad = sorted(
        (src, dst)
        for src, targets in graph.items()
        if not _within(src, EXPLORE) and src != f"{PACKAGE}.cli"
        for dst in targets
        if _within(dst, EXPLORE)
    )
    assert not bad, "imports the explorer: " + ", ".join(f"{a} -> {b}" for a, b in bad)
    assert f"{PACKAGE}.{EXPLORE}.app" in graph["ringnav.explore.serve"]


def test_checks_can_fail() -> None:
    # The checks themselves, on a small graph with the faults they look for.
    bad = {
        "ringnav.a": {"ringnav.b"},
        "ringnav.b": {"ringnav.c"},
        "ringnav.c": {"ringnav.a"},
        "ringnav.references.vdp": {"ringnav.viz.figures"},
        "ringnav.viz.figures": {"ringnav.runner"},
        "ringnav.runner": set(),
    }
    assert find_cycle(bad) == ["ringnav.a", "ringnav.b", "ringnav.c", "ringnav.a"]
    assert forbidden_edges(bad, MODEL_PACKAGES, ABOVE_MODELS) == [
        ("ringnav.references.vdp", "ringnav.viz.figures")
    ]
    assert forbidden_edges(bad, ("viz",), ABOVE_VIZ) == [("ringnav.viz.figures", "ringnav.runner")]
    tree = ast.parse("def f():\n    from ringnav.viz import figures\n")
    assert imports_of(tree, "ringnav.sim.loop", False, ["ringnav.viz", "ringnav.viz.figures"]) == {
        "ringnav.viz.figures"
    }
