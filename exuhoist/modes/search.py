"""Natural frequencies of the frozen hoist: which modes are searched, and where.

The n lowest modes, every mode up to f_max by overlapping shift-invert windows (spectral
slicing, checked for gaps), and windows around estimates of the longitudinal modes beyond
(rope + end mass, Eq. beta tan beta = rho l / M; fixed-free quarter-wave branches of the
balance rope). The U-loop's pendulum and string modes are dense (~90 per Hz: 0.02 Hz
upwards), so the longitudinal modes sit among hundreds of them.
"""
from __future__ import annotations

import numpy as np

from ..errors import ScenarioError
from .classify import (CLASSES, FAMILY_GAP, FAMILY_GAP_DEFAULT, FAMILY_SHARE, EnergySplit,
                       classify, families)
from .eigen import ReducedPencil, null_space_basis
from .freeze import frozen_scenario, trip_state
from .linear import ENDS, constraint_matrix, linear_system
from .result import Modes

__all__ = ["rope_end_mass_roots", "natural_frequencies"]


def rope_end_mass_roots(mass_ratio, n):
    """First n roots beta of beta tan(beta) = mass_ratio: longitudinal modes u ~ sin(beta x / l)
    of the continuum rope of MODEL.md s.3 (x down from the sheave, u = 0 there) with the end
    mass M: EA u'(l) = M omega^2 u(l); omega = beta c / l, c = sqrt(EA / rho), ratio rho l / M.
    Used to place search windows (module docstring), not as a result;
    analysis.end_mass_rope_roots.

    Parameters
    ----------
    mass_ratio : float
        rho l / M, the rope's mass over the end mass.
    n : int
        Number of roots.

    Returns
    -------
    numpy.ndarray
        Shape (n,): beta_1 < beta_2 < ... (beta_j in ((j - 1) pi, (j - 1/2) pi)).
    """
    from ..results.analysis import end_mass_rope_roots
    return end_mass_rope_roots(float(mass_ratio), int(n))



def _estimates(system, split, cls, count):
    """Rough circular frequencies [rad/s] where the first ``count`` modes of a class should lie
    (to place shift-invert windows): rope + end mass (conveyance + static balance-rope load / g)
    for the hoisting ropes (rope_end_mass_roots); fixed-free branches of the balance rope at the
    axial wave speed, (2j - 1) c / (4 L_branch), for its longitudinal modes."""
    sc = system.scenario
    if cls in ("hoisting_left", "hoisting_right"):
        k = 0 if cls == "hoisting_left" else 1
        hr, cv = sc.hoisting_ropes, sc.conveyances
        Qa, rho, M, l = ((hr.Q_a_left, hr.rho_left, cv.M_left, sc.trip.l_left_0) if k == 0 else
                         (hr.Q_a_right, hr.rho_right, cv.M_right, sc.trip.l_right_0))
        branch = _branches(sc)[k]
        M = M + sc.balance_rope.rho * branch
        beta = rope_end_mass_roots(rho * l / M, count)
        return beta * np.sqrt(Qa / rho) / l
    c = split.wave_speeds[split.i_axial]
    if not np.isfinite(c):
        c = np.sqrt(sc.balance_rope.Q_a / sc.balance_rope.rho)
    w = [(2 * j - 1) * np.pi * c / (2.0 * L) for L in _branches(sc) for j in range(1, count + 1)]
    return np.sort(np.array(w))[:max(count, 2)]


def _branches(sc):
    """Lengths of the left and right balance-rope branches (attachment to the loop's lowest
    point, s_loop = (l_B - H) / 2)."""
    s_loop = 0.5 * (sc.balance_rope.length - sc.geometry.H)
    return s_loop, sc.balance_rope.length - s_loop



