"""Exudyn hoisting rope + conveyance (plugin/hoisting_rope.py, plugin/conveyance.py) against
independent truths: the closed-form frequency equation of a rod with end mass, the static
stretch, the NumPy reference matrices (exuhoist.reference.rod3) and a scipy solve_ivp
integration of the reference equations."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import exudyn as exu  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.conveyance import add_conveyance  # noqa: E402
from exuhoist.plugin.hoisting_rope import (VariableLengthRod, add_hoisting_rope,  # noqa: E402
                                           rope_coordinates, static_stretch, top_tension)
from exuhoist.reference.rod3 import HoistingRope  # noqa: E402

QA, RHO, MC, G = 1.097e8, 6.42, 1.0e4, 9.81


def _settings(h, t_end, rtol=1e-8, atol=1e-6, rho_inf=0.8):
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = int(round(t_end / h))
    ti.endTime = t_end
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.newton.relativeTolerance = rtol
    ti.newton.absoluteTolerance = atol
    ti.verboseMode = 0
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h
    return ss


def _system(length_function, zeta=0.0, excitation=None, n=10, initial_w="static"):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, MC, G)
    rope = add_hoisting_rope(mbs, QA, RHO, zeta, n, length_function, G, top_excitation=excitation,
                             conveyance=conv, initial_w=initial_w)
    sens = mbs.AddSensor(eii.SensorNode(nodeNumber=conv.node, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, conv, rope, sens


def _exact_frequency(l, k):
    """k-th root of beta l tan(beta l) = rho l / M (fixed top, end mass), in Hz."""
    r = RHO * l / MC
    bl = brentq(lambda x: x * np.tan(x) - r, (k - 1) * np.pi + 1e-12, (k - 0.5) * np.pi - 1e-12)
    return bl / l * np.sqrt(QA / RHO) / (2 * np.pi)


@pytest.mark.parametrize("l", [10.0, 100.0, 500.0, 910.0])
def test_fixed_length_frequencies(l):
    SC, mbs, conv, rope, sens = _system(lambda t: (l, 0.0, 0.0))
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    f, _ = mbs.ComputeODE2Eigenvalues(ss, convert2Frequencies=True)
    # measured: mode 1 rel. error <= 2e-8, mode 2 <= 8.4e-6 (10 quadratic elements)
    assert abs(f[0] / _exact_frequency(l, 1) - 1) < 1e-6
    assert abs(f[1] / _exact_frequency(l, 2) - 1) < 2e-5


def test_free_vibration_frequency_50m():
    """Independent of the eigen solver: zero crossings of a free vibration (released from the
    static stretch of g + 1 m/s^2), h = 1 ms."""
    l = 50.0
    n = 10
    w0 = static_stretch(n, l, RHO, QA, MC, G + 1.0)
    SC, mbs, conv, rope, sens = _system(lambda t: (l, 0.0, 0.0), initial_w=w0)
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, _settings(1e-3, 3.0, 1e-10, 1e-10, 1.0))
    d = mbs.GetSensorStoredData(sens)
    t, y = d[:, 0], d[:, 1] - static_stretch(n, l, RHO, QA, MC, G)[-1]
    i = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    f_sim = (len(tc) - 1) / (tc[-1] - tc[0])
    assert abs(f_sim / _exact_frequency(l, 1) - 1) < 1e-4


@pytest.mark.parametrize("damping_rate", ["material", "spatial"])
def test_rod_matrices_vs_reference(damping_rate):
    n, zeta = 10, 2e-3
    plug = VariableLengthRod(QA, RHO, zeta, n, G, MC, damping_rate)
    ref = HoistingRope(QA, RHO, zeta, n, G, end_mass=MC, damping_rate=damping_rate)
    base_p, base_r = plug.matrices(300.0, 0.0, 0.0), ref.matrices(300.0, 0.0, 0.0)
    for l, v, a in [(10.0, 0.0, 0.0), (224.0, 6.0, 0.75), (50.0, -6.0, -0.75), (910.0, 3.0, 0.3),
                    (300.0, 6.0, -0.75)]:
        P, R = plug.matrices(l, v, a), ref.matrices(l, v, a)
        for A, B in zip(P, R):
            assert np.allclose(A, B, rtol=1e-12, atol=1e-12 * np.abs(B).max())
        if l == 300.0:     # the transport (v, a) parts alone, which are small next to Q_a/l K0
            for A, B, A0, B0 in zip(P, R, base_p, base_r):
                dB = B - B0
                assert np.allclose(A - A0, dB, rtol=1e-9, atol=1e-9 * max(np.abs(dB).max(), 1e-300))


def test_static_solve_and_conveyance_load():
    l = 300.0
    SC, mbs, conv, rope, sens = _system(lambda t: (l, 0.0, 0.0), initial_w=None)
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.staticSolver.verboseMode = 0
    ss.solution.file.write = False
    assert mbs.SolveStatic(ss)
    assert np.allclose(rope_coordinates(mbs, rope), static_stretch(10, l, RHO, QA, MC, G),
                       rtol=1e-9, atol=1e-14)
    assert np.isclose(top_tension(mbs, rope), (MC + RHO * l) * G, rtol=1e-10)


def test_top_excitation_prescribed():
    l, A, om = 50.0, 0.01, 2 * np.pi * 1.8
    exc = lambda t: (A * np.sin(om * t), A * om * np.cos(om * t), -A * om**2 * np.sin(om * t))  # noqa
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, MC, G)
    rope = add_hoisting_rope(mbs, QA, RHO, 0.0, 10, lambda t: (l, 0.0, 0.0), G, exc, conv,
                             initial_w_t=np.r_[A * om, np.zeros(20)])
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=rope.node, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, _settings(0.005, 1.0))
    d = mbs.GetSensorStoredData(s)
    assert np.allclose(d[:, 1], A * np.sin(om * d[:, 0]), atol=1e-9)


def _reference_run(length_function, excitation, t_eval, zeta, rtol=1e-10, atol=1e-13):
    """scipy solve_ivp of the reference's reduced equations (free dofs 1..2n, end mass M_C)."""
    ref = HoistingRope(QA, RHO, zeta, 10, G, end_mass=MC)
    q0 = ref.static_displacement(length_function(0.0)[0], excitation(0.0)[0])
    nf = ref.ndof - 1

    def rhs(t, y):
        M, C, K, F = ref.constrained(*length_function(t), *excitation(t))
        return np.concatenate([y[nf:], np.linalg.solve(M, F - C @ y[nf:] - K @ y[:nf])])

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.concatenate([q0[1:], np.zeros(nf)]),
                    method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    assert sol.success
    return sol.y[nf - 1]


