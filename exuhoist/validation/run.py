"""Run the validation notebooks and write the validation report.

    exuhoist validate [--fast] [--out DIR] [--engine auto|nbclient|inprocess] [NOTEBOOK ...]
    python -m exuhoist.validation.run ...         (the same)

NOTEBOOK is a notebook's number (``2``), name (``2_natural_frequencies``) or the path of any
``.ipynb`` file; without one, every notebook of the suite runs (``notebooks()``).

Parameters: the notebook's cell tagged ``parameters`` holds the defaults (``FAST = False``,
``OUT`` a folder); the runner adds a cell after it that sets ``FAST`` (the quick variant the
tests run) and ``OUT`` (``DIR/<notebook>``, for the figures and the checks), the papermill
convention. A notebook without a parameters cell gets that cell first.

Checks: a notebook records them with ``check = Checks(OUT)`` (``checks.py``), which keeps them in
``OUT/checks.json``; a failed check does not stop the notebook, but the run exits non-zero, and
so does a notebook that stops on an error or records no check.

Engines: ``nbclient`` executes each notebook in its own Jupyter kernel (the python3 kernel of
ipykernel, working folder ``DIR/<notebook>``; ``pip install exuhoist[validate]``);
``inprocess`` runs the code cells in order in one namespace of this process (matplotlib's Agg
backend, the cells' printed output captured). ``auto``, the default, is nbclient when it is
installed. Both keep the executed notebook, ``DIR/<notebook>.ipynb`` (nbclient: with every
output, figures included; inprocess: the printed output and the error).

Report: ``DIR/report.md``, rewritten after every notebook: one table (notebook, case, quantity,
exuhoist, reference, error, tolerance, pass) and the figures.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import json
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from . import checks as _checks

HERE = Path(__file__).resolve().parent
ENGINES = ("auto", "nbclient", "inprocess")
DEFAULT_OUT = "exuhoist-validation"


class NotebookError(ValueError):
    """A notebook the suite does not have, or an engine that is not installed."""


@dataclass
class NotebookResult:
    """One executed notebook: its checks (``checks.py`` records), figures (PNG files in its
    folder), wall seconds, engine, the error that stopped it (``None``: it ran to the end) and
    the executed notebook's path."""
    name: str
    checks: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    wall: float = 0.0
    engine: str = ""
    error: str | None = None
    executed: Path | None = None

    @property
    def problem(self) -> str | None:
        """Why the notebook fails (``None``: it passes)."""
        if self.error is not None:
            return f"stopped at {self.error}"
        if not self.checks:
            return "recorded no check"
        failed = [c for c in self.checks if not c["passed"]]
        return f"{len(failed)} of {len(self.checks)} checks fail" if failed else None

    @property
    def passed(self) -> bool:
        return self.problem is None


def notebooks() -> list[Path]:
    """The suite's notebooks, in their order (``1_...ipynb`` to ``4_...ipynb``)."""
    return sorted(HERE.glob("[0-9]*.ipynb"))


def find_notebook(name) -> Path:
    """A notebook named by its number, its name (with or without ``.ipynb``) or its path."""
    path = Path(name)
    if path.suffix == ".ipynb" and path.is_file():
        return path
    for nb in notebooks():
        if str(name) in (nb.name, nb.stem, nb.stem.split("_", 1)[0]) or path.name == nb.name:
            return nb
    available = ", ".join(nb.stem for nb in notebooks())
    raise NotebookError(f"no validation notebook {str(name)!r}; available: {available} "
                        "(or the path of an .ipynb file)")


def have_nbclient() -> bool:
    """Whether the Jupyter engine can run: nbclient, nbformat and ipykernel importable."""
    return all(importlib.util.find_spec(m) is not None
               for m in ("nbclient", "nbformat", "ipykernel"))


