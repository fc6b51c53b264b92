"""Fast tests of the Exudyn-backend prototypes (plugin/cable.py, hoisting_rope.py,
conveyance.py) against independent truths, plus the stick-slip friction prototypes
(an exact active-set switch and Exudyn's bristle model) on a 1-DOF disk.

The active-set friction helper `add_coordinate_friction` lives here until plugin/rbrsd.py
takes it over (see docs/exudyn_notes.md, section e).
"""
from __future__ import annotations

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.cable import (PAPER_MESH_PARTS, add_cable, attach_cable_end,  # noqa: E402
                                   dynamic_settings, paper_element_lengths, solve_static_u_loop,
                                   u_loop_curve)
from exuhoist.plugin.conveyance import add_conveyance  # noqa: E402
from exuhoist.plugin.hoisting_rope import (add_hoisting_rope, fixed_mesh_rod_matrices,  # noqa: E402
                                           prescribe_coordinate, static_stretch)

RHO, EA, EI, MC, G = 6.42, 1.097e8, 52.12, 1.0e4, 9.81


def _solve(mbs, ss):
    solver = exu.MainSolverImplicitSecondOrder()
    solver.SolveSystem(mbs, ss)
    return solver.it


def _scalar(x):
    return float(np.atleast_1d(x)[0])


# ---------------------------------------------------------------- mesh, U-loop ----
def test_paper_mesh():
    le = paper_element_lengths()
    assert len(le) == 421 == sum(n for n, _ in PAPER_MESH_PARTS)
    assert np.isclose(le.sum(), 966.4)
    # the fine part V (0.2 m) covers the arc 25.6 .. 41.6 m
    s = np.concatenate([[0.0], np.cumsum(le)])
    fine = s[:-1][np.isclose(le, 0.2)]
    assert np.isclose(fine[0], 25.6) and np.isclose(fine[-1] + 0.2, 41.6)


def test_u_loop_curve_geometry():
    curve, s_bot, y_bot = u_loop_curve(966.4)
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
    return solve_static_u_loop()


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