def test_variable_length_vs_reference_solve_ivp():
    """Trip start: 8 s at a = 0.75 m/s^2 from rest, l 200 -> 224 m, from the static state
    (the acceleration jumps at t = 0). Generalized-alpha (rho_inf 0.8, h = 2 ms) vs DOP853.
    Measured: max |difference| 2.5e-4 of the q_C range (h = 1 ms: 6e-5)."""
    l0, a, T, zeta = 200.0, 0.75, 8.0, 1e-3
    lf = lambda t: (l0 + 0.5 * a * t * t, a * t, a)  # noqa: E731
    SC, mbs, conv, rope, sens = _system(lf, zeta)
    h = 2e-3
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, _settings(h, T))
    d = mbs.GetSensorStoredData(sens)
    q_ref = _reference_run(lf, lambda t: (0.0, 0.0, 0.0), d[:, 0], zeta)
    rng = np.ptp(q_ref)
    assert rng > 0.04                                # dynamic response, not just static
    assert np.max(np.abs(d[:, 1] - q_ref)) < 0.01 * rng
    assert np.max(np.abs(d[:, 1] - q_ref)) < 1e-3 * rng


@pytest.mark.slow
def test_variable_length_with_excitation_vs_reference():
    """Rope shortening at 6 m/s with a smooth sheave excitation e = A0 sin^3(omega t) (zero
    initial velocity and acceleration, so Exudyn's initial accelerations are consistent)."""
    l0, v, T, zeta, A0, om = 120.0, -6.0, 1.5, 1e-3, 0.01, 2 * np.pi * 1.8
    lf = lambda t: (l0 + v * t, v, 0.0)  # noqa: E731

    def exc(t):
        s, c = np.sin(om * t), np.cos(om * t)
        return A0 * s**3, 3 * A0 * om * s * s * c, 3 * A0 * om**2 * (2 * s * c * c - s**3)

    SC, mbs, conv, rope, sens = _system(lf, zeta, excitation=exc)
    h = 1e-3
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, _settings(h, T))
    d = mbs.GetSensorStoredData(sens)
    q_ref = _reference_run(lf, exc, d[:, 0], zeta, rtol=1e-8, atol=1e-11)
    rng = np.ptp(q_ref)
    assert np.max(np.abs(d[:, 1] - q_ref)) < 0.01 * rng


def test_slowly_lengthening_rope_quasistatic():
    """50 -> 100 m over 10 s (smooth): q_C follows the static stretch of the current length."""
    l0, dl, T = 50.0, 50.0, 10.0

    def lf(t):
        s = min(t / T, 1.0)
        on = t < T
        return (l0 + dl * (0.5 - 0.5 * np.cos(np.pi * s)),
                dl * 0.5 * np.pi / T * np.sin(np.pi * s) if on else 0.0,
                dl * 0.5 * (np.pi / T) ** 2 * np.cos(np.pi * s) if on else 0.0)

    SC, mbs, conv, rope, sens = _system(lf, zeta=0.02)
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, _settings(0.01, T + 2.0, 1e-6, 1e-4))
    d = mbs.GetSensorStoredData(sens)
    for tk in (0.25 * T, 0.5 * T, 0.75 * T, T + 2.0):
        k = np.argmin(np.abs(d[:, 0] - tk))
        l, _, a = lf(d[k, 0])
        # quasi-static: the transport acceleration reduces g to g - a
        q_qs = static_stretch(10, l, RHO, QA, MC, G - a)[-1]
        assert np.isclose(d[k, 1], q_qs, rtol=0.01)
