"""The package imports downward only (docs/ARCHITECTURE.md).

The import graph of ``src/ringnav`` is read with :mod:`ast`, counting every
import: module level, inside functions and under ``TYPE_CHECKING``. Checked:
no cycles among ringnav modules; no loops among the top-level packages beyond
the listed ones; every package in a layer, importing its layer or lower ones;
the model packages never import the layers above them; ``viz`` never imports
the drivers or ``studies``; who may import ``ros2`` and ``explore``; and the
diagram, import table and module map of docs/ARCHITECTURE.md against the code.
"""

from __future__ import annotations

import ast
import re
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
    "dispatch",
    "scenarios",
    "viz",
    "drivers",
    "cli",
    "studies",
    "sweep",
    "benchmark",
    "reports",
    "ros2",
    "explore",
)
#: What viz must never import: it takes a Trajectory or typed results.
ABOVE_VIZ = ("drivers", "studies")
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
    assert "ringnav.core.errors" in graph["ringnav.references.vdp"]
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


#: The ROS 2 node and robot: a driver layer only the CLI loads (its options: the endpoints;
#: its subcommands: ``ringnav.cli.ros2``).
ROS2_USERS = ("ringnav.cli", "ringnav.drivers.options", "ringnav.ros2")


def test_ros2_is_a_driver_only_the_cli_loads(graph: dict[str, set[str]]) -> None:
    users = sorted(
        a
        for a, deps in graph.items()
        if any(d == "ringnav.ros2" or d.startswith("ringnav.ros2.") for d in deps)
        and not any(a == u or a.startswith(u + ".") for u in ROS2_USERS)
    )
    assert not users, "imports ringnav.ros2 (only the CLI may): " + ", ".join(users)
    # the wire contract is plain data: it loads without any optional extra or model
    assert graph["ringnav.ros2.contract"] <= {"ringnav.core.errors"}


def test_only_the_cli_imports_the_explorer(graph: dict[str, set[str]]) -> None:
    bad = sorted(
        (src, dst)
        for src, targets in graph.items()
        if not _within(src, EXPLORE) and not _within(src, "cli")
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
        "ringnav.viz.figures": {"ringnav.drivers.runner"},
        "ringnav.drivers.runner": set(),
    }
    assert find_cycle(bad) == ["ringnav.a", "ringnav.b", "ringnav.c", "ringnav.a"]
    assert forbidden_edges(bad, MODEL_PACKAGES, ABOVE_MODELS) == [
        ("ringnav.references.vdp", "ringnav.viz.figures")
    ]
    assert forbidden_edges(bad, ("viz",), ABOVE_VIZ) == [
        ("ringnav.viz.figures", "ringnav.drivers.runner")
    ]
    tree = ast.parse("def f():\n    from ringnav.viz import figures\n")
    assert imports_of(tree, "ringnav.sim.loop", False, ["ringnav.viz", "ringnav.viz.figures"]) == {
        "ringnav.viz.figures"
    }


# --- Packages and layers -------------------------------------------------------------
#
# The module graph above can be acyclic while two packages import each other
# through different modules (``sim.sampled -> batch.single`` and
# ``batch.closed_loop -> sim.rk4``); importing either package then loads the
# other's face. Here each top-level package (or loose root module) of ringnav is
# one node, and each node sits in one layer of docs/ARCHITECTURE.md.

#: The layers, bottom up. A package imports only from its own layer or a lower one.
LAYERS: dict[str, tuple[str, ...]] = {
    "foundations": ("core",),
    "models": ("references", "sensors", "plants", "controllers"),
    "engines": ("sim", "metrics", "estimation", "batch", "fleet", "runtime"),
    "configuration": ("dispatch", "scenarios"),
    "results and figures": ("io", "viz"),
    "drivers": (
        "drivers",
        "studies",
        "sweep",
        "benchmark",
        "reports",
        "explore",
        "envs",
        "learn",
        "ros2",
        "cli",
        "__main__",
    ),
}

#: Package loops that remain (each a set of packages that import each other):
#: none. A loop added fails the test; listing one here is the only way to let it
#: stand, and a listed loop that is fixed fails the test until it is removed.
KNOWN_PACKAGE_LOOPS: frozenset[frozenset[str]] = frozenset()
#: Imports from a lower layer to a higher one that remain (same rule as above).
KNOWN_UPWARD_IMPORTS: frozenset[tuple[str, str]] = frozenset()