class _Pool:
    """Eigenpairs collected from several windows, without duplicates (a pair is a duplicate
    if its eigenvalue agrees to 1e-6 and its vector is M-parallel to one already kept), with
    their energy shares."""

    def __init__(self, Mr, split, T):
        self.Mr, self.split, self.T = Mr, split, T
        self.lam, self.Z = np.zeros(0), None
        self.pot = np.zeros((len(CLASSES), 0))
        self.kin, self.rigid = None, np.zeros(0, bool)

    def add(self, lam, Z):
        """Add a window; returns the potential shares (5, k) of the window's modes."""
        pot, kin, rigid, _ = self.split(self.T @ Z, lam)
        keep = []
        for j in range(lam.size):
            close = np.flatnonzero(np.abs(self.lam - lam[j]) <= 1e-6 * max(abs(lam[j]), 1.0))
            if close.size and np.max(np.abs(Z[:, j] @ (self.Mr @ self.Z[:, close]))) > 0.5:
                continue
            keep.append(j)
        if keep:
            self.lam = np.concatenate([self.lam, lam[keep]])
            self.Z = Z[:, keep] if self.Z is None else np.hstack([self.Z, Z[:, keep]])
            self.pot = np.hstack([self.pot, pot[:, keep]])
            self.rigid = np.concatenate([self.rigid, rigid[keep]])
            kk = {k: v[keep] for k, v in kin.items()}
            self.kin = kk if self.kin is None else {k: np.concatenate([self.kin[k], kk[k]])
                                                    for k in kk}
        return pot

    def families(self, ci):
        """[(omega^2 of the family, S)] of class index ci among the modes so far."""
        o = np.argsort(self.lam)
        f = np.sqrt(np.maximum(self.lam[o], 0.0))
        gap = FAMILY_GAP.get(CLASSES[ci], FAMILY_GAP_DEFAULT)
        return [(fam[0] ** 2, fam[1]) for fam in families(f, self.pot[ci, o], gap=gap)]

    def result(self):
        o = np.argsort(self.lam)
        return (self.lam[o], self.Z[:, o], self.pot[:, o], {k: v[o] for k, v in self.kin.items()},
                self.rigid[o])


def _check_options(n, f_max, find, ends, conveyances):
    """ScenarioError / ValueError for options natural_frequencies does not take."""
    if isinstance(n, bool) or not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ScenarioError(f"n = {n!r}: the number of modes must be a positive integer")
    if f_max is not None and not (np.isfinite(f_max) and f_max > 0):
        raise ScenarioError(f"f_max = {f_max!r}: must be a positive frequency in Hz")
    unknown = [c for c in find if c not in CLASSES]
    if unknown:
        raise ValueError(f"find: unknown classes {unknown}; allowed are {', '.join(CLASSES)}")
    if ends not in ENDS:
        raise ValueError(f"ends = {ends!r}: allowed values are {', '.join(map(repr, ENDS))}")
    if conveyances not in ("free", "fixed"):
        raise ValueError(f"conveyances = {conveyances!r}: allowed values are 'free', 'fixed'")


def _sweep(eig, pool, n, f_max, slice_size):
    """The n lowest modes (sigma just below zero: K0 may be singular, e.g. the free spin), then
    overlapping slices of ``slice_size`` modes up to f_max [Hz], into ``pool``. Returns the
    eigenvalue intervals known completely: [(-inf, top)]."""
    lam_max = (2 * np.pi * f_max) ** 2 if f_max is not None else -np.inf
    sigma = -1e-4
    lw, Zw = eig.window(sigma, max(n, 2) if f_max is None else max(n, slice_size))
    pool.add(lw, Zw)
    top = float(lw.max())
    covered = [(-np.inf, top)]
    while top < lam_max:
        step = max(top - sigma, 1e-6)
        s_new = top + 0.7 * step
        for _ in range(20):
            lw, Zw = eig.window(s_new, slice_size)
            if lw.min() <= top * (1 + 1e-9):     # overlaps the known range: no gap
                break
            s_new = 0.5 * (s_new + top)          # possible gap: move the window down
        else:
            raise RuntimeError("spectral slicing could not close a gap")
        pool.add(lw, Zw)
        sigma, top = s_new, max(top, float(lw.max()))
        covered[0] = (-np.inf, top)
    return covered


