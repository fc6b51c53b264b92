"""The reference hoist linearised about its static state (modal analysis, exuhoist.modes).

rod3 hoisting ropes at fixed length (v = a = 0: K = Q_a / l_e K0, M with the conveyance as end
mass, MODEL.md s.3) and the ANCF16LC balance rope's exact tangent K0 = d f_el / dq (Eq. 25,
Green or engineering strain as the static solution) and mass M(q0) (Eq. 12/22), in the
reference/system.py layout x = [w_L, w_R, q_B]; w and q_C positive down. The constraints are
the linear rows g1, g3, g5-g10 of MODEL.md s.5 (modes.linear.base_constraints).
"""
from __future__ import annotations

import numpy as np

__all__ = ["linear_system"]


def linear_system(frozen, static):
    """K0, M0, G (modes.linear.LinearSystem) of the frozen scenario ``frozen`` about its static
    state ``static`` (a StaticSolution of the reference backend)."""
    from ..mesh import balance_rope_mesh
    from ..modes.linear import LinearSystem, base_constraints, rows_to_csr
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
    G = rows_to_csr(base_constraints(nw, mesh.n_nodes), K.shape[0])
    return LinearSystem(K.tocsr(), M.tocsr(), G, nw, mesh.n_nodes, mesh.element_lengths, q, axial,
                        frozen, static, "numpy", static.info.get("rbrsd_left", "free"))
