"""Undamped free motion of an ANCF16LC rope conserves energy (patch and energy tests).

A short, stretched and twisted rope with rotary inertia flies freely (no gravity, no
constraints) with initial translational, bending and spin velocities. Generalized-alpha with
rho_inf = 1 is non-dissipative; its energy error must fall at second order with the step.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from exuhoist.reference.ancf16lc import BalanceRopeElements
from exuhoist.reference.genalpha import FunctionModel, NewtonOptions, integrate


def free_rope(J_m):
    el = BalanceRopeElements(np.full(4, 0.5), 2e4, 200.0, 150.0, 40.0, 5.0, 6.42,
                             J_m=J_m, zeta_B=0.0, g=0.0)
    q0 = el.straight_coordinates(direction=(1.0, 0.3, 0.2), stretch=1.01, twist_rate=0.2)
    x = el.node_arclength()
    v0 = np.zeros((el.n_nodes, 8))
    v0[:, 1] = 0.5 * np.sin(np.pi * x / x[-1])       # bending
    v0[:, 2] = 0.3 * x                                 # rotation
    v0[:, 3] = 2.0 * np.cos(np.pi * x / x[-1])        # spin / torsion
    return el, q0, v0.ravel()


def model(el):
    def force(q, v, t):
        return el.elastic_force(q) + el.quadratic_velocity_force(q, v)

    def jac(q, v, t):
        K = el.stiffness(q)
        Kq, Cq = el.inertia_jacobians(q, v, np.zeros_like(q))
        return K + Kq, Cq

    return FunctionModel(n=el.ndof, mass=lambda q, t: el.mass_matrix(q), force=force,
                         force_jacobians=jac, mass_constant=False,
                         mass_jacobian=lambda q, a, t: el.inertia_jacobians(q, np.zeros_like(q), a)[0])


def energy(el, q, v):
    return el.kinetic_energy(q, v) + el.strain_energy(q)


def run(el, q0, v0, h, t_end=0.4):
    res = integrate(model(el), q0, v0, 0.0, t_end, h, rho_inf=1.0, formulation="index3",
                    newton=NewtonOptions(rtol=1e-12, atol=1e-13, max_iter=30))
    E = np.array([energy(el, q, v) for q, v in zip(res.q, res.v)])
    return np.abs(E - E[0]).max() / E[0]


def test_energy_conserved_second_order_with_rotary_inertia():
    el, q0, v0 = free_rope(J_m=0.05)      # large J_m so the q-dependent mass matters
    e1 = run(el, q0, v0, 2e-3)
    e2 = run(el, q0, v0, 1e-3)
    assert e2 < 1e-3
    assert e1 / e2 > 3.0                   # second order: ratio ~ 4


@pytest.mark.slow
def test_rotary_inertia_terms_needed_for_conservation():
    """Dropping the quadratic-velocity forces (as the paper's Eq. 20 does) leaves an energy
    error that does not converge away with the step."""
    el, q0, v0 = free_rope(J_m=0.05)
    m = model(el)
    m.force = lambda q, v, t: el.elastic_force(q)
    m.force_jacobians = lambda q, v, t: (el.stiffness(q), None)

    def err(h):
        res = integrate(m, q0, v0, 0.0, 0.4, h, rho_inf=1.0, formulation="index3",
                        newton=NewtonOptions(rtol=1e-12, atol=1e-13, max_iter=30))
        E = np.array([energy(el, q, v) for q, v in zip(res.q, res.v)])
        return np.abs(E - E[0]).max() / E[0]

    e1, e2 = err(2e-3), err(1e-3)
    assert e1 / e2 < 2.0 and e2 > 3 * run(el, q0, v0, 1e-3)
