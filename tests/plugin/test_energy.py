"""The balance rope's energy on a running mbs (plugin/energy.py) and its conservation.

Truths: the NumPy reference's energies of the same state (exuhoist/reference/ancf16lc.py, the
independent implementation: kinetic, gravity, axial and coupling/torsion to round-off; its
bending uses the paper's curvature |r' x r''|/|r'|^3 where Exudyn's cable has r' x r''/|r'|^2,
a factor |r'|^2 on the density), Exudyn's own forces and mass matrix (the potential's gradient
is minus the model's ODE2 right-hand side; the kinetic energy is 1/2 v^T M v), and energy
conservation of undamped, frictionless motion with fixed ends under generalized-alpha at
rho_inf = 1 (no numerical dissipation).
"""
from __future__ import annotations

import numpy as np
import pytest

import exudyn as exu  # noqa: E402

from exuhoist.plugin import balance_rope_energy  # noqa: E402
from exuhoist.model.section import RopeSection  # noqa: E402
from exuhoist.plugin.balance_rope import add_balance_rope, rebase_rotary_mass  # noqa: E402
from exuhoist.plugin.cable import ancf16_permutation  # noqa: E402
from exuhoist.reference.ancf16lc import BalanceRopeElements  # noqa: E402

P = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42)
J_M, G = 6.42e-4, 9.81


def _arc_state(le, seed=0, stretch=1e-3):
    """A smooth 3-D arc (a helix turn of radius 2 m), stretched by ``stretch``, twisted, with
    random smooth rates: X, V (n, 8) in exuhoist order."""
    rng = np.random.default_rng(seed)
    s = np.concatenate([[0.0], np.cumsum(le)])
    R, c = 2.0, 0.3
    th = s / np.hypot(R, c)
    lam = 1.0 + stretch * (1 + 0.5 * np.sin(s))
    X = np.zeros((s.size, 8))
    X[:, 0], X[:, 1], X[:, 2] = R * np.sin(th), -R * np.cos(th), c * th
    X[:, 4:7] = (lam / np.hypot(R, c))[:, None] * np.stack([R * np.cos(th), R * np.sin(th),
                                                            np.full_like(th, c)], 1)
    X[:, 3], X[:, 7] = 0.4 * np.sin(s), 0.4 * np.cos(s)
    V = 0.3 * rng.standard_normal(X.shape)
    return X, V


def _rope(le, X, V, **kw):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, le, RopeSection(**P, J_m=J_M, zeta_B=0.0), X, g=G,
                             initial_velocities=V, show=False, **kw)
    mbs.Assemble()
    return SC, mbs, items


def _reference(le, **over):
    p = dict(P, **over)
    return BalanceRopeElements(le, p["Q_a"], p["Q_b"], p["Q_c"], p["Q_d"], p["EI"], p["rho"],
                               J_m=J_M, zeta_B=0.0, g=G, axial="engineering")


LE = np.array([0.5, 0.3, 0.8, 0.4, 0.6, 0.5])


def test_energy_parts_match_the_numpy_reference():
    """Same state in both backends: kinetic (translational + rotary M_rot(q), Eq. 12/22),
    gravity, axial (engineering strain, 5 Gauss points in both) and coupling + torsion
    (Eq. 13/25) to round-off. Bending: Exudyn's curvature r' x r''/|r'|^2 (3 Gauss points)
    against the reference's |r' x r''|/|r'|^3 (5 points): the densities differ by the factor
    |r'|^2 = 1 + O(2 eps), eps <= 1.5e-3 here, plus the quadrature of a smooth arc."""
    X, V = _arc_state(LE)
    SC, mbs, items = _rope(LE, X, V)
    E = balance_rope_energy(mbs, items)
    q, v = X.ravel(), V.ravel()
    ref = _reference(LE)
    assert E.kinetic == pytest.approx(ref.kinetic_energy(q, v), rel=1e-12)
    assert E.kinetic_rotary > 1e-3 * E.kinetic                  # the rotary part is in it
    assert E.gravity == pytest.approx(ref.gravity_potential(q), rel=1e-12)
    axial = _reference(LE, Q_b=0.0, Q_c=0.0, Q_d=0.0, EI=0.0).strain_energy(q)
    assert E.axial == pytest.approx(axial, rel=1e-11)
    ct = _reference(LE, Q_a=0.0, EI=0.0).strain_energy(q)
    assert E.coupling_torsion == pytest.approx(ct, rel=1e-12)
    eps = np.abs(np.linalg.norm(X[:, 4:7], axis=1) - 1).max()
    bend = _reference(LE, Q_a=0.0, Q_b=0.0, Q_c=0.0, Q_d=0.0).strain_energy(q)
    assert abs(E.bending / bend - 1) < 3 * eps
    d = E.as_dict()
    assert d["total"] == pytest.approx(sum(d[k] for k in ("kinetic_translational", "kinetic_rotary",
                                                          "gravity", "axial", "bending",
                                                          "coupling_torsion")), rel=1e-15)
    # the same from explicit global vectors and from HoistItems-like holders
    sd = mbs.systemData
    E2 = balance_rope_energy(mbs, type("H", (), {"balance_rope": items})(),
                             q=sd.GetODE2Coordinates(), q_t=sd.GetODE2Coordinates_t())
    assert E2 == E


