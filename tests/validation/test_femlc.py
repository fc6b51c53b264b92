"""Fast tests of the independent Fig. 4 references: validation/references/femlc.py (linear
coupled longitudinal-torsional rod FEM) and coupled_rod_modal.py (closed-form modal solution)."""
import numpy as np
import pytest

from exuhoist.validation.references.coupled_rod_modal import CoupledRodModal, green_prestressed
from exuhoist.validation.references.femlc import FEMLC, RopeParams

P = RopeParams()
A0, OMEGA = 0.01, 2 * np.pi * 1.8


@pytest.fixture(scope="module")
def cf():
    c = CoupledRodModal.from_params(P)
    c.natural_frequencies(1500.0)
    return c


def test_static_stretch_matches_closed_form():
    """Quadratic elements hold the exact static field (N linear in x, M_t = 0): nodal values
    and the whole u(x) = (M g x + rho g (L x - x^2/2)) / EA_released are exact."""
    uL, phiL = P.static_end()
    assert uL == pytest.approx((P.M * P.g * P.L + 0.5 * P.rho * P.g * P.L ** 2) / P.EA_released)
    for n in (1, 3, 8):
        fem = FEMLC(P, n_el=n)
        u, phi = fem.static()
        x = fem.x
        u_ex = (P.M * P.g * x + P.rho * P.g * (P.L * x - 0.5 * x ** 2)) / P.EA_released
        np.testing.assert_allclose(u, u_ex, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(phi, -P.Q_bc / P.Q_d * u_ex, rtol=1e-10, atol=1e-13)
    assert u[-1] == pytest.approx(uL, rel=1e-12) and phi[-1] == pytest.approx(phiL, rel=1e-12)


def test_wave_speeds_and_modes_are_coupled():
    c = CoupledRodModal.from_params(P)
    # the 2x2 wave problem: det(C - c^2 R) = 0 for both speeds; torsion-dominated wave slower
    for ci in c.c:
        assert abs(np.linalg.det(c.C - ci ** 2 * c.R)) < 1e-9 * np.linalg.det(c.C)
    np.testing.assert_allclose(c.V.T @ c.R @ c.V, np.eye(2), atol=1e-12)
    assert c.c[0] == pytest.approx(1308.42, rel=1e-4) and c.c[1] == pytest.approx(4185.42, rel=1e-4)


def test_first_frequencies_fem_vs_closed_form(cf):
    w_cf = cf._omega[:6]
    w_fem = FEMLC(P, n_el=40).natural_frequencies(6)
    np.testing.assert_allclose(w_fem, w_cf, rtol=1e-5)
    assert np.all(w_fem >= w_cf * (1 - 1e-12))          # consistent-mass FE: upper bounds
    # first mode near the twist-released rod with end mass: beta tan(beta) = rho L / M
    from scipy.optimize import brentq
    beta = brentq(lambda b: b * np.tan(b) - P.rho * P.L / P.M, 1e-6, 1.0)
    w_rel = beta * np.sqrt(P.EA_released / P.rho) / P.L
    assert w_cf[0] == pytest.approx(13.22466, rel=1e-6)
    # the twist that follows the stretch (phi' ~ -Q_bc/Q_d u') carries rotary inertia
    # I_p (Q_bc/Q_d)^2 ~ 9 kg/m per unit u_dot^2, more than rho: the first mode is 0.83 % below
    # the quasi-static (J_m -> 0) value, which would put the beat period ~6 % off
    assert 5e-3 < 1 - w_cf[0] / w_rel < 1.2e-2


def test_mesh_convergence_of_frequencies(cf):
    """Quadratic elements: frequency error O(h^4)."""
    w_ref = cf._omega[2]
    err = [FEMLC(P, n_el=n).natural_frequencies(3)[2] / w_ref - 1 for n in (4, 8, 16)]
    assert all(e > 0 for e in err)
    rates = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(rates > 3.5), rates


def test_mode_shapes_satisfy_the_boundary_conditions(cf):
    for w in cf._omega[:5]:
        x = np.array([0.0, P.L - 1e-4, P.L])
        u, phi = cf.mode_shape(w, x)
        assert abs(u[0]) < 1e-14 and abs(phi[0]) < 1e-14
        du, dphi = (u[2] - u[1]) / 1e-4, (phi[2] - phi[1]) / 1e-4
        Mt = P.Q_bc * du + P.Q_d * dphi
        N = P.Q_a * du + P.Q_bc * dphi
        scale = P.Q_bc * abs(du) + P.Q_d * abs(dphi)
        assert abs(Mt) < 1e-3 * scale                    # free end twist
        assert N == pytest.approx(P.M * w ** 2 * u[2], rel=1e-3)


def test_modal_truncation_converges(cf):
    t = np.linspace(0.0, 4.0, 401)
    u20, p20 = cf.response(t, A0, OMEGA, n_modes=20, start="sheave")
    u60, p60 = cf.response(t, A0, OMEGA, n_modes=60, start="sheave")
    assert np.abs(u20 - u60).max() < 1e-6 * np.abs(u60).max()
    assert np.abs(p20 - p60).max() < 1e-4 * np.abs(p60).max()
    assert u60[0] == 0.0 and p60[0] == 0.0


@pytest.mark.parametrize("start", ["sheave", "rest"])
def test_femlc_time_response_matches_modal_solution(cf, start):
    """Newmark average acceleration: second order in h; agrees with the closed form."""
    T = 3.0
    errs = []
    for h in (2e-3, 1e-3):
        r = FEMLC(P, n_el=20).simulate(A0, OMEGA, T, h, start=start, output_every=int(round(0.01 / h)))
        u, phi = cf.response(r.t, A0, OMEGA, n_modes=60, start=start)
        errs.append(np.abs(r.u_end - u).max() / np.abs(u).max())
        if start == "sheave":
            assert np.abs(r.phi_end - phi).max() < 2e-3 * np.abs(phi).max()
        else:
            assert np.abs(r.phi_end - phi).max() < 2e-2 * np.abs(phi).max()
    assert errs[1] < 2e-3
    if start == "sheave":
        assert errs[0] / errs[1] > 3.5                   # order 2


def test_femlc_beat_period():
    """Undamped forced response near resonance: the end displacement's envelope minima recur
    with the beat period 2 pi / |omega - omega_1|."""
    fem = FEMLC(P, n_el=6)
    w1 = fem.natural_frequencies(1)[0]
    Tb = 2 * np.pi / abs(OMEGA - w1)
    r = fem.simulate(A0, OMEGA, 3.5 * Tb - (3.5 * Tb) % 1e-3, 1e-3, start="sheave")
    u = r.u_end
    # cycle peaks of |u| and the times where their envelope is smallest
    from scipy.signal import find_peaks
    ip, _ = find_peaks(np.abs(u), distance=int(0.4 * np.pi / OMEGA / 1e-3))
    env_t, env = r.t[ip], np.abs(u)[ip]
    mins = [env_t[i] for i in range(1, env.size - 1) if env[i] < env[i - 1] and env[i] < env[i + 1]
            and env[i] < 0.5 * env.max()]
    assert len(mins) >= 2
    assert np.mean(np.diff(mins)) == pytest.approx(Tb, rel=0.05)


def test_bad_arguments():
    with pytest.raises(ValueError):
        FEMLC(P, 2).simulate(start="moving")
    with pytest.raises(ValueError):
        FEMLC(P, 2).simulate(t_end=1.0, h=0.3)


def test_green_prestressed_tangent():
    """Green strain: tension T = lam N0 with N0 = EA_released (lam^2 - 1)/2 at the mean static
    tension; the tangent stiffens omega_1 by ~1.5 eps0 (0.16 %)."""
    cg, lam0 = green_prestressed(P)
    T = P.M * P.g + 0.5 * P.rho * P.g * P.L
    assert lam0 * P.EA_released * 0.5 * (lam0 ** 2 - 1) == pytest.approx(T, rel=1e-12)
    eps0 = lam0 - 1
    assert eps0 == pytest.approx(P.static_end()[0] / P.L, rel=3e-3)   # Green stretches 0.17 % less
    w_g = cg.natural_frequencies(100.0)[0]
    w_l = CoupledRodModal.from_params(P).natural_frequencies(100.0)[0]
    assert w_g / w_l - 1 == pytest.approx(1.5 * eps0, rel=0.1)
