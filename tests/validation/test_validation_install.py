"""The validation suite as a part of the package: findable from any folder, its runner
(``exuhoist validate``) on small synthetic notebooks in both engines, and pyproject.toml's
package list against the folders it has to install.

Truths: a synthetic notebook with one check that passes and one that fails (exit code 1, the
report's rows), one that passes (exit code 0), one that stops in a cell (the error kept,
exit code 1), and the injected parameters read back from what the notebook computed.
"""
from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from exuhoist.validation import run as vrun

ROOT = Path(__file__).resolve().parents[2]
needs_nbclient = pytest.mark.skipif(not vrun.have_nbclient(),
                                    reason="nbclient, nbformat and ipykernel: exuhoist[validate]")


def _notebook(path, body, with_parameters=True):
    """A notebook in the suite's form: parameters cell, Checks(OUT), then ``body``'s cells."""
    cells = []
    if with_parameters:
        cells.append(dict(cell_type="code", execution_count=None, id="params",
                          metadata={"tags": ["parameters"]}, outputs=[],
                          source="FAST = False\nOUT = 'report/never-used'"))
    setup = ("from pathlib import Path\nfrom exuhoist.validation.checks import Checks\n"
             "OUT = Path(OUT)\ncheck = Checks(OUT)")
    for k, src in enumerate([setup] + body):
        cells.append(dict(cell_type="code", execution_count=None, id=f"c{k}", metadata={},
                          outputs=[], source=src))
    cells.insert(0, dict(cell_type="markdown", id="title", metadata={}, source="# synthetic"))
    nb = dict(cells=cells, metadata={"kernelspec": {"name": "python3", "language": "python",
                                                    "display_name": "Python 3"}},
              nbformat=4, nbformat_minor=5)
    Path(path).write_text(json.dumps(nb, indent=1))
    return Path(path)


PASS_AND_FAIL = [
    "print('FAST is', FAST)\n"
    "check('flags', 'FAST injected', float(FAST), 1.0, 0.0)\n"
    "check('sums', '0.1 + 0.2', 0.1 + 0.2, 0.3, 1e-12)",
    "import matplotlib.pyplot as plt\n"
    "fig, ax = plt.subplots(); ax.plot([0, 1], [1, 0]); fig.savefig(OUT / 'line.png')",
    "check('sums', 'off by one', 2.0, 1.0, 0.5, 'm')",
]
PASSING = ["check('flags', 'OUT is the notebook folder', float(OUT.name == 'ok'), 1.0, 0.0)"]
BROKEN = ["check('before the error', 'one', 1.0, 1.0, 0.0)", "1 / 0",
          "check('never reached', 'two', 2.0, 2.0, 0.0)"]