def test_whole_rope_object_has_the_cables_energy():
    """The whole-rope object (element="kernel") on a fixed mesh is the same discretisation as
    the cable elements plus the torsion object: every energy part of the same state agrees to
    round-off."""
    X, V = _arc_state(LE)
    SC, mbs, items = _rope(LE, X, V)
    SCk, mbsk, itemsk = _rope(LE, X, V, element="kernel")
    E_c = balance_rope_energy(mbs, items).as_dict()
    E_k = balance_rope_energy(mbsk, itemsk).as_dict()
    for k, v in E_c.items():
        assert E_k[k] == pytest.approx(v, rel=1e-11, abs=1e-12 * abs(E_c["total"])), k


def test_moving_mesh_energy_is_the_material_motions():
    """A straight, stretched rope translating at V while the moving mesh slides along it at
    c_dot: the nodal rates are V + c_dot r' (mesh rates), the material velocity is V, so the
    translational kinetic energy is 1/2 rho L |V|^2 (L the material length), the axial energy
    1/2 EA eps^2 L, no bending, gravity -rho g . int r ds (closed forms)."""
    from exuhoist.model.mesh import BalanceRopeMesh
    from exuhoist.model.moving_mesh import MeshMotion
    n_el, L0, eps, cd = 8, 4.0, 2e-3, 0.7
    le = np.full(n_el, L0 / n_el)
    s = np.concatenate([[0.0], np.cumsum(le)])
    d = np.array([0.6, -0.8, 0.0])
    Vel = np.array([0.3, 0.1, -0.2])
    X = np.zeros((n_el + 1, 8))
    X[:, 0:3] = (1 + eps) * s[:, None] * d
    X[:, 4:7] = (1 + eps) * d
    V = np.zeros_like(X)
    V[:, 0:3] = Vel + cd * (1 + eps) * d
    mesh = BalanceRopeMesh(le, s, np.zeros(n_el, int), (L0,) + (0.0,) * 8, (n_el,) + (0,) * 8)
    motion = MeshMotion(mesh, np.ones(n_el + 1), lambda t: (cd * t, cd, 0.0), 0.0, coarse=1.0)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, le, RopeSection(**P, J_m=J_M, zeta_B=0.0), X, g=G,
                             initial_velocities=V, show=False, element="kernel", motion=motion)
    mbs.Assemble()
    E = balance_rope_energy(mbs, items)
    assert E.kinetic_translational == pytest.approx(0.5 * P["rho"] * L0 * Vel @ Vel, rel=1e-12)
    assert E.axial == pytest.approx(0.5 * P["Q_a"] * eps ** 2 * L0, rel=1e-10)
    assert abs(E.bending) < 1e-12 * E.axial
    y_mean = (1 + eps) * d[1] * L0 / 2
    assert E.gravity == pytest.approx(P["rho"] * G * y_mean * L0, rel=1e-12)


