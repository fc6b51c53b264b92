"""Section forces recovered from the element equilibrium (exuhoist/results/sections.py,
docs/section_forces.md) against independent truths: the heavy-elastica oracle
(tests/oracles/heavy_elastica.py, its own checks in tests/oracles/test_heavy_elastica.py),
closed forms, each backend's own equations of motion, finite differences in time of the
motion itself.

Tolerances come from the references' own accuracy: the oracle is converged to < 1e-6 N in the
tension, the closed forms are exact; what is left is the finite-element error of the discrete
equilibrium, measured on the paper's 0.2 m bend mesh (bottom tension 1.3106 N against the
oracle's 1.3322 N, max |dN| 0.022 N, max |dM| 0.061 N m, both backends) and bounded here with
a margin of about 2 (the stated bounds of docs/section_forces.md).
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import exuhoist
from exuhoist.model import kinematics as kin
from exuhoist.model.mesh import balance_rope_mesh
from exuhoist.model.moving_mesh import MeshMotion, material_rates, node_speeds, pattern_weights
from exuhoist.reference.ancf16lc import BalanceRopeElements
from exuhoist.reference.genalpha import FunctionModel, NewtonOptions, integrate
from exuhoist.reference.static import equilibrium, node_section_forces
from exuhoist.results.sections import (element_force_vectors, material_acceleration,
                                       material_node_velocity, section_forces,
                                       state_section_forces)
from oracles.heavy_elastica import solve_heavy_elastica

P = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42,
         zeta_B=0.005, J_m=6.42 * 0.04 ** 2 / 16)
G = 9.81
Q_BC = 0.5 * (P["Q_b"] + P["Q_c"])
EA_FREE = P["Q_a"] - Q_BC ** 2 / P["Q_d"]      # twist released (mu = 0): M_t = 0
W = P["rho"] * G


def u_loop_scenario(L=30.0, H=0.0, mu=0.0, bend=0.2):
    """A cheap U-loop of the paper's section: attachments 2.5 m apart (paper S_c), the right
    one H above the left, rope length L; part V (8 m of ``bend`` elements) centred on the
    loop's lowest point (L - H)/2, 0.4 m elements beside it, 0.8 m towards the attachments.
    The trip is frozen (travel 0) with hoisting ropes that put the attachments at that height
    difference."""
    parts = [0.0, 3.2, 1.6, 1.6, 8.0, 1.6, 1.6, 3.2, 0.0]
    parts[0] = 0.5 * (L - H) - 4.0 - 6.4
    parts[8] = L - sum(parts[:8])
    return exuhoist.Scenario.paper().with_updates({
        "name": "u_loop_30m", "rbrsd.mu": mu, "balance_rope.length": L, "geometry.H": H,
        "trip.l_left_0": 10.0 + H, "trip.l_right_0": 10.0, "trip.travel": 0.0,
        "output.observation_depth": 5.0, "mesh.part_lengths": parts,
        "mesh.element_lengths": [0.8, 0.8, 0.4, 0.4, bend, 0.4, 0.4, 0.8, 0.8]})


@pytest.fixture(scope="module")
def u_loop():
    sc = u_loop_scenario()
    oracle = solve_heavy_elastica(sc.balance_rope.length, (sc.geometry.S_c, sc.geometry.H),
                                  EA_FREE, P["EI"], P["rho"], G, tol=1e-8)
    return sc, oracle


@pytest.fixture(scope="module")
def static_states(u_loop):
    sc, _ = u_loop
    import exudyn  # noqa: F401  (a required dependency)
    return {be: exuhoist.solve_static(sc, backend=be) for be in ("numpy", "exudyn")}


# ---------------------------------------------------------------- the static U-loop

@pytest.mark.parametrize("backend", ["numpy", "exudyn"])
def test_u_loop_static_solution_against_the_heavy_elastica(u_loop, static_states, backend):
    """The static solution's stored section forces (the backends' static solvers fill them
    by the recovery) along the whole loop and at its bottom, on the paper's 0.2 m bend mesh:
    within 1 % of the largest tension (the requirement) and within the stated absolute bound
    0.05 N everywhere and at the bottom (1.31 N against the oracle's 1.33 N)."""
    sc, oracle = u_loop
    st = static_states[backend]
    br = st.balance_rope
    d = oracle.at(br.s)
    Nmax = d["N"].max()
    err = np.abs(br.axial_force - d["N"])
    assert err.max() < 0.01 * Nmax
    assert err.max() < 0.05                                        # 5e-5 of the top tension
    S_b, bottom = oracle.bottom()
    ib = int(np.argmin(np.abs(br.s - S_b)))                        # the node at the bottom
    assert abs(br.s[ib] - S_b) < 1e-6                              # symmetric loop: a node
    assert abs(br.axial_force[ib] - bottom["N"][0]) < 0.05
    assert br.axial_force.min() > 0                                # in tension everywhere
    assert st.summary()["axial_force_min"] == pytest.approx(br.axial_force.min())
    assert np.abs(br.bending_moment - np.abs(d["M"])).max() < 0.12  # of 60.2 N m at the bottom
    assert abs(br.curvature[ib] - bottom["kappa"][0]) < 3e-3
    assert np.abs(br.shear_force - np.abs(d["V"])).max() < 0.1
    assert br.bending_moment[[0, -1]].max() < 1e-6                 # pins: no moment
    assert np.abs(br.twisting_moment).max() < 1e-6                 # mu = 0: released twist


def test_u_loop_inside_the_elements_and_the_strain_value(u_loop, static_states):
    """Inside the elements (the balance of the piece from node a) N and M stay within the
    stated bounds of the oracle; the strain at a point, Q_a eps + Q_bc tau, misses by more
    than half the top tension (the reason for the recovery)."""
    sc, oracle = u_loop
    for backend, st in static_states.items():
        sf = state_section_forces(st.balance_rope, sc, backend, axial=st.info["axial_strain"],
                                  xi=np.linspace(0.0, 1.0, 6))
        assert sf.mismatch.max() < 1e-4                            # both sides agree: statics
        p = sf.points
        dp = oracle.at(p.s.ravel())
        assert np.abs(p.N.ravel() - dp["N"]).max() < 0.15
        assert np.abs(p.M[..., 2].ravel() - dp["M"]).max() < 0.12
    st = static_states["numpy"]
    el = BalanceRopeElements(balance_rope_mesh(sc).element_lengths, P["Q_a"], P["Q_b"], P["Q_c"],
                             P["Q_d"], P["EI"], P["rho"], g=G)
    N_strain, _ = node_section_forces(el, st.balance_rope.q)
    d = oracle.at(st.balance_rope.s)
    assert np.abs(N_strain - d["N"]).max() > 0.5 * d["N"].max()


@pytest.mark.parametrize("backend", ["numpy", "exudyn"])
def test_twisting_moment_is_the_end_torque(backend):
    """mu = 0.1 (ends stuck): the recovered twisting moment is constant along the rope and
    equal to the RBRSD end torque (an isotropic rod without distributed torque)."""
    if backend == "exudyn":
        import exudyn  # noqa: F401  (a required dependency)
    st = exuhoist.solve_static(u_loop_scenario(mu=0.1), backend=backend)
    T_end = st.info["end_torque_right"]
    assert abs(T_end) > 0.1 and st.info["rbrsd_right"] == "stick"
    np.testing.assert_allclose(st.balance_rope.twisting_moment, T_end, rtol=0,
                               atol=1e-6 * max(1.0, abs(T_end)))


def test_recovery_in_another_chart(u_loop, static_states):
    """The U-loop solved again with the frame in chart psi = 50 deg (a different
    discretisation: the twist-coupled state leaves the plane by 3 mm instead of 0.7 mm): what
    must hold in any chart holds -- the pin forces are minus the support reactions, the
    released rope carries no twisting moment -- and N, |M| stay within the (larger)
    discretisation error of the oracle."""
    sc, oracle = u_loop
    m = balance_rope_mesh(sc)
    X = static_states["numpy"].balance_rope.q.reshape(-1, 8)
    psi = np.radians(50.0)
    Y, _ = kin.remap_chart(X, np.zeros_like(X), m.element_lengths, 0.0, psi)
    el = BalanceRopeElements(m.element_lengths, P["Q_a"], P["Q_b"], P["Q_c"], P["Q_d"], P["EI"],
                             P["rho"], g=G)
    el.set_chart(psi)
    k = 8 * (m.n_nodes - 1)
    q, _, _ = equilibrium(el, Y.ravel(), [0, 1, 2, 3, k, k + 1, k + 2], el.gravity_force(),
                          tol=1e-7)
    b = section_forces(q.reshape(-1, 8), m.element_lengths, P, G, psi=psi)
    reaction = el.elastic_force(q) - el.gravity_force()
    np.testing.assert_allclose(b.F[0], -reaction[0:3], atol=1e-9 * abs(reaction[1]))
    np.testing.assert_allclose(b.F[-1], reaction[k:k + 3], atol=1e-9 * abs(reaction[1]))
    assert b.mismatch.max() < 1e-3 and np.abs(b.T).max() < 1e-6
    d = oracle.at(b.s)
    assert np.abs(b.N - d["N"]).max() < 0.2
    assert np.abs(b.M_bend - np.abs(d["M"])).max() < 0.2


def test_element_vectors_are_the_reference_forces(u_loop, static_states):
    """Assembled, the element vectors are the reference's f_el - f_grav (static) and
    f_el + f_damp + M q_tt + f_qv - f_grav (dynamic, with damping and rotary inertia)."""
    sc, _ = u_loop
    m = balance_rope_mesh(sc)
    q = static_states["numpy"].balance_rope.q
    el = BalanceRopeElements(m.element_lengths, P["Q_a"], P["Q_b"], P["Q_c"], P["Q_d"], P["EI"],
                             P["rho"], J_m=P["J_m"], zeta_B=P["zeta_B"], g=G)
    fe = element_force_vectors(q.reshape(-1, 8), m.element_lengths, P, G)
    ref = el.elastic_force(q) - el.gravity_force()
    assert np.abs(el.assemble_vector(fe) - ref).max() < 1e-10
    rng = np.random.default_rng(1)
    V, A = 0.1 * rng.normal(size=q.size), rng.normal(size=q.size)
    fe = element_force_vectors(q.reshape(-1, 8), m.element_lengths, P, G, V=V, A=A)
    ref = ref + el.damping_force(q, V) + el.inertia_force(q, V, A)
    assert np.abs(el.assemble_vector(fe) - ref).max() < 1e-9 * np.abs(ref).max()


# ---------------------------------------------------------------- hanging straight rope

def _hanging(L, n, M):
    """(s, X, N(s)): a vertical rope of unstretched length L hanging from the origin with an
    end mass M, in its stretched equilibrium (eps = N / EA, twist released): the closed form
    N(s) = rho g (L - s) + M g, the weight below s plus the end mass."""
    s = np.linspace(0.0, L, n + 1)
    N = W * (L - s) + M * G
    X = np.zeros((n + 1, 8))
    X[:, 1] = -(s + (W * (L * s - 0.5 * s * s) + M * G * s) / EA_FREE)
    X[:, 5] = -(1.0 + N / EA_FREE)
    return s, X, N


@pytest.mark.parametrize("axial", ["engineering", "green"])
def test_hanging_rope_with_end_mass_reference(axial):
    """The reference's elements, top pinned (r, phi), an end mass M at the free lower end: the
    recovered tension is the closed form to round-off whatever the strain measure (the chain
    is statically determinate), no moment, no twist."""
    L, n, M = 40.0, 8, 100.0
    s, X0, N_exact = _hanging(L, n, M)
    el = BalanceRopeElements(np.diff(s), P["Q_a"], P["Q_b"], P["Q_c"], P["Q_d"], P["EI"],
                             P["rho"], g=G, axial=axial)
    f = el.gravity_force()
    f[8 * n + 1] -= M * G                                        # the end mass's weight
    q, _, _ = equilibrium(el, X0.ravel(), [0, 1, 2, 3], f, tol=1e-10)
    sf = section_forces(q.reshape(-1, 8), np.diff(s), P, G, axial=axial)
    np.testing.assert_allclose(sf.N, N_exact, rtol=0, atol=1e-6 * N_exact[0])
    assert np.abs(sf.M_bend).max() < 1e-6 and np.abs(sf.T).max() < 1e-6
    assert np.abs(sf.shear_norm).max() < 1e-6 * N_exact[0]


def test_hanging_rope_with_end_mass_exudyn():
    """The same with Exudyn's cable and the torsion object (plugin/balance_rope.py) solved by
    Exudyn's static solver, the end mass's weight a nodal force."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exuhoist.model.section import RopeSection
    from exuhoist.plugin.balance_rope import add_balance_rope
    L, n, M = 40.0, 8, 100.0
    s, X0, N_exact = _hanging(L, n, M)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    section = RopeSection(Q_a=P["Q_a"], Q_b=P["Q_b"], Q_c=P["Q_c"], Q_d=P["Q_d"], EI=P["EI"],
                          rho=P["rho"], J_m=None, zeta_B=0.0)
    items = add_balance_rope(mbs, np.diff(s), section, X0, g=G, show=False)
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(eii.NodePointGround(
        visualization=eii.VNodePointGround(show=False))), coordinate=0))
    top = items.cable.nodes[0]
    for c in (0, 1, 2):
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=top, coordinate=c))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mk]))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, 0)]))
    mbs.AddLoad(eii.Force(markerNumber=items.position_marker(mbs, -1), loadVector=[0, -M * G, 0]))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.staticSolver.newton.absoluteTolerance = 1e-8
    ss.staticSolver.verboseMode = 0
    assert mbs.SolveStatic(ss)
    sf = section_forces(items.coordinates(mbs), np.diff(s), P, G, measures="exudyn")
    np.testing.assert_allclose(sf.N, N_exact, rtol=0, atol=1e-6 * N_exact[0])
    assert np.abs(sf.M_bend).max() < 1e-6 and np.abs(sf.T).max() < 1e-6


# ---------------------------------------------------------------- dynamic states

def test_dynamic_recovery_balances_with_the_reference_equations_of_motion(u_loop,
                                                                          static_states):
    """A moving, bent rope pinned at both ends: with the accelerations of the reference's own
    equations of motion (M q_tt = f_grav - f_el - f_damp - f_qv at the free coordinates) the
    two sides of every inner node agree and the section force at the left pin is minus its
    reaction; without A the sides differ by about the inertia of half an element on each."""
    sc, _ = u_loop
    m = balance_rope_mesh(sc)
    q = static_states["numpy"].balance_rope.q.copy()
    n = m.n_nodes
    rng = np.random.default_rng(3)
    V = np.zeros((n, 8))
    V[:, 0:3] = 0.3 * rng.normal(size=(n, 3)) * np.sin(np.pi * m.node_s / m.node_s[-1])[:, None]
    V[:, 3] = 0.5 * rng.normal(size=n)
    V = V.ravel()
    el = BalanceRopeElements(m.element_lengths, P["Q_a"], P["Q_b"], P["Q_c"], P["Q_d"], P["EI"],
                             P["rho"], J_m=P["J_m"], zeta_B=P["zeta_B"], g=G)
    rhs = el.gravity_force() - el.elastic_force(q) - el.damping_force(q, V) \
        - el.quadratic_velocity_force(q, V)
    free = np.ones(el.ndof, bool)
    free[[0, 1, 2, 8 * (n - 1), 8 * (n - 1) + 1, 8 * (n - 1) + 2]] = False
    M = el.mass_matrix(q).tocsc()
    A = np.zeros(el.ndof)
    A[free] = spla.spsolve(M[free][:, free], rhs[free])
    sf = section_forces(q, m.element_lengths, P, G, V=V.reshape(n, 8), A=A.reshape(n, 8))
    scale = np.abs(sf.F).max()
    assert sf.mismatch.max() < 1e-8 * scale
    reaction = (el.elastic_force(q) + el.damping_force(q, V) + el.inertia_force(q, V, A)
                - el.gravity_force())[0:3]
    np.testing.assert_allclose(sf.F[0], -reaction, atol=1e-8 * scale)
    static_only = section_forces(q, m.element_lengths, P, G, V=V.reshape(n, 8))
    acc = np.linalg.norm(A.reshape(n, 8)[:, 0:3], axis=1)
    le_mean = np.r_[m.element_lengths[0], 0.5 * (m.element_lengths[:-1] + m.element_lengths[1:]),
                    m.element_lengths[-1]]
    assert np.all(static_only.mismatch[1:-1] < 1.5 * P["rho"] * le_mean[1:-1] * acc[1:-1] + 1e-6)


def _moving_mesh(sc, travel):
    mesh = balance_rope_mesh(sc)
    return mesh, MeshMotion(mesh, pattern_weights(mesh), travel, 0.0)


def test_material_rates_on_the_moving_mesh_are_time_derivatives_at_a_material_point():
    """On the axially moving mesh (the nodes move through the material), the material
    acceleration of results/sections.py and the material velocity (moving_mesh.material_rates,
    material_node_velocity) are the time derivatives of r(s, t) at a fixed material s, by
    central differences of a state and a mesh that move as polynomials in t: in a steady
    element of the pattern, in the transition element (its length changes) and at a node."""
    sc = u_loop_scenario()
    c = lambda t: (0.3 + 1.5 * t + 0.6 * t * t, 1.5 + 1.2 * t, 1.2)     # noqa: E731
    mesh, motion = _moving_mesh(sc, c)
    rng = np.random.default_rng(7)
    X0 = exuhoist.solve_static(sc, backend="numpy").balance_rope.q.reshape(-1, 8)
    V0, A0 = 0.2 * rng.normal(size=X0.shape), rng.normal(size=X0.shape)

    def state(t):
        return X0 + V0 * t + 0.5 * A0 * t * t, V0 + A0 * t, A0

    def r_at(s, t):
        X = state(t)[0]
        m = motion.mesh_at(t)
        e = int(np.searchsorted(m.node_s, s, side="right") - 1)
        L = m.element_lengths[e]
        N = kin.hermite(np.array([L]), np.array([(s - m.node_s[e]) / L]))[0][0, 0]
        Xe = np.stack([X[e, 0:3], X[e, 4:7], X[e + 1, 0:3], X[e + 1, 4:7]])
        return N @ Xe

    t, h = 0.4, 1e-4
    m = motion.mesh_at(t)
    rates = motion.rates(t)
    X, V, A = state(t)
    w = motion.weights
    steady = int(np.flatnonzero((w[1:] == 1) & (w[:-1] == 1))[5])
    transition = int(np.flatnonzero(w[1:] != w[:-1])[0])
    for e in (steady, transition):
        for xi in (0.3, 0.8):
            s = m.node_s[e] + xi * m.element_lengths[e]
            fd = (r_at(s, t + h) - 2 * r_at(s, t) + r_at(s, t - h)) / h ** 2
            a = material_acceleration(X, V, A, rates.L, [xi], rates)[e, 0]
            assert np.abs(a - fd).max() < 1e-5 * np.abs(a).max() + 1e-6, (e, xi, a, fd)
            v = material_rates(m, rates, X, V, [s])[0, 0:3]
            np.testing.assert_allclose(v, (r_at(s, t + h) - r_at(s, t - h)) / (2 * h),
                                       rtol=0, atol=1e-5)             # h^2 r_ttt / 6
    k = steady + 1                   # a node of the pattern: r_tt jumps there (r'' does)
    hn = 1e-7
    fd = (r_at(m.node_s[k], t + hn) - r_at(m.node_s[k], t - hn)) / (2 * hn)
    vn = material_node_velocity(X, V, node_speeds(rates))[k]
    np.testing.assert_allclose(vn, fd, rtol=0, atol=1e-5)
    assert np.abs(vn - V[k, 0:3]).max() > 0.5                      # not the nodal rate


def test_moving_mesh_recovery_balances_with_the_plugin_equations_of_motion(u_loop,
                                                                           static_states):
    """The plugin's whole-rope object on the axially moving mesh (plugin/rope_element.py:
    Lagrange's equations of each element, with the convective inertia of the moving nodes):
    with the accelerations of its equations of motion (both ends pinned) the recovered
    section forces balance at every inner node and the pin force is minus the reaction -- the
    momentum flux through the moving nodes, by which the element equations differ from the
    material balance, cancels between neighbours. The same state read with the nodal rates as
    if they were material rates is off by kilonewtons."""
    import exudyn  # noqa: F401  (a required dependency)
    from exuhoist.plugin.rope_element import RopeElement
    sc, _ = u_loop
    mesh, motion = _moving_mesh(sc, lambda t: (0.0, 4.0, 0.75))    # at c_ref, moving
    br = sc.balance_rope
    X = static_states["exudyn"].balance_rope.q.reshape(-1, 8)
    n = mesh.n_nodes
    ref = np.concatenate([X[:, [0, 1, 2, 4, 5, 6]].ravel(), np.zeros(2 * n)])
    tc = RopeElement(mesh.element_lengths, ref, br.Q_a, 0.5 * (br.Q_b + br.Q_c), br.Q_d, br.EI,
                     br.rho, sc.g, P["J_m"], P["zeta_B"], motion=motion)
    rng = np.random.default_rng(5)
    V = np.zeros((n, 8))
    V[:, 0:3] = 0.3 * rng.normal(size=(n, 3)) * np.sin(np.pi * mesh.node_s / mesh.node_s[-1])[:, None]
    V[:, 3] = 0.5 * rng.normal(size=n)
    x, v = np.empty(8 * n), np.empty(8 * n)
    x[tc.perm], v[tc.perm] = X.ravel(), V.ravel()
    t = 0.0
    rates = motion.rates(t)
    f = tc.lhs_total(x - ref, v, t)
    M = (tc.rotary_mass_matrix(x - ref)
         + tc._csr_data(tc._translational_mass_data(rates.L))).tocsc()
    pinned = np.zeros(8 * n, bool)
    pinned[[0, 1, 2, 8 * (n - 1), 8 * (n - 1) + 1, 8 * (n - 1) + 2]] = True   # exuhoist order
    free = ~pinned[tc.perm]                                                   # object-local
    a = np.zeros(8 * n)
    a[free] = spla.spsolve(M[free][:, free], -f[free])
    A = a[tc.perm].reshape(n, 8)
    section = dict(P, zeta_B=P["zeta_B"], J_m=P["J_m"])
    sf = section_forces(X, rates.L, section, G, V=V, A=A, measures="exudyn", rates=rates)
    scale = np.abs(sf.F).max()
    assert sf.mismatch.max() < 1e-8 * scale
    reaction = (f + M @ a)[tc.perm][0:3]
    np.testing.assert_allclose(sf.F[0], -reaction, atol=1e-8 * scale)
    naive = section_forces(X, rates.L, section, G, V=V, A=A, measures="exudyn")
    assert naive.mismatch.max() > 1e3


def _pinned_rope_model(el, r0):
    """A DAE model of the element chain with its first node's r and phi held at r0, 0."""
    n = el.ndof
    G_ = sp.csr_matrix((np.ones(4), (np.arange(4), np.arange(4))), shape=(4, n))
    c0 = np.r_[r0, 0.0]

    def force(q, v, t):
        return (el.elastic_force(q) + el.damping_force(q, v) + el.quadratic_velocity_force(q, v)
                - el.gravity_force())

    def jac(q, v, t):
        Kd, Cd = el.damping_jacobians(q, v)
        Kq, Cq = el.inertia_jacobians(q, v, np.zeros_like(q))
        return el.stiffness(q) + Kd + Kq, Cd + Cq

    return FunctionModel(n=n, mass=lambda q, t: el.mass_matrix(q), force=force,
                         force_jacobians=jac, mass_constant=False,
                         constraint=lambda q, t: q[:4] - c0,
                         constraint_jacobian=lambda q, t: G_,
                         constraint_dt=lambda q, t: np.zeros(4),
                         mass_jacobian=lambda q, a, t: el.inertia_jacobians(
                             q, np.zeros_like(q), a)[0])


def test_swinging_rope_satisfies_the_tangential_equation_of_motion():
    """A short heavy rope pinned at its top, released straight at 40 deg from the vertical,
    swings for 0.15 s (the reference's generalized-alpha; the axial transient of the release is
    damped within 0.05 s by zeta_B). At the end the recovered tension, from the integrator's
    state, satisfies the tangential equation of motion of the part beyond s in integral form,
    N(s) = t(s) . int_s^L rho (g - a) ds' (free end: no force there), with the acceleration a
    taken by central differences in time of the computed positions at fixed material points
    (not the integrator's accelerations). Bound: the difference quotient of the
    generalized-alpha positions differs from the true acceleration by O(h) of its rate,
    measured below 1e-3 of the top tension at h = 1e-3 s."""
    L, ne, h = 3.0, 6, 1e-3
    el = BalanceRopeElements(np.full(ne, L / ne), P["Q_a"], P["Q_b"], P["Q_c"], P["Q_d"],
                             P["EI"], P["rho"], J_m=P["J_m"], zeta_B=P["zeta_B"], g=G,
                             axial="engineering")
    ang = np.radians(40.0)
    q0 = el.straight_coordinates(direction=(np.sin(ang), -np.cos(ang), 0.0))
    res = integrate(_pinned_rope_model(el, np.zeros(3)), q0, np.zeros_like(q0), 0.0, 0.15, h,
                    rho_inf=0.8, newton=NewtonOptions(rtol=1e-11, atol=1e-12, max_iter=30),
                    store=("q", "v", "acc"))
    q, v, acc = res.q[-2], res.v[-2], res.acc[-2]                 # the output before the last
    sf = section_forces(q, el.le, el, G, V=v, A=acc, axial="engineering")
    xg, wg = kin.gauss_legendre(5)
    Nh = kin.hermite(el.le, xg)[0]                                # (ne, 5, 4)

    def r_gauss(qq):
        return np.einsum("egk,ekc->egc", Nh, el.element_coordinates(qq).reshape(ne, 4, 4)[..., :3])

    a = (r_gauss(res.q[-1]) - 2 * r_gauss(res.q[-2]) + r_gauss(res.q[-3])) / h ** 2
    load = P["rho"] * (np.array([0.0, -G, 0.0]) - a) * (el.le[:, None, None] * wg[None, :, None])
    beyond = np.cumsum(load.sum(axis=1)[::-1], axis=0)[::-1]      # int over elements e..ne-1
    N_eom = np.einsum("ec,ec->e", sf.t[:-1], beyond)              # at the elements' node a
    assert sf.N[0] > 0.5 * W * L                                  # a swinging, tensioned rope
    assert abs(sf.N[-1]) < 1e-6 * sf.N[0]                         # the free end
    np.testing.assert_allclose(sf.N[:-1], N_eom, rtol=0, atol=1e-3 * sf.N[0])
    still = W * L * np.cos(ang)                                   # not the hanging value
    assert abs(sf.N[0] - still) > 1e-2 * sf.N[0]
