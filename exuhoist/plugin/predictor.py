"""The Newton start of each generalized-alpha step from the last step's accelerations.

Exudyn's implicit solver (CSolverImplicitSecondOrder, Arnold-Bruls form of MODEL.md s.6)
starts every step's Newton iteration from the predictor q_p, q_t_p (computed with the
algorithmic accelerations of the step start) and end-of-step accelerations q_tt = 0. Its
Newton unknown is an increment dq applied as q -= dq, q_t -= gamma' dq, q_tt -= beta' dq, with

    beta' = (1 - alpha_m) / (h^2 beta (1 - alpha_f)),   gamma' = gamma / (h beta),

so every iterate lies on the line (q_p + d, q_t_p + gamma' d, beta' d). The state moved along
that line by d = g / beta' -- (q_p + d, q_t_p + gamma' d, g) -- is a valid first iterate
with q_tt = g: the step's equations and their root are unchanged, only the iteration starts
nearer to it. With g = the accelerations of the last converged step (Exudyn's StartOfStep
configuration) the first iterate is one step of smooth motion closer than Exudyn's zero, which
costs the moving-mesh hoist about one Newton iteration per step.

Near rope-rope contact the last accelerations (of an impact) are a bad guess, and the start
stays Exudyn's while the contact's clearance bound (RopeContact.clearance) is below
``clearance``. Nothing is stored between steps: the StartOfStep
configuration holds the accelerations, so a resumed run (which sets q_tt) starts its steps as
the uninterrupted one.
"""
from __future__ import annotations

import numpy as np
import exudyn as exu

__all__ = ["AccelerationPredictor", "add_pre_newton"]

_CHAIN = "exuhoist.pre_newton_chain"


def _pre_newton_chain(mbs, t, newton_it, discontinuous_it):
    for fn in mbs.variables.get(_CHAIN, ()):
        fn(mbs, t, newton_it, discontinuous_it)


def add_pre_newton(mbs, function):
    """Add a function to the chain that fills the mbs's single PreNewtonResidual slot.

    Exudyn calls it before every Newton residual: ``function(mbs, t, newtonIt, discIt)``.
    A function the mbs had before the first call stays first in the chain.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system whose PreNewtonResidual slot the chain fills.
    function : callable
        ``function(mbs, t, newton_iteration, discontinuous_iteration)``; added once.

    Returns
    -------
    list
        The chain (a list in mbs.variables).
    """
    chain = mbs.variables.setdefault(_CHAIN, [])
    if not chain:
        prev = mbs.GetPreNewtonResidualUserFunction()
        prev = prev.get("function") if isinstance(prev, dict) else prev
        if callable(prev) and prev is not _pre_newton_chain:
            chain.append(prev)
    if function not in chain:
        chain.append(function)
    mbs.SetPreNewtonResidualUserFunction(_pre_newton_chain)
    return chain


class AccelerationPredictor:
    """The first Newton iterate of each step moved to q_tt = the last step's accelerations
    (module docstring). ``attach(solver)`` for every new solver; ``contact``: the
    model.contact.RopeContact of the system or None, with ``clearance`` [m] the gap below
    which a step keeps Exudyn's zero start; ``enabled`` False: every step keeps it (the Newton
    policy's choice, plugin/newton.py); ``steps`` counts the steps started from the
    prediction."""

    def __init__(self, mbs, contact=None, clearance=0.1):
        self.mbs, self.contact, self.clearance = mbs, contact, float(clearance)
        self.solver = None
        self.enabled = True
        self.steps = 0
        add_pre_newton(mbs, self)

    def attach(self, solver):
        """The solver whose steps are predicted (None: none)."""
        self.solver = solver

    def __call__(self, mbs, t, newton_it, discontinuous_it):
        s = self.solver
        if newton_it != 0 or s is None or not self.enabled or mbs is not self.mbs:
            return
        if self.contact is not None and self.contact.clearance < self.clearance:
            return
        sd = mbs.systemData
        g = np.asarray(sd.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.StartOfStep),
                       float)
        h = float(s.it.currentStepSize)
        am, af, beta, gamma = s.alphaM, s.alphaF, s.newmarkBeta, s.newmarkGamma
        beta_p = (1.0 - am) / (h * h * beta * (1.0 - af))
        gamma_p = gamma / (h * beta)
        d = g / beta_p
        cur = exu.ConfigurationType.Current
        q = np.asarray(sd.GetODE2Coordinates(configuration=cur), float) + d
        q_t = np.asarray(sd.GetODE2Coordinates_t(configuration=cur), float) + gamma_p * d
        sd.SetODE2Coordinates(q, configuration=cur)
        sd.SetODE2Coordinates_t(q_t, configuration=cur)
        sd.SetODE2Coordinates_tt(g, configuration=cur)
        self.steps += 1