def test_potential_is_the_potential_of_exudyns_forces():
    """At rest (no damping, no velocity terms) Exudyn's ODE2 right-hand side of the rope is
    minus the gradient of gravity + axial + bending + coupling/torsion: directional
    derivatives by central differences (step 1e-6, truncation ~1e-12) in random directions."""
    X, _ = _arc_state(LE, seed=1)
    SC, mbs, items = _rope(LE, X, None)
    sd = mbs.systemData
    n = sd.ODE2Size()
    q0 = np.array(sd.GetODE2Coordinates(), float)
    zero = np.zeros(n)

    def potential(q):
        return balance_rope_energy(mbs, items, q=q, q_t=zero).potential

    from exuhoist.plugin.cable import ode2_rhs
    rhs = ode2_rhs(mbs)[:n]
    rng = np.random.default_rng(2)
    for _ in range(4):
        d = rng.standard_normal(n)
        h = 1e-6
        dE = (potential(q0 + h * d) - potential(q0 - h * d)) / (2 * h)
        assert dE == pytest.approx(-rhs @ d, rel=1e-6, abs=1e-6 * np.abs(rhs).sum())


def test_kinetic_energy_is_half_v_M_v_of_exudyns_mass_matrix():
    """With the split rotary mass re-based to the state, Exudyn's system mass matrix is the
    cables' constant mass plus M_rot(q): 1/2 v^T M v equals the kinetic energy."""
    X, V = _arc_state(LE, seed=3)
    SC, mbs, items = _rope(LE, X, V)
    rebase_rotary_mass(mbs, items)
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EXUdense
    ss.solution.file.write = False
    ss.timeIntegration.numberOfSteps, ss.timeIntegration.endTime = 1, 1e-3
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    solver.ComputeMassMatrix(mbs)
    M = np.asarray(solver.GetSystemMassMatrix(), float)
    solver.FinalizeSolver(mbs, ss)
    v = np.array(mbs.systemData.GetODE2Coordinates_t(), float)
    E = balance_rope_energy(mbs, items)
    assert E.kinetic == pytest.approx(0.5 * v @ M @ v, rel=1e-12)


def test_nonuniform_section_is_refused():
    X, V = _arc_state(LE)
    SC, mbs, items = _rope(LE, X, V)
    mbs.SetObjectParameter(items.cable.objects[2], "bendingStiffness", 10.0)
    with pytest.raises(ValueError, match="bendingStiffness"):
        balance_rope_energy(mbs, items)


# ---------------------------------------------------------------- energy conservation, rho_inf = 1
def small_u_loop():
    """A 30 m balance rope (paper section) hanging in a U between attachments 2.5 m apart and
    8 m in height, 0.5 m elements: its mu = 0 static state (plugin.static.solve_static)."""
    from exuhoist.plugin.static import solve_static
    from exuhoist.model.scenario import Scenario
    sc = Scenario.paper().with_updates({
        "balance_rope.length": 30.0, "geometry.H": 8.0, "trip.travel": 0.0,
        "trip.l_left_0": 18.0, "trip.l_right_0": 10.0,
        "output.observation_depth": 4.0, "rbrsd.mu": 0.0,
        "mesh.part_lengths": (1.5, 1.5, 1.5, 1.5, 6.0, 4.5, 4.5, 4.5, 4.5),
        "mesh.element_lengths": (0.5,) * 9})
    st = solve_static(sc)
    return sc, np.asarray(st.balance_rope.q, float).reshape(-1, 8)


