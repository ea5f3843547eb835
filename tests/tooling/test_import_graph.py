"""herd's import graph reads top to bottom: no cycle between files, none between sub-packages, and every
sub-package imports only the layers below it.

Every `import` and `from ... import` of herd/**/*.py counts, wherever it stands: at module level, inside a
function (a lazy import is still a dependency) or under `if TYPE_CHECKING:`; relative imports are resolved.
`from herd.x import y` is an edge to the module herd.x.y when that is a module, else to herd.x. Importing
herd.x.y also runs herd/x/__init__.py, but that implicit step is not an edge (else every package would
form a cycle with its own modules). Names looked up at run time (importlib, `_EXPORTS` tables) are not
imports and are not counted.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from itertools import pairwise
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "herd"
ENTRY = "herd/*.py"  # the top-level modules: the entry points (python -m herd.train, herd.evaluate, ...)

# Low to high: a sub-package may import any layer before its own and, without a cycle, a peer of its own
# layer (bench and the entry points); never a later layer.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("world",),
    ("envs",),
    ("models",),
    ("io",),  # checkpoint files, progress lines, torch threads: what policies and everything above read
    ("data",),
    ("policies",),
    ("evaluation",),
    ("training",),
    ("deploy",),  # the real robot: poses -> policies -> velocity commands
    ("bench", ENTRY),
)

Edges = dict[tuple[str, str], list[str]]  # (importer, imported) -> where: ["herd/a/b.py:12", ...]


def module_name(path: Path, root: Path = ROOT) -> str:
    """herd/a/b.py -> herd.a.b; herd/a/__init__.py -> herd.a."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_files(root: Path = ROOT) -> dict[str, Path]:
    """{module name: file} for every herd/**/*.py."""
    return {module_name(path, root): path for path in sorted((root / PACKAGE).rglob("*.py"))}