def package_of(module: str) -> str:
    """The top-level package (or root module) of ``module``, without ``ringnav.``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def package_graph(graph: Mapping[str, set[str]]) -> dict[str, set[str]]:
    """Collapse the module graph onto top-level packages (self-edges dropped)."""
    packages: dict[str, set[str]] = {}
    for src, targets in graph.items():
        if src == PACKAGE:
            continue
        deps = packages.setdefault(package_of(src), set())
        deps.update(package_of(t) for t in targets if t != PACKAGE)
    for name, deps in packages.items():
        deps.discard(name)
    return packages


def strong_components(graph: Mapping[str, set[str]]) -> set[frozenset[str]]:
    """The loops of ``graph``: its strongly connected components of two or more nodes."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: set[frozenset[str]] = set()

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = _pop_down_to(stack, node)
            if len(component) > 1:
                found.add(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _pop_down_to(stack: list[str], node: str) -> frozenset[str]:
    """Pop ``stack`` down to ``node``, included: the strongly connected component it roots."""
    cut = len(stack) - 1 - stack[::-1].index(node)
    component = frozenset(stack[cut:])
    del stack[cut:]
    return component


def layer_of(package: str) -> int:
    """Position of ``package``'s layer in :data:`LAYERS` (0 is the bottom)."""
    for i, members in enumerate(LAYERS.values()):
        if package in members:
            return i
    raise KeyError(package)


def upward_imports(packages: Mapping[str, set[str]]) -> set[tuple[str, str]]:
    """Edges from a package to one of a higher layer."""
    return {(a, b) for a, deps in packages.items() for b in deps if layer_of(b) > layer_of(a)}


def _loops_text(loops: Iterable[frozenset[str]], packages: Mapping[str, set[str]]) -> str:
    return "; ".join(
        " <-> ".join(sorted(loop))
        + " ("
        + ", ".join(f"{a} -> {b}" for a in sorted(loop) for b in sorted(packages[a] & loop))
        + ")"
        for loop in sorted(loops, key=sorted)
    )


@pytest.fixture(scope="module")
def packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    return package_graph(graph)


def test_every_package_has_a_layer(packages: dict[str, set[str]]) -> None:
    placed = [p for members in LAYERS.values() for p in members]
    assert len(placed) == len(set(placed)), "a package is in two layers"
    assert set(packages) - set(placed) == set(), "place these packages in LAYERS"
    assert set(placed) - set(packages) == set(), "LAYERS names packages that do not exist"


def test_no_new_package_loops(packages: dict[str, set[str]]) -> None:
    loops = strong_components(packages)
    new = loops - KNOWN_PACKAGE_LOOPS
    assert not new, "package loop: " + _loops_text(new, packages)
    gone = KNOWN_PACKAGE_LOOPS - loops
    assert not gone, "fixed, remove from KNOWN_PACKAGE_LOOPS: " + str(sorted(map(sorted, gone)))


def test_packages_import_their_layer_or_below(packages: dict[str, set[str]]) -> None:
    up = upward_imports(packages)
    assert up - KNOWN_UPWARD_IMPORTS == set(), "imports a higher layer: " + ", ".join(
        f"{a} -> {b}" for a, b in sorted(up - KNOWN_UPWARD_IMPORTS)
    )
    gone = KNOWN_UPWARD_IMPORTS - up
    assert not gone, "fixed, remove from KNOWN_UPWARD_IMPORTS: " + str(sorted(gone))


def test_package_checks_can_fail() -> None:
    # Two packages that import each other through different modules: no module
    # cycle, one package loop.
    graph = {
        "ringnav.sim.sampled": {"ringnav.batch.single"},
        "ringnav.batch.single": {"ringnav.sim.loop"},
        "ringnav.sim.loop": set(),
        "ringnav.core.errors": set(),
        "ringnav.references.vdp": {"ringnav.core.errors", "ringnav.scenarios.schema"},
        "ringnav.scenarios.schema": set(),
    }
    assert find_cycle(graph) is None
    packages = package_graph(graph)
    assert packages["sim"] == {"batch"}
    assert strong_components(packages) == {frozenset({"sim", "batch"})}
    assert upward_imports(packages) == {("references", "scenarios")}


# --- docs/ARCHITECTURE.md: the diagram, the may-import table and the module map ------
#
# Generated from the graph and the module docstrings; the test fails when the doc
# and the code disagree. ``python tests/test_layering.py`` rewrites the blocks.

ARCHITECTURE = Path(__file__).resolve().parents[1] / "docs" / "ARCHITECTURE.md"
_BLOCK = re.compile(
    r"(<!-- begin generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S
)


def _node(package: str) -> str:
    return "p_" + package.strip("_")


def layer_diagram(packages: Mapping[str, set[str]]) -> str:
    """A mermaid chart of the layers, top down; an arrow means 'imports from'."""
    layers = list(LAYERS.items())
    lines = ["```mermaid", "flowchart TD"]
    for i, (layer, members) in reversed(list(enumerate(layers))):
        lines.append(f'  L{i}["{layer}"]')
        lines.append(f"  subgraph G{i} [{layer}]")
        lines.append("    direction LR")
        lines += [f'    {_node(m)}["{m}"]' for m in members]
        lines.append("  end")
    uses = {(layer_of(a), layer_of(b)) for a, deps in packages.items() for b in deps}
    lines.append("  %% an arrow: a package of the upper layer imports one of the lower")
    for i, j in sorted(uses, reverse=True):
        if i > j:
            lines.append(f"  G{i} --> G{j}")
    for a, b in sorted(upward_imports(packages)):
        lines.append(f"  {_node(a)} -.->|still upward| {_node(b)}")
    lines.append("```")
    lines = [line for line in lines if not line.startswith("  L")]
    return "\n".join(lines) + "\n"


def may_import_table(packages: Mapping[str, set[str]]) -> str:
    """What each package imports today, layer by layer (bottom up)."""
    rows = ["| layer | package | imports |", "|---|---|---|"]
    for layer, members in LAYERS.items():
        for m in members:
            deps = sorted(packages.get(m, ()), key=lambda d: (layer_of(d), d))
            cells = [f"`{d}`" + (" (upward)" if layer_of(d) > layer_of(m) else "") for d in deps]
            rows.append(
                f"| {layer} | `{m}` | {', '.join(cells) or 'the standard library, numpy'} |"
            )
    return "\n".join(rows) + "\n"


def _summary(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    text = " ".join(doc.split("\n\n")[0].split())
    text = re.sub(r":\w+:`~?(?:[\w.]*\.)?([^`.]+)`", r"`\1`", text)
    return text.replace("``", "`").replace("|", "\\|")


def module_map(root: Path = SRC, package: str = PACKAGE) -> str:
    """One row per module of ``package``, layer by layer: its path and its docstring's summary."""
    base = root / package

    def order(path: Path) -> tuple[int, str, str]:
        name = module_name(path, root)
        top = -1 if name == package else layer_of(package_of(name))
        return top, package_of(name), path.relative_to(base).as_posix()

    rows = ["| module | what it owns |", "|---|---|"]
    for path in sorted(base.rglob("*.py"), key=order):
        rows.append(f"| `{path.relative_to(base).as_posix()}` | {_summary(path)} |")
    return "\n".join(rows) + "\n"


def generated_blocks(graph: Mapping[str, set[str]]) -> dict[str, str]:
    packages = package_graph(graph)
    return {
        "layers": layer_diagram(packages),
        "may-import": may_import_table(packages),
        "modules": module_map(),
    }


def doc_blocks(text: str) -> dict[str, str]:
    return {m["name"]: m["body"] for m in _BLOCK.finditer(text)}


def rewrite_doc(text: str, blocks: Mapping[str, str]) -> str:
    return _BLOCK.sub(lambda m: m[1] + blocks[m["name"]] + m[4], text)


_REGENERATE = "run `python tests/test_layering.py` to regenerate docs/ARCHITECTURE.md"


def test_architecture_doc_has_the_diagram_and_the_table(graph: dict[str, set[str]]) -> None:
    doc = doc_blocks(ARCHITECTURE.read_text(encoding="utf-8"))
    want = generated_blocks(graph)
    assert set(doc) == set(want)
    assert doc["layers"] == want["layers"], "the layer diagram is stale: " + _REGENERATE
    assert doc["may-import"] == want["may-import"], "the may-import table is stale: " + _REGENERATE


def test_module_map_lists_every_module(graph: dict[str, set[str]]) -> None:
    listed = set(
        re.findall(r"^\| `([\w/]+\.py)` \|", doc_blocks(ARCHITECTURE.read_text())["modules"], re.M)
    )
    modules = {p.relative_to(SRC / PACKAGE).as_posix() for p in (SRC / PACKAGE).rglob("*.py")}
    assert modules - listed == set(), "not in the module map: " + _REGENERATE
    assert listed - modules == set(), "the module map lists modules that are gone: " + _REGENERATE


def test_doc_blocks_round_trip() -> None:
    text = "a\n<!-- begin generated: x -->\nold\n<!-- end generated -->\nb\n"
    assert doc_blocks(text) == {"x": "old\n"}
    assert doc_blocks(rewrite_doc(text, {"x": "new\n"})) == {"x": "new\n"}
    new = rewrite_doc(text, {"x": "new\n"})
    assert new == "a\n<!-- begin generated: x -->\nnew\n<!-- end generated -->\nb\n"


if __name__ == "__main__":
    ARCHITECTURE.write_text(
        rewrite_doc(ARCHITECTURE.read_text(encoding="utf-8"), generated_blocks(import_graph())),
        encoding="utf-8",
    )
