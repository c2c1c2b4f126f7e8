"""The package's import structure: no import cycles between modules or between subpackages.

Reference: the layering the code keeps (docs/contracts.md, "Layout"): enumerations, options and
bundles at the bottom of ``kernels``; ``contact`` and ``fracture`` over ``kernels`` and
``mesh``; the integrator over those; the solver and the run on top. A cycle makes a module's
meaning depend on import order and keeps a layer from being read (or tested) alone.
"""

from __future__ import annotations

import ast
from pathlib import Path

import fragdem

PACKAGE = Path(fragdem.__file__).resolve().parent


def module_imports() -> dict[str, set[str]]:
    """fragdem module -> the fragdem modules it imports at import time (not inside functions)."""
    imports = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ("fragdem",) + path.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found = set()
        stack = list(ast.parse(path.read_text(encoding="utf-8")).body)
        while stack:
            node = stack.pop()
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("fragdem"):
                found.add(node.module)
            elif isinstance(node, ast.ImportFrom) and node.level:
                base = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
                found.add(base + ("." + node.module if node.module else ""))
            elif isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names if alias.name.startswith("fragdem"))
            stack.extend(ast.iter_child_nodes(node))
        imports[name] = found
    return {name: {d for d in deps if d in imports} for name, deps in imports.items()}


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """The components of more than one node (Tarjan), i.e. the import cycles."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def unit(name: str) -> str:
    """The subpackage a module belongs to (fragdem.contact.nearest -> fragdem.contact), or the
    module itself for a top-level module."""
    parts = name.split(".")
    return ".".join(parts[:2]) if len(parts) > 2 or (PACKAGE / parts[-1]).is_dir() else name


def test_no_import_cycle_between_modules():
    assert strongly_connected(module_imports()) == []


def test_no_import_cycle_between_subpackages():
    units: dict[str, set[str]] = {}
    for name, deps in module_imports().items():
        units.setdefault(unit(name), set()).update(unit(d) for d in deps if unit(d) != unit(name))
    assert strongly_connected(units) == []


def test_the_detector_finds_a_cycle():
    """The check is not vacuous: a two-package loop is reported."""
    assert strongly_connected({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