def imported_modules(module: str, is_package: bool, source: str, known: set[str]) -> list[tuple[str, int]]:
    """(herd module, line) for every import in `source` (module-level, in functions, under TYPE_CHECKING).

    A herd name that is no module of `known` comes back as it was written, so that the caller can report it.
    """
    here = module if is_package else module.rpartition(".")[0]  # the package relative imports start from
    found: list[tuple[str, int]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.append((sub if sub in known else target, node.lineno))
    herd = [(name, line) for name, line in found if name == PACKAGE or name.startswith(PACKAGE + ".")]
    return list(dict.fromkeys(herd))  # once per line, not once per name a line imports


def file_graph(root: Path = ROOT) -> tuple[Edges, list[str]]:
    """The import edges between herd's modules, and the herd imports that name no module (`file:line name`)."""
    files = package_files(root)
    known = set(files)
    edges: Edges = defaultdict(list)
    unknown: list[str] = []
    for module, path in files.items():
        where = path.relative_to(root).as_posix()
        for target, line in imported_modules(module, path.name == "__init__.py", path.read_text(), known):
            if target not in known:
                unknown.append(f"{where}:{line} imports {target}")
            elif target != module:
                edges[(module, target)].append(f"{where}:{line}")
    return dict(edges), unknown


def subpackage(module: str, packages: set[str]) -> str:
    """herd.<dir> and herd.<dir>.* -> <dir>; herd and herd.<module> (herd/*.py) -> the entry-point layer.

    `packages`: the module names that are packages (an __init__.py).
    """
    parts = module.split(".")
    if len(parts) > 2 or (len(parts) == 2 and module in packages):
        return parts[1]
    return ENTRY


def package_graph(edges: Edges, root: Path = ROOT) -> Edges:
    """The file edges that cross sub-packages, as edges between sub-packages."""
    packages = {m for m, path in package_files(root).items() if path.name == "__init__.py"}
    out: Edges = defaultdict(list)
    for (src, dst), where in edges.items():
        a, b = subpackage(src, packages), subpackage(dst, packages)
        if a != b:
            out[(a, b)] += [f"{w} ({src} -> {dst})" for w in where]
    return dict(out)


def cycles(edges: Edges) -> list[list[str]]:
    """The cycles, as [a, b, ..., a]: in each strongly connected component of more than one node (Tarjan), a
    shortest cycle through each of its nodes, each cycle once."""
    graph: dict[str, list[str]] = defaultdict(list)
    for src, dst in sorted(edges):
        graph[src].append(dst)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph[node]:
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted({n for edge in edges for n in edge}):
        if node not in index:
            visit(node)
    found: dict[tuple[str, ...], list[str]] = {}
    for component in sorted(sorted(c) for c in components):
        for start in component:
            cycle = _cycle_in(start, set(component), graph)
            first = cycle.index(min(cycle))
            found.setdefault(tuple(cycle[first:-1] + cycle[:first]), cycle)  # the same cycle, rotated
    return list(found.values())


def _cycle_in(start: str, members: set[str], graph: dict[str, list[str]]) -> list[str]:
    """A shortest cycle from `start` back to it through `members` (its strongly connected component)."""
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt_frontier = []
        for node in frontier:
            for nxt in graph[node]:
                if nxt == start:
                    return paths[node] + [start]
                if nxt in members and nxt not in paths:
                    paths[nxt] = paths[node] + [nxt]
                    nxt_frontier.append(nxt)
        frontier = nxt_frontier
    raise AssertionError(f"no cycle through {start}")  # a strongly connected component always has one


def describe(cycle: list[str], edges: Edges) -> str:
    """`a -> b -> a`, then each edge with the lines that make it."""
    lines = [" -> ".join(cycle)]
    for src, dst in pairwise(cycle):
        lines.append(f"    {src} -> {dst}: {', '.join(edges[(src, dst)][:3])}")
    return "\n".join(lines)


def rank(package: str) -> int:
    for i, layer in enumerate(LAYERS):
        if package in layer:
            return i
    raise KeyError(package)


def layer_violations(packages: Edges) -> list[str]:
    """Each import of a later layer by an earlier one, with where it is."""
    out = []
    for (src, dst), where in sorted(packages.items()):
        if rank(dst) > rank(src):
            out.append(f"{src} -> {dst} ({dst} sits above {src}): " + "; ".join(where[:5]))
    return out


# --- the package ----------------------------------------------------------------------------------


def test_every_herd_import_names_a_module_of_the_package():
    _, unknown = file_graph()
    assert not unknown, "imports of herd modules that do not exist:\n  " + "\n  ".join(unknown)


def test_no_cycle_between_files():
    edges, _ = file_graph()
    found = cycles(edges)
    assert not found, "import cycles between files:\n" + "\n".join(describe(c, edges) for c in found)


def test_no_cycle_between_subpackages():
    packages = package_graph(file_graph()[0])
    found = cycles(packages)
    assert not found, "import cycles between sub-packages:\n" + "\n".join(describe(c, packages) for c in found)


def test_every_subpackage_has_a_layer():
    placed = {p for layer in LAYERS for p in layer}
    files = package_files()
    packages = {m for m, path in files.items() if path.name == "__init__.py"}
    present = {subpackage(module, packages) for module in files}
    assert present <= placed, f"sub-packages in no layer of LAYERS (place them): {sorted(present - placed)}"
    assert placed - {ENTRY} <= present, f"LAYERS names sub-packages that do not exist: {sorted(placed - present)}"


def test_lower_layers_never_import_higher_ones():
    bad = layer_violations(package_graph(file_graph()[0]))
    order = " -> ".join(layer[0] if len(layer) == 1 else "{" + ", ".join(layer) + "}" for layer in LAYERS)
    assert not bad, f"imports against the layer order {order}:\n  " + "\n  ".join(bad)


# --- the checker itself -------------------------------------------------------------------------------


def _graph_of(sources: dict[str, str], tmp_path: Path) -> tuple[Edges, list[str]]:
    for name, text in sources.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return file_graph(tmp_path)


def test_the_checker_sees_lazy_relative_and_type_checking_imports(tmp_path):
    edges, unknown = _graph_of(
        {
            "herd/__init__.py": "",
            "herd/a/__init__.py": "from herd.a.x import X\n",
            "herd/a/x.py": "def f():\n    from .y import Y\n",
            "herd/a/y.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from herd.a import x\n",
            "herd/b/__init__.py": "",
            "herd/b/z.py": "from ..a import X\nimport herd.a.y as y\nfrom herd.gone import g\nimport numpy\n",
        },
        tmp_path,
    )
    assert set(edges) == {
        ("herd.a", "herd.a.x"),
        ("herd.a.x", "herd.a.y"),  # inside a function, relative
        ("herd.a.y", "herd.a.x"),  # under TYPE_CHECKING, a name that is a module
        ("herd.b.z", "herd.a"),  # relative, two levels up, a name that is no module
        ("herd.b.z", "herd.a.y"),
    }
    assert unknown == ["herd/b/z.py:3 imports herd.gone"]
    assert [describe(c, edges).splitlines()[0] for c in cycles(edges)] == ["herd.a.x -> herd.a.y -> herd.a.x"]


def test_the_checker_names_the_edge_against_the_order():
    packages = {("world", "envs"): ["herd/world/w.py:3 (herd.world.w -> herd.envs.e)"], ("envs", "world"): ["x"]}
    assert layer_violations(packages) == [
        "world -> envs (envs sits above world): herd/world/w.py:3 (herd.world.w -> herd.envs.e)"
    ]
    assert cycles(packages) == [["envs", "world", "envs"]]
