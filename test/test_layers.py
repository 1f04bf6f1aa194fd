"""The map of the house holds: every package imports only what its docstring allows, and no
module or package imports itself back round a circle (lazy and TYPE_CHECKING imports count).

Each package's ``__init__`` docstring has a line ``May import: a, b, c`` (continued on
indented lines, ``nothing`` for none). The import graph is read from the source with
``ast``, every ``import`` statement anywhere in a module included.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "qlattice_planner"
PACKAGE = "qlattice_planner"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path) -> set[str]:
    """Every qlattice_planner module a file imports (``from X import y`` counts X.y when
    that is a module, else X)."""
    tree = ast.parse(path.read_text())
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in MODULES else target)
    return {m for m in found if m == PACKAGE or m.startswith(PACKAGE + ".")}


MODULES = {module_name(p): p for p in ROOT.rglob("*.py")}


def graph() -> dict[str, set[str]]:
    return {name: {m for m in imported_modules(path) if m in MODULES and m != name}
            for name, path in MODULES.items()}


def top_package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def is_package(name: str) -> bool:
    return (ROOT / name / "__init__.py").is_file()


def declared() -> dict[str, set[str]]:
    """``May import`` of every package."""
    out = {}
    for init in sorted(ROOT.glob("*/__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        m = re.search(r"^May import: (.*(?:\n[ \t]+.*)*)", doc, re.MULTILINE)
        assert m, f"{init}: the docstring has no 'May import:' line"
        names = {n.strip() for n in m.group(1).replace("\n", " ").split(",") if n.strip()}
        out[init.parent.name] = set() if names == {"nothing"} else names
    return out


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_every_package_declares_what_it_may_import():
    rules = declared()
    packages = {p.name for p in ROOT.iterdir() if is_package(p.name)}
    assert set(rules) == packages
    for name, allowed in rules.items():
        assert allowed <= packages, f"{name} names unknown packages {allowed - packages}"


def test_the_declared_layers_have_no_circle():
    assert find_cycle(declared()) is None


def test_no_module_imports_itself_back():
    cycle = find_cycle(graph())
    assert cycle is None, " -> ".join(cycle or [])


def test_no_package_imports_itself_back():
    edges: dict[str, set[str]] = {}
    for module, targets in graph().items():
        src = top_package(module)
        if not is_package(src):
            continue
        edges.setdefault(src, set()).update(
            t for t in map(top_package, targets) if is_package(t) and t != src)
    cycle = find_cycle(edges)
    assert cycle is None, " -> ".join(cycle or [])


@pytest.mark.parametrize("package", sorted(p.name for p in ROOT.iterdir()
                                           if (p / "__init__.py").is_file()))
def test_imports_follow_the_layers(package):
    allowed = declared()[package]
    wrong = []
    for module, targets in graph().items():
        if top_package(module) != package:
            continue
        for target in targets:
            other = top_package(target)
            if other == package:
                continue
            if not is_package(other) or other not in allowed:
                wrong.append(f"{module} imports {target}")
    assert not wrong, f"against the layering ('May import: {', '.join(sorted(allowed))}'): " \
                      + "; ".join(sorted(wrong))
