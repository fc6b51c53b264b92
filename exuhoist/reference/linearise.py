"""The reference hoist linearised about its static state (modal analysis, exuhoist.modes).

rod3 hoisting ropes at fixed length (v = a = 0: K = Q_a / l_e K0, M with the conveyance as end
mass, MODEL.md s.3) and the ANCF16LC balance rope's exact tangent K0 = d f_el / dq (Eq. 25,
Green or engineering strain as the static solution) and mass M(q0) (Eq. 12/22), in the
reference/system.py layout x = [w_L, w_R, q_B]; w and q_C positive down. The constraints are
the linear rows g1, g3, g5-g10 of MODEL.md s.5 (``hoist_constraints``).
"""
from __future__ import annotations

import numpy as np

__all__ = ["hoist_constraints", "linear_system"]


def hoist_constraints(nw, nn):
    """G (CSR, 8 x (2 nw + 8 nn)) of the bilateral constraints linearised about the static
    state (MODEL.md s.5, Eq. 17; reference/system.py): g1, g3 sheave nodes dw_L0 = dw_R0 = 0;
    g5-g10 balance-rope end positions dr_X = dr_Z = 0 and dr_Y + dq_C = 0 (r_Y up, q_C
    positive down: the end follows its conveyance). nw coordinates per hoisting rope, nn
    balance-rope nodes."""
    import scipy.sparse as sp
    iB, iE = 2 * nw, 2 * nw + 8 * (nn - 1)
    rows = [{0: 1.0}, {nw: 1.0}]
    for base, conv in ((iB, nw - 1), (iE, 2 * nw - 1)):
        rows += [{base: 1.0}, {base + 1: 1.0, conv: 1.0}, {base + 2: 1.0}]
    r = [i for i, d in enumerate(rows) for _ in d]
    c = [j for d in rows for j in d]
    v = [x for d in rows for x in d.values()]
    return sp.csr_matrix((v, (r, c)), shape=(len(rows), 2 * nw + 8 * nn))


def linear_system(frozen, static):
    """K0, M0, G of the frozen scenario ``frozen`` about its static state ``static`` (a
    StaticSolution of the reference backend) and what the modal energy split needs: a dict of
    the keywords of exuhoist.modes.LinearSystem that the backend knows (K, M, G, nw, n_nodes,
    element_lengths, q_static, axial, ends_static)."""
    from ..model.mesh import balance_rope_mesh
    from .rod3 import HoistingRope
    from .static import balance_rope_elements
    from .system import block_diag
    hr, cv, sp_ = frozen.hoisting_ropes, frozen.conveyances, frozen.trip
    mats = []
    for Qa, rho, M, l in ((hr.Q_a_left, hr.rho_left, cv.M_left, sp_.l_left_0),
                          (hr.Q_a_right, hr.rho_right, cv.M_right, sp_.l_right_0)):
        rope = HoistingRope(Qa, rho, 0.0, hr.n_elements, frozen.g, end_mass=M)
        Mr, _, Kr, _ = rope.matrices(l, 0.0, 0.0, sparse=True)
        mats.append((Kr, Mr))
    mesh = balance_rope_mesh(frozen)
    axial = static.info.get("axial_strain", "green")
    el = balance_rope_elements(frozen, mesh, axial=axial)
    q = np.asarray(static.balance_rope.q, float)
    K = block_diag((mats[0][0], mats[1][0], el.stiffness(q)))
    M = block_diag((mats[0][1], mats[1][1], el.mass_matrix(q)))
    nw = 2 * hr.n_elements + 1
    G = hoist_constraints(nw, mesh.n_nodes)
    return dict(K=K.tocsr(), M=M.tocsr(), G=G, nw=nw, n_nodes=mesh.n_nodes,
                element_lengths=mesh.element_lengths, q_static=q, axial=axial,
                ends_static=static.info.get("rbrsd_left", "free"))
