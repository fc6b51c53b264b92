"""Split mass: a constant mass matrix for Exudyn plus the variable remainder as a force.

Why: as soon as one object of an mbs has a massMatrixUserFunction, Exudyn's implicit solver
re-assembles the WHOLE system mass matrix (all 421 cable elements included) at every residual
evaluation, a large share of the wall time on the paper hoist, more at travel speed, where
Newton needs more iterations. The hoist's only variable masses are the
balance rope's rotary inertia M_rot(q) (MODEL.md Eq. 12/22) and the hoisting ropes' M(l(t))
(MODEL.md s.3). They are written as

    M(q, t) q_tt = M0 q_tt + (M(q, t) - M0) q_tt,

M0 a constant massMatrix (so the system mass matrix is constant and assembled once per solver
initialisation), and the remainder dM q_tt moved to the right-hand side of the object's force
user function with q_tt = the solver's current Newton iterate of the accelerations (Exudyn's
residual is M q_tt - f with exactly that q_tt), its Jacobian fM dM added in the jacobian user
function. The residual is the same as with the mass callback; M0 is re-based to the current
M at every solver (re)initialisation (`rebase`), so that Exudyn's initial accelerations, which
are computed with M0 alone, are exact too; a solver start at a time M0 was not based for is
refused by the force callbacks (check_solver_start, MassBaseError).
"""
from __future__ import annotations

import numpy as np
import exudyn as exu
from ..errors import MassBaseError

__all__ = ["newton_mass_factor", "current_accelerations", "mass_container", "MassBaseError",
           "check_solver_start"]

def newton_mass_factor(fODE2, fODE2_t):
    """Coefficient fM of the mass matrix in Exudyn's scaled generalized-alpha Newton matrix
    fM M + fODE2 K + fODE2_t D, from the two factors a jacobianUserFunction receives.

    Exudyn (CSolverImplicitSecondOrder, Arnold-Bruls form, residual scaled by beta h^2) passes
    fODE2 = beta h^2 and fODE2_t = gamma h, and puts (1 - alpha_m)/(1 - alpha_f) on M. With
    rho = spectral radius, gamma = 1/2 + (1 - rho)/(1 + rho) and beta = (gamma + 1/2)^2 / 4, so
    sqrt(fODE2)/fODE2_t = (gamma + 1/2)/(2 gamma) gives gamma, hence rho and
    fM = (1 - alpha_m)/(1 - alpha_f) = 2 - rho (Newmark beta = 1/4, gamma = 1/2: rho = 1,
    fM = 1). fODE2_t = 0 (static solver): 0."""
    fK, fD = float(fODE2), float(fODE2_t)
    if fD <= 0.0 or fK <= 0.0:
        return 0.0
    s = np.sqrt(fK) / fD
    if s <= 0.5:
        return 1.0
    gamma = 0.5 / (2.0 * s - 1.0)
    d = gamma - 0.5
    rho = min(1.0, max(0.0, (1.0 - d) / (1.0 + d)))
    return 2.0 - rho


def current_accelerations(mbs, ltg):
    """Object-local accelerations of the current configuration (the Newton iterate during a
    step; zeros in a static solve); ltg = the object's global ODE2 indices (int array)."""
    a = mbs.systemData.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.Current)
    return np.asarray(a, float)[ltg]


def mass_container(M):
    """exu.MatrixContainer (sparse) of a dense array or a scipy sparse matrix."""
    mc = exu.MatrixContainer()
    if hasattr(M, "tocoo"):
        C = M.tocoo()
        mc.SetWithSparseMatrix(np.column_stack([C.row, C.col, C.data]), C.shape[0], C.shape[1],
                               useDenseMatrix=False)
    else:
        mc.SetWithDenseMatrix(np.asarray(M, float), useDenseMatrix=False)
    return mc


START_TOLERANCE = 1e-9
"""[s] per second of |t|: two start times this close are the same solver start (the plugin's
own clock and Exudyn's sum of steps differ in the last bits)."""


def check_solver_start(mbs, t, base_time, what, rebase):
    """Refuse a solver start that M0 was not re-based for (a force callback's check).

    Exudyn computes a new solver's initial accelerations with the constant M0 alone, from
    the force callbacks evaluated at the start time, the time of the Initial configuration.
    M0 = M at ``base_time`` (the last re-basing, or the object's creation at t = 0); a start at
    another time would give initial accelerations of the wrong mass, so this raises
    MassBaseError there, naming ``what`` and its ``rebase`` call. Calls during the steps (t
    after the start) pass."""
    tol = START_TOLERANCE * (1.0 + abs(t))
    if abs(t - base_time) <= tol:
        return
    t_start = mbs.systemData.GetTime(exu.ConfigurationType.Initial)
    if abs(t - t_start) <= tol:
        raise MassBaseError(
            f"a solver starts at t = {t_start:.9g} s, but the split mass of {what} was based "
            f"for a start at t = {base_time:.9g} s: Exudyn's initial accelerations would see "
            f"the wrong mass matrix. Re-base before mbs.SolveDynamic: items.rebase_mass(mbs, "
            f"t) for a hoist of add_hoist, {rebase} for this item alone; or start the solver "
            f"with exuhoist.plugin.solve_dynamic(mbs, items, simulationSettings), which does.")
