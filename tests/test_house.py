"""The house rules of DESIGN.md, checked on the source: which package may import which,
and no import cycles inside a package.

Imports are read with ``ast`` from every module (function-level and TYPE_CHECKING imports
included: a cycle "only for type hints" is still a cycle a reader has to untangle).  An
import of ``a.b`` is an edge to the module ``a.b`` (its ``__init__`` if a package); the
implicit import of a package's ``__init__`` by Python is not an edge.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import ROOT

PACKAGES = ("skyloop", "sitl", "vehicles", "autopilot", "tools")
# package -> packages (and third-party roots) it must never import
FORBIDDEN = {
    "sitl": {"tools"},
    "vehicles": {"autopilot", "sitl", "tools", "pymavlink"},
    "autopilot": {"vehicles", "sitl", "tools", "pymavlink"},
    "tools": set(),
    "skyloop": set(),
}
# packages whose modules must not import each other in a circle
ACYCLIC = ("tools", "autopilot", "sitl", "vehicles", "skyloop")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            out[_module_name(path)] = path
    return out


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The project module ``name`` names, or its nearest parent that is one (``a.b.C``
    imported as a name from module ``a.b``)."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> tuple[set[str], set[str]]:
    """(project modules imported, top-level names of every import) of one module."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    internal, roots = set(), set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[:len(base) - node.level + (1 if is_pkg else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            names = [f"{prefix}.{a.name}" for a in node.names] + [prefix]
        for name in names:
            roots.add(name.split(".")[0])
            target = _resolve(name, modules)
            if target is not None and target != module:
                internal.add(target)
    return internal, roots


@pytest.fixture(scope="module")
def graph() -> dict[str, tuple[set[str], set[str]]]:
    modules = project_modules()
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_import_runs_up_the_house(graph, package):
    bad = []
    for module, (internal, roots) in graph.items():
        if module.split(".")[0] != package:
            continue
        hit = {t for t in internal if t.split(".")[0] in FORBIDDEN[package]}
        hit |= {r for r in roots if r in FORBIDDEN[package] and r == "pymavlink"}
        bad += [f"{module} -> {t}" for t in sorted(hit)]
    assert not bad, f"{package} must not import {sorted(FORBIDDEN[package])}: " + "; ".join(bad)


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


@pytest.mark.parametrize("package", ACYCLIC)
def test_no_import_cycle_inside_a_package(graph, package):
    edges = {m: {t for t in internal if t.split(".")[0] == package}
             for m, (internal, _) in graph.items() if m.split(".")[0] == package}
    assert _cycles(edges) == [], f"import cycles in {package}/"


def test_the_cycle_finder_finds_cycles():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_simulator_packages_load_no_tools():
    """What `skyloop run` needs loads nothing of tools/ (DESIGN: sitl never imports tools)."""
    code = ("import sys, sitl, vehicles, autopilot\n"
            "import sitl.server, sitl.run, sitl.fly, sitl.testing, sitl.recording\n"
            "print(sorted(m for m in sys.modules if m == 'tools' or m.startswith('tools.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=120, check=True)
    assert out.stdout.strip() == "[]"


def test_every_package_says_what_lives_there():
    missing = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in (ROOT / pkg).rglob("__init__.py")
               if ast.get_docstring(ast.parse(p.read_text())) is None]
    assert not missing, f"packages without a docstring: {missing}"