def resolve_engine(engine="auto") -> str:
    if engine not in ENGINES:
        raise NotebookError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        return "nbclient" if have_nbclient() else "inprocess"
    if engine == "nbclient" and not have_nbclient():
        raise NotebookError("the nbclient engine needs nbclient, nbformat and ipykernel: "
                            "pip install exuhoist[validate]")
    return engine


def parameters_source(fast, out) -> str:
    return (f"# Parameters set by exuhoist validate\nFAST = {bool(fast)!r}\n"
            f"OUT = {str(Path(out).resolve())!r}\n")


def _parameters_position(cells) -> int:
    """Index after the cell tagged ``parameters`` (0 without one)."""
    for k, cell in enumerate(cells):
        if "parameters" in cell.get("metadata", {}).get("tags", []):
            return k + 1
    return 0


def run_notebook(path, fast=True, out=None, engine="auto", progress=None) -> NotebookResult:
    """Execute one notebook with ``FAST = fast`` and ``OUT = out/<name>``; write
    ``out/<name>.ipynb`` executed. ``progress(text)``: a line per executed cell (default: none).
    An error in a cell ends the notebook and is kept in the result (``error``), not raised."""
    path = Path(path)
    engine = resolve_engine(engine)
    out = Path(out or DEFAULT_OUT)
    folder = out / path.stem
    folder.mkdir(parents=True, exist_ok=True)
    (folder / _checks.FILE).unlink(missing_ok=True)     # no checks left from an earlier run
    executed = out / path.name
    progress = progress or (lambda text: None)
    t0 = time.perf_counter()
    run = _run_nbclient if engine == "nbclient" else _run_inprocess
    error = run(path, fast, folder, executed, progress)
    return NotebookResult(path.stem, _checks.load(folder), sorted(folder.glob("*.png")),
                          time.perf_counter() - t0, engine, error, executed)


def _cell_error(count, ename, evalue) -> str:
    text = " ".join(str(evalue).split())
    return f"In [{count}]: {ename}: {text[:300]}" if text else f"In [{count}]: {ename}"


