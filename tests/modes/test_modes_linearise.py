"""plugin.linearise: M, K, D and the constraint Jacobian of an mbs composed from the plugin's
builders, against closed-form natural frequencies.

Discretisation error (the tolerances): the balance rope is cubic Hermite (ANCF) elements with
consistent mass, and Exudyn's Gauss rules integrate the linearised mass and stiffness exactly,
so the eigenvalue error of a second-order (string, rod) problem is O(h^(2p)) = O(h^6) (p = 3):
the frequency error of mode n falls 64x per halving of h. Measured on the taut string below,
relative error ~ (k h)^6 / 6.7e4 (k = n pi / L); the tests allow (k h)^6 / 1e4 and check the
rate itself.
"""
import numpy as np
import pytest
import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.modes import constrained_modes
from exuhoist.model.section import RopeSection
from exuhoist.plugin.balance_rope import add_balance_rope
from exuhoist.plugin.cable import pin_end
from exuhoist.plugin.linearise import linearise
from exuhoist.validation.references.closed_forms import rope_end_mass


def _dof_mask(n, indices):
    m = np.zeros(n, bool)
    m[np.asarray(indices, int)] = True
    return m


def _share(lin, X, mask):
    """Kinetic-energy share x_d^T M_dd x_d of the coordinates ``mask`` (mass-normalised X)."""
    return np.einsum("im,im->m", X[mask], lin.M[mask][:, mask] @ X[mask])


def _modes_near(lin, f_targets, mask, k=8):
    """For each target [Hz]: the frequency of the mode nearest to it among those with more than
    99 % of their kinetic energy in ``mask`` (shift-invert window at the target)."""
    out = []
    for ft in f_targets:
        f, X = constrained_modes(lin.K, lin.M, lin.G, k=k, sigma=(2 * np.pi * ft) ** 2)
        f = f[_share(lin, X, mask) > 0.99]
        out.append(f[np.argmin(np.abs(f - ft))] if f.size else np.nan)
    return np.array(out)


# ------------------------------------------------------------------ taut string
L0, EPS, EA, RHO, EI = 10.0, 1e-2, 1e6, 1.0, 1e-2
T = EA * EPS


