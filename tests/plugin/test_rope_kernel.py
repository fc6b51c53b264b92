"""The whole-rope element kernel (plugin/rope_kernel.py, plugin/rope_element.py).

Independent truths: Exudyn's own ObjectANCFCable plus the torsion object (TorsionCoupling),
whose internal forces and Jacobians the kernel must reproduce to round-off on a fixed mesh;
complex-step gradients of the energy and dissipation functions written out here; central
differences of the kernel's own force for its Jacobians; and the moving-mesh inertia terms
against the Lagrange equations of the kinetic energy evaluated by finite differences.
"""
import numpy as np
import pytest

import exudyn as exu  # noqa: E402

from exuhoist.plugin import rope_kernel as rk  # noqa: E402
from exuhoist.plugin.balance_rope import add_balance_rope  # noqa: E402
from exuhoist.model.section import RopeSection  # noqa: E402
from rope_states import bent_twisted_chain  # noqa: E402

O = np.array([0.6, -0.7, 0.3, 0.4, 0.9, -0.5, 0.2, 1.1])
OD = np.random.default_rng(1).normal(size=8)
H = 1e-30


def _cs_grad(W, x):
    g = np.zeros(x.size)
    for j in range(x.size):
        z = x.astype(complex)
        z[j] += 1j * H
        g[j] = W(z).imag / H
    return g


def _fd_jac(fun, x, h=1e-6):
    return np.array([(fun(x + h * e) - fun(x - h * e)) / (2 * h) for e in np.eye(x.size)]).T


def _axial_energy(o, Qa=1.1e4, Cbc=230.0, Qd=27.5):
    ax, ay, az = o[0], o[1], o[2]
    rho2 = ax * ax + ay * ay
    L = np.sqrt(rho2 + az * az)
    eps = L - 1
    tau = o[6] + (ax * o[4] - ay * o[3]) * az / (rho2 * L)
    return 0.5 * Qa * eps ** 2 + Cbc * eps * tau + 0.5 * Qd * tau ** 2


def _bending_energy(o, EI=52.12):
    a, c = o[:3], o[3:6]
    f = np.cross(a, c)
    return 0.5 * EI * (f * f).sum() / (a * a).sum() ** 2


def _bending_dissipation(od, o=O, dB=0.26):
    a, c, ad, cd = o[:3], o[3:6], od[:3], od[3:6]
    f, g = np.cross(a, c), (a * a).sum()
    kd = ((np.cross(ad, c) + np.cross(a, cd)) * g - f * 2 * (a * ad).sum()) / g ** 2
    return 0.5 * dB * (kd * kd).sum()


