"""Set-valued (unregularised) Coulomb friction on chosen velocity components.

Used for the torsional boundary of the round balance rope at the two RBRSDs (MODEL.md s.5,
paper Eqs. 19, 26-28): the end twist rate w = W_T v (here w = phi_dot at each rope end).

Sign convention (ours; the OCR'd Eq. 27 writes ``+ W_T^T lambda_T`` on the left-hand side,
which together with the projection of Eq. 27-28 would make friction *add* energy, so we
follow the dissipative reading and test it):

    M a + f(q, v, t) + G^T lambda = W_T^T lambda_T          (lambda_T: torque ON the body)
    lambda_T = proj_[-T_FT, T_FT](lambda_T - r w),   w = W_T v,   T_FT = mu |T_m|   (Eq. 27-28)

The fixed point of the projection equation is exactly Coulomb's law, for any r > 0:
  * stick:  |lambda_T| <= T_FT  and  w = 0          (|lambda_T - r w| < T_FT)
  * slip:   lambda_T = -T_FT sign(w)                (|lambda_T - r w| >= T_FT)
No smoothing constant enters; r only changes how the semismooth Newton iteration moves.

The generalized (Clarke) Jacobian of the projection is 1 inside the interval and 0 outside,
so the semismooth Newton step on Eq. 27 is an active-set step: stick elements become
velocity constraints ``W_i v = 0`` with multiplier ``-lambda_T,i``; slip elements get the
saturated torque ``lambda_T,i = -T_FT,i sign(w_i)`` as a known force.  The integrator
(:mod:`exuhoist.reference.genalpha`) re-classifies the elements at every Newton iterate.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.sparse as sp

#: element state codes (as stored in the output)
STICK = 0
SLIP_POS = 1    # slipping with w > 0, friction torque = -T_FT
SLIP_NEG = -1   # slipping with w < 0, friction torque = +T_FT


def project_box(x, bound):
    """proj_[-bound, bound](x), element-wise (Eq. 28, the convex set C_T)."""
    return np.clip(x, -bound, bound)


def classify(lam_t, w, r, bound):
    """Semismooth-Newton active set of Eq. 27 at the iterate (lam_t, w).

    y = lam_t - r w;  |y| < bound -> STICK;  y >= bound -> SLIP_NEG (lambda = +bound);
    y <= -bound -> SLIP_POS (lambda = -bound).  Returns (state, lambda for slip elements)."""
    y = lam_t - r * w
    state = np.where(y >= bound, SLIP_NEG, np.where(y <= -bound, SLIP_POS, STICK)).astype(int)
    lam_slip = -bound * state.astype(float)        # SLIP_POS -> -bound, SLIP_NEG -> +bound
    return state, lam_slip


def active_set_changed(old_state, new_state, bound):
    """True if the Newton active set changed: a stick/slip switch, or a slip-direction switch
    of an element with a non-zero limit (with T_FT = 0, e.g. mu = 0, the sign of a vanishing
    rate is irrelevant and must not keep Newton iterating)."""
    old_stick, new_stick = old_state == STICK, new_state == STICK
    if np.any(old_stick != new_stick):
        return True
    return bool(np.any((old_state != new_state) & (bound > 0)))


def projection_residual(lam_t, w, r, bound):
    """Residual of Eq. 27: lambda_T - proj(lambda_T - r w).  Zero iff Coulomb's law holds."""
    return lam_t - project_box(lam_t - r * w, bound)


@dataclass
class CoulombFriction:
    """A set of Coulomb friction elements acting on velocity components w = W v.

    W      : (nf, n) sparse matrix (W_T of Eq. 26); rows normally select one coordinate each.
    bound  : friction limit T_FT = mu |T_m| per element (array (nf,) or scalar), or a callable
             bound(t) -> array.  It may not depend on the state (no normal-force coupling).
    r      : augmentation parameter of Eq. 27 per element (None: chosen by the integrator from
             the iteration matrix, r_i = (W A W^T)_ii / (h gamma'); only affects convergence).
    names  : labels for the output (e.g. ["left RBRSD", "right RBRSD"]).
    """
    W: sp.csr_matrix
    bound: object = 0.0
    r: object = None
    names: Sequence[str] = field(default_factory=list)

    def __post_init__(self):
        self.W = sp.csr_matrix(self.W, dtype=float)
        if not self.names:
            self.names = [f"friction{i}" for i in range(self.nf)]
        if len(self.names) != self.nf:
            raise ValueError("CoulombFriction: len(names) != number of rows of W")

    @classmethod
    def on_coordinates(cls, indices, n, bound, r=None, names=None):
        """Friction on coordinates q[indices] (e.g. the end twist angles phi of the rope)."""
        idx = np.atleast_1d(np.asarray(indices, dtype=int))
        if np.any(idx < 0) or np.any(idx >= n):
            raise ValueError(f"friction indices {idx} out of range for n = {n}")
        W = sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, n))
        return cls(W=W, bound=bound, r=r, names=list(names) if names is not None else [])

    @property
    def nf(self) -> int:
        return self.W.shape[0]

    def bounds(self, t) -> np.ndarray:
        """T_FT(t) >= 0 per element."""
        b = self.bound(t) if callable(self.bound) else self.bound
        b = np.broadcast_to(np.abs(np.asarray(b, dtype=float)), (self.nf,)).copy()
        return b

    def rates(self, v) -> np.ndarray:
        """w = W_T v (the slip rates, Eq. 19: g'_1, g'_2)."""
        return self.W @ v
