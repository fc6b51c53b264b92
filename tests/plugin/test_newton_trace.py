"""The Newton-line check of benchmarks/newton_trace.py on the paper hoist (full Newton, so that
each iterate's increment is solved with the matrix at that iterate): with the backend's
own Newton matrix the residual keeps to its linear model along the Newton increment (to
round-off on this nearly linear step: the matrix is the residual's derivative); with the
balance rope's Jacobian scaled by 0.8 it leaves it in proportion to the distance (Taylor's
theorem is the truth: an error O(s^2) for the exact derivative, O(s) for any other)."""
from __future__ import annotations


import numpy as np
import pytest

import exuhoist.plugin.stepper as stepper

from cases import paper_run_full_newton
from script_modules import benchmark_module  # noqa: E402


newton_trace = benchmark_module("newton_trace")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return paper_run_full_newton(tmp_path_factory.mktemp("nt") / "run")


def _scaled_rope_jacobian(monkeypatch, factor):
    started = stepper.ExudynStepper._started

    def _started(self, solver):
        obj = self.items.balance_rope.torsion_object
        J = self.mbs.GetObjectParameter(obj, "jacobianUserFunction")
        J = J["function"] if isinstance(J, dict) else J
        if not getattr(J, "scaled", False):
            def scaled(*args):
                return factor * J(*args)
            scaled.scaled = True
            self.mbs.SetObjectParameter(obj, "jacobianUserFunction", scaled)
        return started(self, solver)

    monkeypatch.setattr(stepper.ExudynStepper, "_started", _started)


@pytest.mark.parametrize("factor", [1.0, 0.8])
def test_newton_line_tells_an_exact_matrix_from_a_wrong_one(run_dir, monkeypatch, factor):
    if factor != 1.0:
        _scaled_rope_jacobian(monkeypatch, factor)
    tracer = newton_trace.trace(run_dir, 0.05, check=(0.12, 0))
    c = tracer.checked
    assert c is not None and abs(c["t"] - 0.12) < 1e-9
    e, r0 = c["e"], float(np.linalg.norm(c["r0"]))
    if factor == 1.0:
        # the linear model holds to round-off (this step is nearly linear: r(x_1) is as small)
        assert max(e.values()) < 1e-6 * r0
    else:
        # it misses by s times the matrix's error on the increment, far above round-off
        assert e[0.1] > 1e-5 * r0
        assert np.log10(e[0.1] / e[0.01]) == pytest.approx(1.0, abs=0.1)
    solves, _ = newton_trace.steps_of(tracer.rows)
    assert len(solves) >= 5 and all(len(v) >= 1 for v in solves.values())