def test_pointwise_forces_are_energy_and_dissipation_gradients():
    """Static forces = complex-step gradients of W (exact to round-off); the bending damping
    force = gradient of the dissipation function 1/2 dB |kappa_dot|^2."""
    f = rk.local_axial(O, 0 * OD, 1.1e4, 230.0, 27.5, 0.0, 0.0)[0]
    assert np.allclose(f, _cs_grad(_axial_energy, O), rtol=1e-13, atol=1e-12 * np.abs(f).max())
    f = rk.local_bending(O, 0 * OD, 52.12, 0.26)[0]
    assert np.allclose(f, _cs_grad(_bending_energy, O), rtol=1e-13, atol=1e-12 * np.abs(f).max())
    fd = rk.local_bending(O, OD, 52.12, 0.26)[0] - f
    assert np.allclose(fd, _cs_grad(_bending_dissipation, OD), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("point", ["axial", "bending"])
def test_pointwise_jacobians_are_derivatives_of_the_force(point):
    """K and D of a point against central differences of its own force (h = 1e-6: truncation
    and round-off of about 1e-9 relative, so 1e-7 is the bound)."""
    if point == "axial":
        call = lambda o, od: rk.local_axial(o, od, 1.1e4, 230.0, 27.5, 0.005, 6.4e-3)
    else:
        call = lambda o, od: rk.local_bending(o, od, 52.12, 0.26)
    f, K, D = call(O, OD)
    Kfd = _fd_jac(lambda x: call(x, OD)[0], O)
    Dfd = _fd_jac(lambda x: call(O, x)[0], OD)
    assert np.abs(K - Kfd).max() <= 1e-7 * np.abs(K).max()
    assert np.abs(D - Dfd).max() <= 1e-7 * np.abs(D).max()


LE = np.array([0.9, 1.1, 0.7, 1.3])
PAR = dict(Qa=1.1e5, Qb=2.4e3, Qc=2.2e3, Qd=2.7e2, EI=52.0, rho=6.4, Jm=6.4e-4, zeta=0.005)


def _exudyn_rope(parts):
    X, _, _, _ = bent_twisted_chain(LE, seed=3)
    V = 0.3 * np.random.default_rng(5).standard_normal(X.shape)
    p = PAR
    cable, tors = "cable" in parts, "torsion" in parts
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    section = RopeSection(p["Qa"] if cable else 1e-300, p["Qb"] if tors else 0.0,
                          p["Qc"] if tors else 0.0, p["Qd"] if tors else 0.0,
                          p["EI"] if cable else 1e-300, p["rho"], p["Jm"] if tors else 0.0,
                          p["zeta"])
    items = add_balance_rope(mbs, LE, section, X, g=0.0, reference_coordinates=X,
                             initial_velocities=V, show=False)
    mbs.Assemble()
    params = (p["Qa"] if cable else 0.0, 0.5 * (p["Qb"] + p["Qc"]) if tors else 0.0,
              p["Qd"] if tors else 0.0, p["EI"] if cable else 0.0, p["zeta"],
              p["Jm"] if tors else 0.0)
    return mbs, items, params


@pytest.mark.parametrize("parts", [("cable",), ("torsion",), ("cable", "torsion")])
def test_kernel_equals_exudyn_cable_and_torsion_object(parts):
    """On a fixed mesh the kernel IS Exudyn's ObjectANCFCable (axial, bending, their damping,
    Exudyn's Gauss rules) plus TorsionCoupling (coupling, torsion, damping, f_qv): forces and
    the Jacobians fK K + fD D of Exudyn's own ODE2 right-hand side, to round-off."""
    mbs, items, params = _exudyn_rope(parts)
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, exu.SimulationSettings())
    n2 = mbs.systemData.ODE2Size()
    solver.ComputeODE2RHS(mbs)
    rhs = np.array(solver.GetSystemResidual())[:n2]
    tc = items.coupling
    ltg = items.ltg(mbs)
    x = items.object_coordinates(mbs) + tc.ref
    v = np.asarray(mbs.systemData.GetODE2Coordinates_t())[ltg]
    f = rk.force_vector(x, v, tc.idx, LE, params)
    assert np.abs(f + rhs[ltg]).max() <= 1e-13 * np.abs(f).max()
    for fK, fD in ((1.0, 0.0), (0.0, 1.0), (0.3, 0.02)):
        solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=-fK, scalarFactor_ODE2_t=-fD)
        J = np.array(solver.GetSystemJacobian())[:n2, :n2][np.ix_(ltg, ltg)]
        _, Ke = rk.element_jacobians(x, v, tc.idx, LE, params, fK, fD)
        Kg = np.zeros((tc.n, tc.n))
        for e in range(LE.size):
            Kg[np.ix_(tc.idx[e], tc.idx[e])] += Ke[e]
        assert np.abs(Kg - J).max() <= 1e-13 * np.abs(J).max()


def test_convective_jacobian_is_the_derivative_of_the_moving_force():
    """On a moving mesh (s_a_dot, L_dot != 0) the force depends on q also through the material
    rates; the kernel's fK = 1 Jacobian against central differences of its force in q, and
    fD = 1 against differences in q_dot."""
    X, x, ref, qt = bent_twisted_chain(LE, seed=2)
    from exuhoist.plugin.cable import ancf16_permutation  # noqa: F401
    from exuhoist.plugin.torsion_coupling import TorsionCoupling
    tc = TorsionCoupling(LE, ref, 1.0, 1.0, 1.0, 1.0)
    p = PAR
    params = (p["Qa"], 0.5 * (p["Qb"] + p["Qc"]), p["Qd"], p["EI"], p["zeta"], p["Jm"])
    sad = np.array([0.0, 2.0, -1.5, 0.7])
    Ld = np.array([0.5, 0.0, 0.3, -0.2])
    v = 0.2 * qt
    f = lambda xx, vv: rk.force_vector(xx, vv, tc.idx, LE, params, sad, Ld)
    K = np.zeros((tc.n, tc.n))
    D = np.zeros((tc.n, tc.n))
    for e, (A, B) in enumerate(zip(*[rk.element_jacobians(x, v, tc.idx, LE, params, fK, fD,
                                                          sad, Ld)[1]
                                     for fK, fD in ((1.0, 0.0), (0.0, 1.0))])):
        K[np.ix_(tc.idx[e], tc.idx[e])] += A
        D[np.ix_(tc.idx[e], tc.idx[e])] += B
    h = 1e-7
    cols = np.random.default_rng(0).choice(tc.n, 12, replace=False)
    for j in cols:
        e = np.zeros(tc.n)
        e[j] = h
        assert np.allclose(K[:, j], (f(x + e, v) - f(x - e, v)) / (2 * h),
                           rtol=1e-5, atol=1e-6 * np.abs(K).max())
        assert np.allclose(D[:, j], (f(x, v + e) - f(x, v - e)) / (2 * h),
                           rtol=1e-5, atol=1e-6 * np.abs(D).max())


