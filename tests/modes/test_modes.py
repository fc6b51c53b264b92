"""exuhoist.modes: natural frequencies about the static state (paper Fig. 3)."""
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

import exuhoist
from exuhoist import modes
from exuhoist.model.scenario import ScenarioError
from exuhoist.validation.references.closed_forms import rope_end_mass

PAPER = exuhoist.Scenario.paper()
MU0 = PAPER.with_updates({"rbrsd.mu": 0.0})


def run(*args):
    return subprocess.run([sys.executable, "-m", "exuhoist.cli", *args], capture_output=True,
                          text=True)


# ------------------------------------------------------------------ single components
@pytest.mark.parametrize("L", [50.0, 910.0])
def test_rope_with_end_mass_matches_closed_form(L):
    """rod3 (10 quadratic elements, sheave node constrained by G) vs beta tan beta = rho l / M."""
    from exuhoist.reference.rod3 import HoistingRope
    rope = HoistingRope(1.097e8, 6.42, 0.0, 10, 9.81, end_mass=1e4)
    M, _, K, _ = rope.matrices(L)
    G = sp.csr_matrix(([1.0], ([0], [0])), shape=(1, rope.ndof))
    f, X = modes.constrained_modes(K, M, G, k=3)
    cf = rope_end_mass(L, 1.097e8, 6.42, 1e4, 3)
    assert abs(f[0] / cf[0] - 1) < 1e-7 and abs(f[1] / cf[1] - 1) < 2e-5
    assert np.allclose(X[0], 0.0)                                  # the sheave does not move
    assert np.allclose(X.T @ M @ X, np.eye(3), atol=1e-10)         # mass-normalised
    # the estimate used to place search windows is the same closed form
    beta = modes.rope_end_mass_roots(6.42 * L / 1e4, 3)
    assert np.allclose(beta * np.sqrt(1.097e8 / 6.42) / L / (2 * np.pi), cf, rtol=1e-12)


def test_plugin_rope_matches_closed_form():
    """The Exudyn plugin's rod matrices give the same modes."""
    from exuhoist.plugin.hoisting_rope import VariableLengthRod
    rod = VariableLengthRod(1.097e8, 6.42, 0.0, 10, 9.81, end_mass=1e4)
    M, _, K, _ = rod.matrices(50.0)
    G = sp.csr_matrix(([1.0], ([0], [0])), shape=(1, rod.ndof))
    f, _ = modes.constrained_modes(K, M, G, k=2)
    cf = rope_end_mass(50.0, 1.097e8, 6.42, 1e4, 2)
    assert np.allclose(f, cf, rtol=2e-5)


def test_null_space_basis():
    rng = np.random.default_rng(1)
    n = 30
    G = sp.lil_matrix((5, n))
    for i, cols in enumerate(([0], [3, 7], [10, 11, 12], [20], [3, 7])):   # last row = row 1
        for c in cols:
            G[i, c] = rng.normal() if i != 4 else G[1, c]
    G = G.tocsr()
    T = modes.null_space_basis(G)
    assert T.shape == (n, n - 4)                                   # rank 4
    assert np.abs(G @ T).max() < 1e-12
    assert np.linalg.matrix_rank(T.toarray()) == n - 4
    assert modes.null_space_basis(sp.csr_matrix((0, n))).shape == (n, n)


def test_families_merge_split_modes():
    f = np.array([0.5, 0.9360, 0.9368, 1.2, 2.0, 2.5])
    share = np.array([0.0, 0.25, 0.29, 0.05, 0.9, 0.2])
    fam = modes.families(f, share)
    assert [round(x[0], 4) for x in fam] == [0.9368, 2.0]          # dominant member
    assert abs(fam[0][1] - 0.54) < 1e-12 and fam[0][2] == [1, 2]
    assert modes.families(f, share, s_min=0.6) == [(2.0, 0.9, [4])]


# ------------------------------------------------------------------ trip states
def test_trip_state_t_and_H():
    st = modes.trip_state(PAPER, t=60.0)
    assert np.isclose(st.s, 24.0 + 6.0 * 52.0) and np.isclose(st.H, 899.2 - 2 * st.s)
    assert np.isclose(st.l_left, 910.0 - st.s) and np.isclose(st.l_right, 10.0 + st.s)
    back = modes.trip_state(PAPER, H=st.H)
    assert abs(back.t - 60.0) < 1e-8 and np.isclose(back.v, 6.0)
    w, w2 = st.excitation(PAPER)
    assert np.isclose(w, 2 * 6.0 / 2.5) and np.isclose(w2, 2 * w)
    assert modes.trip_state(PAPER, H=899.2).t == 0.0
    fr = modes.frozen_scenario(PAPER, st)
    assert fr.trip.travel == 0.0 and fr.geometry.H == st.H and fr.mesh.mode == "auto"
    assert modes.frozen_scenario(PAPER, modes.trip_state(PAPER, t=0.0)).mesh.mode == "explicit"


@pytest.mark.parametrize("kw, text", [(dict(H=2000.0), "H = 2000.0: outside"),
                                      (dict(t=-1.0), "t = -1.0: outside"),
                                      (dict(t=1.0, H=0.0), "exactly one")])
def test_trip_state_bad_input(kw, text):
    with pytest.raises(ScenarioError, match=text):
        modes.trip_state(PAPER, **kw)


# ------------------------------------------------------------------ the hoist
@pytest.fixture(scope="module")
def modes_t0():
    return modes.natural_frequencies(MU0, t=0.0, n=110, backend="numpy")