def _run_nbclient(path, fast, folder, executed, progress):
    """Execute in a fresh Jupyter kernel; returns the error that stopped it (or None)."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, DeadKernelError
    from nbclient.util import run_sync

    nb = nbformat.read(path, as_version=4)
    cell = nbformat.v4.new_code_cell(parameters_source(fast, folder),
                                     metadata={"tags": ["injected-parameters"]})
    nb.cells.insert(_parameters_position(nb.cells), cell)
    t0 = time.perf_counter()

    def done(cell, cell_index, **_):
        progress(f"In [{cell.get('execution_count')}] done ({time.perf_counter() - t0:.1f} s)")

    client = NotebookClient(nb, timeout=None, kernel_name="python3", on_cell_executed=done,
                            extra_arguments=["--IPKernelApp.log_level=ERROR"])
    # The kernel is started and stopped here rather than by client.execute(), whose own
    # SIGINT handler shuts the kernel down and leaves a "dead kernel" error: here Ctrl-C
    # raises KeyboardInterrupt as everywhere in exuhoist, and the kernel is shut down after.
    km = client.create_kernel_manager()
    client.km = km
    error = None
    try:
        try:
            client.start_new_kernel(env=_kernel_env(), cwd=str(folder))
            client.start_new_kernel_client()
        except (KeyError, RuntimeError, OSError) as exc:      # no python3 kernel, no reply
            raise NotebookError(f"the Jupyter kernel python3 did not start ({exc}); "
                                "--engine inprocess runs the notebooks without one") from exc
        for index, cell in enumerate(nb.cells):
            client.execute_cell(cell, index, execution_count=client.code_cells_executed + 1)
    except CellExecutionError as exc:
        if exc.ename == "KeyboardInterrupt":        # Ctrl-C reached the kernel first
            raise KeyboardInterrupt from None
        error = _cell_error(client.code_cells_executed, exc.ename, exc.evalue)
    except DeadKernelError as exc:
        error = f"the kernel died: {' '.join(str(exc).split())[:300]}"
    finally:
        _cancel_pending_tasks()                 # an interrupted cell's wait for its reply
        with contextlib.suppress(Exception):
            client.kc.stop_channels()
        with contextlib.suppress(Exception):
            run_sync(km.shutdown_kernel)(now=True)
        nbformat.write(nb, executed)
    return error


def _cancel_pending_tasks():
    try:
        import asyncio
        from jupyter_core.utils import ensure_event_loop
        loop = ensure_event_loop()
        tasks = asyncio.all_tasks(loop)
        for task in tasks:
            task.cancel()
        loop.run_until_complete(asyncio.gather(*tasks, return_exceptions=True))
    except Exception:           # an older jupyter_core: at worst a warning about the task
        pass


def _kernel_env() -> dict:
    """The kernel's environment: this one, with the source checkout that holds the running
    exuhoist (if it runs from one) first on PYTHONPATH, so the kernel imports the same code."""
    env = dict(os.environ)
    root = Path(__file__).resolve().parents[2]
    if (root / "pyproject.toml").is_file() and (root / "exuhoist" / "__init__.py").is_file():
        paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
        env["PYTHONPATH"] = os.pathsep.join([str(root)] + paths)
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")   # no debugger warning on stderr
    return env


def _run_inprocess(path, fast, folder, executed, progress):
    """Run the code cells in one namespace of this process; returns the error or None."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nb = json.loads(Path(path).read_text())
    cell = {"cell_type": "code", "execution_count": None,
            "metadata": {"tags": ["injected-parameters"]}, "outputs": [],
            "source": parameters_source(fast, folder)}
    if nb.get("nbformat", 4) == 4 and nb.get("nbformat_minor", 0) >= 5:
        cell["id"] = "injected-parameters"
    nb["cells"].insert(_parameters_position(nb["cells"]), cell)
    ns = {"__name__": "__main__"}
    t0 = time.perf_counter()
    error, count = None, 0
    try:
        for cell in nb["cells"]:
            if cell["cell_type"] != "code":
                continue
            count += 1
            cell["execution_count"] = count
            src = cell["source"] if isinstance(cell["source"], str) else "".join(cell["source"])
            stdout, stderr = io.StringIO(), io.StringIO()
            try:
                with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                    exec(compile(src, f"{Path(path).name} In [{count}]", "exec"), ns)
            except Exception as exc:
                error = _cell_error(count, type(exc).__name__, exc)
                cell["outputs"] = _streams(stdout, stderr) + [{
                    "output_type": "error", "ename": type(exc).__name__, "evalue": str(exc),
                    "traceback": traceback.format_exception(type(exc), exc,
                                                            exc.__traceback__.tb_next)}]
                break
            cell["outputs"] = _streams(stdout, stderr)
            progress(f"In [{count}] done ({time.perf_counter() - t0:.1f} s)")
    finally:
        plt.close("all")
        Path(executed).write_text(json.dumps(nb, indent=1) + "\n")
    return error


def _streams(stdout, stderr):
    return [{"output_type": "stream", "name": name, "text": buf.getvalue()}
            for name, buf in (("stdout", stdout), ("stderr", stderr)) if buf.getvalue()]