def test_moving_mesh_inertia_is_the_lagrange_equation():
    """Translational kinetic energy of one element with a moving node and a changing length,
    T(q, q_dot, t) = 1/2 rho int |dr/dt at fixed s|^2 ds, written here directly from
    r(s, t) = N(xi(s, t); L(t)) q: the LHS M q_ddot + C q_dot + K q of moving_mesh_inertia
    against d/dt(dT/dq_dot) - dT/dq by central differences along a prescribed trajectory q(t)
    (s_a(t), L(t) given; one component). Difference errors about 1e-8: bound 1e-6."""
    rho = 3.0
    sa = lambda t: 0.4 * t + 0.1 * t * t
    Lf = lambda t: 1.2 + 0.3 * t - 0.05 * t * t
    xi, w = np.polynomial.legendre.leggauss(8)
    xi, w = 0.5 * (xi + 1), 0.5 * w

    def T(q, qd, t):
        # material velocity of r(s, t) = N(xi(s, t); L(t)) q at fixed s by a complex step in t
        # (exact: no truncation or cancellation, so the outer differences stay clean)
        L = Lf(t)
        s = sa(t) + xi * L
        def r_at(tt, qq):
            Lt = Lf(tt)
            x = (s - sa(tt)) / Lt
            N = np.stack([1 - 3 * x ** 2 + 2 * x ** 3, Lt * (x - 2 * x ** 2 + x ** 3),
                          3 * x ** 2 - 2 * x ** 3, Lt * (x ** 3 - x ** 2)], -1)
            return N @ qq
        vel = r_at(t + 1j * H, q + 1j * H * qd).imag / H
        return 0.5 * rho * L * np.sum(w * vel * vel)

    q = lambda t: np.array([0.3 + 0.2 * t, 1.0 - 0.4 * t * t, -0.2 + 0.1 * t, 0.8 + 0.3 * t])
    qd = lambda t: np.array([0.2, -0.8 * t, 0.1, 0.3])
    qdd = lambda t: np.array([0.0, -0.8, 0.0, 0.0])
    t0, h = 0.7, 1e-4

    def grad(fun, x, hh=1e-5):
        return np.array([(fun(x + hh * e) - fun(x - hh * e)) / (2 * hh) for e in np.eye(4)])

    p = lambda t: grad(lambda y: T(q(t), y, t), qd(t))
    lhs_fd = (p(t0 + h) - p(t0 - h)) / (2 * h) - grad(lambda y: T(y, qd(t0), t0), q(t0))
    L0 = Lf(t0)
    Ld, Ldd = 0.3 - 0.1 * t0, -0.1
    sd, sdd = 0.4 + 0.2 * t0, 0.2
    C, K = rk.moving_mesh_inertia(np.array([L0]), rho, [sd], [Ld], [sdd], [Ldd])
    M = rk.element_mass(np.array([L0]), rho)
    lhs = M[0] @ qdd(t0) + C[0] @ qd(t0) + K[0] @ q(t0)
    assert np.allclose(lhs, lhs_fd, rtol=1e-6, atol=1e-7 * np.abs(lhs).max())