def test_hoist_modes_and_classification(modes_t0):
    m = modes_t0
    assert np.all(np.diff(m.frequencies) >= 0)
    # RBRSD free (mu = 0 statics: free): the uniform spin is a zero-frequency torsional mode
    assert m.ends == "free" and m.frequencies[0] < 1e-4 and m.classes[0] == "balance_torsional"
    # the U-loop's pendulum modes are the lowest elastic ones (tens of mHz), lateral
    assert 0.01 < m.frequencies[1] < 0.03 and m.classes[1] == "balance_lateral"
    assert np.mean(m.classes == "balance_lateral") > 0.8
    # left rope (910 m, 10 t + the short balance-rope branch): near the rigid-branch closed form
    fL, SL = m.longitudinal("hoisting_left")
    est = rope_end_mass(910.0, 1.097e8, 6.42, 1e4 + 6.42 * 33.6, 1)[0]
    assert abs(fL[0] / est - 1) < 0.01 and SL[0] > 0.95
    # the balance rope's long branch: about a quarter wave at the axial wave speed
    fB, SB = m.longitudinal("balance_longitudinal")
    c = m.info["axial_wave_speed"]
    # independent: the faster wave of the linear coupled rod, [[Q_a, Q_bc], [Q_bc, Q_d]] v =
    # c^2 diag(rho, 2 J_m) v (polar inertia 2 J_m, J_m = rho d^2 / 16, d = 40 mm; Table 1)
    from scipy.linalg import eigh
    rho, Qbc = 6.42, 0.5 * (2.371e5 + 2.301e5)
    c_rod = np.sqrt(eigh(np.array([[1.097e8, Qbc], [Qbc, 2.751e3]]),
                         np.diag([rho, 2 * rho * 0.04 ** 2 / 16]), eigvals_only=True).max())
    assert abs(c / c_rod - 1) < 1e-3                                  # Costello coupling
    assert 0.9 < fB[0] / (c / (4 * (966.4 - 33.6))) < 1.0 and SB[0] > 0.5
    # the energy shares of an elastic mode add up to one and the shapes are mass-normalised
    i = m.of_class("hoisting_left")[0]
    assert abs(m.potential[:, i].sum() - 1.0) < 1e-6
    x = m.shapes[:, i]
    assert abs(x @ (m.system.M @ x) - 1.0) < 1e-8
    assert abs(x @ (m.system.K @ x) / m.omega[i] ** 2 - 1.0) < 1e-6
    # constraints hold: sheave fixed, balance-rope ends follow the conveyances
    s = m.system
    assert np.abs(s.G @ m.shapes).max() < 1e-10


def test_stuck_ends_remove_the_spin_mode(modes_t0):
    static = modes_t0.system.static
    with pytest.raises(ValueError, match="static solution comes from the 'numpy' backend"):
        modes.natural_frequencies(MU0, t=0.0, n=20, static=static, backend="exudyn")
    m = modes.natural_frequencies(MU0, t=0.0, n=20, ends="stuck", static=static, find=(),
                                  backend="numpy")
    assert m.ends == "stuck" and m.frequencies[0] > 0.01
    # the pendulum modes stay (those bending out of the loop's plane feel the end twist: the
    # curved loop couples out-of-plane bending with torsion)
    assert np.allclose(m.frequencies[:5], modes_t0.frequencies[1:6], rtol=0.03)


def test_bad_arguments():
    with pytest.raises(ScenarioError, match="n = 0"):
        modes.natural_frequencies(MU0, n=0)
    with pytest.raises(ValueError, match="ends = 'sticky'"):
        modes.natural_frequencies(MU0, ends="sticky")
    with pytest.raises(ScenarioError, match="H = -5000.0"):
        modes.frequency_table(MU0, H_values=[0.0, -5000.0])


# ------------------------------------------------------------------ command line
# the Table 2 pattern with twice the element lengths (speed)
COARSE = ("[rbrsd]\nmu = 0.0\n[mesh]\n"
          "element_lengths = [6.4, 3.2, 1.6, 0.8, 0.4, 0.8, 1.6, 3.2, 6.4]\n")


@pytest.mark.slow
def test_cli_modes_and_table(tmp_path):
    p = tmp_path / "coarse.toml"
    p.write_text(COARSE)
    r = run("modes", str(p), "--H", "899.2", "--n", "8")
    assert r.returncode == 0, r.stderr
    assert "f [Hz]" in r.stdout and "balance_lateral" in r.stdout
    assert "hoisting_left" in r.stdout and "RBRSD ends free" in r.stdout
    out = tmp_path / "out"
    r = run("modes", str(p), "--table", "899.2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "hoist L1" in r.stdout and "899.2" in r.stdout
    rows = np.loadtxt(out / "frequency_table.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape == (1, 14) and 0.49 < rows[0, 4] < 0.51
    assert (out / "fig3_frequencies.png").stat().st_size > 10000


@pytest.mark.parametrize("args, text", [(("--H", "5000"), "H = 5000.0: outside"),
                                        (("--t", "-3"), "t = -3.0: outside"),
                                        (("--table", "1,x"), "expected comma-separated numbers"),
                                        (("--n", "0"), "expected a positive integer"),
                                        (("--t", "1", "--H", "2"), "not allowed with argument"),
                                        (("--ends", "sticky"), "invalid choice")])
def test_cli_bad_input_is_one_message(args, text):
    r = run("modes", *args)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and text in r.stderr