def write_report(results, out, fast=None) -> Path:
    """``out/report.md``: the table of every check, the notebooks that stopped, the figures."""
    out = Path(out)
    esc = lambda x: str(x).replace("|", "\\|").replace("\n", " ")
    mode = "" if fast is None else f"{'fast' if fast else 'full'} mode; "
    engines = ", ".join(sorted({r.engine for r in results}))
    n = sum(len(r.checks) for r in results)
    n_pass = sum(c["passed"] for r in results for c in r.checks)
    lines = ["# exuhoist validation report", "",
             f"{mode}engine {engines}; {n_pass} of {n} checks pass"
             + "".join(f"; {r.name}: {r.problem}" for r in results if r.problem) + ".", "",
             "| notebook | case | quantity | exuhoist | reference | error | tolerance | pass |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        for c in r.checks:
            lines.append(f"| {r.name} | {esc(c['case'])} | {esc(c['quantity'])} "
                         f"| {c['value']:.6g} {c['unit']} | {c['reference']:.6g} {c['unit']} "
                         f"| {c['error']:.3g} | {c['tolerance']:.3g} "
                         f"| {'yes' if c['passed'] else '**NO**'} |")
        if r.error is not None or not r.checks:
            lines.append(f"| {r.name} | {esc(r.problem)} | | | | | | **NO** |")
    lines += ["", "| notebook | checks passing | wall [s] | executed notebook |",
              "| --- | --- | --- | --- |"]
    for r in results:
        link = f"[{r.executed.name}]({r.executed.name})" if r.executed else ""
        lines.append(f"| {r.name} | {sum(c['passed'] for c in r.checks)}/{len(r.checks)} "
                     f"| {r.wall:.1f} | {link} |")
    lines.append("")
    for r in results:
        for f in r.figures:
            lines.append(f"![{f.stem}]({Path(f).relative_to(out).as_posix()})")
        lines.append("")
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def validate(names=(), fast=False, out=DEFAULT_OUT, engine="auto", log=None) -> int:
    """Run the named notebooks (default: all), write ``out/report.md``; 0 when every notebook
    ran to its end and every check passed, else 1. Progress goes to ``log`` (stderr)."""
    log = log or sys.stderr
    say = lambda text: print(text, file=log, flush=True)
    paths = [find_notebook(x) for x in names] or notebooks()
    requested = engine
    engine = resolve_engine(engine)
    if requested == "auto" and engine == "inprocess":
        say("validate: nbclient is not installed (pip install exuhoist[validate]): running the "
            "notebooks in this process")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotebookError(f"--out {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    say(f"validate: {len(paths)} notebook{'s' * (len(paths) != 1)}, "
        f"{'fast' if fast else 'full'} mode, engine {engine}, into {out}")
    results = []
    for k, path in enumerate(paths, 1):
        tag = f"[{k}/{len(paths)}] {path.stem}"
        say(f"{tag} ...")
        r = run_notebook(path, fast=fast, out=out, engine=engine,
                         progress=lambda text: say(f"    {text}"))
        results.append(r)
        write_report(results, out, fast=fast)
        n_pass = sum(c["passed"] for c in r.checks)
        say(f"{tag}: {n_pass}/{len(r.checks)} checks pass ({r.wall:.1f} s)"
            + (f"; {r.problem}" if r.problem else "") + f"; executed notebook {r.executed}")
    report = write_report(results, out, fast=fast)
    failed = [r for r in results if not r.passed]
    print(f"wrote {report}: " + (f"{len(failed)} of {len(results)} notebooks fail"
                                 if failed else f"all {len(results)} notebooks pass"))
    return 1 if failed else 0


def add_arguments(p):
    names = ", ".join(nb.stem for nb in notebooks())
    p.add_argument("notebooks", nargs="*", metavar="NOTEBOOK",
                   help=f"a notebook's number, name or path (default: all of {names})")
    p.add_argument("--fast", action="store_true",
                   help="the quick variant the tests run (minutes; the full mode takes ~25 min)")
    p.add_argument("--out", default=DEFAULT_OUT,
                   help="folder for report.md, the executed notebooks and the figures "
                        "(default: %(default)s in the current folder)")
    p.add_argument("--engine", choices=ENGINES, default="auto",
                   help="nbclient: a Jupyter kernel per notebook (pip install exuhoist[validate]); "
                        "inprocess: this process; auto: nbclient when installed (default)")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m exuhoist.validation.run",
                                description=__doc__.splitlines()[0])
    add_arguments(p)
    args = p.parse_args(argv)
    try:
        return validate(args.notebooks, fast=args.fast, out=args.out, engine=args.engine)
    except NotebookError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