def _moving_string(V, span=10.0, n_el=20, T=642.0, rho=6.42, EA=1e7, A=1e-4, h=0.01,
                   t_end=2.7):
    """A taut rope (tension T, no gravity) whose material flows at V through a span pinned
    in space at both ends: every node on the moving mesh (s_i(t) = s_i0 - V t/(1 + eps)),
    plucked into sin(pi x/span) at rest; returns (t, midspan y)."""
    import exudyn.itemInterface as eii
    from exuhoist.model.mesh import BalanceRopeMesh
    from exuhoist.model.moving_mesh import MeshMotion
    eps = T / EA
    L0 = span / (1 + eps)
    le = np.full(n_el, L0 / n_el)
    s = np.concatenate([[0.0], np.cumsum(le)])
    x = s * (1 + eps)
    X = np.zeros((n_el + 1, 8))
    X[:, 0], X[:, 4] = x, 1 + eps
    X[:, 1] = A * np.sin(np.pi * x / span)
    X[:, 5] = A * np.pi / span * np.cos(np.pi * x / span)
    mesh = BalanceRopeMesh(le, s, np.zeros(n_el, int), (L0,) + (0.0,) * 8, (n_el,) + (0,) * 8)
    cd = V / (1 + eps)
    motion = MeshMotion(mesh, np.ones(n_el + 1), lambda t: (-cd * t, -cd, 0.0), 0.0, coarse=1.0)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    it = add_balance_rope(mbs, le, RopeSection(EA, 0.0, 0.0, 1.0, 1e-3, rho, 1e-4, 0.0), X,
                          g=0.0, element="kernel", motion=motion, show=False)
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(eii.NodePointGround()),
                                                coordinate=0))
    for node in (it.cable.nodes[0], it.cable.nodes[-1]):
        for c in range(3):
            m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
            mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, m]))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mbs.AddMarker(
        eii.MarkerNodeCoordinate(nodeNumber=it.torsion_node, coordinate=0))]))
    sens = mbs.AddSensor(eii.SensorNode(nodeNumber=it.cable.nodes[n_el // 2], storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime = int(round(t_end / h)), t_end
    ti.generalizedAlpha.spectralRadius = 1.0
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-8, 1e-6
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h
    ti.verboseMode = 0
    mbs.SolveDynamic(ss)
    d = mbs.GetSensorStoredData(sens)
    return d[:, 0], d[:, 2]


def test_axially_moving_string_frequency():
    """The convective inertia of the moving mesh, against the closed form of an axially
    moving string between fixed supports: omega_1 = pi (c^2 - V^2)/(c l), c = sqrt(T/rho)
    (V = 0.6 c: 0.64 of the standing string's frequency). The half period from the first
    downward to the first upward midspan crossing; errors: time step (omega h)^2/12 ~ 3e-5,
    mesh and bending stiffness ~1e-5, amplitude nonlinearity ~1e-5: bound 1e-3."""
    c, V, span = 10.0, 6.0, 10.0
    t, y = _moving_string(V)
    down = np.flatnonzero((y[:-1] > 0) & (y[1:] <= 0))[0]
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    cross = lambda i: t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    half = cross(up) - cross(down)
    assert half == pytest.approx(np.pi / (np.pi * (c * c - V * V) / (c * span)), rel=1e-3)


def test_rope_object_equals_cable_and_torsion_objects():
    """The whole-rope object (add_balance_rope(element='kernel')) against the native path
    (ObjectANCFCable per element + the torsion object + LoadMassProportional gravity): Exudyn's
    ODE2 right-hand side of the two systems in the same bent, twisted, moving state agree to
    round-off, and so do the RBRSD end torques (end_phi_lhs from the two end elements)."""
    from exuhoist.plugin.torsion_coupling import TorsionCoupling
    X, _, _, _ = bent_twisted_chain(LE, seed=4)
    V = 0.3 * np.random.default_rng(6).standard_normal(X.shape)
    p = PAR
    out = {}
    for element in ("cable", "kernel"):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        section = RopeSection(p["Qa"], p["Qb"], p["Qc"], p["Qd"], p["EI"], p["rho"], p["Jm"],
                              p["zeta"])
        items = add_balance_rope(mbs, LE, section, X, g=9.81, reference_coordinates=X,
                                 initial_velocities=V, show=False, element=element)
        mbs.Assemble()
        solver = exu.MainSolverStatic()
        solver.InitializeSolver(mbs, exu.SimulationSettings())
        solver.ComputeODE2RHS(mbs)
        ltg = items.ltg(mbs)
        rhs = np.array(solver.GetSystemResidual())[:mbs.systemData.ODE2Size()][ltg]
        q = items.object_coordinates(mbs)
        qt = np.asarray(mbs.systemData.GetODE2Coordinates_t())[ltg]
        out[element] = rhs, items.coupling.end_phi_lhs(q, qt), \
            TorsionCoupling.end_phi_lhs(items.coupling, q, qt)
    assert np.abs(out["kernel"][0] - out["cable"][0]).max() <= 1e-12 * np.abs(out["cable"][0]).max()
    # the kernel's end torques against the torsion object's own (NumPy) closed forms
    assert np.allclose(out["kernel"][1], out["cable"][1], rtol=1e-9)
    assert np.allclose(out["kernel"][1], out["kernel"][2], rtol=1e-9)
