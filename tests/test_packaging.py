"""The package as others install it: one version, a licence, a true Python floor, every
imported third-party package declared, and a clear error for an Exudyn outside the range."""
import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import exuhoist

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]

#: import name -> distribution name, where they differ
DISTRIBUTION = {"PIL": "pillow", "yaml": "pyyaml", "sklearn": "scikit-learn", "tomli_w": "tomli-w"}


def _requirement_names(reqs):
    import re
    return {re.split(r"[\s\[<>=!~;]", r.strip(), maxsplit=1)[0].lower().replace("_", "-")
            for r in reqs}


def test_one_version_everywhere():
    from importlib.metadata import version
    out = subprocess.run([sys.executable, "-m", "exuhoist", "--version"], capture_output=True,
                         text=True, check=True, cwd=ROOT.parent).stdout
    assert out.strip() == f"exuhoist {exuhoist.__version__}"
    assert PROJECT["dynamic"] == ["version"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "exuhoist.__version__"}
    assert version("exuhoist") == exuhoist.__version__


def test_python_m_exuhoist_runs_the_command():
    r = subprocess.run([sys.executable, "-m", "exuhoist", "info"], capture_output=True, text=True,
                       cwd=ROOT.parent)
    assert r.returncode == 0, r.stderr
    assert "scenario: paper" in r.stdout


def test_licence_and_metadata():
    text = (ROOT / "LICENSE").read_text()
    assert "BSD 3-Clause License" in text and "Redistribution and use" in text
    assert PROJECT["license"] == "BSD-3-Clause" and PROJECT["license-files"] == ["LICENSE"]
    assert PROJECT["authors"] and PROJECT["urls"] and PROJECT["classifiers"]


def test_python_floor_is_the_code_s():
    """tomllib is imported (scenario files): the floor is 3.11."""
    assert PROJECT["requires-python"] == ">=3.11"
    assert any("import tomllib" in p.read_text() for p in (ROOT / "exuhoist").rglob("*.py"))


def _third_party_imports():
    stdlib = set(sys.stdlib_module_names)
    found = {}
    for path in (ROOT / "exuhoist").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            for n in names:
                top = n.split(".")[0]
                if top not in stdlib and top != "exuhoist":
                    found.setdefault(top, path.relative_to(ROOT))
    return found


def test_every_imported_package_is_declared():
    declared = _requirement_names(PROJECT["dependencies"])
    for extra in PROJECT.get("optional-dependencies", {}).values():
        declared |= _requirement_names(extra)
    missing = {top: str(where) for top, where in _third_party_imports().items()
               if DISTRIBUTION.get(top, top).lower().replace("_", "-") not in declared}
    assert not missing, missing


@pytest.mark.parametrize("found, ok", [("1.13.6", True), ("1.14.0", True), ("1.12.3", False),
                                       ("2.0.1", False)])
def test_exudyn_outside_the_range_is_a_clear_error(monkeypatch, found, ok):
    import exuhoist.plugin as plugin
    monkeypatch.setattr(plugin, "version", lambda name: found)
    if ok:
        plugin._check_exudyn()
    else:
        with pytest.raises(ImportError, match=f"Exudyn {found} is installed"):
            plugin._check_exudyn()
    assert "exudyn>=1.13,<2" in PROJECT["dependencies"]
