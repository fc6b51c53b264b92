"""The checks a validation notebook records: one comparison of exuhoist with a reference each.

In a notebook::

    check = Checks(OUT)
    check("static mu = 0.1", "lowest point y", y_exuhoist, y_reference, 1e-3, "m")

Each call prints one line and rewrites ``OUT/checks.json`` (so a notebook that stops later keeps
the checks before), which the runner reads back for the report.
"""
from __future__ import annotations

import json
from pathlib import Path

FILE = "checks.json"


class Checks:
    """``check(case, quantity, value, reference, tolerance, unit="")``: records a comparison
    that passes when ``|value - reference| <= tolerance`` (a NaN fails); returns whether it
    passed. A new ``Checks(out)`` starts ``out/checks.json`` empty."""

    def __init__(self, out):
        self.path = Path(out) / FILE
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.records: list[dict] = []
        self._write()

    def __call__(self, case, quantity, value, reference, tolerance, unit=""):
        value, reference, tolerance = float(value), float(reference), float(tolerance)
        error = abs(value - reference)
        passed = bool(error <= tolerance)           # False for a NaN value or reference
        self.records.append(dict(case=str(case), quantity=str(quantity), value=value,
                                 reference=reference, error=error, tolerance=tolerance,
                                 unit=str(unit), passed=passed))
        self._write()
        print(f"{str(case):40s} {str(quantity):40s} {value:12.6g} {reference:12.6g} "
              f"{'ok' if passed else 'FAIL'}")
        return passed

    def _write(self):
        from ..files import write_json
        write_json(self.path, self.records, indent=1)


def load(out) -> list[dict]:
    """The checks a notebook recorded in ``out`` (empty when it recorded none)."""
    path = Path(out) / FILE
    return json.loads(path.read_text()) if path.is_file() else []
