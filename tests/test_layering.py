"""The architecture holds: control, task, core (and robots, realism) never import mujoco; imports
point one way between the layers; and no module imports itself back through others (no circles)."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import legsim

ROOT = Path(legsim.__file__).parent


@pytest.mark.parametrize("package", ["legsim.control", "legsim.task", "legsim.core", "legsim.robots", "legsim.realism"])
def test_package_does_not_load_mujoco(package):
    code = f"import sys, {package}, pkgutil, importlib\n" \
           f"for m in pkgutil.walk_packages({package}.__path__, '{package}.'): importlib.import_module(m.name)\n" \
           "print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", f"{package} pulled in mujoco"


def test_the_check_can_fail():
    """The physics layer does import mujoco: the probe above really sees it."""
    code = "import sys, legsim.physics.plant; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


LOWER_LAYERS = {"core": (), "robots": ("core",), "control": ("core",), "task": ("core",), "realism": ("core",),
                "physics": ("core", "robots"), "sim": ("core", "robots", "control", "task", "physics", "realism"),
                "analysis": ("core", "robots", "control", "task", "physics", "realism", "sim")}


def module_name(path: Path) -> str:
    """legsim/app/cli/main.py -> legsim.app.cli.main; a package's __init__.py -> the package."""
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, modules: set[str]) -> set[str]:
    """The legsim modules ``path`` imports, at module level or inside functions: ``from a.b import
    c`` counts as a.b.c when that is a module, else as a.b."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("legsim")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("legsim"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules else node.module)
    return found


def import_graph() -> dict[str, set[str]]:
    paths = {module_name(p): p for p in ROOT.rglob("*.py")}
    return {name: imported_modules(path, set(paths)) - {name} for name, path in paths.items()}


@pytest.mark.parametrize("package", sorted(LOWER_LAYERS))
def test_imports_point_one_way(package):
    """app -> analysis -> sim -> {task, control, physics, realism} -> {robots, core}: every
    `legsim.X` a module of this package imports is itself or one of the layers below it."""
    allowed = {package, *LOWER_LAYERS[package]}
    for name, imports in import_graph().items():
        if name.split(".")[1:2] != [package]:
            continue
        for imported in imports - {"legsim"}:  # the package root holds only __version__
            layer = imported.split(".")[1] if "." in imported else ""
            assert layer in allowed, f"{name} imports {imported}"


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of ``graph`` with more than one node."""
    index, low, stack, on_stack, components, counter = {}, {}, [], set(), [], [0]

    def visit(node):
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in graph:
                continue
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(10000, limit))  # the depth-first walk; restored: other tests rely on the default
    try:
        for node in graph:
            if node not in index:
                visit(node)
    finally:
        sys.setrecursionlimit(limit)
    return components


def test_no_import_circles():
    """No module reaches itself through the modules it imports (function-level imports count)."""
    assert strongly_connected(import_graph()) == []


def test_the_circle_check_can_fail():
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
