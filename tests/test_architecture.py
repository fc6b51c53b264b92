"""The house rules of the package: no import cycles, imports by layer, the two backends
independent of each other, short functions and modules, and a README that is a user's page."""
import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "exuhoist"


def _module(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph():
    """{module: set of exuhoist modules it imports}, every import counted (module level and
    inside functions, absolute and relative)."""
    files = {_module(p): p for p in PKG.rglob("*.py")}
    graph = {m: set() for m in files}
    for mod, path in files.items():
        base = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                stem = node.module or ""
                if node.level:
                    b = base[: len(base) - (node.level - 1)]
                    stem = ".".join(b + ([node.module] if node.module else []))
                targets = [stem] + [f"{stem}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in files:
                    t = t.rpartition(".")[0]
                if t and t != mod and not mod.startswith(t + "."):
                    graph[mod].add(t)
    return graph


def cycles(graph):
    """The strongly connected sets of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles():
    assert cycles(import_graph()) == []


#: what a layer may import (besides itself, errors, files and log); "exuhoist" is the package's
#: __init__ (its __version__)
LAYERS = {
    "exuhoist.model": {"exuhoist.model"},
    "exuhoist.results": {"exuhoist.model", "exuhoist.results", "exuhoist"},
    "exuhoist.run": {"exuhoist.model", "exuhoist.results", "exuhoist.run"},
    "exuhoist.plugin": {"exuhoist.model", "exuhoist.results", "exuhoist.run", "exuhoist.plugin"},
    "exuhoist.reference": {"exuhoist.model", "exuhoist.results", "exuhoist.run",
                           "exuhoist.reference"},
}
ANYWHERE = {"exuhoist.errors", "exuhoist.files", "exuhoist.log", "exuhoist.extras"}


def _layer_of(module):
    for layer in LAYERS:
        if module == layer or module.startswith(layer + "."):
            return layer
    return module


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_imports_go_down_the_layers(layer):
    """model/ knows no solver and no results; results/ reads model/ only; run/ drives with
    model/ and results/; each backend builds on those three and never on the other."""
    bad = []
    for mod, targets in import_graph().items():
        if _layer_of(mod) != layer:
            continue
        for t in targets:
            if t in ANYWHERE:
                continue
            if _layer_of(t) not in LAYERS[layer] and t not in LAYERS[layer]:
                bad.append(f"{mod} -> {t}")
    assert not bad, bad


def test_analysis_and_plots_never_import_a_backend():
    graph = import_graph()
    for mod in ("exuhoist.results.analysis", "exuhoist.results.plots"):
        assert not {t for t in graph[mod] if t.startswith(("exuhoist.plugin",
                                                          "exuhoist.reference"))}, mod


CODE = """
import sys, importlib, pkgutil
import exuhoist.{a} as pkg
for m in pkgutil.iter_modules(pkg.__path__):
    importlib.import_module("exuhoist.{a}." + m.name)
print(sorted(k for k in sys.modules if k.startswith("exuhoist.{b}")))
"""


def test_plugin_does_not_import_reference():
    out = subprocess.run([sys.executable, "-c", CODE.format(a="plugin", b="reference")],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


def test_reference_does_not_import_plugin_or_exudyn():
    code = CODE.format(a="reference", b="plugin") + "\nprint('exudyn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["[]", "False"], out


def _compiled(node):
    return any("jit" in ast.unparse(d) for d in node.decorator_list)


def test_functions_and_the_run_module_are_short():
    """No function longer than 120 lines (docstring included) but the compiled numba kernels,
    and each backend's run.py at most 400 lines."""
    long = []
    for path in PKG.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _compiled(node):
                n = node.end_lineno - node.lineno + 1
                if n > 120:
                    long.append(f"{path.relative_to(ROOT)}:{node.name} ({n} lines)")
    assert not long, long
    for backend in ("plugin", "reference"):
        assert len((PKG / backend / "run.py").read_text().splitlines()) <= 400, backend


def test_readme_is_a_users_page():
    """At most 250 lines, its first lines the two set-up commands, and every docs page it
    points to exists."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    head = text.split("```", 2)[1].splitlines()
    commands = [ln for ln in head[1:] if ln.strip()]
    assert len(commands) == 2 and all("pip install" in c for c in commands)
    assert "pytest" in commands[1]
    pages = set(re.findall(r"\((docs/[^)#\s]+)", text))
    assert pages, "the README points to no docs page"
    missing = sorted(p for p in pages if not (ROOT / p).is_file())
    assert not missing, missing
