"""Is a dynamic start consistent with the constraints?

A start is consistent when the initial coordinates satisfy every constraint and the initial
velocities satisfy its time derivative (for a prescribed coordinate q = e(t): q_t(0) = e_t(0)).
Exudyn's generalized-alpha (index 3) accepts an inconsistent start and corrects it in the first
step with an impulse; with spectral radius rho_inf < 1 the high-frequency response to that
impulse is damped, with rho_inf = 1 (no numerical dissipation) it is not: it rings on, and in
a geometrically nonlinear model (the ANCF cable) it can grow until an element folds. So a run
at rho_inf = 1 should start consistently (the matching initial velocity, or a prescribed motion
that starts with zero rate), and ``check_consistent_start`` warns when it does not.

The residuals are Exudyn's own algebraic equations of the initialised solver
(MainSolverImplicitSecondOrder.ComputeAlgebraicEquations at position and at velocity level),
in the constraints' units (m, rad; m/s, rad/s).
"""
from __future__ import annotations

import warnings

import numpy as np
from ..errors import InconsistentStartWarning

__all__ = ["InconsistentStartWarning", "constraint_residuals", "check_consistent_start"]


def constraint_residuals(mbs, solver):
    """(position, velocity): the largest absolute constraint residual of the current state of
    mbs at position level and at velocity level (0.0, 0.0 without constraints). ``solver``: an
    initialised MainSolverImplicitSecondOrder of mbs (InitializeSolver done)."""
    nA = int(solver.GetAEsize())
    if nA == 0:
        return 0.0, 0.0
    start = int(solver.GetODE2size()) + int(solver.GetODE1size())
    out = []
    for velocity in (False, True):
        solver.ComputeAlgebraicEquations(mbs, velocityLevel=velocity)
        r = np.asarray(solver.GetSystemResidual(), float)[start:start + nA]
        out.append(float(np.abs(r).max()))
    return out[0], out[1]


def check_consistent_start(mbs, solver, spectral_radius, position_tolerance=1e-6,
                           velocity_tolerance=1e-6, where=""):
    """Warn (InconsistentStartWarning) when spectral_radius = 1 and the start violates a
    constraint by more than the tolerances (module docstring).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system in its initial state.
    solver : exudyn.MainSolverImplicitSecondOrder
        A solver of mbs after ``InitializeSolver``.
    spectral_radius : float
        The generalized-alpha rho_inf of the run; below 1 nothing is checked.
    position_tolerance : float, default 1e-6
        Allowed position-level residual [m or rad].
    velocity_tolerance : float, default 1e-6
        Allowed velocity-level residual [m/s or rad/s].
    where : str, default ''
        Named in the warning.

    Returns
    -------
    tuple of float or None
        The largest residuals (position, velocity); None for spectral_radius < 1.
    """
    if spectral_radius < 1.0 - 1e-12:
        return None
    pos, vel = constraint_residuals(mbs, solver)
    if pos > position_tolerance or vel > velocity_tolerance:
        at = f" ({where})" if where else ""
        warnings.warn(f"generalized-alpha with rho_inf = 1 starts inconsistently{at}: the "
                      f"constraints are violated by {pos:.3g} (position level) and {vel:.3g} "
                      f"(velocity level); without numerical damping the correcting impulse "
                      f"rings on undamped. Start with the matching velocities, or use "
                      f"rho_inf < 1", InconsistentStartWarning, stacklevel=2)
    return pos, vel
