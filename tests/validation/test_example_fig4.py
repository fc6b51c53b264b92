"""The Fig. 4 tensioned rope (examples/fig4_tensioned_rope.py) with a consistent start, and the
warning for an inconsistent start at rho_inf = 1 (plugin/initial_conditions.py).

Truths: the closed-form modal solution of the linear coupled rod with the end mass
(validation/references/coupled_rod_modal.py, independent of exuhoist), the modal solver's
first longitudinal frequency against that closed form, and the velocity-level constraint
residual of a start whose top node is at rest while the excitation moves with A0 omega.
"""
from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

import exudyn as exu

from exuhoist.plugin.initial_conditions import (InconsistentStartWarning,  # noqa: E402
                                                 check_consistent_start)
from exuhoist.model.scenario import Scenario  # noqa: E402
from exuhoist.validation.references.coupled_rod_modal import CoupledRodModal  # noqa: E402
from exuhoist.validation.references.femlc import RopeParams  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fig4():
    spec = importlib.util.spec_from_file_location("fig4", ROOT / "examples" / "fig4_tensioned_rope.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_first_frequencies_swivel_and_fixed_twist(fig4):
    """Modal solver (10 elements) against the closed form of the coupled rod with the free
    (swivel) bottom twist: 2.1048 Hz, beat with 1.8 Hz 3.28 s; the fixed bottom twist gives
    the uncoupled rod's beta l tan(beta l) = rho l / M: 2.3449 Hz, beat 1.84 s. The FE mesh
    error at 10 elements is below 1e-5 (the closed forms are exact; cubic Hermite elements
    converge as le^4)."""
    w_cf = CoupledRodModal.from_params(RopeParams()).natural_frequencies(200.0)[0]
    f_free = fig4.frequencies(n_el=10, bottom_twist="free")[0]
    assert f_free == pytest.approx(w_cf / (2 * np.pi), rel=1e-5)
    assert 1 / (f_free - 1.8) == pytest.approx(3.28, abs=0.01)
    from scipy.optimize import brentq
    P = RopeParams()
    r = P.rho * P.L / P.M
    bl = brentq(lambda x: x * np.tan(x) - r, 1e-9, 0.5 * np.pi - 1e-9)
    f_fixed_cf = bl / P.L * np.sqrt(P.Q_a / P.rho) / (2 * np.pi)
    f_fixed = fig4.frequencies(n_el=10, bottom_twist="fixed")[0]
    assert f_fixed == pytest.approx(f_fixed_cf, rel=1e-5)
    assert 1 / (f_fixed - 1.8) == pytest.approx(1.84, abs=0.01)


def test_undamped_rho_one_sheave_start_follows_the_closed_form(fig4):
    """zeta_B = 0, rho_inf = 1, the consistent "sheave" start: no warning, the start satisfies
    the constraints at position and velocity level, and the end displacement and end twist
    follow the closed-form modal solution (same start, 60 modes: exact) over 2 s within 3e-3
    of their peaks. The error is the time step's (10 elements give the same as 20): the
    trapezoidal rule's phase error (omega_1 h)^2/12 per radian, 1.5e-3 rad after 2 s at
    h = 2 ms (measured 1.0e-3 of the twist peak, 2.7e-3 and 3.9e-3 at h = 4 ms)."""
    sc = Scenario.paper().with_updates({"balance_rope.zeta_B": 0.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error", InconsistentStartWarning)
        out = fig4.run(t_end=2.0, n_el=10, h=0.002, verbose=False, scenario=sc, rho_inf=1.0,
                       start="sheave")
    pos, vel = out["start_residuals"]
    assert pos < 1e-9 and vel < 1e-9
    u_cf, phi_cf = CoupledRodModal.from_params(RopeParams()).response(out["t"], n_modes=60,
                                                                     start="sheave")
    dphi = out["phi"] - out["static_twist"]
    assert np.abs(out["w_end"] - u_cf).max() < 3e-3 * np.abs(u_cf).max()
    assert np.abs(dphi - phi_cf).max() < 3e-3 * np.abs(phi_cf).max()


def test_inconsistent_start_at_rho_one_is_reported(fig4):
    """The rope at rest while the top is prescribed to move with A0 omega = 0.113 m/s: the
    velocity-level residual is exactly that, and rho_inf = 1 warns; rho_inf < 1 is not
    checked; the example's starts are consistent."""
    SC, mbs, items, sens, excitation = fig4.build(n_el=4)
    fig4._solve_static(mbs)
    excitation["on"] = True
    from exuhoist.plugin.cable import dynamic_settings
    ss = dynamic_settings(1e-3, 1e-2, spectral_radius=1.0)
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    with pytest.warns(InconsistentStartWarning, match="rho_inf = 1"):
        pos, vel = check_consistent_start(mbs, solver, 1.0)
    assert pos < 1e-9
    assert vel == pytest.approx(0.01 * 2 * np.pi * 1.8, rel=1e-12)
    assert check_consistent_start(mbs, solver, 0.8) is None
    for start in ("sheave", "rest"):
        fig4._start_velocities(mbs, items, excitation, start)
        solver.InitializeSolver(mbs, ss)
        with warnings.catch_warnings():
            warnings.simplefilter("error", InconsistentStartWarning)
            pos, vel = check_consistent_start(mbs, solver, 1.0)
        assert vel < 1e-12
    solver.FinalizeSolver(mbs, ss)
