"""What the examples, the docs' and README's Python snippets and the validation notebooks import
from exuhoist exists, and the examples and snippets use only the public modules (deep module
paths may move; the notebooks, which validate the internals, may import them)."""
import ast
import importlib
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the modules whose names are the public API (docs/api.md); exuhoist.render is the renderer's
PUBLIC = {"exuhoist", "exuhoist.plugin", "exuhoist.modes", "exuhoist.studies", "exuhoist.render"}


def _python_blocks(text):
    """The ```python blocks of a Markdown page."""
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def _notebook_cells(path):
    cells = json.loads(path.read_text())["cells"]
    return ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]


def _sources():
    """{label: [code]}: each example, each docs page or README with Python snippets, each
    notebook."""
    out = {}
    for p in sorted((ROOT / "examples").glob("*.py")):
        out[f"examples/{p.name}"] = [p.read_text()]
    for p in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        blocks = _python_blocks(p.read_text())
        if blocks:
            out[str(p.relative_to(ROOT))] = blocks
    for p in sorted((ROOT / "exuhoist" / "validation").glob("*.ipynb")):
        out[str(p.relative_to(ROOT))] = _notebook_cells(p)
    return out


SOURCES = _sources()


def _statements(code):
    """The import statements of a piece of code: parsed whole if it is Python, else line by
    line (snippets with placeholders), joining parenthesised continuations."""
    code = "\n".join(ln for ln in code.splitlines() if not ln.lstrip().startswith(("%", "!")))
    try:
        return [n for n in ast.walk(ast.parse(code)) if isinstance(n, (ast.Import, ast.ImportFrom))]
    except SyntaxError:
        pass
    out, lines = [], code.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i].split("#")[0].strip()
        if re.match(r"(from\s+\S+\s+)?import\s", ln):
            while ln.count("(") > ln.count(")") and i + 1 < len(lines):
                i += 1
                ln += " " + lines[i].split("#")[0].strip()
            out += [n for n in ast.parse(ln).body]
        i += 1
    return out


def _imports(code):
    """[(module, [names])] of the exuhoist imports in code (names empty for ``import m``)."""
    out = []
    for node in _statements(code):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.split(".")[0] == "exuhoist"]
        elif node.module and node.module.split(".")[0] == "exuhoist" and not node.level:
            out.append((node.module, [a.name for a in node.names]))
    return out


def _references(code):
    """Dotted names ``exuhoist.a.b`` the code uses as attributes (exuhoist.Scenario.paper)."""
    return set(re.findall(r"(?<![\w.])exuhoist(?:\.[A-Za-z_]\w*)+", code))


def _resolve(dotted):
    """Import or getattr each part of a dotted name; AttributeError / ImportError if absent."""
    parts = dotted.split(".")
    obj = importlib.import_module(parts[0])
    for k, part in enumerate(parts[1:], start=1):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            obj = importlib.import_module(".".join(parts[:k + 1]))
    return obj


@pytest.mark.parametrize("label", sorted(SOURCES))
def test_every_imported_name_exists(label):
    missing = []
    for code in SOURCES[label]:
        for module, names in _imports(code):
            try:
                m = importlib.import_module(module)
            except ImportError as exc:
                missing.append(f"{module}: {exc}")
                continue
            missing += [f"{module}.{n}" for n in names if n != "*" and not hasattr(m, n)]
        for dotted in _references(code):
            try:
                _resolve(dotted)
            except (AttributeError, ImportError):
                missing.append(dotted)
    assert not missing, missing


@pytest.mark.parametrize("label", sorted(k for k in SOURCES if not k.endswith(".ipynb")))
def test_examples_and_docs_use_only_public_modules(label):
    deep = []
    for code in SOURCES[label]:
        deep += [m for m, _ in _imports(code) if m not in PUBLIC]
        for dotted in _references(code):
            parts = dotted.split(".")
            module = next((".".join(parts[:k]) for k in range(len(parts), 0, -1)
                           if ".".join(parts[:k]) in PUBLIC), "exuhoist")
            rest = parts[len(module.split(".")):]
            if rest and rest[0] not in getattr(importlib.import_module(module), "__all__",
                                               [rest[0]]):
                deep.append(dotted)
    assert not deep, deep


def test_the_sources_are_found():
    assert "examples/u_loop_between_pins.py" in SOURCES and "README.md" in SOURCES
    assert sum(k.endswith(".ipynb") for k in SOURCES) >= 4
    assert any(m == "exuhoist.modes" for c in SOURCES[
        "exuhoist/validation/2_natural_frequencies.ipynb"] for m, _ in _imports(c))


def test_the_checks_find_a_deep_or_missing_name():
    code = "from exuhoist.plugin.cable import dynamic_settings\nx = exuhoist.no_such_name\n"
    assert _imports(code) == [("exuhoist.plugin.cable", ["dynamic_settings"])]
    assert _references(code) == {"exuhoist.plugin.cable", "exuhoist.no_such_name"}
    with pytest.raises((AttributeError, ImportError)):
        _resolve("exuhoist.no_such_name")
    assert _imports("from exuhoist.plugin import (a,\n    b)  # x\n...") == [
        ("exuhoist.plugin", ["a", "b"])]
