"""Fast tests of the Exudyn-backend cable prototypes (plugin/cable.py; the plain cable's static
U-loop and state readers of the benchmarks, benchmarks/plain_cable.py), the balance-rope end
coupling to a conveyance and the ObjectGenericODE2 jacobian convention, against independent
truths. The hoisting rope / conveyance tests are in test_plugin_hoisting.py, the stick-slip
friction (plugin/rbrsd.py) in test_plugin_rbrsd.py.
"""
from __future__ import annotations


import numpy as np
import pytest

import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.model.mesh import balance_rope_mesh
from exuhoist.plugin.cable import add_cable, attach_cable_end, dynamic_settings, u_loop_curve
from exuhoist.model.scenario import Scenario
from exuhoist.plugin.conveyance import add_conveyance
from exuhoist.plugin.hoisting_rope import prescribe_coordinate
from script_modules import benchmark_module  # noqa: E402




plain_cable = benchmark_module("plain_cable")

RHO, EA, EI, MC, G = 6.42, 1.097e8, 52.12, 1.0e4, 9.81


def _solve(mbs, ss):
    solver = exu.MainSolverImplicitSecondOrder()
    solver.SolveSystem(mbs, ss)
    return solver.it


# ---------------------------------------------------------------- mesh, U-loop ----
def test_paper_mesh():
    le = plain_cable.paper_element_lengths()
    # paper Table 2: 2 + 4 + 8 + 16 + 80 + 16 + 8 + 4 + 283 elements
    assert balance_rope_mesh(Scenario.paper()).part_elements == (2, 4, 8, 16, 80, 16, 8, 4, 283)
    assert len(le) == 421
    assert np.isclose(le.sum(), 966.4)
    # the fine part V (0.2 m) covers the arc 25.6 .. 41.6 m
    s = np.concatenate([[0.0], np.cumsum(le)])
    fine = s[:-1][np.isclose(le, 0.2)]
    assert np.isclose(fine[0], 25.6) and np.isclose(fine[-1] + 0.2, 41.6)


def test_u_loop_curve_geometry():
    curve, s_bot, y_bot = u_loop_curve(966.4, (0.0, 0.0, 0.0), (2.5, 899.2, 0.0))
    p, t = curve([0.0, s_bot, 966.4])
    assert np.allclose(p[0], [0, 0, 0]) and np.allclose(p[2], [2.5, 899.2, 0])
    assert np.isclose(p[1, 1], y_bot) and np.isclose(p[1, 0], 1.25)
    assert np.allclose(np.linalg.norm(t, axis=1), 1.0)
    # arc length check by fine sampling
    s = np.linspace(0, 966.4, 200001)
    pp, _ = curve(s)
    assert np.isclose(np.sum(np.linalg.norm(np.diff(pp, axis=0), axis=1)), 966.4, rtol=1e-6)


@pytest.fixture(scope="module")
def static_loop():
    return plain_cable.solve_static_u_loop()


def test_static_u_loop(static_loop):
    r = static_loop
    assert r.converged
    # ends stay pinned
    assert np.allclose(r.positions[0], [0, 0, 0], atol=1e-6)
    assert np.allclose(r.positions[-1], [2.5, 899.2, 0], atol=1e-6)
    # planar
    assert np.max(np.abs(r.positions[:, 2])) < 1e-8
    # lowest point sits on the fine part (25.6..41.6 m) near the middle of the loop
    assert 30.0 < r.s_lowest < 37.0
    # independent estimate: inextensible U (two verticals + half circle) gives y = -32.89 m;
    # the rope's elastic stretch (rho g l^2 / (2 EA) ~ 0.25 m on the long branch) lets the loop
    # sink by about half of it, the free elastica bottom a little more
    stretch = RHO * G * (966.4 - r.s_lowest) ** 2 / (2 * EA)
    y_est = r.info["y_bottom_reference"] - 0.5 * stretch
    assert abs(r.lowest_point[1] - y_est) < 0.3
    # vertical equilibrium of the long branch: top tension = weight below it (+ tiny loop tension)
    T_top = r.info["axial_force_top_right"]
    assert np.isclose(T_top, RHO * G * (966.4 - r.s_lowest), rtol=0.01)


