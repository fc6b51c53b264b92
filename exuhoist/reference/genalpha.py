"""Generalized-alpha time integration of constrained mechanical systems (NumPy reference).

Problem (MODEL.md s.6; paper Eqs. 20, 27):

    M(q,t) acc + f(q, v, t) + G(q,t)^T lambda = W_T^T lambda_T          (n equations)
    g(q, t) = 0                                                          (m, index 3)
    lambda_T = proj_[-T_FT, T_FT](lambda_T - r W_T v)                    (nf, Eqs. 27-28)

``f`` is everything that is not inertia: f = f_internal(q, v, t) - f_external(q, v, t)
(elastic + damping + gyroscopic forces minus gravity and applied loads).  Gravity therefore
appears in f with a MINUS sign (f = +m g e_Y for a mass in our Y-up frame).  ``lambda`` are the
multipliers of the bilateral constraints; ``lambda_T`` the Coulomb friction forces acting ON
the body in the directions W_T (see :mod:`exuhoist.reference.friction`).

Time discretisation: Chung-Hulbert generalized-alpha in the Arnold-Bruls form, with the
algorithmic acceleration ``a`` (not equal to the true acceleration ``acc``):

    (1-alpha_m) a_{n+1} + alpha_m a_n = (1-alpha_f) acc_{n+1} + alpha_f acc_n
    q_{n+1} = q_n + h v_n + h^2 (1/2-beta) a_n + h^2 beta a_{n+1}
    v_{n+1} = v_n + h (1-gamma) a_n + h gamma a_{n+1}
    alpha_m = (2 rho-1)/(rho+1), alpha_f = rho/(rho+1), gamma = 1/2 + alpha_f - alpha_m,
    beta = (1 - alpha_m + alpha_f)^2 / 4;

and the equations of motion and constraints enforced at t_{n+1}.  This is second order for q
and v (index 3, Arnold & Bruls 2007); rho_inf in [0, 1] is the spectral radius at h omega ->
infinity (rho = 1: no dissipation; undamped linear problems conserve energy exactly).

Newton iteration in the unknown dq (acc += dq/beta', v += gamma/(h beta) dq), beta' =
h^2 beta (1-alpha_f)/(1-alpha_m).  The dynamic equations are multiplied by beta' and the
multipliers divided by it (Bottasso, Bauchau & Cardona 2007 scaling), which makes the
saddle-point matrix O(1)-conditioned as h -> 0:

    [ M + beta'(K + K_M + K_G) + beta' c_v C    G^T ] [ dq          ]     [ beta' r_q ]
    [ G                                          0   ] [ beta' dlam  ] = - [ g         ]

K = df/dq, C = df/dv, c_v = gamma/(h beta), K_M = d(M acc)/dq (optional callback),
K_G = d(G^T lambda)/dq (optional callback; zero for the linear constraints g = B q - c(t)).
The matrix is factorised with scipy.sparse.linalg.splu.

Friction (Eqs. 19, 27-28; friction.py).  The projection equation is solved inside the same
Newton loop by a semismooth Newton / active-set step, re-classifying every element at every
iterate from y = lambda_T - r w (no regularisation):
  * slip elements: lambda_T = -T_FT sign(w) is a known force in r_q;
  * stick elements: a velocity-level row  W_i dq = -w_i / c_v  with multiplier -lambda_T,i,
    so a stuck end has w = 0 to round-off;
  * elements stuck already at t_n ("held") get in addition a GGL-type position row
    W_i (q_{n+1} - q_n) = 0 with its own correction q += W_i^T nu (no creep), and their
    algorithmic memory is cleared (W a_n = W acc_n = 0, the exact stuck values) -- without
    this the slip->stick jump rings on in a_n with ratio -(1-gamma)/gamma, the holding torque
    oscillates and can exceed T_FT, giving spurious one-step slips.
  * a slipping element whose rate would change sign within a step is put in stick for that
    step (a Coulomb element passes through stick; otherwise the stopping impulse, which the
    discrete multiplier of the first stuck step contains, fakes a one-step reverse slip);
    a reversal follows at the next step if the holding torque then exceeds T_FT.
Switching instants are resolved to the step (error O(h) in the event times); the multiplier
lambda_T of the first stuck step contains that stopping impulse (|lambda_T| may exceed
T_FT in that one step) and is not the holding torque; from the next step on it is.

Index / constraint-force oscillations: the plain index-3 form ("index3") is order 2 in q
and v, but lambda has an O(h) start-up transient (measured on the pendulum with v0 != 0:
0.6 N at h = 0.01, 0.3 N at h = 0.005, decaying within ~0.2 s), undamped lambda oscillations
for rho_inf = 1, and G v = O(h^2) only.  The default is therefore the stabilised index-2 form
("ggl", Gear-Gupta-Leimkuhler as used with generalized-alpha by Arnold, Bruls & Cardona;
together with the perturbed start a0 = acc(t0 + (alpha_m - alpha_f) h)): it adds the
velocity constraint
G v + g_t = 0 with extra multipliers nu and the position correction q += G^T nu:

    [ A         G^T   beta' K G^T ] [ dq_b       ]     [ beta' r_q            ]
    [ G         0     G G^T       ] [ beta' dlam ] = - [ g                    ]
    [ G         0     0           ] [ dnu        ]     [ (G v + g_t) / c_v    ]

which satisfies both position and velocity constraints at every step and removes the
multiplier oscillation; it needs g_t (callback or a central difference).  d(G v)/dq and
d(G^T nu)/dq are left out of the iteration matrix (exact for g = B q - c(t); otherwise the
convergence is linear with a small rate).  Measured on the Cartesian pendulum (tests): both
forms give order 2.0 in q and about 2 in lambda at t = 1 s; "ggl" keeps the lambda error
O(h^2) at every step (0.007 N at h = 0.01) and conserves energy to O(h^2) for rho_inf = 1.
For rheonomic g = B q - c(t) supply constraint_dt = -c_dot(t) (else a central difference).

Convergence (NewtonOptions) tests the force residual by the velocity error it causes, so
that modified Newton (reused LU) and full Newton agree to ~rtol-level per step.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional, Protocol, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .friction import CoulombFriction, STICK, SLIP_POS, SLIP_NEG, classify, active_set_changed
from ..errors import NewtonFailure

__all__ = ["DAEModel", "FunctionModel", "NewtonOptions", "NewtonFailure", "GenAlphaResult",
           "GeneralizedAlpha", "integrate", "genalpha_parameters"]


# --------------------------------------------------------------------------- protocol
class DAEModel(Protocol):
    """The callbacks the integrator needs (duck-typed; optional ones may be absent).

    Required
      n : int                                   number of coordinates
      mass_constant : bool                      True -> mass() is called once
      mass(q, t) -> (n, n) sparse/ndarray       M(q, t)
      force(q, v, t) -> (n,)                    f = f_int - f_ext (M acc + f + G^T lam = W_T^T lam_T)
      force_jacobians(q, v, t) -> (K, C)        K = df/dq, C = df/dv, (n, n) sparse/ndarray/None
    Constraints (absent -> unconstrained)
      constraint(q, t) -> (m,)                  g(q, t)
      constraint_jacobian(q, t) -> (m, n)       G = dg/dq (sparse)
    Optional
      constraint_dt(q, t) -> (m,)               partial g / partial t, used by "ggl" (default:
                                                central difference in t; give -c_dot(t) for
                                                g = B q - c(t))
      constraint_acc_rhs(q, v, t) -> (m,)       c with  g_ddot = G acc - c,  i.e.
                                                c = -(d(G v)/dq v + 2 G_t v + g_tt)
                                                (initial accelerations; default: finite diff.)
      constraint_hessian(q, lam, t) -> (n, n)   d(G^T lam)/dq (default: zero)
      mass_jacobian(q, acc, t) -> (n, n)        d(M(q) acc)/dq (default: zero)
    """
    n: int
    mass_constant: bool

    def mass(self, q, t): ...
    def force(self, q, v, t): ...
    def force_jacobians(self, q, v, t): ...


@dataclass
class FunctionModel:
    """A DAEModel from plain functions (tests, small models).  See :class:`DAEModel`."""
    n: int
    mass: Callable
    force: Callable
    force_jacobians: Callable
    constraint: Optional[Callable] = None
    constraint_jacobian: Optional[Callable] = None
    constraint_dt: Optional[Callable] = None
    constraint_acc_rhs: Optional[Callable] = None
    constraint_hessian: Optional[Callable] = None
    mass_jacobian: Optional[Callable] = None
    mass_constant: bool = True


# --------------------------------------------------------------------------- options/results
@dataclass
class NewtonOptions:
    """Newton settings.  Converged when, after at least one correction and with an unchanged
    friction active set, either all residuals are small --
      position type  max(|g|, |held stick drift|)                      <= tol_q,
      velocity type  max(c_v beta' |r_q| / max diag M  (the velocity error the force residual
                     makes in this step), |w_stick|, |G v + g_t|)       <= tol_v,
    tol_q = atol + rtol max(1, |q|_inf), tol_v = atol + rtol max(1, |v|_inf) -- or a later
    correction satisfies |dq|_inf <= tol_q and c_v |dq|_inf <= tol_v."""
    rtol: float = 1e-10
    atol: float = 1e-12
    max_iter: int = 20
    reuse_jacobian: bool = False      # modified Newton: keep the LU across iterations/steps
    max_jacobian_age: int = 20        # refresh after this many solves with one LU
    contraction: float = 0.25         # refresh a reused LU when err_k > contraction * err_{k-1}
    max_halvings: int = 4             # step-halving retries after a Newton failure


@dataclass
class GenAlphaResult:
    """Stored output.  Arrays are (n_out, ...); missing quantities are None.
    friction_lambda: torque ON the body per element; friction_state: 0 stick, +1/-1 slip
    with positive/negative rate (see friction.py)."""
    t: np.ndarray
    q: Optional[np.ndarray] = None
    v: Optional[np.ndarray] = None
    acc: Optional[np.ndarray] = None
    lam: Optional[np.ndarray] = None
    friction_lambda: Optional[np.ndarray] = None
    friction_state: Optional[np.ndarray] = None
    friction_names: Sequence[str] = field(default_factory=list)
    stats: dict = field(default_factory=dict)


def genalpha_parameters(rho_inf):
    """Chung-Hulbert parameters (alpha_m, alpha_f, gamma, beta) for spectral radius rho_inf."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError("rho_inf must lie in [0, 1]")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gam = 0.5 + af - am
    bet = 0.25 * (gam + 0.5) ** 2
    return am, af, gam, bet