def taut_string(ne):
    """A balance rope (add_balance_rope, no coupling, no gravity, negligible rotary inertia)
    of unstretched length L0 along X, both ends pinned (pin_end: position fixed, slope free)
    at distance L0 (1 + EPS), linearised at the uniformly stretched state (tension
    T = EA EPS, engineering strain) given as q: the built configuration is the unstretched one."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    le = np.full(ne, L0 / ne)
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((ne + 1, 8))
    X[:, 0], X[:, 4] = s, 1.0
    br = add_balance_rope(mbs, le, RopeSection(EA, 0.0, 0.0, 10.0, EI, RHO, 1e-8, 0.0), X,
                          g=0.0, show=False)
    pin_end(mbs, br.cable.end_markers[0], [0.0, 0.0, 0.0])
    pin_end(mbs, br.cable.end_markers[1], [L0 * (1 + EPS), 0.0, 0.0])
    mbs.Assemble()
    q = np.zeros(len(mbs.systemData.GetODE2Coordinates()))
    dofs = np.array([br.cable.ode2_indices(mbs, i) for i in range(ne + 1)])   # (n, 6)
    q[dofs[:, 0]], q[dofs[:, 3]] = EPS * s, EPS
    lin = linearise(mbs, q=q)
    lateral = _dof_mask(lin.n, dofs[:, [1, 2, 4, 5]].ravel())
    axial = _dof_mask(lin.n, dofs[:, [0, 3]].ravel())
    return lin, lateral, axial


def string_frequencies(n):
    """Closed form [Hz] of the tensioned string (+ the small bending term) in the rope's
    unstretched coordinate X (kinetic 1/2 rho v_t^2, potential 1/2 [T/(1+eps) v'^2 +
    EI (v''/(1+eps))^2], Exudyn's engineering strain and curvature r' x r'' / |r'|^2), pinned
    ends: f_n = 1/(2 pi) sqrt((T/(1+eps) k^2 + EI k^4/(1+eps)^2) / rho), k = n pi / L0; i.e.
    f_n = n/(2L) sqrt(T / (rho A)) on the stretched length L = L0 (1+eps) with the mass per
    stretched length. Axial: fixed-fixed rod, f_n = n/(2 L0) sqrt(EA / rho)."""
    k = np.asarray(n, float) * np.pi / L0
    lat = np.sqrt((T / (1 + EPS) * k ** 2 + EI * k ** 4 / (1 + EPS) ** 2) / RHO) / (2 * np.pi)
    ax = k * np.sqrt(EA / RHO) / (2 * np.pi)
    return lat, ax


def test_taut_string_matches_closed_form():
    n = np.arange(1, 5)
    f_lat, f_ax = string_frequencies(n)
    errs = {}
    for ne in (10, 20):
        lin, lateral, axial = taut_string(ne)
        f, X = constrained_modes(lin.K, lin.M, lin.G, k=12)
        f = f[_share(lin, X, lateral) > 0.99]
        # the two lateral directions give equal pairs
        assert f.size >= 8 and np.allclose(f[0:8:2], f[1:8:2], rtol=1e-9)
        errs[ne] = f[0:8:2] / f_lat - 1
        tol = (n * np.pi / ne) ** 6 / 1e4                    # (k h)^6 / 1e4, k h = n pi / ne
        assert np.all(np.abs(errs[ne]) < tol), (ne, errs[ne], tol)
    # the O(h^6) rate: mode 3 (mode 1 and 2 are at round-off level at ne = 20)
    rate = errs[10][2] / errs[20][2]
    assert 40 < rate < 90, rate
    # axial modes (fixed-fixed rod), ne = 20
    g = _modes_near(lin, f_ax[:2], axial)
    assert np.all(np.abs(g / f_ax[:2] - 1) < (np.arange(1, 3) * np.pi / 20) ** 6 / 1e4), g


# ------------------------------------------------------------------ a rope with a mass
L, EA_R, RHO_R, EI_R, QD, JM, MASS = 50.0, 1.097e8, 6.42, 52.0, 2751.0, 6.42e-4, 1e3


def rope_with_mass(ne, zeta_B=0.0):
    """A balance rope (add_balance_rope: the paper's Q_a, rho, EI, Q_d, J_m = rho d^2 / 16,
    no coupling, no gravity: stress free) hanging along -Y, top pinned, a MassPoint of MASS
    at the bottom (SphericalJoint), linearised at its built state (q None)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    le = np.full(ne, L / ne)
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((ne + 1, 8))
    X[:, 1], X[:, 5] = -s, -1.0
    br = add_balance_rope(mbs, le, RopeSection(EA_R, 0.0, 0.0, QD, EI_R, RHO_R, JM, zeta_B), X,
                          g=0.0, show=False)
    pin_end(mbs, br.cable.end_markers[0], [0.0, 0.0, 0.0])
    node = mbs.AddNode(eii.NodePoint(referenceCoordinates=[0.0, -L, 0.0]))
    body = mbs.AddObject(eii.MassPoint(nodeNumber=node, mass=MASS))
    marker = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body))
    mbs.AddObject(eii.SphericalJoint(markerNumbers=[br.cable.end_markers[1], marker]))
    mbs.Assemble()
    dofs = np.array([br.cable.ode2_indices(mbs, i) for i in range(ne + 1)])
    n2 = len(mbs.systemData.GetODE2Coordinates())
    axial = _dof_mask(n2, np.concatenate([dofs[:, [1, 4]].ravel(),
                                          [mbs.GetNodeODE2Index(node) + 1]]))
    twist = _dof_mask(n2, mbs.GetNodeODE2Index(br.torsion_node) + np.arange(2 * (ne + 1)))
    return mbs, axial, twist