# ------------------------------------------------------------ hoisting rope -------
def _rope_system(l_fun, n=10, zeta=0.0, excitation=lambda t: (0.0, 0.0), w0=None, acc=None):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, MC, G, transport_acceleration=acc,
                          q0=0.0 if w0 is None else w0[-1])
    rope = add_hoisting_rope(mbs, n, l_fun, fixed_mesh_rod_matrices(n, RHO, EA, zeta, G),
                             excitation=excitation, bottom_node=conv.node, initial_w=w0)
    sens = mbs.AddSensor(eii.SensorNode(nodeNumber=conv.node, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, conv, rope, sens


def test_rod_end_mass_first_frequency():
    """Fixed-length rod, clamped top, end mass: beta l tan(beta l) = rho l / M."""
    from scipy.optimize import brentq
    l, n = 50.0, 10
    SC, mbs, conv, rope, sens = _rope_system(lambda t: (l, 0.0, 0.0), n)
    _solve(mbs, dynamic_settings(1e-3, 4.0, relative_tolerance=1e-8, absolute_tolerance=1e-10))
    d = mbs.GetSensorStoredData(sens)
    t, y = d[:, 0], d[:, 1] - static_stretch(n, l, RHO, EA, MC, G)[-1]
    i = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    f_sim = (len(tc) - 1) / (tc[-1] - tc[0])
    bl = brentq(lambda x: x * np.tan(x) - RHO * l / MC, 1e-6, 1.5)
    f_exact = bl / l * np.sqrt(EA / RHO) / (2 * np.pi)
    assert abs(f_sim / f_exact - 1) < 1e-3


def test_rod_variable_length_quasistatic():
    """Slowly lengthening rope (50 -> 100 m, smooth): q_C follows the static stretch of the
    current length; checks the time-dependent M(t), K(t), F(t) path and the transport load."""
    l0, dl, T, n = 50.0, 50.0, 10.0, 10

    def l_fun(t):
        s = min(t / T, 1.0)
        return (l0 + dl * (0.5 - 0.5 * np.cos(np.pi * s)),
                dl * 0.5 * np.pi / T * np.sin(np.pi * s) if t < T else 0.0,
                dl * 0.5 * (np.pi / T) ** 2 * np.cos(np.pi * s) if t < T else 0.0)

    w0 = static_stretch(n, l0, RHO, EA, MC, G)
    SC, mbs, conv, rope, sens = _rope_system(l_fun, n, zeta=0.02, w0=w0,
                                             acc=lambda t: l_fun(t)[2])
    _solve(mbs, dynamic_settings(0.01, T + 2.0))
    d = mbs.GetSensorStoredData(sens)
    q_end = d[-1, 1]
    assert np.isclose(q_end, static_stretch(n, l0 + dl, RHO, EA, MC, G)[-1], rtol=0.01)
    # halfway the quasi-static value of the current length (transport acceleration is tiny)
    k = np.argmin(np.abs(d[:, 0] - 0.5 * T))
    assert np.isclose(d[k, 1], static_stretch(n, l_fun(d[k, 0])[0], RHO, EA, MC, G)[-1], rtol=0.02)


def test_rod_top_excitation_prescribed():
    """w_0 = e(t) by the CoordinateConstraint with offset user functions."""
    l, n, A, om = 50.0, 10, 0.01, 2 * np.pi * 1.8
    w0 = static_stretch(n, l, RHO, EA, MC, G)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, MC, G, q0=w0[-1])
    rope = add_hoisting_rope(mbs, n, lambda t: (l, 0.0, 0.0), fixed_mesh_rod_matrices(n, RHO, EA),
                             excitation=lambda t: (A * np.sin(om * t), A * om * np.cos(om * t)),
                             bottom_node=conv.node, initial_w=w0,
                             initial_w_t=np.r_[A * om, np.zeros(2 * n)])
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=rope.node, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    _solve(mbs, dynamic_settings(0.005, 1.0))
    d = mbs.GetSensorStoredData(s)
    assert np.allclose(d[:, 1], A * np.sin(om * d[:, 0]), atol=1e-9)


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


# ----------------------------------------------------------- stick-slip friction ---
def add_coordinate_friction(mbs, marker, node, friction_torque, internal_torque, sticking=False,
                            direction=1.0):
    """Exact Coulomb stick/slip on one ODE2 coordinate by an active set (prototype).

    stick: CoordinateConstraint q = q_stick (index 3; its Lagrange multiplier lambda is the
           sticking torque, friction torque on the coordinate = -lambda);
    slip:  constraint inactive, LoadCoordinate -direction * friction_torque.
    Switching in a PostNewton user function (discontinuous iteration): stick -> slip when the
    torque of everything else |internal_torque(mbs)| > friction_torque (the paper's criterion
    |T_ITF| < mu |T_m|; using lambda instead chatters, because lambda carries the impact of
    stopping within one step); slip -> stick when the velocity reverses, unless the torque
    still exceeds the limit the other way (then slip reverses directly).  At most one switch per
    time step (the end-of-step velocity after a reversal inside the step may still have the old
    sign, which would otherwise ping-pong between reverse and stick).
    Returns (constraint, load, state dict).
    """
    st = {"stick": sticking, "dir": float(direction), "switches": []}
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    q0 = _scalar(mbs.GetNodeParameter(node, "initialCoordinates"))
    c = mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, marker], offset=q0,
                                               activeConnector=sticking,
                                               visualization=eii.VCoordinateConstraint(show=False)))
    ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=marker, load=0.0, loadUserFunction=lambda mbs, t, load:
                                        0.0 if st["stick"] else -st["dir"] * friction_torque))

    def post_newton(mbs, t):
        if st.get("t_switch") == t:
            return [0.0, -1.0]      # at most one switch per step: avoids stick/slip ping-pong
        q = _scalar(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))
        v = _scalar(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates_t))
        T = internal_torque(mbs)
        if st["stick"]:
            if abs(T) > friction_torque:
                st.update(stick=False, dir=float(np.sign(T)))
                mbs.SetObjectParameter(c, "activeConnector", False)
                st["switches"].append((t, "slip"))
                st["t_switch"] = t
                return [1.0, -1.0]
        elif v * st["dir"] < 0:
            if abs(T) > friction_torque and np.sign(T) != st["dir"]:
                st["dir"] = float(np.sign(T))
                st["switches"].append((t, "reverse"))
            else:
                st["stick"] = True
                mbs.SetObjectParameter(c, "offset", q)
                mbs.SetObjectParameter(c, "activeConnector", True)
                st["switches"].append((t, "stick"))
            st["t_switch"] = t
            return [1.0, -1.0]
        return [0.0, -1.0]

    mbs.SetPostNewtonUserFunction(post_newton)
    return c, ld, st