# ------------------------------------------------ balance-rope end on a conveyance -
def test_cable_end_follows_conveyance():
    """A short cable hanging from a moving attachment (x, y(t) - q_C, z): the end node's Y
    displacement must equal y(t) - q_C(t) with q_C a prescribed conveyance coordinate."""
    le = np.full(8, 1.0)
    s = np.concatenate([[0.0], np.cumsum(le)])
    P = np.column_stack([0 * s, -s, 0 * s])
    S = np.tile([0.0, -1.0, 0.0], (len(s), 1))
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, P, S, RHO, EA, EI)
    conv = add_conveyance(mbs, MC, G)
    qc = lambda t: 0.05 * np.sin(3 * t) ** 2            # noqa: E731 (prescribed q_C, q_C(0)=0)
    qc_t = lambda t: 0.3 * np.sin(3 * t) * np.cos(3 * t)  # noqa: E731
    prescribe_coordinate(mbs, conv.marker, qc, qc_t)
    yt = lambda t: [0.0, 0.1 * t**3, 0.0]               # noqa: E731 rigid hoisting, from rest
    yt_t = lambda t: [0.0, 0.3 * t**2, 0.0]             # noqa: E731
    attach_cable_end(mbs, items, 0, yt, yt_t, coupling_marker=conv.marker)
    sens = mbs.AddSensor(eii.SensorNode(nodeNumber=items.nodes[0], storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    _solve(mbs, dynamic_settings(0.005, 1.0))
    d = mbs.GetSensorStoredData(sens)
    t = d[:, 0]
    assert np.allclose(d[:, 2], 0.1 * t**3 - qc(t), atol=1e-9)
    assert np.allclose(d[:, [1, 3]], 0.0, atol=1e-9)


# ------------------------------------------------ GenericODE2 jacobian convention ---
def test_generic_ode2_jacobian_convention():
    """forceUserFunction returns the RHS; jacobianUserFunction must return
    fODE2 * dLHS/dq + fODE2_t * dLHS/dq_t (LHS = -force); dense numpy or sparse
    MatrixContainer and scipy csr_matrix all work and reproduce the constant-matrix ObjectGenericODE2."""
    k, d, m = 400.0, 2.0, 1.0
    K = np.array([[2 * k, -k], [-k, k]])
    D = d / k * K
    res = {}
    import scipy.sparse as sp
    for mode in ("matrix", "dense", "sparse", "csr"):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        nd = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=2, referenceCoordinates=[0, 0],
                                             initialCoordinates=[0.1, 0.0],
                                             initialCoordinates_t=[0, 0]))
        if mode == "matrix":
            mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[nd], massMatrix=m * np.eye(2),
                                                stiffnessMatrix=K, dampingMatrix=D))
        else:
            def jac(mbs, t, i, q, q_t, f, f_t, mode=mode):
                J = f * K + f_t * D
                if mode == "dense":
                    return J
                if mode == "csr":
                    return sp.csr_matrix(J)
                mc = exu.MatrixContainer()
                r, c = np.nonzero(J)
                mc.SetWithSparseMatrix(np.column_stack([r, c, J[r, c]]), 2, 2, useDenseMatrix=False)
                return mc

            mbs.AddObject(eii.ObjectGenericODE2(
                nodeNumbers=[nd], massMatrix=m * np.eye(2),
                forceUserFunction=lambda mbs, t, i, q, q_t: -K @ np.asarray(q) - D @ np.asarray(q_t),
                jacobianUserFunction=jac))
        s = mbs.AddSensor(eii.SensorNode(nodeNumber=nd, storeInternal=True,
                                         outputVariableType=exu.OutputVariableType.Coordinates))
        mbs.Assemble()
        ss = dynamic_settings(0.005, 1.0, relative_tolerance=1e-10, absolute_tolerance=1e-12)
        if mode == "dense":
            ss.linearSolver.solverType = exu.LinearSolverType.EXUdense
        it = _solve(mbs, ss)
        res[mode] = (mbs.GetSensorStoredData(s)[:, 1:], it.newtonStepsCount / it.currentStepIndex)
    for mode in ("dense", "sparse", "csr"):
        assert np.allclose(res[mode][0], res["matrix"][0], atol=1e-10)
        assert res[mode][1] < 1.5                     # exact jacobian: ~1 iteration per step


def test_cable_energy_and_axial_force():
    """Straight cable pre-stretched by eps: N = EA eps (Exudyn's |r'| - 1), U = 1/2 EA eps^2 L."""
    cable_axial_force, cable_strain_energy = (plain_cable.cable_axial_force,
                                              plain_cable.cable_strain_energy)
    le = np.array([1.0, 2.0, 0.5])
    s = np.concatenate([[0.0], np.cumsum(le)])
    P = np.column_stack([s, 0 * s, 0 * s])
    S = np.tile([1.0, 0.0, 0.0], (len(s), 1))
    eps = 1e-3
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, P, S, RHO, EA, EI, gravity=None, initial_positions=P * (1 + eps),
                      initial_slopes=S * (1 + eps))
    mbs.Assemble()
    assert np.allclose(cable_axial_force(mbs, items), EA * eps, rtol=1e-10)
    assert np.isclose(cable_strain_energy(mbs, items), 0.5 * EA * eps**2 * le.sum(), rtol=1e-10)


def test_ancf16_permutation_with_exudyn_layout():
    """The object-local q of ObjectGenericODE2([cable nodes..., torsion node]) is node after node
    in nodeNumbers order; ancf16_permutation maps it to the 8-per-node convention."""
    from exuhoist.plugin.cable import ancf16_permutation
    nn = 3
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = [mbs.AddNode(eii.NodePointSlope1(referenceCoordinates=[0] * 6,
                                             initialCoordinates=[10 * i + k for k in (0, 1, 2, 4, 5, 6)]))
             for i in range(nn)]
    tn = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=2 * nn, referenceCoordinates=[0] * 6,
                                         initialCoordinates=[10 * i + k for i in range(nn) for k in (3, 7)],
                                         initialCoordinates_t=[0] * 6))
    seen = {}

    def f(mbs, t, itemNumber, q, q_t):
        seen["q"] = np.array(q)
        return np.zeros(len(q))

    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes + [tn], massMatrix=np.eye(8 * nn),
                                              forceUserFunction=f))
    mbs.Assemble()
    mbs.systemData.SetODE2Coordinates(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
    mbs.GetObjectOutputBody(obj, exu.OutputVariableType.Force, localPosition=[0, 0, 0])  # calls f
    q_conv = seen["q"][ancf16_permutation(nn)]
    assert np.array_equal(q_conv, [10 * i + k for i in range(nn) for k in range(8)])
