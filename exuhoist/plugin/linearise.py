"""Linearisation of an Exudyn system about a state at rest: M, K (and D) and the constraint
Jacobian G from Exudyn's own solver (modal analysis, exuhoist.modes).

About a state q0 with q0_t = 0 the ODE2 equations M(q) q_tt = f(q, q_t) - C_q^T lambda and the
algebraic equations C(q) = 0 linearise to

    M0 dq_tt + D0 dq_t + K0 dq + G^T dlambda = 0,   G dq = 0,

with K0 = -d f / dq and D0 = -d f / dq_t at (q0, 0) (Exudyn's ODE2 Jacobian of the right-hand
side with the factors -1), M0 Exudyn's system mass matrix and G = C_q its position-level
constraint Jacobian. ``linearise`` does this for any assembled mbs, e.g. one composed from the
plugin's builders (add_balance_rope, add_cable, add_hoisting_rope, add_conveyance);
``linear_system`` for the whole hoist of add_hoist in the reference layout of
exuhoist/reference/system.py.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Linearisation", "linearise", "linear_system"]


@dataclass
class Linearisation:
    """M, K, D (CSR, n x n; D None unless asked for) and G (CSR, m x n) of an Exudyn system in
    the order of ``coordinates`` (global ODE2 indices); G holds the algebraic equations that
    touch an ODE2 coordinate."""
    M: object
    K: object
    G: object
    D: object
    coordinates: np.ndarray

    @property
    def n(self):
        return self.K.shape[0]


def _settings():
    import exudyn as exu
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.verboseMode = 0
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def linearise(mbs, q=None, coordinates=None, damping=False) -> Linearisation:
    """M0, K0 (and D0 with ``damping``) and the constraint Jacobian G of the assembled ``mbs``
    about the state q at rest (module docstring).

    The velocities are taken as zero. Masses that a builder splits into a constant part and a
    state-dependent remainder (plugin/split_mass.py) enter as built: re-base them
    (rebase_rotary_mass) at q first when q is not the state they were built at. The system's
    state is left at q.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system.
    q : array_like, default None
        Global ODE2 coordinates of the state (Exudyn displacements from the reference, as
        ``mbs.systemData.GetODE2Coordinates()``); None: the initial coordinates.
    coordinates : array_like of int, default None
        The global ODE2 indices in the order wanted for the rows and columns (a permutation of
        all of them; None: Exudyn's order), e.g. ``mbs.systemData.GetObjectLTGODE2(object)``
        of the parts.
    damping : bool, default False
        Also compute D0 = -d f / dq_t.

    Returns
    -------
    Linearisation
        M, K, D (CSR, n x n; D None unless ``damping``) and G (CSR, m x n) in the order of
        ``coordinates``.

    Raises
    ------
    ValueError
        When mbs is not assembled, q has the wrong shape or coordinates is not a permutation.
    """
    import exudyn as exu
    import scipy.sparse as sp
    if not mbs.systemIsConsistent:
        raise ValueError("linearise: the system is not assembled (call mbs.Assemble() first)")
    ss = _settings()
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, ss)
    try:
        n2, n1 = solver.GetODE2size(), solver.GetODE1size()
        cur = exu.ConfigurationType.Current
        if q is not None:
            q = np.asarray(q, float)
            if q.shape != (n2,):
                raise ValueError(f"linearise: q has shape {q.shape}; the system has {n2} ODE2 "
                                 f"coordinates")
            mbs.systemData.SetODE2Coordinates(list(q), configuration=cur)
        mbs.systemData.SetODE2Coordinates_t([0.0] * n2, configuration=cur)
        idx = np.arange(n2) if coordinates is None else np.asarray(coordinates, int)
        if idx.size != n2 or np.unique(idx).size != n2 or idx.min() < 0 or idx.max() >= n2:
            raise ValueError(f"linearise: coordinates must be a permutation of the {n2} ODE2 "
                             f"indices (got {np.unique(idx).size} distinct of {idx.size})")
        solver.ComputeMassMatrix(mbs)
        Mx = sp.csr_matrix(np.asarray(solver.GetSystemMassMatrix())[:n2, :n2])
        Dx = None
        if damping:
            solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=0.0, scalarFactor_ODE2_t=-1.0,
                                          scalarFactor_ODE1=0.0)
            Dx = sp.csr_matrix(np.asarray(solver.GetSystemJacobian())[:n2, :n2])
        solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=-1.0, scalarFactor_ODE2_t=0.0,
                                      scalarFactor_ODE1=0.0)
        solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0,
                                 scalarFactor_ODE1=0.0, velocityLevel=False)
        J = np.asarray(solver.GetSystemJacobian())
    finally:
        solver.FinalizeSolver(mbs, ss)
    Kx = sp.csr_matrix(J[:n2, :n2])
    C = J[:n2, n2 + n1:]                                   # (n2, m): constraint Jacobian^T
    pick = lambda A: A[idx][:, idx].tocsr()
    G = sp.csr_matrix(C[idx].T)
    G.data[np.abs(G.data) < 1e-14] = 0.0
    G.eliminate_zeros()
    G = G[np.diff(G.indptr) > 0]                           # rows of other coordinates only
    return Linearisation(M=pick(Mx), K=pick(Kx), G=G.tocsr(),
                         D=None if Dx is None else pick(Dx), coordinates=idx)


def linear_system(frozen, static):
    """K0, M0, G of the frozen scenario ``frozen`` about its static state ``static`` (a
    StaticSolution of the Exudyn backend): the plugin's hoist (add_hoist) built in that state
    without RBRSD constraints (the modal analysis adds the end-twist rows it wants), linearised
    by ``linearise`` and reordered to the reference layout x = [w_L, w_R, q_B] (engineering
    strain). A dict of the keywords of exuhoist.modes.LinearSystem that the backend knows (K,
    M, G, nw, n_nodes, element_lengths, q_static, axial, ends_static)."""
    import exudyn as exu
    from .hoist import add_hoist
    sc0 = frozen.with_updates({"rbrsd.mu": 0.0})
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, sc0, static=static, show=False)
    mbs.Assemble()
    sd = mbs.systemData
    br = items.balance_rope
    idx = np.concatenate([np.asarray(sd.GetObjectLTGODE2(items.rope_left.object), int),
                          np.asarray(sd.GetObjectLTGODE2(items.rope_right.object), int),
                          br.ltg(mbs)[br.coupling.perm]])
    n2 = len(sd.GetODE2Coordinates())
    if np.unique(idx).size != n2 or idx.size != n2:
        raise RuntimeError(f"exudyn backend: the hoist layout covers {np.unique(idx).size} of "
                           f"{n2} ODE2 coordinates")
    lin = linearise(mbs, coordinates=idx)
    nw = 2 * frozen.hoisting_ropes.n_elements + 1
    return dict(K=lin.K, M=lin.M, G=lin.G, nw=nw, n_nodes=br.n_nodes,
                element_lengths=np.asarray(br.element_lengths, float),
                q_static=np.asarray(static.balance_rope.q, float), axial="engineering",
                ends_static=static.info.get("rbrsd_left", "free"))
