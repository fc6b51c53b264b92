"""The Newton start of each generalized-alpha step from the accelerations of the last steps.

Exudyn's implicit solver (CSolverImplicitSecondOrder, Arnold-Bruls form of MODEL.md s.6)
starts every step's Newton iteration from the predictor q_p, q_t_p (computed with the
algorithmic accelerations of the step start) and end-of-step accelerations q_tt = 0. Its
Newton unknown is an increment dq applied as q -= dq, q_t -= gamma' dq, q_tt -= beta' dq, with

    beta' = (1 - alpha_m) / (h^2 beta (1 - alpha_f)),   gamma' = gamma / (h beta),

so every iterate lies on the line (q_p + d, q_t_p + gamma' d, beta' d). The state moved along
that line by d = g / beta' -- (q_p + d, q_t_p + gamma' d, g) -- is a valid first iterate
with q_tt = g: the step's equations and their root are unchanged, only the iteration starts
nearer to it. The guess g of the end-of-step accelerations a_{n+1} is

    g = a_n + (a_n - a_{n-1}) h / h_prev        (linear in time, ``extrapolate``),
    g = a_n                                     (without, or on a solver's first step),

a_n the accelerations of the step start (Exudyn's StartOfStep configuration), a_{n-1} those
of the step before (kept here, h_prev its length). The linear guess is one order of h closer
in smooth motion and saves iterations where the rope swings fast.

Near rope-rope contact the last accelerations (of an impact) are a bad guess, and the start
stays Exudyn's while the contact's clearance bound (RopeContact.clearance) is below
``clearance``. The kept accelerations a_{n-1} go into the checkpoint (``state`` /
``restore``), so a resumed run starts its steps as the uninterrupted one; a new solver (a
re-split or remesh changes the coordinates' meaning) starts without them.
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
    """The first Newton iterate of each step moved to q_tt = the guess g of the end-of-step
    accelerations (module docstring). ``attach(solver)`` for every new solver; ``contact``:
    the model.contact.RopeContact of the system or None, with ``clearance`` [m] the gap below
    which a step keeps Exudyn's zero start; ``enabled`` False: every step keeps it (the Newton
    policy's choice, plugin/newton.py); ``extrapolate`` False: g = a_n; ``steps`` counts the
    steps started from a guess, ``extrapolated`` those from the linear one."""

    def __init__(self, mbs, contact=None, clearance=0.1, extrapolate=True):
        self.mbs, self.contact, self.clearance = mbs, contact, float(clearance)
        self.extrapolate = bool(extrapolate)
        self.solver = None
        self.enabled = True
        self.steps = self.extrapolated = 0
        self._last = self._before = None      # (t, a) of the current step's start, the last's
        add_pre_newton(mbs, self)

    def attach(self, solver):
        """The solver whose steps are predicted (None: none); its first step has no
        accelerations of a step before."""
        self.solver = solver
        self._last = self._before = None

    def state(self):
        """The kept step starts {predictor_t: (2,), predictor_a: (2, n)} for a checkpoint
        (empty before a solver's second step)."""
        if self._last is None or self._before is None:
            return {}
        return dict(predictor_t=np.array([self._before[0], self._last[0]]),
                    predictor_a=np.stack([self._before[1], self._last[1]]))

    def restore(self, snap):
        """Take back ``state`` after ``attach`` of a resumed run's solver (ignored when the
        checkpoint has none or its accelerations do not fit the system)."""
        if "predictor_t" not in snap:
            return
        t, a = np.asarray(snap["predictor_t"], float), np.asarray(snap["predictor_a"], float)
        if a.ndim != 2 or a.shape[1] != self.mbs.systemData.ODE2Size():
            return
        self._before, self._last = (float(t[0]), a[0].copy()), (float(t[1]), a[1].copy())

    def _guess(self, s, sd):
        """g (module docstring); keeps the step starts as they come."""
        g = np.asarray(sd.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.StartOfStep),
                       float)
        h = float(s.it.currentStepSize)
        t0 = float(s.it.currentTime) - h                       # this step's start
        # a new step, not a repeat of this one (a halved step or a discontinuous iteration)
        if self._last is None or abs(t0 - self._last[0]) > 1e-3 * h:
            self._before, self._last = self._last, (t0, g.copy())
        b = self._before
        if not self.extrapolate or b is None or b[1].shape != g.shape:
            return g, False
        h_prev = t0 - b[0]
        if not h_prev > 0.0:
            return g, False
        return g + (g - b[1]) * (h / h_prev), True

    def __call__(self, mbs, t, newton_it, discontinuous_it):
        s = self.solver
        if newton_it != 0 or s is None or mbs is not self.mbs:
            return
        sd = mbs.systemData
        g, linear = self._guess(s, sd)
        if not self.enabled:
            return
        if self.contact is not None and self.contact.clearance < self.clearance:
            return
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
        self.extrapolated += int(linear)