def _run_cli(args, cwd):
    return subprocess.run([sys.executable, "-m", "exuhoist.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_package_findable_from_another_folder(tmp_path):
    """exuhoist.validation, its references and its notebooks from a folder outside the
    repository (in CI: the installed package; in a checkout: the checkout's folder)."""
    code = ("import exuhoist.validation.run as r, exuhoist.validation.references.femlc as f\n"
            "import exuhoist.validation.checks\n"
            "print([p.name for p in r.notebooks() if p.is_file()])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, check=True).stdout
    names = [p.name for p in sorted((ROOT / "validation").glob("[0-9]*.ipynb"))]
    assert len(names) == 4 and out.strip() == repr(names)


def test_validate_help_from_another_folder(tmp_path):
    r = _run_cli(["validate", "--help"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "--fast" in r.stdout and "exuhoist-validation" in r.stdout
    assert "1_initial_equilibrium" in r.stdout
    script = Path(sys.executable).parent / "exuhoist"          # the console script, if any
    if script.is_file():
        r = subprocess.run([str(script), "validate", "--help"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "--engine" in r.stdout, r.stderr


def test_unknown_notebook_is_a_one_line_error(tmp_path, capsys):
    from exuhoist.cli import main
    assert main(["validate", "9", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "'9'" in err
    assert all(p.stem in err for p in vrun.notebooks())
    assert not (tmp_path / "o").exists()                     # refused before any work


def test_find_notebook_by_number_name_and_path(tmp_path):
    nb = vrun.notebooks()[1]
    assert vrun.find_notebook("2") == nb == vrun.find_notebook(nb.stem)
    assert vrun.find_notebook(nb.name) == nb
    assert vrun.find_notebook(f"validation/{nb.name}").resolve() == nb   # the repository path
    own = _notebook(tmp_path / "mine.ipynb", PASSING)
    assert vrun.find_notebook(str(own)) == own


def test_inprocess_engine(tmp_path):
    """The engine without Jupyter: exit codes, report rows, figure, executed notebook."""
    mixed = _notebook(tmp_path / "mixed.ipynb", PASS_AND_FAIL)
    ok = _notebook(tmp_path / "ok.ipynb", PASSING, with_parameters=False)
    broken = _notebook(tmp_path / "broken.ipynb", BROKEN)
    out, log = tmp_path / "out", io.StringIO()
    assert vrun.validate([str(ok)], fast=True, out=out, engine="inprocess", log=log) == 0
    assert vrun.validate([str(mixed), str(ok), str(broken)], fast=True, out=out,
                         engine="inprocess", log=log) == 1
    report = (out / "report.md").read_text()
    assert "| mixed | flags | FAST injected | 1  | 1  | 0 | 0 | yes |" in report
    assert "| mixed | sums | off by one | 2 m | 1 m | 1 | 0.5 | **NO** |" in report
    assert "| ok | flags | OUT is the notebook folder |" in report
    assert "| broken | before the error | one |" in report and "never reached" not in report
    assert "stopped at In [5]: ZeroDivisionError: division by zero" in report
    assert "![line](mixed/line.png)" in report and (out / "mixed" / "line.png").stat().st_size
    executed = json.loads((out / "mixed.ipynb").read_text())
    texts = [o.get("text", "") for c in executed["cells"] for o in c.get("outputs", [])]
    assert any(t.startswith("FAST is True\n") for t in texts)
    injected = [c for c in executed["cells"]
                if "injected-parameters" in c["metadata"].get("tags", [])]
    assert len(injected) == 1 and "FAST = True" in injected[0]["source"]
    err = json.loads((out / "broken.ipynb").read_text())
    assert any(o.get("ename") == "ZeroDivisionError"
               for c in err["cells"] for o in c.get("outputs", []))
    assert "[3/3] broken" in log.getvalue() and "In [3] done" in log.getvalue()


def test_auto_falls_back_to_inprocess_with_a_note(tmp_path, monkeypatch):
    monkeypatch.setattr(vrun, "have_nbclient", lambda: False)
    nb = _notebook(tmp_path / "ok.ipynb", PASSING)
    log = io.StringIO()
    assert vrun.validate([str(nb)], fast=True, out=tmp_path / "out", log=log) == 0
    notes = [line for line in log.getvalue().splitlines() if "nbclient is not installed" in line]
    assert len(notes) == 1 and "engine inprocess" in log.getvalue()
    with pytest.raises(vrun.NotebookError, match="pip install exuhoist\\[validate\\]"):
        vrun.resolve_engine("nbclient")


@needs_nbclient
def test_nbclient_engine_from_another_folder(tmp_path):
    """``exuhoist validate`` in a Jupyter kernel, started in a folder outside the repository:
    the default out folder there, exit codes, report, executed notebooks with outputs."""
    work = tmp_path / "work"
    work.mkdir()
    ok = _notebook(work / "ok.ipynb", PASSING)
    r = _run_cli(["validate", "--fast", "--engine", "nbclient", "ok.ipynb"], work)
    assert r.returncode == 0, r.stdout + r.stderr
    out = work / "exuhoist-validation"
    assert (out / "report.md").is_file() and (out / "ok.ipynb").is_file() and ok.is_file()
    assert "[1/1] ok: 1/1 checks pass" in r.stderr and "wrote" in r.stdout

    _notebook(work / "mixed.ipynb", PASS_AND_FAIL)
    _notebook(work / "broken.ipynb", BROKEN)
    r = _run_cli(["validate", "--fast", "--out", "o", "mixed.ipynb", "broken.ipynb"], work)
    assert r.returncode == 1, r.stdout + r.stderr
    report = (work / "o" / "report.md").read_text()
    assert "engine nbclient" in report
    assert "| mixed | flags | FAST injected | 1  | 1  | 0 | 0 | yes |" in report
    assert "| mixed | sums | off by one | 2 m | 1 m | 1 | 0.5 | **NO** |" in report
    assert "stopped at In [5]: ZeroDivisionError: division by zero" in report
    assert "| broken | before the error | one |" in report and "never reached" not in report
    executed = json.loads((work / "o" / "mixed.ipynb").read_text())
    outputs = [o for c in executed["cells"] for o in c.get("outputs", [])]
    assert any("FAST is True" in "".join(o.get("text", "")) for o in outputs)
    assert any("image/png" in o.get("data", {}) for o in outputs)       # the inline figure
    assert (work / "o" / "mixed" / "line.png").is_file()


def test_pyproject_installs_every_package_and_the_notebooks():
    """The explicit package list (docs/ is mapped to exuhoist.docs) against the folders that
    hold Python files."""
    import tomllib
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert conf["package-dir"] == {"exuhoist.docs": "docs"}
    expected = {"exuhoist.docs"}
    for folder in [ROOT / "exuhoist", *(ROOT / "exuhoist").rglob("*")]:
        if folder.is_dir() and folder.name != "__pycache__" and any(folder.glob("*.py")):
            expected.add(".".join(("exuhoist", *folder.relative_to(ROOT / "exuhoist").parts)))
    assert set(conf["packages"]) == expected
    assert "*.ipynb" in conf["package-data"]["exuhoist.validation"]
    assert "*.md" in conf["package-data"]["exuhoist.docs"]


def test_cited_documents_exist():
    """Every docs/<name>.md that the code, the tests, the examples or the README cite is a file
    of docs/ (installed as exuhoist/docs)."""
    import re
    cited = {}
    for path in [ROOT / "README.md", *ROOT.glob("exuhoist/**/*.py"), *ROOT.glob("tests/**/*.py"),
                 *ROOT.glob("examples/*.py"),
                 *ROOT.glob("benchmarks/*.py")]:
        for name in re.findall(r"docs/([A-Za-z0-9_./-]+?\.md)", path.read_text()):
            cited.setdefault(name, path.relative_to(ROOT))
    assert "MODEL.md" in cited and "design.md" in cited
    missing = {n: str(p) for n, p in cited.items() if not (ROOT / "docs" / n).is_file()}
    assert not missing


def test_kernel_imports_the_running_checkout():
    """The tests run this checkout's runner, which puts the checkout first on the kernel's
    PYTHONPATH (else the kernel could import another installed exuhoist)."""
    assert Path(vrun.__file__).resolve().parent == ROOT / "exuhoist" / "validation"
    assert vrun._kernel_env()["PYTHONPATH"].split(os.pathsep)[0] == str(ROOT)
