"""The package layout cannot silently decay: layers, no import cycles, few flat modules.

The rules are docs/architecture.md's. Imports are read with ``ast`` (nothing is imported), so
a lazy import inside a function counts like any other; an import under ``if TYPE_CHECKING:``
counts for the layer rules but not for cycles, since it never runs.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "uwoc_mj"

GROUND = {"uwoc_mj.config", "uwoc_mj.errors", "uwoc_mj.resources", "uwoc_mj.shapes"}
SUBPACKAGES = ("optics", "tracking", "motion", "sim", "outputs", "paper", "api", "design")
#: Every module's layer (docs/architecture.md): a module imports only lower layers and its own
#: room. Rooms of one layer do not import each other.
LAYERS = {"ground": 0, "optics": 1, "tracking": 1, "motion": 1, "uwoc_mj.scenario": 2,
          "sim": 3, "outputs": 4, "paper": 4, "uwoc_mj.runner": 5, "api": 6,
          "uwoc_mj.bench": 6, "uwoc_mj.sweep": 7, "design": 8, "uwoc_mj": 9, "uwoc_mj.cli": 10,
          "uwoc_mj.__main__": 11}
#: What a room may import besides the ground, if less than every lower layer.
ONLY = {"paper": {"tracking"}}
MAX_FLAT_MODULES = 9


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, child.end_lineno + 1))
    return lines


def read_imports(sources: dict[str, str]) -> dict[str, list[tuple[str, bool]]]:
    """For each module, the package modules it imports: (module, runs at run time)."""
    modules = set(sources)
    graph: dict[str, list[tuple[str, bool]]] = {}
    for name, text in sources.items():
        tree = ast.parse(text)
        typing_only = _type_checking_lines(tree)
        edges = []
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    targets.append(sub if sub in modules else node.module)
            for target in targets:
                if target in modules:
                    edges.append((target, node.lineno not in typing_only))
        # A package __init__ that exports names lazily imports their modules on first use.
        for node in ast.walk(tree):
            if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict)
                    and any(getattr(t, "id", "") == "_EXPORTS" for t in node.targets)):
                for value in node.value.values:
                    edges.append((f"{name}.{value.value}", True))
        graph[name] = edges
    return graph


def room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in SUBPACKAGES) else None


def place(module: str) -> tuple[str, int] | None:
    """(room or flat module, layer) of a module, or None if the layers do not say."""
    if module in GROUND:
        return "ground", 0
    here = room(module)
    key = here if here in LAYERS else module
    return (key, LAYERS[key]) if key in LAYERS else None


def layer_violations(graph: dict[str, list[tuple[str, bool]]]) -> list[str]:
    problems = []
    for module, edges in graph.items():
        here = place(module)
        if here is None:
            problems.append(f"{module}: no layer in docs/architecture.md's table")
            continue
        for target, _ in edges:
            there = place(target)
            if there is None or there[0] == here[0]:
                continue
            if there[1] >= here[1]:
                problems.append(f"{module} ({here[0]}, layer {here[1]}) imports {target} "
                                f"({there[0]}, layer {there[1]})")
            elif here[0] in ONLY and there[0] not in ONLY[here[0]] | {"ground"}:
                problems.append(f"{module} ({here[0]}) imports {target} ({there[0]})")
    return problems


def cycles(graph: dict[str, list[tuple[str, bool]]]) -> list[list[str]]:
    """Import cycles among run-time imports (depth-first search, each cycle once)."""
    runtime = {m: sorted({t for t, runs in edges if runs and t != m})
               for m, edges in graph.items()}
    found, state, stack = [], {}, []

    def visit(node: str) -> None:
        state[node] = "open"
        stack.append(node)
        for nxt in runtime.get(node, ()):
            if state.get(nxt) == "open":
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(runtime):
        if node not in state:
            visit(node)
    return found


@pytest.fixture(scope="module")
def package_graph():
    sources = {module_name(p, PACKAGE): p.read_text() for p in PACKAGE.rglob("*.py")}
    return read_imports(sources)


def test_no_module_imports_up_the_layers(package_graph):
    assert layer_violations(package_graph) == []


def test_no_import_cycles(package_graph):
    assert cycles(package_graph) == []


def test_at_most_nine_flat_modules_and_each_room_says_what_it_owns():
    flat = sorted(p.stem for p in PACKAGE.glob("*.py")
                  if p.name not in ("__init__.py", "__main__.py"))
    assert len(flat) <= MAX_FLAT_MODULES, flat
    for sub in SUBPACKAGES:
        doc = ast.get_docstring(ast.parse((PACKAGE / sub / "__init__.py").read_text()))
        assert doc and "import" in doc.lower(), sub  # what it owns and what it may import
    assert {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()
            } == set(SUBPACKAGES)


def test_each_rooms_public_names_resolve():
    import importlib

    for sub in SUBPACKAGES:
        package = importlib.import_module(f"uwoc_mj.{sub}")
        for name in package.__all__:
            assert getattr(package, name) is not None, (sub, name)


def test_the_checker_finds_an_upward_import_and_a_cycle():
    """The rules above are only as good as the reader: fed a bad package, it must object."""
    sources = {
        "uwoc_mj.tracking.est": "from uwoc_mj.optics.channel import Channel\n",
        "uwoc_mj.optics.channel": "from uwoc_mj.sim import world\n",
        "uwoc_mj.sim.world": "import uwoc_mj.optics.channel\n",
        "uwoc_mj.sim": "",
        "uwoc_mj.outputs.plots": "from uwoc_mj.runner import read\n",
        "uwoc_mj.runner": "def f():\n    from uwoc_mj.outputs import plots\n",
        "uwoc_mj.outputs": "",
        "uwoc_mj.paper.figures": "from uwoc_mj.sim import world\n",
        "uwoc_mj.config": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                           "    from uwoc_mj.scenario import Scenario\n"),
        "uwoc_mj.scenario": "",
        "uwoc_mj.stray": "",
    }
    graph = read_imports(sources)
    problems = layer_violations(graph)
    assert any("tracking.est (tracking, layer 1) imports uwoc_mj.optics.channel" in p
               for p in problems)
    assert any("optics.channel (optics, layer 1) imports uwoc_mj.sim.world" in p
               for p in problems)
    assert any("outputs.plots (outputs, layer 4) imports uwoc_mj.runner" in p for p in problems)
    assert any("paper.figures (paper) imports uwoc_mj.sim.world" in p for p in problems)
    assert any("uwoc_mj.config (ground, layer 0) imports uwoc_mj.scenario" in p
               for p in problems)  # typing counts here
    assert any("uwoc_mj.stray: no layer" in p for p in problems)
    found = {frozenset(c) for c in cycles(graph)}
    assert frozenset({"uwoc_mj.optics.channel", "uwoc_mj.sim.world"}) in found
    assert frozenset({"uwoc_mj.outputs.plots", "uwoc_mj.runner"}) in found


def test_every_room_ships_in_the_wheel():
    """pyproject.toml lists the packages setuptools installs: a room missing from it is
    missing from every non-editable install."""
    import tomllib

    project = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())
    listed = set(project["tool"]["setuptools"]["packages"])
    assert {f"uwoc_mj.{sub}" for sub in SUBPACKAGES} <= listed


def test_the_layout_in_the_docs_names_every_module():
    """docs/architecture.md's layout block names every module of the package, each in its
    room's rows (a module added without it leaves the page's map behind)."""
    import re

    page = (PACKAGE.parent / "docs" / "architecture.md").read_text()
    block = page[page.index("```\nuwoc_mj/\n") + 4:]
    block = block[:block.index("```")]
    named: dict[str, set[str]] = {}
    room = ""
    for line in block.splitlines()[1:]:
        head = re.match(r"  (\w+)/", line)
        if head:
            room = head.group(1)
        elif not line.startswith("   "):
            room = ""  # a flat module's row
        named.setdefault(room, set()).update(re.findall(r"(\w+)\.py\b", line))
    found = {"": {p.stem for p in PACKAGE.glob("*.py")} - {"__init__", "__main__"}}
    for sub in SUBPACKAGES:
        found[sub] = {p.stem for p in (PACKAGE / sub).glob("*.py")} - {"__init__"}
    missing = {r: sorted(found[r] - named.get(r, set())) for r in found}
    stale = {r: sorted(named.get(r, set()) - found[r]) for r in found}
    assert not any(missing.values()) and not any(stale.values()), (missing, stale)