J_D, K_D, T_F, PHI0 = 1.0, 100.0, 4.0, 0.5


def _coulomb_oscillator_final():
    """Exact: amplitude drops by 2 T_F / k per half cycle; stops when |phi| <= T_F / k."""
    a, d, n = PHI0, T_F / K_D, 0
    while abs(a) > d:
        a = -np.sign(a) * (abs(a) - 2 * d)
        n += 1
    return a, n * np.pi / np.sqrt(K_D / J_D)


def _disk(mbs):
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[PHI0],
                               initialVelocities=[0.0]))
    mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=J_D))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    gn = mbs.AddNode(eii.NodePointGround())
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    return n, m, gm


@pytest.mark.parametrize("h", [0.01, 0.005])
def test_friction_active_set_coulomb_oscillator(h):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, m, gm = _disk(mbs)
    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[gm, m], stiffness=K_D))
    c, ld, st = add_coordinate_friction(
        mbs, m, n, T_F, lambda mbs: -K_D * _scalar(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates)),
        sticking=False, direction=-1.0)
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    ss = dynamic_settings(h, 3.0)
    ss.timeIntegration.discontinuous.iterationTolerance = 1e-6
    _solve(mbs, ss)
    phi_end, t_stop = _coulomb_oscillator_final()
    d = mbs.GetSensorStoredData(s)
    assert abs(d[-1, 1] - phi_end) < 0.1 * T_F / K_D * (h / 0.005)     # 2 mrad at h = 5 ms
    stick_times = [t for t, what in st["switches"] if what == "stick"]
    assert len(stick_times) == 1 and abs(stick_times[0] - t_stop) < 2.5 * h
    assert st["stick"]
    lam = _scalar(mbs.GetObjectOutput(c, exu.OutputVariableType.Force))
    assert np.isclose(-lam, K_D * d[-1, 1], rtol=1e-6)     # friction torque = -lambda


def test_friction_bristle_model_coulomb_oscillator():
    """Exudyn's own ObjectConnectorCoordinateSpringDamperExt bristle model (frictionProportionalZone
    = 0, NodeGenericData [friction state, last sticking position, limit-stop state])."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, m, gm = _disk(mbs)
    dn = mbs.AddNode(eii.NodeGenericData(numberOfDataCoordinates=3, initialCoordinates=[-T_F, 0, 0]))
    k_stick = 1e5
    mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamperExt(
        markerNumbers=[gm, m], nodeNumber=dn, stiffness=K_D, dynamicFrictionForce=T_F,
        stickingStiffness=k_stick, stickingDamping=0.2 * np.sqrt(k_stick * J_D),
        frictionProportionalZone=0.0))
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    _solve(mbs, dynamic_settings(0.005, 3.0))
    phi_end, _ = _coulomb_oscillator_final()
    assert abs(mbs.GetSensorStoredData(s)[-1, 1] - phi_end) < 0.1 * T_F / K_D


# ------------------------------------------------ static solve and eigenvalues ------
def test_rod_static_and_eigenvalues():
    """SolveStatic of rope + conveyance = closed-form stretch; ComputeODE2Eigenvalues (with the
    top CoordinateConstraint handled by Exudyn's null-space method) gives beta l tan(beta l)."""
    from scipy.optimize import brentq
    l, n = 50.0, 10
    SC, mbs, conv, rope, sens = _rope_system(lambda t: (l, 0.0, 0.0), n)
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.solution.file.write = False
    assert mbs.SolveStatic(ss)
    ltg = np.asarray(mbs.systemData.GetObjectLTGODE2(rope.object))   # object-local -> global
    w = np.asarray(mbs.systemData.GetODE2Coordinates())[ltg]
    assert np.allclose(w, static_stretch(n, l, RHO, EA, MC, G), rtol=1e-8, atol=1e-12)
    f, _ = mbs.ComputeODE2Eigenvalues(ss, convert2Frequencies=True)
    bl = brentq(lambda x: x * np.tan(x) - RHO * l / MC, 1e-6, 1.5)
    assert np.isclose(f[0], bl / l * np.sqrt(EA / RHO) / (2 * np.pi), rtol=1e-5)


def test_cable_energy_and_axial_force():
    """Straight cable pre-stretched by eps: N = EA eps (Exudyn's |r'| - 1), U = 1/2 EA eps^2 L."""
    from exuhoist.plugin.cable import cable_axial_force, cable_strain_energy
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