def _sp(A, n1, n2):
    if A is None:
        return sp.csr_matrix((n1, n2))
    if sp.issparse(A):
        return A.tocsr()
    return sp.csr_matrix(np.asarray(A, dtype=float).reshape(n1, n2))


# --------------------------------------------------------------------------- integrator
class GeneralizedAlpha:
    """Generalized-alpha integrator for ``model`` (a :class:`DAEModel`).

    GeneralizedAlpha(model, h, rho_inf=0.8, friction=None, newton=None, formulation="ggl")
      .initialize(q0, v0, t0=0.0, acc0=None, lam0=None, a0=None, start="perturbed")
      .step(h=None)            one step (with step-halving retries), returns the new t
      .run(t_end, ...)         integrate with output, returns GenAlphaResult
    State after each step: t, q, v, acc (true acceleration), a (algorithmic acceleration),
    lam (bilateral multipliers), lam_T and friction_state (friction elements).
    """

    def __init__(self, model, h, rho_inf=0.8, friction: Optional[CoulombFriction] = None,
                 newton: Optional[NewtonOptions] = None, formulation="ggl"):
        if formulation not in ("index3", "ggl"):
            raise ValueError("formulation must be 'index3' or 'ggl'")
        if not h > 0:
            raise ValueError("h must be positive")
        self.model, self.h, self.rho_inf = model, float(h), float(rho_inf)
        self.params = genalpha_parameters(rho_inf)
        self.friction = friction
        self.newton = newton or NewtonOptions()
        self.formulation = formulation
        self.n = int(model.n)
        self.has_constraints = getattr(model, "constraint", None) is not None
        self.nf = friction.nf if friction is not None else 0
        if friction is not None and friction.W.shape[1] != self.n:
            raise ValueError("friction.W has the wrong number of columns")
        self._M = None
        self._lu = None
        self._lu_key = None
        self._lu_age = 0
        self._r = None
        self.stats = dict(steps=0, newton_iterations=0, factorizations=0, halvings=0,
                          max_iterations_in_step=0)

    # ---- model evaluation helpers
    def _mass(self, q, t):
        if self.model.mass_constant and self._M is not None:
            return self._M
        M = _sp(self.model.mass(q, t), self.n, self.n).tocsr()
        if self.model.mass_constant:
            self._M = M
        return M

    def _g(self, q, t):
        if not self.has_constraints:
            return np.zeros(0)
        return np.atleast_1d(np.asarray(self.model.constraint(q, t), dtype=float))

    def _G(self, q, t, m):
        if not self.has_constraints:
            return sp.csr_matrix((0, self.n))
        return _sp(self.model.constraint_jacobian(q, t), m, self.n)

    def _g_t(self, q, t, g):
        if not self.has_constraints:
            return np.zeros(0)
        fn = getattr(self.model, "constraint_dt", None)
        if fn is not None:
            return np.asarray(fn(q, t), dtype=float)
        d = 1e-6 * max(1.0, abs(t))
        return (self._g(q, t + d) - self._g(q, t - d)) / (2 * d)

    def _acc_rhs(self, q, v, t, m):
        """c in G acc = c (acceleration-level constraint), exact callback or central diff."""
        if m == 0:
            return np.zeros(0)
        fn = getattr(self.model, "constraint_acc_rhs", None)
        if fn is not None:
            return np.asarray(fn(q, v, t), dtype=float)
        scale = max(1.0, abs(t))
        d = 1e-4 * scale
        phi = lambda s: self._g(q + s * v, t + s)
        return -(phi(d) - 2 * phi(0.0) + phi(-d)) / d ** 2

    # ---- initial state
    def initialize(self, q0, v0, t0=0.0, acc0=None, lam0=None, a0=None, start="perturbed"):
        """Set the initial state.  acc0/lam0 default to the consistent values from
        [M G^T; G 0][acc; lam] = [-f + W_T^T lam_T; c] with the friction active set found by
        the stick test |lam_T| <= T_FT (elements with w != 0 slip).
        The algorithmic acceleration a0 (if not given): start="consistent" -> a0 = acc0;
        start="perturbed" -> a0 = acc(t0 + (alpha_m - alpha_f) h), the consistent acceleration
        of the Taylor-shifted state (Arnold & Bruls 2007): removes the O(h) start-up
        oscillation of lambda and acc."""
        n = self.n
        self.t = float(t0)
        self.q = np.array(q0, dtype=float).reshape(n)
        self.v = np.array(v0, dtype=float).reshape(n)
        m = self._g(self.q, self.t).size
        self.m = m
        self.lam_T = np.zeros(self.nf)
        self.friction_state = np.zeros(self.nf, dtype=int)
        M = self._mass(self.q, self.t)
        acc, lam, lamT, state = self._consistent_acceleration(self.q, self.v, self.t)
        self.lam_T, self.friction_state = lamT, state
        self.acc = acc if acc0 is None else np.array(acc0, dtype=float).reshape(n)
        self.lam = (lam if lam0 is None else np.array(lam0, dtype=float)).reshape(m)
        if a0 is not None:
            self.a = np.array(a0, dtype=float).reshape(n)
        elif start == "consistent":
            self.a = self.acc.copy()
        elif start == "perturbed":
            am, af = self.params[:2]
            s = (am - af) * self.h
            qs = self.q + s * self.v + 0.5 * s * s * self.acc
            vs = self.v + s * self.acc
            self.a = self._consistent_acceleration(qs, vs, self.t + s)[0]
        else:
            raise ValueError("start must be 'consistent' or 'perturbed'")
        dM = M.diagonal()
        self._mscale = float(np.max(np.abs(dM))) if dM.size and np.max(np.abs(dM)) > 0 else 1.0
        self._r = None
        return self

    def _consistent_acceleration(self, q, v, t):
        """acc, lam, lam_T, friction state at (q, v, t) from the acceleration-level problem."""
        n, m = self.n, self.m
        M = self._mass(q, t)
        f = np.asarray(self.model.force(q, v, t), dtype=float)
        G = self._G(q, t, m)
        c = self._acc_rhs(q, v, t, m)
        fr = self.friction
        if fr is None:
            K = sp.bmat([[M, G.T], [G, None]], format="csc") if m else M.tocsc()
            x = spla.splu(K).solve(np.concatenate([-f, c]))
            return x[:n], x[n:], np.zeros(0), np.zeros(0, dtype=int)
        bound = fr.bounds(t)
        w = fr.rates(v)
        state = np.where(w > 0, SLIP_POS, np.where(w < 0, SLIP_NEG, STICK)).astype(int)
        lamT = -bound * state
        for _ in range(self.nf + 2):
            stick = state == STICK
            Ws = fr.W[np.flatnonzero(stick)]
            Gall = sp.vstack([G, Ws]).tocsr()
            lam_slip = np.where(stick, 0.0, lamT)
            rhs = np.concatenate([-f + fr.W.T @ lam_slip, c, np.zeros(Ws.shape[0])])
            K = sp.bmat([[M, Gall.T], [Gall, None]], format="csc") if Gall.shape[0] else M.tocsc()
            x = spla.splu(K).solve(rhs)
            acc, mu = x[:n], x[n:]
            lamT = np.where(stick, 0.0, lamT)
            lamT[stick] = -mu[m:]
            viol = stick & (np.abs(lamT) > bound)
            if not np.any(viol):
                break
            lamT[viol] = np.sign(lamT[viol]) * bound[viol]
            state[viol] = np.where(lamT[viol] < 0, SLIP_POS, SLIP_NEG)
        return acc, mu[:m], lamT, state

    def set_state(self, t, q, v, acc, a=None, lam=None):
        """Overwrite the state (e.g. to study the one-step map of a linear problem)."""
        self.t = float(t)
        self.q, self.v = np.array(q, float), np.array(v, float)
        self.acc = np.array(acc, float)
        self.a = self.acc.copy() if a is None else np.array(a, float)
        if lam is not None:
            self.lam = np.array(lam, float)

    def reset_factorisation(self):
        """Drop the factorised iteration matrix: the next Newton iteration assembles and
        factorises a new one (call when the model's matrices changed outside the integrator,
        e.g. a remesh or a chart switch)."""
        self._lu = None

    # ---- one step
    def step(self, h=None):
        """Advance by h (default self.h); on Newton failure retry with two half steps,
        recursively up to NewtonOptions.max_halvings times.  Returns the new time."""
        h = self.h if h is None else float(h)
        self._step_rec(h, 0)
        self.stats["steps"] += 1
        return self.t

    def _step_rec(self, h, depth):
        ok, info = self._attempt(h)
        if ok:
            return
        if depth >= self.newton.max_halvings:
            raise NewtonFailure(self.t + h, h, *info)
        self.stats["halvings"] += 1
        self.reset_factorisation()
        self._step_rec(h / 2, depth + 1)
        self._step_rec(h / 2, depth + 1)

    def _assemble(self, q, v, t1, acc, lam, M, G, Ws, Wh, bp, cv):
        """Factorise the scaled iteration matrix.  Unknowns [dq_b, beta' dmu, dnu], rows
        [dynamics; g; stick rates; (ggl: G v + g_t); held stick positions]; see module doc."""
        model = self.model
        K, C = model.force_jacobians(q, v, t1)
        n, m, ns, nh = self.n, self.m, Ws.shape[0], Wh.shape[0]
        K = _sp(K, n, n)
        A = M + bp * K + (bp * cv) * _sp(C, n, n)
        if not model.mass_constant and getattr(model, "mass_jacobian", None) is not None:
            A = A + bp * _sp(model.mass_jacobian(q, acc, t1), n, n)
        if m and getattr(model, "constraint_hessian", None) is not None:
            A = A + bp * _sp(model.constraint_hessian(q, lam, t1), n, n)
        A = A.tocsr()
        ggl = self.formulation == "ggl" and m > 0
        Gall = sp.vstack([G, Ws]).tocsr()
        P = sp.vstack([G, Wh]).tocsr() if ggl else Wh
        p = P.shape[0]
        Z = lambda a, b: sp.csr_matrix((a, b))
        mu = m + ns
        if mu + p == 0:
            KKT = A.tocsc()
        else:
            rows = [[A, Gall.T, bp * (K @ P.T)],
                    [G, Z(m, mu), G @ P.T],
                    [Ws, Z(ns, mu), Z(ns, p)]]
            if ggl:
                rows.append([G, Z(m, mu), Z(m, p)])
            rows.append([Wh, Z(nh, mu), Wh @ P.T])
            rows = [r for r in rows if r[0].shape[0] > 0]
            if p == 0:
                rows = [r[:2] for r in rows]
            KKT = sp.bmat(rows, format="csc")
        if self.friction is not None:
            d = A.diagonal()
            self._r = np.abs(self.friction.W @ d) / (cv * bp)   # ~ J_eff / (h gamma')
            self._r[self._r == 0] = 1.0
        self.stats["factorizations"] += 1
        return spla.splu(KKT), P

    def _predict(self, h):
        """The step's predictor (acc_{n+1} = acc_n) from the state at t_n: (a_n, acc_n, acc,
        q, v). Elements stuck at t_n have zero exact acceleration, so the algorithmic memory
        in those directions is removed (a_n, acc_n projected on W_h a = 0); otherwise the
        slip->stick jump rings on in a_n and pollutes lambda_T."""
        am, af, gam, bet = self.params
        fr = self.friction
        a_n, acc_n = self.a, self.acc
        if fr is not None and np.any(self.friction_state == STICK):
            Wh0 = fr.W[np.flatnonzero(self.friction_state == STICK)]
            WW = (Wh0 @ Wh0.T).toarray()
            proj = lambda x: x - Wh0.T @ np.linalg.solve(WW, Wh0 @ x)
            a_n, acc_n = proj(a_n), proj(acc_n)
        acc = acc_n.copy()
        a1 = ((1 - af) * acc + af * acc_n - am * a_n) / (1 - am)
        q = self.q + h * self.v + h * h * ((0.5 - bet) * a_n + bet * a1)
        v = self.v + h * ((1 - gam) * a_n + gam * a1)
        return a_n, acc_n, acc, q, v

    def _friction_update(self, q, v, lamT, state, bound, anchor):
        """The stick/slip states of the iterate (semismooth Coulomb, MODEL.md s.5):
        (changed, lam_T, states, stick and held indices, their rows W_s / W_h, the stick
        rates w_s and the held drifts w_h). A slipping element whose rate crosses zero within
        the step sticks first: the reversal (if the holding torque exceeds T_FT) is decided at
        the next step with the memory-free holding torque, not with the stopping impulse."""
        fr = self.friction
        w = fr.rates(v)
        new_state, lam_slip = classify(lamT, w, self._r, bound)
        flip = (self.friction_state != STICK) & (new_state == -self.friction_state)
        new_state[flip & (bound > 0)] = STICK
        changed = active_set_changed(state, new_state, bound)
        lamT = np.where(new_state != STICK, lam_slip, lamT)
        stick = new_state == STICK
        stick_idx = np.flatnonzero(stick)
        held_idx = np.flatnonzero(stick & (self.friction_state == STICK))
        Ws, Wh = fr.W[stick_idx], fr.W[held_idx]
        ws = w[stick_idx]
        wh = (fr.W @ q)[held_idx] - anchor[held_idx]
        return changed, lamT, new_state, stick_idx, held_idx, Ws, Wh, ws, wh

    def _attempt(self, h):
        am, af, gam, bet = self.params
        opt = self.newton
        model, fr, n, m, nf = self.model, self.friction, self.n, self.m, self.nf
        ggl = self.formulation == "ggl" and m > 0
        t1 = self.t + h
        bp = h * h * bet * (1 - af) / (1 - am)
        cv = gam / (h * bet)
        a_n, acc_n, acc, q, v = self._predict(h)
        lam = self.lam.copy()
        lamT = self.lam_T.copy()
        state = self.friction_state.copy()
        bound = fr.bounds(t1) if fr is not None else np.zeros(0)
        anchor = fr.W @ self.q if fr is not None else np.zeros(0)
        if fr is not None and self._r is None:
            M0 = self._mass(q, t1)
            self._r = np.abs(fr.W @ M0.diagonal()) / (cv * bp)
            self._r[self._r == 0] = 1.0
        empty = sp.csr_matrix((0, n))
        Ws = Wh = empty
        stick_idx = held_idx = np.zeros(0, dtype=int)
        err_prev = np.inf
        fresh = False
        it = 0
        for it in range(opt.max_iter + 1):
            M = self._mass(q, t1)
            f = np.asarray(model.force(q, v, t1), dtype=float)
            g = self._g(q, t1)
            G = self._G(q, t1, m)
            changed = False
            if fr is not None:
                (changed, lamT, state, stick_idx, held_idx, Ws, Wh, ws,
                 wh) = self._friction_update(q, v, lamT, state, bound, anchor)
            else:
                ws = wh = np.zeros(0)
            rq = M @ acc + f
            if m:
                rq = rq + G.T @ lam
            if nf:
                rq = rq - fr.W.T @ lamT
            parts = [bp * rq, g, ws / cv]
            # position-type residuals (g, held drift) against tol_q, velocity-type ones
            # (force residual as the velocity error it makes, rate constraints) against tol_v
            tol_q = opt.atol + opt.rtol * max(1.0, np.max(np.abs(q)))
            tol_v = opt.atol + opt.rtol * max(1.0, np.max(np.abs(v)))
            err_v = [cv * bp * np.max(np.abs(rq)) / self._mscale if n else 0.0,
                     np.max(np.abs(ws)) if ws.size else 0.0]
            err_q = [np.max(np.abs(g)) if m else 0.0,
                     np.max(np.abs(wh)) if wh.size else 0.0]
            if ggl:
                gv = G @ v + self._g_t(q, t1, g)
                parts.append(gv / cv)
                err_v.append(np.max(np.abs(gv)))
            parts.append(wh)
            err = float(np.max(np.concatenate([np.array(err_q) / tol_q,
                                               np.array(err_v) / tol_v])))
            if not np.isfinite(err):
                return False, (it, err, "non-finite residual")
            if it > 0 and err <= 1.0 and not changed:
                break
            if it == opt.max_iter:
                return False, (it, err, "too many iterations")
            key = (h, tuple(stick_idx), tuple(held_idx))
            need = (self._lu is None or not opt.reuse_jacobian or key != self._lu_key
                    or self._lu_age >= opt.max_jacobian_age
                    or (it > 0 and err > opt.contraction * err_prev and not fresh))
            if need:
                self._lu, self._P = self._assemble(q, v, t1, acc, lam, M, G, Ws, Wh, bp, cv)
                self._lu_key, self._lu_age, fresh = key, 0, True
            else:
                fresh = False
            err_prev = err
            x = self._lu.solve(-np.concatenate(parts))
            self._lu_age += 1
            self.stats["newton_iterations"] += 1
            ns = Ws.shape[0]
            dq = x[:n]
            dmu = x[n:n + m + ns] / bp
            if m:
                lam = lam + dmu[:m]
            if ns:
                lamT = lamT.copy()
                lamT[stick_idx] -= dmu[m:]
            acc = acc + dq / bp
            v = v + cv * dq
            q = q + dq
            corr = np.max(np.abs(dq)) if n else 0.0
            if self._P.shape[0]:                 # correction directions at the iterate
                Pc = sp.vstack([G, Wh]).tocsr() if ggl else Wh
                dqn = Pc.T @ x[n + m + ns:]
                q = q + dqn
                corr = max(corr, np.max(np.abs(dqn)))
            # increment test (covers residuals that round-off keeps above the tolerance)
            if it > 0 and corr <= tol_q and cv * corr <= tol_v:
                if fr is None:
                    break
                st2 = classify(lamT, fr.rates(v), self._r, bound)[0]
                prev = self.friction_state
                st2[(prev != STICK) & (st2 == -prev) & (bound > 0)] = STICK
                if not active_set_changed(state, st2, bound):
                    break
        self.stats["max_iterations_in_step"] = max(self.stats["max_iterations_in_step"], it)
        a1 = ((1 - af) * acc + af * acc_n - am * a_n) / (1 - am)
        self.t, self.q, self.v, self.acc, self.a, self.lam = t1, q, v, acc, a1, lam
        self.lam_T, self.friction_state = lamT, state
        return True, None

    # ---- driver
    def run(self, t_end, output_interval=None, output_callback=None,
            store=("q", "v", "lam", "friction"), progress=None, progress_interval=1.0):
        """Integrate to t_end.  Output (stored arrays and/or output_callback(integrator))
        at t0 and then at the first step reaching each multiple of output_interval (default:
        every step), and at t_end.  progress(t, t_end, wall_seconds) is called at most every
        progress_interval wall seconds and once at the end.  store: subset of
        ("q", "v", "acc", "lam", "friction") or () to keep only times."""
        h = self.h
        t0 = self.t
        out_dt = h if output_interval is None else float(output_interval)
        rec = {k: [] for k in ("t", "q", "v", "acc", "lam", "lam_T", "state")}

        def record():
            rec["t"].append(self.t)
            if "q" in store: rec["q"].append(self.q.copy())
            if "v" in store: rec["v"].append(self.v.copy())
            if "acc" in store: rec["acc"].append(self.acc.copy())
            if "lam" in store: rec["lam"].append(self.lam.copy())
            if "friction" in store and self.nf:
                rec["lam_T"].append(self.lam_T.copy())
                rec["state"].append(self.friction_state.copy())
            if output_callback is not None:
                output_callback(self)

        record()
        wall0 = last = time.perf_counter()
        k_out = 1
        eps_t = 1e-6 * h    # accumulated rounding of t over many steps exceeds 1e-9 h
        while self.t < t_end - eps_t:
            hs = min(h, t_end - self.t)
            self.step(hs)
            done = self.t >= t_end - eps_t
            if self.t >= t0 + k_out * out_dt - eps_t or done:
                record()
                while t0 + k_out * out_dt <= self.t + eps_t:
                    k_out += 1
            now = time.perf_counter()
            if progress is not None and now - last >= progress_interval:
                progress(self.t, t_end, now - wall0)
                last = now
        if progress is not None:
            progress(self.t, t_end, time.perf_counter() - wall0)
        arr = lambda key: np.array(rec[key]) if rec[key] else None
        return GenAlphaResult(t=np.array(rec["t"]), q=arr("q"), v=arr("v"), acc=arr("acc"),
                              lam=arr("lam"), friction_lambda=arr("lam_T"),
                              friction_state=arr("state"),
                              friction_names=list(self.friction.names) if self.friction else [],
                              stats=dict(self.stats, wall=time.perf_counter() - wall0))


def integrate(model, q0, v0, t0, t_end, h, *, rho_inf=0.8, friction=None, newton=None,
              formulation="ggl", acc0=None, lam0=None, a0=None, start="perturbed",
              **run_kw) -> GenAlphaResult:
    """GeneralizedAlpha(...).initialize(q0, v0, t0, acc0, lam0, a0, start).run(t_end, **run_kw)
    (run_kw: output_interval, output_callback, store, progress, progress_interval)."""
    ga = GeneralizedAlpha(model, h, rho_inf=rho_inf, friction=friction, newton=newton,
                          formulation=formulation)
    ga.initialize(q0, v0, t0, acc0=acc0, lam0=lam0, a0=a0, start=start)
    return ga.run(t_end, **run_kw)