def test_rope_with_end_mass_matches_closed_form():
    """Axial: beta tan beta = rho L / M, f = beta c / (2 pi L), c = sqrt(EA / rho)
    (closed_forms.rope_end_mass); torsion (both end twists free): f_n = n/(2L) sqrt(Q_d / I_p),
    I_p = 2 J_m."""
    f_ax = rope_end_mass(L, EA_R, RHO_R, MASS, 3)
    f_tw = np.arange(1, 4) / (2 * L) * np.sqrt(QD / (2 * JM))
    ne = 20
    mbs, axial, twist = rope_with_mass(ne)
    lin = linearise(mbs)
    assert lin.D is None
    # beta_n in ((n - 1) pi, (n - 1/2) pi): k h = beta_n / ne < (n - 1/2) pi / ne
    tol = ((np.arange(1, 4) - 0.5) * np.pi / ne) ** 6 / 1e4
    assert np.all(np.abs(_modes_near(lin, f_ax, axial) / f_ax - 1) < tol)
    tol = (np.arange(1, 4) * np.pi / ne) ** 6 / 1e4
    assert np.all(np.abs(_modes_near(lin, f_tw, twist) / f_tw - 1) < tol)


def test_damping_and_layout():
    """Kelvin-Voigt damping (MODEL.md Eq. 13: axial zeta_B Q_a, bending zeta_B EI, torsion
    zeta_B Q_d) about a stress-free state, where K0 is the material stiffness alone:
    D0 = zeta_B K0. ``coordinates`` reorders rows and columns; bad input is refused."""
    mbs, _, _ = rope_with_mass(6, zeta_B=0.01)
    lin = linearise(mbs, damping=True)
    assert abs(lin.D - 0.01 * lin.K).max() < 1e-12 * abs(lin.K).max()
    assert lin.G.shape == (6, lin.n)                         # two spherical joints
    perm = np.random.default_rng(0).permutation(lin.n)
    lp = linearise(mbs, coordinates=perm)
    for a, b in ((lp.K, lin.K), (lp.M, lin.M)):
        assert abs(a - b[perm][:, perm]).max() == 0.0
    assert abs(lp.G - lin.G[:, perm]).max() == 0.0
    with pytest.raises(ValueError, match="permutation"):
        linearise(mbs, coordinates=perm[:-1])
    with pytest.raises(ValueError, match="ODE2 coordinates"):
        linearise(mbs, q=np.zeros(3))
    SC = exu.SystemContainer()
    with pytest.raises(ValueError, match="not assembled"):
        linearise(SC.AddSystem())


def test_hoist_linearisation_is_dispatched_by_backend():
    """Each backend has its own module (modes.linear_system picks it, as solve_static); an unknown backend is
    refused before any work."""
    import importlib
    import exuhoist
    from exuhoist import modes
    for package in ("reference", "plugin"):
        assert callable(importlib.import_module(f"exuhoist.{package}.linearise").linear_system)
    with pytest.raises(ValueError, match="backend = 'fortran': allowed values"):
        modes.linear_system(exuhoist.Scenario.paper(), backend="fortran")
    with pytest.raises(ValueError, match="backend = 'fortran': allowed values"):
        exuhoist.solve_static(exuhoist.Scenario.paper(), backend="fortran")


def test_modes_of_a_rope_set_are_refused_naming_the_equivalent_rope():
    """The modal analysis takes the hoist with one balance rope; a set is refused before any
    work, with the scenario that gives its in-phase modes."""
    from exuhoist import Scenario
    from exuhoist.errors import NotBuiltError
    from exuhoist.modes import linear_system
    sc = Scenario.paper().with_updates({"balance_rope.count": 2})
    for backend in ("exudyn", "numpy"):
        with pytest.raises(NotBuiltError, match="N-fold section"):
            linear_system(sc, backend=backend)