def released_energy(sc, X_start, X_static, t_end, h=0.01, V_start=None, rtol=1e-10,
                    mass_update=None, dt_out=0.1):
    """Balance rope alone, ends pinned at their static positions, zeta_B = 0, no RBRSD (free
    twist: mu = 0), released from X_start (at rest or with V_start) under gravity;
    generalized-alpha at rho_inf = 1. Returns (t, E(t) - E(0) over the energy above the
    static state X_static, energies). Newton: relative tolerance rtol (relative to the
    predictor's residual), absolute 1e-4 N."""
    from dataclasses import replace
    from exuhoist.model.mesh import balance_rope_mesh
    from exuhoist.plugin.cable import dynamic_settings, pin_end
    br = sc.balance_rope
    opts = {} if mass_update is None else dict(mass_update=mass_update)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    section = replace(RopeSection.from_balance_rope(br), zeta_B=0.0)
    items = add_balance_rope(mbs, balance_rope_mesh(sc).element_lengths, section, X_static,
                             g=sc.g, show=False, **opts)
    for k in (0, -1):
        pin_end(mbs, items.cable.end_markers[k], X_static[k, 0:3])
    mbs.Assemble()
    sd = mbs.systemData
    n = sd.ODE2Size()
    E_static = balance_rope_energy(mbs, items, q=items.global_vector(mbs, X_static),
                                   q_t=np.zeros(n)).total
    q0 = items.global_vector(mbs, X_start)
    v0 = np.zeros(n)
    if V_start is not None:
        x = np.empty(items.coupling.n)
        x[items.coupling.perm] = np.asarray(V_start, float).ravel()
        v0[items.ltg(mbs)] = x
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates(list(q0), configuration=cfg)
        sd.SetODE2Coordinates_t(list(v0), configuration=cfg)
    rebase_rotary_mass(mbs, items)
    ss = dynamic_settings(h, t_end, spectral_radius=1.0, relative_tolerance=rtol,
                          absolute_tolerance=1e-4)
    ss.timeIntegration.adaptiveStep = True
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    solver.it.maxStepSize = h
    E = [balance_rope_energy(mbs, items)]
    ts = [0.0]
    for k in range(1, int(round(t_end / dt_out)) + 1):
        solver.it.endTime = k * dt_out
        assert solver.SolveSteps(mbs, ss), f"integration failed at {solver.it.currentTime}"
        E.append(balance_rope_energy(mbs, items))
        ts.append(k * dt_out)
    solver.FinalizeSolver(mbs, ss)
    tot = np.array([e.total for e in E])
    return np.array(ts), (tot - tot[0]) / (tot[0] - E_static), E


def swing_and_twist(items_s, X, L, v=0.3, w=5.0):
    """Initial rates of a smooth out-of-plane swing v sin(pi s/L) and twist rate
    w sin(2 pi s/L) (with their s-derivatives on r' and phi')."""
    s = np.asarray(items_s, float)
    V = np.zeros_like(X)
    V[:, 2], V[:, 6] = v * np.sin(np.pi * s / L), v * np.pi / L * np.cos(np.pi * s / L)
    V[:, 3], V[:, 7] = w * np.sin(2 * np.pi * s / L), w * 2 * np.pi / L * np.cos(2 * np.pi * s / L)
    return V


def _undamped_drift(t_end, **kw):
    from exuhoist.model.mesh import balance_rope_mesh
    sc, X = small_u_loop()
    s = balance_rope_mesh(sc).node_s
    V = swing_and_twist(s, X, s[-1], w=1.0)
    return released_energy(sc, X, X, t_end, V_start=V, **kw)


def _assert_keeps_energy(t_end):
    """A small U-loop (30 m, 60 elements), static, set swinging out of plane (0.3 m/s) and
    twisting (1 rad/s, smooth rates), undamped, frictionless, ends pinned: at rho_inf = 1 the
    total energy (kinetic incl. rotary, gravity, axial, bending, coupling and torsion) stays
    within 1e-4 of the energy above static (the default rotary mass, exact at every Newton
    iterate). The trapezoidal rule keeps a quadratic energy exactly; its error here is the
    nonlinearity's (about 1e-5 over 10 s at h = 0.01, a tenth of the bound). Newton's
    relative tolerance is set to 1e-10 so that the absolute 1e-4 N binds: relative to the
    predictor residual, which at rho_inf = 1 carries the undamped stiff axial modes, the
    default 1e-6 leaves residuals that add energy in single steps (docs/design.md "Energy at rho_inf = 1").
    Much faster twist (5 rad/s) drifts by 1e-2 at h = 0.01 and 4.5e-3 at h = 0.005: the
    integrator's nonlinear energy error, which rho_inf < 1 (the default 0.8) damps."""
    t, drift, E = _undamped_drift(t_end)
    assert E[0].kinetic_rotary > 1e-3 * E[0].kinetic             # the twist is in it
    assert max(e.kinetic for e in E) > 0.5 * E[0].kinetic         # it moves (no blow-up)
    assert np.abs(drift).max() < 1e-4, np.abs(drift).max()


def test_undamped_small_u_loop_keeps_its_energy_at_rho_1():
    """_assert_keeps_energy over 2 s (the default suite's share)."""
    _assert_keeps_energy(2.0)


@pytest.mark.slow
def test_undamped_small_u_loop_keeps_its_energy_at_rho_1_over_10s():
    """_assert_keeps_energy over 10 s."""
    _assert_keeps_energy(10.0)
