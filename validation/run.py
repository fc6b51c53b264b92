"""Execute the validation notebooks headless and write the validation report.

    python -m validation.run [--fast] [--out validation/report] [NOTEBOOK ...]

Each notebook's code cells run in order in one namespace (no Jupyter kernel needed), with
``FAST`` (bool) and ``OUT`` (a folder for figures) predefined. A notebook records its checks by
calling ``check(case, quantity, value, reference, tolerance, unit="")`` (also predefined); a
failed check does not stop the notebook, but the run exits non-zero. The report (Markdown,
with the figures) lists case, quantity, exuhoist, reference, error, tolerance, pass.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


class Check(dict):
    pass


def run_notebook(path, fast=True, out=None):
    """Run one notebook; returns (checks, figures, wall seconds)."""
    import matplotlib
    matplotlib.use("Agg")
    path = Path(path)
    out = Path(out or HERE / "report") / path.stem
    out.mkdir(parents=True, exist_ok=True)
    checks = []

    def check(case, quantity, value, reference, tolerance, unit=""):
        err = abs(float(value) - float(reference))
        c = Check(notebook=path.stem, case=case, quantity=quantity, value=float(value),
                  reference=float(reference), error=err, tolerance=float(tolerance), unit=unit,
                  passed=bool(err <= tolerance))
        checks.append(c)
        return c["passed"]

    ns = {"FAST": fast, "OUT": out, "check": check, "__name__": "__validation__"}
    nb = json.loads(path.read_text())
    t0 = time.perf_counter()
    for k, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        src = "".join(cell["source"])
        try:
            exec(compile(src, f"{path.name}[cell {k}]", "exec"), ns)
        except Exception as exc:
            raise RuntimeError(f"{path.name}, cell {k} failed: {exc!r}") from exc
    figures = sorted(out.glob("*.png"))
    return checks, figures, time.perf_counter() - t0


def notebooks():
    return sorted(HERE.glob("[0-9]*.ipynb"))


def write_report(results, out):
    out = Path(out)
    lines = ["# exuhoist validation report", "",
             "| notebook | case | quantity | exuhoist | reference | error | tolerance | pass |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    esc = lambda x: str(x).replace("|", "\\|")
    for checks, _, _ in results:
        for c in checks:
            lines.append(f"| {c['notebook']} | {esc(c['case'])} | {esc(c['quantity'])} | {c['value']:.6g} {c['unit']} "
                         f"| {c['reference']:.6g} {c['unit']} | {c['error']:.3g} | {c['tolerance']:.3g} "
                         f"| {'yes' if c['passed'] else '**NO**'} |")
    lines.append("")
    for checks, figures, wall in results:
        for f in figures:
            lines.append(f"![{f.stem}]({f.relative_to(out).as_posix()})")
        lines.append("")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return out / "report.md"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("notebooks", nargs="*")
    p.add_argument("--fast", action="store_true", help="the quick variant the tests run")
    p.add_argument("--out", default=str(HERE / "report"))
    args = p.parse_args(argv)
    paths = [Path(x) for x in args.notebooks] or notebooks()
    results = []
    for nb in paths:
        print(f"running {nb.name} ...", flush=True)
        results.append(run_notebook(nb, fast=args.fast, out=args.out))
        checks, _, wall = results[-1]
        print(f"  {sum(c['passed'] for c in checks)}/{len(checks)} checks pass ({wall:.1f} s)")
    report = write_report(results, args.out)
    print(f"wrote {report}")
    failed = [c for r in results for c in r[0] if not c["passed"]]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