def natural_frequencies(scenario, t=None, H=None, n=120, f_max=None, backend="exudyn",
                        ends="auto", conveyances="free",
                        find=("hoisting_left", "hoisting_right", "balance_longitudinal"),
                        n_find=2, static=None, keep_shapes=True, window=40, max_window=320,
                        slice_size=120):
    """Natural frequencies and mode shapes of the hoist frozen at trip time t or at attachment
    height difference H (default t = 0), linearised about its static state (linear.py).

    n: at least the n lowest modes; f_max [Hz]: also every mode up to f_max (spectral slicing:
    overlapping shift-invert windows of ``slice_size`` modes, checked for gaps); find, n_find:
    make sure the first n_find families (``Modes.families``) of these classes are found, by
    windows of ``window`` modes (widened up to ``max_window``) around estimates of where they
    lie beyond the sweep (hoisting ropes: rope + end mass; balance rope: fixed-free branches);
    backend 'numpy' | 'exudyn'; ends 'auto' | 'free' | 'stuck' (RBRSD: free or fixed twist);
    conveyances 'free' | 'fixed'; static: a StaticSolution of the FROZEN scenario to reuse
    (frozen_scenario(scenario, trip_state(...))).

    Parameters
    ----------
    scenario : Scenario
        The hoist and its trip.
    t : float, default None
        Trip time [s] (t and H None: t = 0).
    H : float, default None
        Attachment height difference [m], instead of t.
    n : int, default 120
        At least the n lowest modes.
    f_max : float, default None
        Also every mode up to f_max [Hz] (spectral slicing); None: only the n lowest.
    backend : str, default "exudyn"
        "exudyn" (the plugin) or "numpy" (the reference).
    ends : {'auto', 'free', 'stuck'}, default 'auto'
        The RBRSD end twists (constraint_matrix).
    conveyances : {'free', 'fixed'}, default 'free'
        Whether the conveyances are held.
    find : sequence of str, default ("hoisting_left", "hoisting_right", "balance_longitudinal")
        Classes (CLASSES) whose first n_find families are searched for beyond the sweep.
    n_find : int, default 2
        How many families of each class in ``find``.
    static : StaticSolution, default None
        The frozen scenario's static state from the same backend (None: solved here).
    keep_shapes : bool, default True
        Keep the mode shapes and the LinearSystem in the result.
    window : int, default 40
        Modes per search window around an estimate (doubled up to ``max_window``).
    max_window : int, default 320
        The widest search window.
    slice_size : int, default 120
        Modes per window of the spectral slicing up to f_max.

    Returns
    -------
    Modes
        Frequencies [Hz] sorted, shapes, energy classes and shares, the state and info.

    Raises
    ------
    ScenarioError
        A bad n, f_max, or a t / H outside the trip.
    ValueError
        An unknown class in ``find``, a bad ``ends`` or ``conveyances``.
    NotBuiltError
        For several balance ropes (linear_system).
    RuntimeError
        When the spectral slicing cannot close a gap.
    """
    import time
    t0 = time.perf_counter()
    if t is None and H is None:
        t = 0.0
    _check_options(n, f_max, find, ends, conveyances)
    state = trip_state(scenario, t=t, H=H)
    frozen = frozen_scenario(scenario, state)
    system = linear_system(frozen, static, backend)
    t_sys = time.perf_counter() - t0
    G, used = constraint_matrix(system, ends, conveyances)
    T = null_space_basis(G)
    eig = ReducedPencil(system.K, system.M, T)
    split = EnergySplit(system)
    pool = _Pool(eig.Mr, split, T)
    covered = _sweep(eig, pool, n, f_max, slice_size)   # every mode in these intervals is known
    for c in find:
        ci = CLASSES.index(c)
        for w_est in _estimates(system, split, c, n_find):
            fam = pool.families(ci)
            if len(fam) >= n_find and w_est ** 2 > fam[n_find - 1][0]:
                break
            if any(lo <= w_est ** 2 <= hi for lo, hi in covered):
                continue
            k = window
            while k <= max_window:
                lw, Zw = eig.window(w_est ** 2, k)
                shares_w = pool.add(lw, Zw)
                covered.append((float(lw.min()), float(lw.max())))
                if np.sum(shares_w[ci]) >= FAMILY_SHARE:
                    break
                k *= 2
    lam, Z, pot, kin, rigid = pool.result()
    X = T @ Z
    cls, plane = classify(pot, kin, rigid)
    freqs = np.sqrt(np.maximum(lam, 0.0)) / (2.0 * np.pi)
    info = {"n_dof": int(system.n), "n_reduced": int(T.shape[1]), "eigsh_calls": int(eig.calls),
            "wall_time": time.perf_counter() - t0, "system_time": t_sys,
            "complete_up_to_Hz": float(np.sqrt(max(covered[0][1], 0.0)) / (2 * np.pi)),
            "axial_wave_speed": float(split.wave_speeds[split.i_axial]),
            "torsional_wave_speed": float(split.wave_speeds[1 - split.i_axial]),
            "lowest_eigenvalue": float(lam[0])}
    return Modes(frequencies=freqs, shapes=X if keep_shapes else None,
                 classes=np.array([CLASSES[i] for i in cls]), plane=plane, potential=pot,
                 kinetic=kin, state=state, scenario=frozen, ends=used, conveyances=conveyances,
                 backend=backend, system=system if keep_shapes else None, info=info)

