"""The frozen hoist linearised about its static state: K0, M0 and the constraint matrix G.

About the static state q0 (velocities zero) the equations of motion
M(q) q'' + f(q, q') + G^T lambda = f_ext linearise to

    M0 dq'' + K0 dq + G^T dlambda = 0,   G dq = 0,

with K0 = d f_el / dq at q0 (the EXACT tangent: material + geometric (stress) stiffness of the
ANCF16LC rope, Eq. 25; the rod3 stiffness of the ropes, s.3), M0 = M(q0) (translational plus
the q-dependent rotary mass of Eq. 22; the quadratic-velocity terms and d(M a)/dq vanish at
rest), and G the bilateral constraints (all linear): sheave nodes w_L0 = w_R0 = 0 (g1, g3),
balance-rope end positions tied to the conveyances (g5-g10: dr_X = dr_Z = 0, dr_Y + dq_C = 0,
q_C positive down). Gravity is a dead load (no stiffness of its own). Damping is left out
(undamped modes).

Each backend builds the system in its own module, ``linear_system(frozen, static)`` of
exuhoist/reference/linearise.py ("numpy": rod3.HoistingRope, ancf16lc.BalanceRopeElements,
Green strain) and exuhoist/plugin/linearise.py ("exudyn": the plugin's add_hoist system, M, K
and G from Exudyn's solver, engineering strain), chosen as ``solve_static`` is
(linear_system, which wraps the parts into a ``LinearSystem``).

RBRSD (s.5), option ``ends`` of ``constraint_matrix``:
  "free"   both end twists free (zero end torque; a slipping RBRSD is a constant torque, which
           has no stiffness): the uniform spin is a zero-frequency mode;
  "stuck"  both end twists fixed (d phi = 0 at both ends: the RBRSD sticks);
  "auto"   as the static state: stuck if its RBRSD sticks, else free.
``conveyances="fixed"`` additionally holds both conveyances (balance rope between fixed
attachments, ropes fixed-fixed).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ENDS", "LinearSystem", "rows_to_csr", "linear_system", "constraint_matrix"]

ENDS = ("auto", "free", "stuck")


@dataclass
class LinearSystem:
    """K0, M0 (CSR, n x n) and the constraint matrix G (CSR, m x n) in the layout
    x = [w_L (2n_r+1), w_R (2n_r+1), q_B (8 n_nodes)] (reference/system.py), plus what the
    energy split needs."""
    K: object
    M: object
    G: object
    nw: int
    n_nodes: int
    element_lengths: np.ndarray
    q_static: np.ndarray           # (8 n_nodes,) balance-rope static coordinates
    axial: str                     # strain measure of the backend ('green' / 'engineering')
    scenario: object               # the frozen scenario
    static: object                 # its StaticSolution
    backend: str
    ends_static: str               # "stick" or "free"/"slip" (the static RBRSD state)

    @property
    def n(self):
        return self.K.shape[0]

    @property
    def slices(self):
        nw = self.nw
        return slice(0, nw), slice(nw, 2 * nw), slice(2 * nw, self.n)

    def twist_dofs(self):
        return np.array([2 * self.nw + 3, 2 * self.nw + 8 * (self.n_nodes - 1) + 3])

    def conveyance_dofs(self):
        return np.array([self.nw - 1, 2 * self.nw - 1])


def rows_to_csr(rows, n):
    """CSR (len(rows) x n) of constraint rows given as {column: value} dicts."""
    import scipy.sparse as sp
    r, c, v = [], [], []
    for i, d in enumerate(rows):
        for j, x in d.items():
            r.append(i)
            c.append(j)
            v.append(x)
    return sp.csr_matrix((v, (r, c)), shape=(len(rows), n))


def linear_system(frozen, static=None, backend="exudyn") -> LinearSystem:
    """K0, M0 and the constraint matrix G of the hoist about its static state (module
    docstring), built by the backend's own linearisation (its module ``linearise``).

    Parameters
    ----------
    frozen : Scenario
        The hoist to linearise, usually frozen at a trip state (frozen_scenario).
    static : StaticSolution, default None
        Its static state from the same backend (None: solved here).
    backend : str, default "exudyn"
        "exudyn" (the plugin) or "numpy" (the reference).

    Returns
    -------
    LinearSystem
        K0, M0, G (CSR) in the layout x = [w_L, w_R, q_B], with the scenario, static state
        and backend.

    Raises
    ------
    NotBuiltError
        For several balance ropes (analyse the set's equivalent rope instead).
    ValueError
        When static comes from the other backend, or backend is unknown.
    StaticSolveError
        When the static solve (static None) does not converge.
    """
    from ..api import solve_static
    from ..backends import backend_module
    from ..errors import NotBuiltError
    from ..model.rope_set import is_rope_set
    module = backend_module(backend, "linearise")
    if is_rope_set(frozen):
        raise NotBuiltError(
            "the linearisation of several balance ropes (balance_rope.count > 1 or "
            "balance_rope.ropes) is not built (modal analysis of a set): the modes of N "
            "identical ropes in phase are those of one rope of N-fold section "
            "(equivalent_set.SCALED_ROPE times N, the set's equivalent rope); analyse that "
            "scenario")
    if static is None:
        static = solve_static(frozen, backend=backend)
    elif getattr(static, "backend", backend) != backend:
        # the two backends' static states differ in their strain measure and coordinates
        raise ValueError(f"linear_system(backend={backend!r}): the static solution comes from "
                         f"the {static.backend!r} backend; pass one of the same backend or none")
    return LinearSystem(**module.linear_system(frozen, static), scenario=frozen,
                        static=static, backend=backend)


def constraint_matrix(system: LinearSystem, ends="auto", conveyances="free"):
    """G of the system plus the optional rows: end twists stuck (d phi = 0) and conveyances
    fixed (d q_C = 0).

    Parameters
    ----------
    system : LinearSystem
        The linearised hoist (linear_system).
    ends : {'auto', 'free', 'stuck'}, default 'auto'
        The RBRSD end twists (module docstring); "auto": as the static state.
    conveyances : {'free', 'fixed'}, default 'free'
        Whether the conveyances are held too.

    Returns
    -------
    G : scipy.sparse.csr_matrix
        The constraint rows (m x n).
    ends : str
        The ends actually used: 'free' or 'stuck'.

    Raises
    ------
    ValueError
        An ends or conveyances value not allowed.
    """
    import scipy.sparse as sp
    if ends not in ENDS:
        raise ValueError(f"ends = {ends!r}: allowed values are {', '.join(map(repr, ENDS))}")
    if conveyances not in ("free", "fixed"):
        raise ValueError(f"conveyances = {conveyances!r}: allowed values are 'free', 'fixed'")
    used = ends if ends != "auto" else ("stuck" if system.ends_static == "stick" else "free")
    extra = []
    if used == "stuck":
        extra += [{int(i): 1.0} for i in system.twist_dofs()]
    if conveyances == "fixed":
        extra += [{int(i): 1.0} for i in system.conveyance_dofs()]
    G = system.G
    if extra:
        G = sp.vstack([G, rows_to_csr(extra, system.n)]).tocsr()
    return G, used

