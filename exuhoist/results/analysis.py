"""Post-processing of stored runs: natural frequencies along the trip, resonance crossings,
envelopes, observation points, loop swing, time-frequency maps and a summary (MODEL.md s.8).

Works only from :class:`~exuhoist.results.solution.Solution` objects and scenarios (never from a
backend), so a stored ``.npz`` run can be analysed years later. Pure NumPy/SciPy, vectorised.

Units: SI. Circular frequencies ``omega`` are in rad/s; names starting with ``f_`` are in Hz.

Definitions (see the functions for details):

- *Static reference shape*: the balance rope's static equilibrium, taken from ``static=`` if
  given, else ``solution.static`` if the run stored it, else the first output frame
  ``r[0]`` (runs start from the static equilibrium).
- *Branches*: at each time the rope is split at its lowest node; nodes from the left end to it
  form the left branch, the rest the right branch.
- *Observation points*: a fixed height ``y_obs = Y_left_end(static) - output.observation_depth``
  (20 m below the left attachment's initial position); the left (right) point is where the left
  (right) branch crosses that height, found by linear interpolation between nodes by height
  (the rope material runs through the point; nodes are not followed). Lateral displacement =
  rope X, Z there minus the static shape's X, Z at the same height on the same branch.
- *Loop region*: rope points below ``y_top`` (default 0, the left attachment's initial height,
  i.e. within about (l_B - H)/2 = 33.6 m of the loop bottom). Their lateral displacement is
  dX = X - X_static(y), dZ = Z - Z_static(y) on the same branch at the same height y, taken
  only above the static bend (where the static branch is steeper than |d(X,Z)/dY| = 0.5,
  :func:`bend_top`; about 0.7 m above the lowest point in the paper case): at the nearly
  horizontal bottom of the U a few cm of vertical motion would read as decimetres to metres of
  fake lateral motion (the static X and, with mu > 0, Z change fastest there); the swinging
  bottom is represented by the branches just above it. :func:`lateral_extremes` reads the
  rope and its static shape every ``LOOP_SPACING`` (5 cm) of arc, on cubic splines through the
  nodes, so that its extremes belong to the rope's motion and not to where a mesh has its nodes
  (a loop-following or axially moving mesh puts them elsewhere than a fixed one). Option
  ``reference="loop"`` counts heights from the current lowest point (removes the loop's slow
  vertical drift). In plane: right = max over the region of dX (+X), left = min dX; out of
  plane: front = max dZ (+Z, towards a viewer of the X-Y plane with X right, Y up), back = min dZ.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model.contact import near_segment_pairs, segment_distances, segment_pairs
from ..model.mesh import loop_position_estimate
from ..model.trip import Trip

__all__ = [
    "end_mass_rope_roots", "rope_end_mass_omega", "hoisting_rope_omega",
    "balance_rope_branch_lengths", "branch_lengths", "balance_rope_omega", "excitation_omega",
    "resonance_crossings", "Campbell", "campbell",
    "moving_average", "highpass", "envelope", "resonance_time", "resonance_peak",
    "static_reference", "observation_height", "ObservationPoints", "observation_points",
    "LateralExtremes", "lateral_extremes", "LOOP_SPACING", "loop_displacements", "bend_top",
    "section_summary",
    "BranchClearance", "branch_clearance",
    "time_frequency", "dominant_frequency", "closest_times", "swing_window", "conveyance_reference",
    "summary", "format_summary", "load_summary", "min_slip_margin", "rbrsd_slip_fraction",
]


# -- natural frequencies ----------------------------------------------------------------------
def end_mass_rope_roots(alpha, n_modes=2, iterations=80):
    """Roots x_n of x tan x = alpha (alpha = rho l / M >= 0), n = 1..n_modes; shape (..., n_modes).

    Solved as x sin x - alpha cos x = 0 on [(n-1) pi, (n-1) pi + pi/2] (no poles there; one root
    each) by vectorised bisection, then two Newton steps. alpha -> 0: x1 -> sqrt(alpha);
    alpha -> inf: x_n -> (n - 1/2) pi.
    """
    a = np.asarray(alpha, float)[..., None]
    if np.any(a < 0) or not np.all(np.isfinite(a)):
        raise ValueError("alpha = rho l / M must be finite and >= 0")
    n = np.arange(n_modes, dtype=float)
    lo = np.broadcast_to(n * np.pi, a.shape[:-1] + (n_modes,)).copy()
    hi = lo + 0.5 * np.pi

    def f(x):
        return x * np.sin(x) - a * np.cos(x)

    flo = f(lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
    x = 0.5 * (lo + hi)
    for _ in range(2):
        d = np.sin(x) + x * np.cos(x) + a * np.sin(x)
        step = np.where(d != 0, f(x) / np.where(d != 0, d, 1.0), 0.0)
        xn = x - step
        x = np.where((xn > n * np.pi) & (xn < n * np.pi + 0.5 * np.pi), xn, x)
    return x


def rope_end_mass_omega(l, Q_a, rho, M, n_modes=2):
    """Longitudinal natural frequencies [rad/s] of a rope of length l fixed at the top with an
    end mass M: omega_n = x_n c / l, x_n tan x_n = rho l / M, c = sqrt(Q_a / rho).
    Shape (..., n_modes)."""
    l = np.asarray(l, float)
    if np.any(l <= 0):
        raise ValueError("rope length must be positive")
    c = np.sqrt(Q_a / rho)
    x = end_mass_rope_roots(rho * l / np.asarray(M, float), n_modes)
    return x * c / l[..., None]


def hoisting_rope_omega(scenario, t, n_modes=2, branch_mass=False, trip=None):
    """Hoisting-rope longitudinal frequencies along the trip [rad/s]: {"left", "right"} ->
    (nt, n_modes).

    Fixed top (sheave), the conveyance as end mass M_C. ``branch_mass=True`` adds the mass of the
    balance-rope branch hanging below the conveyance down to the (tension-free) loop,
    rho_B L_branch(t), as a rigid lumped mass (quasi-static: exact only well below the branch's
    own first frequency); by default the balance rope is neglected. ``trip``: the run's Trip
    (Solution.trip; default: the scenario's own)."""
    trip = Trip(scenario) if trip is None else trip
    hr, cv = scenario.hoisting_ropes, scenario.conveyances
    t = np.asarray(t, float)
    Ml, Mr = cv.M_left, cv.M_right
    if branch_mass:
        L_left, L_right = balance_rope_branch_lengths(scenario, t, trip)
        Ml = Ml + scenario.balance_rope.rho * L_left
        Mr = Mr + scenario.balance_rope.rho * L_right
    return {"left": rope_end_mass_omega(trip.l_left(t), hr.Q_a_left, hr.rho_left, Ml, n_modes),
            "right": rope_end_mass_omega(trip.l_right(t), hr.Q_a_right, hr.rho_right, Mr, n_modes)}


def balance_rope_branch_lengths(scenario, t, trip=None):
    """Material lengths (L_left, L_right) from each attachment to the loop's lowest point.

    The loop stays at a fixed height while the rope runs through it, so the left branch grows by
    the travel: L_left = (l_B - H)/2 + s(t), L_right = l_B - L_left (inextensible estimate)."""
    trip = Trip(scenario) if trip is None else trip
    L_left = loop_position_estimate(scenario) + trip.s(np.asarray(t, float))
    return L_left, scenario.balance_rope.length - L_left


def branch_lengths(solution):
    """Branch lengths (L_left, L_right) [m] of a run, each (nt,): polyline length of the stored
    rope from each end to its lowest node (to check :func:`balance_rope_branch_lengths`)."""
    r = np.asarray(solution.balance_rope.r, float)
    seg = np.linalg.norm(np.diff(r, axis=1), axis=2)
    cum = np.concatenate([np.zeros((r.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)
    i = np.argmin(r[:, :, 1], axis=1)
    L_left = cum[np.arange(r.shape[0]), i]
    return L_left, cum[:, -1] - L_left


def balance_rope_omega(scenario, t, n_modes=2, coupled=False, trip=None):
    """ESTIMATE of the balance rope's longitudinal frequencies along the trip [rad/s].

    Model: each branch is a uniform rod fixed at its attachment and free at the nearly
    tension-free loop: omega_n = (2n - 1) (pi/2) c / L_branch(t), c = sqrt(Q_a / rho), with the
    branch lengths of :func:`balance_rope_branch_lengths`. It neglects the conveyance motion at
    the top (rigid support), the loop's curvature, mass and small tension (a free end, so the two
    branches are uncoupled), elastic stretch, and the axial-torsional coupling unless
    ``coupled=True`` (then Q_a - (Q_b+Q_c)^2/(4 Q_d), the zero-twisting-moment stiffness, a lower
    bound). Returns {"left", "right"} -> (nt, n_modes).
    """
    br = scenario.balance_rope
    Qa = br.Q_a - (br.Q_b + br.Q_c) ** 2 / (4.0 * br.Q_d) if coupled else br.Q_a
    c = np.sqrt(Qa / br.rho)
    k = (2.0 * np.arange(1, n_modes + 1) - 1.0) * 0.5 * np.pi
    L_left, L_right = balance_rope_branch_lengths(scenario, t, trip)
    return {"left": k * c / np.asarray(L_left)[..., None],
            "right": k * c / np.asarray(L_right)[..., None]}


def excitation_omega(scenario, t, multiples=(1, 2), trip=None):
    """Excitation lines m k v(t) / R [rad/s] for each multiple m; shape (nt, len(multiples))."""
    trip = Trip(scenario) if trip is None else trip
    w = trip.excitation_frequency(np.asarray(t, float))
    return np.asarray(w)[..., None] * np.asarray(multiples, float)


def _rope_first_omega(scenario, rope, t, trip=None):
    kind, side = rope.split("+")[0].split("_")
    if kind == "hoisting":
        w = hoisting_rope_omega(scenario, t, 1, branch_mass=rope.endswith("+branch"), trip=trip)
        return w[side][..., 0]
    return balance_rope_omega(scenario, t, 1, trip=trip)[side][..., 0]


ROPES = ("hoisting_left", "hoisting_right", "hoisting_left+branch", "hoisting_right+branch",
         "balance_left", "balance_right")


def resonance_crossings(scenario, ropes=ROPES, multiples=(1, 2), t_end=None, n_grid=4001,
                        trip=None):
    """Times where an excitation line m k v / R meets a rope's first frequency.

    Ropes: "hoisting_left|right" (end mass M_C), "hoisting_left|right+branch" (M_C plus the
    hanging balance-rope branch, see :func:`hoisting_rope_omega`), "balance_left|right"
    (branch estimate of :func:`balance_rope_omega`).

    Sign changes of omega_1(t) - m k v(t)/R on a grid over [0, t_end] (default the trip),
    refined with Brent's method. Returns a list of dicts: rope, multiple, t [s], f [Hz],
    sorted by time. ``trip``: the run's Trip (Solution.trip; default: the scenario's own; t_end
    then defaults to the trip's duration).
    """
    if t_end is None:
        t_end = scenario.t_end if trip is None else trip.duration
    t_end = float(t_end)
    try:
        found = _crossings_cached(scenario, tuple(ropes), tuple(multiples), t_end, int(n_grid),
                                  trip)
    except TypeError:   # an unhashable scenario-like object
        found = _crossings(scenario, tuple(ropes), tuple(multiples), t_end, int(n_grid), trip)
    return [dict(c) for c in found]


@lru_cache(maxsize=64)
def _crossings_cached(scenario, ropes, multiples, t_end, n_grid, trip=None):
    return _crossings(scenario, ropes, multiples, t_end, n_grid, trip)


def _crossings(scenario, ropes, multiples, t_end, n_grid, trip=None):
    from scipy.optimize import brentq
    tg = np.linspace(0.0, t_end, n_grid)
    out = []
    for rope in ropes:
        for m in multiples:
            def d(t, rope=rope, m=m):
                return (_rope_first_omega(scenario, rope, t, trip)
                        - excitation_omega(scenario, t, (m,), trip)[..., 0])
            dg = d(tg)
            idx = np.nonzero(np.sign(dg[:-1]) * np.sign(dg[1:]) < 0)[0]
            for i in idx:
                tc = brentq(lambda x: float(d(np.array(x))), tg[i], tg[i + 1], xtol=1e-9)
                f = float(_rope_first_omega(scenario, rope, np.array(tc), trip)) / (2 * np.pi)
                out.append({"rope": rope, "multiple": int(m) if float(m).is_integer() else m,
                            "t": float(tc), "f": f})
    return tuple(sorted(out, key=lambda c: c["t"]))


@dataclass
class Campbell:
    """Rope frequencies and excitation lines along the trip, all in Hz (``f_*``)."""
    t: np.ndarray
    f_hoisting_left: np.ndarray     # (nt, n_modes)
    f_hoisting_right: np.ndarray
    f_hoisting_left_branch: np.ndarray   # with the balance-rope branch mass
    f_hoisting_right_branch: np.ndarray
    f_balance_left: np.ndarray      # estimate, see balance_rope_omega
    f_balance_right: np.ndarray
    f_excitation: np.ndarray        # (nt, len(multiples))
    multiples: tuple
    crossings: list


def campbell(scenario, t=None, n_modes=2, multiples=(1, 2), t_end=None, trip=None):
    """Data for a Campbell chart over the trip (default 0..scenario.t_end, or the given trip's
    duration, 1001 points); ``trip``: the run's Trip (default: the scenario's own)."""
    if t_end is None:
        t_end = scenario.t_end if trip is None else trip.duration
    t_end = float(t_end)
    t = np.linspace(0.0, t_end, 1001) if t is None else np.asarray(t, float)
    h = hoisting_rope_omega(scenario, t, n_modes, trip=trip)
    hb = hoisting_rope_omega(scenario, t, n_modes, branch_mass=True, trip=trip)
    b = balance_rope_omega(scenario, t, n_modes, trip=trip)
    tw = 2 * np.pi
    return Campbell(t, h["left"] / tw, h["right"] / tw, hb["left"] / tw, hb["right"] / tw,
                    b["left"] / tw, b["right"] / tw,
                    excitation_omega(scenario, t, multiples, trip) / tw, tuple(multiples),
                    resonance_crossings(scenario, multiples=multiples, t_end=t_end, trip=trip))


# -- signals ----------------------------------------------------------------------------------
def _dt(t):
    t = np.asarray(t, float)
    if t.size < 2:
        raise ValueError("need at least two samples")
    return float(np.median(np.diff(t)))


def _uniform(t, x):
    """(t, x) on a uniform grid (linear resampling if the samples are not uniform; NaNs bridged)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    ok = np.isfinite(x)
    if not ok.all():
        if ok.sum() < 2:
            return t, np.zeros_like(x)
        x = np.interp(t, t[ok], x[ok])
    dt = _dt(t)
    if np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9):
        return t, x
    tu = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    return tu, np.interp(tu, t, x)


def moving_average(t, x, window):
    """Centred moving average over ``window`` seconds; near the ends a local straight-line fit
    (Savitzky-Golay, order 1), so a linear drift is removed exactly everywhere."""
    from scipy.signal import savgol_filter
    x = np.asarray(x, float)
    n = max(1, int(round(window / _dt(t))))
    n = min(n + (n % 2 == 0), x.shape[0] - (x.shape[0] % 2 == 0))
    if n < 3:
        return x.copy()
    return savgol_filter(x, n, 1, axis=0, mode="interp")


def highpass(t, x, period=8.0, order=4):
    """Zero-phase Butterworth high-pass (``order`` poles, forward and backward) with cutoff
    1/``period`` Hz, after removing a straight-line fit (even padding of 3 periods): removes
    the slow quasi-static part (rope stretch changing along the trip) and keeps the vibration
    (>= 0.38 Hz passes with < 0.1 % loss at the default 8 s). 1-D, uniform samples."""
    from scipy.signal import butter, sosfiltfilt
    t, x = np.asarray(t, float), np.asarray(x, float)
    if x.shape[0] < 4:
        return x - x.mean()
    x = x - np.polyval(np.polyfit(t - t[0], x, 1), t - t[0])
    dt = _dt(t)
    wn = 2.0 * dt / period                      # cutoff / Nyquist
    if not 0 < wn < 1:
        return x
    sos = butter(order, wn, btype="highpass", output="sos")
    pad = int(min(x.shape[0] - 1, round(3 * period / dt)))
    return sosfiltfilt(sos, x, padtype="even", padlen=pad)


def envelope(t, x, detrend=8.0, smooth=1.0, method="hilbert"):
    """Amplitude envelope of the oscillating part of x(t).

    The slow part is removed first by :func:`highpass` with cutoff 1/``detrend`` Hz (None: only
    the mean); then the envelope is |hilbert(x)| (``method="hilbert"``) or the moving max of |x|
    over ``smooth`` s (``"max"``). ``smooth`` (s): a final moving average of the Hilbert
    envelope (None: none)."""
    from scipy.signal import hilbert
    from scipy.ndimage import maximum_filter1d
    t, x = _uniform(t, x)
    osc = x - np.mean(x) if detrend is None else highpass(t, x, detrend)
    if method == "max":
        n = max(1, int(round((smooth or 1.0) / _dt(t))))
        return maximum_filter1d(np.abs(osc), size=n, mode="nearest")
    if method != "hilbert":
        raise ValueError(f"method = {method!r}: allowed 'hilbert', 'max'")
    env = np.abs(hilbert(osc))
    return env if smooth is None else moving_average(t, env, smooth)


def resonance_time(t, x, window=None, detrend=8.0, smooth=1.0):
    """(time [s], envelope value) of the envelope's peak, optionally within ``window = (t0, t1)``.

    The first and last detrend/2 + smooth seconds of the record (where the high-pass and the
    Hilbert transform have edge effects of up to ~5 %) are not searched unless nothing else is
    left."""
    tu, env, i, _ = _envelope_peak(t, x, window, detrend, smooth)
    return float(tu[i]), float(env[i])


def _envelope_peak(t, x, window, detrend, smooth):
    """(uniform times, envelope, index of its peak in the searched samples, (first, last)
    searched index) of resonance_time."""
    t = np.asarray(t, float)
    tu, _ = _uniform(t, x)
    env = envelope(t, x, detrend=detrend, smooth=smooth)
    sel = np.ones(tu.size, bool) if window is None else (tu >= window[0]) & (tu <= window[1])
    edge = 0.5 * (detrend or 0.0) + (smooth or 0.0)
    inner = sel & (tu >= tu[0] + edge) & (tu <= tu[-1] - edge)
    if inner.any():
        sel = inner
    if not sel.any():
        sel[:] = True
    idx = np.flatnonzero(sel)
    i = idx[np.argmax(env[sel])]
    return tu, env, int(i), (int(idx[0]), int(idx[-1]))


def resonance_peak(t, x, window=None, detrend=8.0, smooth=1.0):
    """resonance_time, with a peak on the edge of the searched samples reported as none.

    An envelope that is largest at the first or the last searched sample (a run shorter than
    the cruise phase, a window's end) has no peak inside the window: the time is NaN and the
    note says where the largest value was.

    Parameters
    ----------
    t, x : array_like
        Times [s] and the signal.
    window : (float, float), default None
        The searched times [s] (None: the whole record).
    detrend, smooth : float
        As resonance_time.

    Returns
    -------
    (float, float, str)
        Time [s] and envelope value of the peak (NaN, NaN at an edge), and the note ("" for a
        peak inside the window).
    """
    tu, env, i, (first, last) = _envelope_peak(t, x, window, detrend, smooth)
    if i not in (first, last):
        return float(tu[i]), float(env[i]), ""
    where = "start" if i == first else "end"
    run_end = " (the run's first output)" if i == 0 else \
        " (the run's last output)" if i == tu.size - 1 else ""
    return float("nan"), float("nan"), (
        f"no resonance peak inside the searched window {tu[first]:.6g}-{tu[last]:.6g} s: the "
        f"envelope is largest at its {where}, t = {tu[i]:.6g} s{run_end}")


def time_frequency(t, x, window=20.0, overlap=0.9, fmax=2.0, nfft=None):
    """Spectrogram (Hann window of ``window`` s, linear detrend per segment): f [Hz] (nf,),
    segment centre times tc [s] (nseg,), single-sided amplitude A (nf, nseg) in x's units
    (a sinusoid of amplitude a shows about a at its frequency). Rows above ``fmax`` dropped."""
    from scipy.signal import spectrogram
    t, x = _uniform(t, x)
    dt = _dt(t)
    nper = int(min(max(8, round(window / dt)), x.size))
    nover = min(nper - 1, int(round(overlap * nper)))
    nfft = nfft or max(nper, 1 << int(np.ceil(np.log2(8 * nper))))
    f, tc, S = spectrogram(x, fs=1.0 / dt, window="hann", nperseg=nper, noverlap=nover,
                           nfft=nfft, detrend="linear", scaling="spectrum", mode="magnitude")
    keep = f <= fmax
    return f[keep], tc + t[0], 2.0 * S[keep]


def dominant_frequency(t, x, t0=None, t1=None, fmin=0.05, fmax=2.0):
    """Frequency [Hz] of the largest spectral peak of x in [t0, t1] within [fmin, fmax].

    Linear detrend, Hann window, 16x zero padding, parabolic peak interpolation (error well
    below the resolution 1/(t1 - t0)). A peak is a local maximum of the spectrum: the slope of
    content below fmin (a slow drift) at the band edge does not count (NaN if there is none)."""
    t, x = _uniform(t, x)
    sel = np.ones(t.size, bool)
    if t0 is not None:
        sel &= t >= t0
    if t1 is not None:
        sel &= t <= t1
    ts, xs = t[sel], x[sel]
    if xs.size < 8:
        return float("nan")
    xs = xs - np.polyval(np.polyfit(ts - ts[0], xs, 1), ts - ts[0])
    w = np.hanning(xs.size)
    nfft = 1 << int(np.ceil(np.log2(16 * xs.size)))
    A = np.abs(np.fft.rfft(xs * w, nfft))
    f = np.fft.rfftfreq(nfft, _dt(ts))
    band = np.flatnonzero((f >= fmin) & (f <= fmax) & (np.arange(f.size) > 0)
                          & (np.arange(f.size) < f.size - 1))
    band = band[(A[band] > A[band - 1]) & (A[band] >= A[band + 1])]      # local maxima only
    if band.size == 0 or not np.any(A[band] > 0):
        return float("nan")
    i = band[np.argmax(A[band])]
    if 0 < i < A.size - 1:
        a, b, c = np.log(A[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        p = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(f[i] + np.clip(p, -0.5, 0.5) * (f[1] - f[0]))
    return float(f[i])


# -- balance-rope geometry --------------------------------------------------------------------
def static_reference(solution, static=None):
    """Static balance-rope node positions (n, 3): ``static`` (StaticSolution, BalanceRopeState or
    array) if given, else ``solution.static`` if stored, else the first frame r[0]."""
    if static is None:
        static = getattr(solution, "static", None)
    if static is None:
        return np.asarray(solution.balance_rope.r[0], float)
    if hasattr(static, "balance_rope"):
        static = static.balance_rope
    return np.asarray(getattr(static, "r", static), float)


def _branch_tables(r_s):
    """Static branches as height tables: [(Y up, X, Z) for left, for right], Y strictly rising."""
    i = int(np.argmin(r_s[:, 1]))
    out = []
    for seg in (r_s[:i + 1][::-1], r_s[i:]):        # both from the bottom upward
        y = seg[:, 1]
        keep = np.concatenate([[True], y[1:] > np.maximum.accumulate(y)[:-1]])
        out.append((y[keep], seg[keep, 0], seg[keep, 2]))
    return out


def observation_height(solution, depth=None, static=None):
    """Height [m] of the observation points: left end of the static shape minus ``depth``
    (default ``output.observation_depth``)."""
    depth = solution.scenario.output.observation_depth if depth is None else depth
    return float(static_reference(solution, static)[0, 1] - depth)


def _crossing(Y, V, y0, i_low, side):
    """Linear interpolation of V (nt, n, k) at height y0 on one branch; NaN where not crossed."""
    nt, n = Y.shape
    j = np.arange(n - 1)[None, :]
    up = Y >= y0
    if side == "left":   # first crossing from the left end, above the lowest node
        cross = up[:, :-1] & ~up[:, 1:] & (j + 1 <= i_low[:, None])
        jj = np.argmax(cross, axis=1)
    else:                # first crossing from the right end, above the lowest node
        cross = ~up[:, :-1] & up[:, 1:] & (j >= i_low[:, None])
        jj = n - 2 - np.argmax(cross[:, ::-1], axis=1)
    ok = cross.any(axis=1)
    it = np.arange(nt)
    y1, y2 = Y[it, jj], Y[it, jj + 1]
    w = np.where(y2 != y1, (y0 - y1) / np.where(y2 != y1, y2 - y1, 1.0), 0.0)
    val = V[it, jj] + w[:, None] * (V[it, jj + 1] - V[it, jj])
    val[~ok] = np.nan
    return val


@dataclass
class ObservationPoints:
    """Lateral displacement [m] and velocity [m/s] at the two observation points (height y)."""
    t: np.ndarray
    y: float
    left_x: np.ndarray
    left_z: np.ndarray
    right_x: np.ndarray
    right_z: np.ndarray
    left_vx: np.ndarray
    left_vz: np.ndarray
    right_vx: np.ndarray
    right_vz: np.ndarray


def observation_points(solution, depth=None, static=None):
    """Rope X, Z at height y_obs on each branch minus the static X, Z there; velocities by
    central differences in time (see the module docstring)."""
    r = np.asarray(solution.balance_rope.r, float)
    t = np.asarray(solution.t, float)
    r_s = static_reference(solution, static)
    y0 = observation_height(solution, depth, static)
    i_low = np.argmin(r[:, :, 1], axis=1)
    (yl, xl, zl), (yr, xr, zr) = _branch_tables(r_s)
    V = r[:, :, [0, 2]]
    L = _crossing(r[:, :, 1], V, y0, i_low, "left") - [np.interp(y0, yl, xl),
                                                        np.interp(y0, yl, zl)]
    R = _crossing(r[:, :, 1], V, y0, i_low, "right") - [np.interp(y0, yr, xr),
                                                         np.interp(y0, yr, zr)]
    g = (lambda v: np.gradient(v, t)) if t.size > 1 else (lambda v: np.zeros_like(v))
    return ObservationPoints(t, y0, L[:, 0], L[:, 1], R[:, 0], R[:, 1],
                             g(L[:, 0]), g(L[:, 1]), g(R[:, 0]), g(R[:, 1]))


@dataclass
class LateralExtremes:
    """Per time: extreme lateral displacements [m] of the loop region and the heights [m] where
    they occur. x_right = max dX, x_left = min dX, z_front = max dZ, z_back = min dZ."""
    t: np.ndarray
    x_right: np.ndarray
    x_left: np.ndarray
    z_front: np.ndarray
    z_back: np.ndarray
    y_x_right: np.ndarray
    y_x_left: np.ndarray
    y_z_front: np.ndarray
    y_z_back: np.ndarray
    y_top: float
    reference: str


def _lowest_height(Y):
    """Height of the lowest point per row of Y (..., n): parabola through the lowest node and its
    neighbours (sub-node accuracy on a curved loop)."""
    Y = np.atleast_2d(Y)
    i = np.clip(np.argmin(Y, axis=1), 1, Y.shape[1] - 2)
    it = np.arange(Y.shape[0])
    a, b, c = Y[it, i - 1], Y[it, i], Y[it, i + 1]
    den = a - 2 * b + c
    corr = np.where(den > 0, (c - a) ** 2 / (8 * np.where(den > 0, den, 1.0)), 0.0)
    return np.minimum(b - corr, Y.min(axis=1))


def bend_top(r_s, y_top=0.0, max_slope=0.5):
    """Height [m] of the top of the static loop bend: the highest node below ``y_top`` next to a
    segment flatter than |d(X, Z)/dY| = ``max_slope`` (above it the branches are steep and
    X(y), Z(y) are well conditioned)."""
    d = np.diff(r_s, axis=0)
    flat = (np.hypot(d[:, 0], d[:, 2]) > max_slope * np.abs(d[:, 1])) & (r_s[:-1, 1] < y_top)
    if not flat.any():
        return float(r_s[:, 1].min())
    j = np.flatnonzero(flat)
    return float(max(r_s[j, 1].max(), r_s[j + 1, 1].max()))


def loop_displacements(solution, y_top=0.0, static=None, reference="absolute", max_slope=0.5):
    """(dX, dZ, Y), each (nt, n): lateral displacement of every node from the static shape at
    the same height on the same branch; NaN outside the loop region Y < y_top and in the bend
    (below :func:`bend_top`), where the static X(y), Z(y) are too flat to compare by height.
    ``reference="loop"`` counts heights from the current lowest point instead of absolutely."""
    r_s = static_reference(solution, static)
    return _loop_disp(np.asarray(solution.balance_rope.r, float), r_s, y_top, reference,
                      bend_top(r_s, y_top, max_slope))


def _loop_disp(r, r_s, y_top, reference, y_bend):
    if reference not in ("loop", "absolute"):
        raise ValueError(f"reference = {reference!r}: allowed 'loop', 'absolute'")
    (yl, xl, zl), (yr, xr, zr) = _branch_tables(r_s)
    Y = r[:, :, 1]
    i_low = np.argmin(Y, axis=1)
    shift = np.zeros(Y.shape[0])
    if reference == "loop":
        shift = _lowest_height(Y) - _lowest_height(r_s[None, :, 1])[0]
    yref = Y - shift[:, None]
    left = np.arange(Y.shape[1])[None, :] <= i_low[:, None]
    Xs = np.where(left, np.interp(yref, yl, xl), np.interp(yref, yr, xr))
    Zs = np.where(left, np.interp(yref, yl, zl), np.interp(yref, yr, zr))
    region = (Y < y_top) & (yref > y_bend)
    dX = np.where(region, r[:, :, 0] - Xs, np.nan)
    dZ = np.where(region, r[:, :, 2] - Zs, np.nan)
    return dX, dZ, Y


def _bend_edge(P, r_s, y_top, reference, y_bend):
    """(dX, dZ, Y), each (k, 2): the loop region's lower edge, where the left (column 0) and
    the right branch (1) cross the bend top y_bend nearest to the lowest point (linear between
    the points of P (k, m, 3), at most ds^2 kappa / 8 off the curve); NaN where a branch does
    not cross. The displacement is often largest there, and reading it only at the points
    next to the edge would make it depend on where they fall."""
    (yl, xl, zl), (yr, xr, zr) = _branch_tables(r_s)
    Y = P[:, :, 1]
    k, m = Y.shape
    it = np.arange(k)
    i_low = np.argmin(Y, axis=1)
    shift = np.zeros(k)
    if reference == "loop":
        shift = _lowest_height(Y) - _lowest_height(r_s[None, :, 1])[0]
    yref = Y - shift[:, None]
    above = yref > y_bend
    j = np.arange(m - 1)[None, :]
    down = above[:, :-1] & ~above[:, 1:] & (j < i_low[:, None])
    up = ~above[:, :-1] & above[:, 1:] & (j >= i_low[:, None])
    jl = np.where(down.any(axis=1), m - 2 - np.argmax(down[:, ::-1], axis=1), -1)
    jr = np.where(up.any(axis=1), np.argmax(up, axis=1), -1)
    out = [np.full((k, 2), np.nan) for _ in range(3)]
    for col, jj, (ys, xs, zs) in ((0, jl, (yl, xl, zl)), (1, jr, (yr, xr, zr))):
        j0 = np.clip(jj, 0, max(m - 2, 0))
        a, b = yref[it, j0], yref[it, j0 + 1]
        f = np.where(b != a, (y_bend - a) / np.where(b != a, b - a, 1.0), 0.0)
        Pc = P[it, j0] + f[:, None] * (P[it, j0 + 1] - P[it, j0])
        ok = (jj >= 0) & (Pc[:, 1] < y_top)
        out[0][:, col] = np.where(ok, Pc[:, 0] - np.interp(y_bend, ys, xs), np.nan)
        out[1][:, col] = np.where(ok, Pc[:, 2] - np.interp(y_bend, ys, zs), np.nan)
        out[2][:, col] = np.where(ok, Pc[:, 1], np.nan)
    return tuple(out)


#: arc spacing [m] at which lateral_extremes reads the loop (module docstring)
LOOP_SPACING = 0.05


def _static_s(solution, static, r_s):
    """(n,) arc coordinates of the static shape's points r_s: the static state's own s, the
    run's first node coordinates when they match, else the chord lengths."""
    st = static if static is not None else getattr(solution, "static", None)
    st = getattr(st, "balance_rope", st)
    s = getattr(st, "s", None)
    if s is not None and np.size(s) == r_s.shape[0]:
        return np.asarray(s, float)
    s0 = np.asarray(solution.balance_rope.node_s(0), float)
    if s0.size == r_s.shape[0]:
        return s0
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(r_s, axis=0), axis=1))])


def _loop_points(s, R, y_top, spacing):
    """(k, m, 3): the rope of frames R (k, n, 3) that share the node arc coordinates s (n,),
    read every ``spacing`` m of arc over the nodes below ``y_top`` (and one node beyond either
    end) by a cubic spline through the nodes in s: points fixed on the rope's material, not
    on its nodes, so that the reading does not depend on where the mesh has its nodes."""
    below = np.flatnonzero((R[:, :, 1] < y_top).any(axis=0))
    if below.size == 0:
        return np.full((R.shape[0], 0, 3), np.nan)
    k0, k1 = max(int(below[0]) - 1, 0), min(int(below[-1]) + 1, s.size - 1)
    if k1 - k0 < 2:
        return R[:, k0:k1 + 1]
    from scipy.interpolate import CubicSpline
    cs = CubicSpline(s[k0:k1 + 1], R[:, k0:k1 + 1], axis=1)
    n = max(2, int(np.ceil((s[k1] - s[k0]) / spacing)) + 1)
    return cs(np.linspace(s[k0], s[k1], n))


def lateral_extremes(solution, y_top=0.0, static=None, reference="absolute", max_slope=0.5,
                     chunk_points=2_000_000, spacing=LOOP_SPACING):
    """Largest in-plane (X: right/left) and out-of-plane (Z: front/back) displacements of the
    loop region from the static shape at each time (definitions: module docstring and
    :func:`loop_displacements`). The rope and its static shape are read every ``spacing`` m
    of arc (default ``LOOP_SPACING``; cubic splines through the nodes in the arc coordinate),
    and at the region's lower edge (where each branch crosses the bend top), so that two
    meshes of the same motion give the same extremes: read at the nodes (``spacing=None``) the
    extreme near the bend top, where dX(y) is steep, depends on which node lies just above it. Processed in time chunks of about ``chunk_points`` points."""
    r_all = solution.balance_rope.r
    r_s = static_reference(solution, static)
    t = np.asarray(solution.t, float)
    names = ("x_right", "x_left", "z_front", "z_back")
    res = {k: np.full(t.size, np.nan) for k in names + tuple("y_" + k for k in names)}
    if spacing is None:
        y_bend = bend_top(r_s, y_top, max_slope)
        frames = lambda sl: np.asarray(r_all[sl], float)
    else:
        if not spacing > 0:
            raise ValueError(f"spacing = {spacing!r}: a positive arc spacing [m] or None")
        r_s = _loop_points(_static_s(solution, static, r_s), r_s[None], y_top, spacing)[0]
        y_bend = bend_top(r_s, y_top, max_slope)
        frames = lambda sl: _loop_points(np.asarray(solution.balance_rope.node_s(sl.start),
                                                    float), np.asarray(r_all[sl], float),
                                         y_top, spacing)
    per_point = r_all.shape[1] if spacing is None else max(1, r_s.shape[0])
    step = max(1, int(chunk_points // per_point))
    for sl in _frame_chunks(solution, t.size, step, same_nodes=spacing is not None):
        P = frames(sl)
        dX, dZ, Y = _loop_disp(P, r_s, y_top, reference, y_bend)
        if Y.shape[1] == 0:
            continue
        if spacing is not None:          # and the region's lower edge on each branch
            eX, eZ, eY = _bend_edge(P, r_s, y_top, reference, y_bend)
            dX, dZ, Y = (np.concatenate([u, v], axis=1) for u, v in ((dX, eX), (dZ, eZ), (Y, eY)))
        it = np.arange(Y.shape[0])
        for name, d, fn in (("x_right", dX, np.argmax), ("x_left", dX, np.argmin),
                            ("z_front", dZ, np.argmax), ("z_back", dZ, np.argmin)):
            ok = np.isfinite(d).any(axis=1)
            i = fn(np.where(np.isfinite(d), d, -np.inf if fn is np.argmax else np.inf), axis=1)
            res[name][sl] = np.where(ok, d[it, i], np.nan)
            res["y_" + name][sl] = np.where(ok, Y[it, i], np.nan)
    return LateralExtremes(t=t, y_top=float(y_top), reference=reference, **res)


def _frame_chunks(solution, nt, step, same_nodes):
    """Slices of at most ``step`` output frames; with ``same_nodes`` each slice also holds
    frames of one set of node arc coordinates only (a remeshed or moving mesh changes them)."""
    s = np.asarray(solution.balance_rope.s)
    if not same_nodes or s.ndim == 1:
        for c0 in range(0, nt, step):
            yield slice(c0, min(nt, c0 + step))
        return
    change = np.flatnonzero(np.any(s[1:nt] != s[:nt - 1], axis=1)) + 1
    bounds = np.concatenate([[0], change, [nt]])
    for a, b in zip(bounds[:-1], bounds[1:]):
        for c0 in range(int(a), int(b), step):
            yield slice(c0, min(int(b), c0 + step))


@dataclass
class BranchClearance:
    """Per time: the smallest distance [m] between two points of the loop region that lie more
    than ``min_arc`` apart along the rope (so the two sides of the bend count, neighbours do
    not), the height y [m] and the arc coordinates s1 < s2 [m] of that pair."""
    t: np.ndarray
    distance: np.ndarray
    y: np.ndarray
    s1: np.ndarray
    s2: np.ndarray
    min_arc: float
    y_top: float


def branch_clearance(solution, y_top=0.0, min_arc=6.0, reach=2.0):
    """How close the loop comes to itself (the collision check users run the model for): at each
    output, the rope below ``y_top`` as the polyline through its nodes (chords of elements of
    0.2 m on the loop, up to 3.2 m on the straight branches) and the closest pair of segments
    more than ``min_arc`` m apart along the rope (so the two sides of the bend count, neighbours
    do not), by exact segment-segment distances. The model has no rope-rope contact: a distance
    below the rope diameter means the branches collided (and pass through each other in the
    simulation). The static U of the paper case gives about 2.4 m (2.5 m attachment spacing).
    ``reach`` [m] only sets the broad phase's search radius (pairs closer than 2 reach are found
    in O(m); farther ones by all pairs), not the result."""
    r_all = solution.balance_rope.r
    t = np.asarray(solution.t, float)
    n = t.size
    out = {k: np.full(n, np.nan) for k in ("distance", "y", "s1", "s2")}
    for i in range(n):
        R = np.asarray(r_all[i], float)
        si = np.asarray(solution.balance_rope.node_s(i), float)
        idx = np.flatnonzero(R[:, 1] < y_top)
        if idx.size < 2:
            continue
        k0, k1 = max(idx[0] - 1, 0), min(idx[-1] + 1, R.shape[0] - 1)
        P, sp = R[k0:k1 + 1], si[k0:k1 + 1]
        # the closest pair more than min_arc apart along the rope: among the pairs closer than
        # 2 reach (grid broad phase, O(m)) if one qualifies there, else among all pairs
        best = _closest_far_pair(P, sp, *near_segment_pairs(P[:-1], P[1:], reach), min_arc, y_top)
        if best is None or best[0] >= 2.0 * reach:
            best = _closest_far_pair(P, sp, *segment_pairs(P.shape[0] - 1), min_arc, y_top)
        if best is None:
            continue
        out["distance"][i], out["y"][i], out["s1"][i], out["s2"][i] = best
    return BranchClearance(t=t, min_arc=float(min_arc), y_top=float(y_top), **out)


def _closest_far_pair(P, sp, a, b, min_arc, y_top):
    """(distance, height, s1, s2) of the closest of the segment pairs (a, b) of the polyline P
    (arc lengths sp at its nodes) whose closest points lie more than min_arc apart along the
    rope, one of them below y_top; None if no pair qualifies."""
    far = sp[b + 1] - sp[a] > min_arc
    a, b = a[far], b[far]
    if a.size == 0:
        return None
    D, u, w = segment_distances(P[a], P[a + 1], P[b], P[b + 1])
    sa = sp[a] + u * (sp[a + 1] - sp[a])
    sb = sp[b] + w * (sp[b + 1] - sp[b])
    ya = P[a, 1] + u * (P[a + 1, 1] - P[a, 1])
    yb = P[b, 1] + w * (P[b + 1, 1] - P[b, 1])
    D = np.where((sb - sa > min_arc) & ((ya < y_top) | (yb < y_top)), D, np.inf)
    j = int(np.argmin(D))
    if not np.isfinite(D[j]):
        return None
    return float(D[j]), float(ya[j] if ya[j] < y_top else yb[j]), float(sa[j]), float(sb[j])


def closest_times(t, wanted):
    """Indices of the output times closest to ``wanted`` and whether each was inside the run."""
    t = np.asarray(t, float)
    wanted = np.atleast_1d(np.asarray(wanted, float))
    idx = np.abs(t[None, :] - wanted[:, None]).argmin(axis=1)
    inside = (wanted >= t[0] - 1e-9) & (wanted <= t[-1] + 1e-9)
    return idx, inside


def swing_window(solution, half_width=10.0, static=None, extremes=None):
    """(t0, t1): +-``half_width`` s around the largest in-plane loop swing (|dX| of
    :func:`lateral_extremes`), clipped to the run; the whole run if there is no swing data."""
    t = np.asarray(solution.t, float)
    ext = lateral_extremes(solution, static=static) if extremes is None else extremes
    m = np.fmax(np.abs(ext.x_right), np.abs(ext.x_left))
    if not np.isfinite(m).any():
        return float(t[0]), float(t[-1])
    ts = t[int(np.nanargmax(m))]
    return float(max(t[0], ts - half_width)), float(min(t[-1], ts + half_width))


# -- summary ----------------------------------------------------------------------------------
def _cruise_window(solution, margin=8.0):
    """Cruise phase of the run's trip (Trip.cruise_window) shrunk by ``margin`` s at both ends
    (the acceleration steps there change the quasi-static rope stretch abruptly; the high-pass
    rings for about one cutoff period), clipped to the run; the whole run if less than 10 s
    would be left."""
    cw = solution.trip.cruise_window()
    t = solution.t
    if cw is None:
        return (t[0], t[-1])
    w = (max(cw[0] + margin, t[0]), min(cw[1] - margin, t[-1]))
    return w if w[1] - w[0] > 10.0 else (t[0], t[-1])


def conveyance_reference(solution):
    """Static conveyance displacements (q_CL0, q_CR0) [m]: ``info["q_CL0"]``/``["q_CR0"]`` if
    the backend stored them, else the first sample."""
    q0 = np.asarray(solution.conveyance[0], float)
    return np.array([float(solution.info.get("q_CL0", q0[0])),
                     float(solution.info.get("q_CR0", q0[1]))])


def summary(solution, swing_half_window=10.0, static=None, contact_distance=None, extremes=None):
    """Key results of a run (MODEL.md s.8) as a flat dict of floats/strings.

    Resonance times: peak of the (8 s high-passed, 1 s-smoothed) Hilbert envelope of q_C within
    the cruise phase less 8 s at each end (acceleration steps excluded); a peak on the edge of
    the searched samples is none (NaN, and ``resonance_left_note`` / ``_right_note`` say why:
    resonance_peak); predicted ones: first-mode crossings of
    the k v / R line in the cruise phase (M_C alone, and with the balance-rope branch mass).
    Peak conveyance displacement: the largest high-passed (dynamic) q_C; "change": the largest
    q_C - q_C0 (includes the quasi-static drift of the rope stretch). Twist-rate resonance: the same envelope peak of the end twist rates. Swing: extremes of
    :func:`lateral_extremes` (or the LateralExtremes given as ``extremes``). Dominant lateral frequency: left observation point X over
    +-``swing_half_window`` s around the largest in-plane swing. Branch clearance
    (:func:`branch_clearance`): the smallest distance of the loop to itself, when it happens,
    and the first time it drops below ``contact_distance`` (default: scenario.contact.diameter,
    0.04 m). Rope-rope contact (exuhoist/model/contact.py, when it was on): the first output with a
    touching pair, the largest overlap D - d (a check of the penalty: it should stay a small
    part of D) and the largest total normal force. Chart switches of the frame
    (kinematics.py "Charts"): their number. Largest twist: max |phi| over nodes and times
    (phi in the paper's chart). Several balance ropes: their clearance (clearance.py
    clearance_summary: smallest distance of neighbouring ropes, first contact time and height
    above the loop bottom, most touching pairs).
    """
    if contact_distance is None:
        contact_distance = solution.scenario.contact.diameter
    t = np.asarray(solution.t, float)
    sc = solution.scenario
    out = {"backend": solution.backend, "t_start": float(t[0]), "t_end": float(t[-1]),
           "mu": sc.rbrsd.mu, "k": sc.sheave.k}
    win = _cruise_window(solution)
    cw = solution.trip.cruise_window() or (np.nan, np.nan)
    cr = [c for c in resonance_crossings(sc, ropes=ROPES[:4], multiples=(1,), trip=solution.trip)
          if cw[0] <= c["t"] <= cw[1]]
    for j, side in enumerate(("left", "right")):
        q = solution.conveyance[:, j]
        tr, amp, note = resonance_peak(t, q, window=win)
        out[f"resonance_time_{side}"] = tr
        out[f"resonance_amplitude_{side}"] = amp
        if note:
            out[f"resonance_{side}_note"] = note
        for suffix in ("", "+branch"):
            pred = [c["t"] for c in cr if c["rope"] == f"hoisting_{side}{suffix}"]
            out[f"predicted_resonance_{side}{suffix.replace('+', '_')}"] = (
                pred[0] if pred else float("nan"))
        tu, qu = _uniform(t, q)
        osc = highpass(tu, qu)
        i = int(np.argmax(np.abs(osc)))
        out[f"peak_conveyance_{side}"] = float(osc[i])
        out[f"t_peak_conveyance_{side}"] = float(tu[i])
        dq = q - conveyance_reference(solution)[j]
        i = int(np.nanargmax(np.abs(dq)))
        out[f"peak_conveyance_change_{side}"] = float(dq[i])
        w = solution.end_twist_rate[:, j]
        i = int(np.nanargmax(np.abs(w)))
        out[f"peak_twist_rate_{side}"] = float(w[i])
        out[f"t_peak_twist_rate_{side}"] = float(t[i])
        tr, _, note = resonance_peak(t, w, window=win)
        out[f"resonance_time_twist_rate_{side}"] = tr
        if note:
            out[f"resonance_twist_rate_{side}_note"] = note
    ext = lateral_extremes(solution, static=static) if extremes is None else extremes
    for key, a, b in (("inplane", ext.x_right, ext.x_left),
                      ("outofplane", ext.z_front, ext.z_back)):
        if np.all(np.isnan(a)):
            out.update({f"max_{key}_swing": float("nan"), f"t_max_{key}_swing": float("nan"),
                        f"side_max_{key}_swing": ""})
            continue
        ia, ib = int(np.nanargmax(a)), int(np.nanargmin(b))
        if abs(a[ia]) >= abs(b[ib]):
            val, i, side = a[ia], ia, "right" if key == "inplane" else "front"
        else:
            val, i, side = b[ib], ib, "left" if key == "inplane" else "back"
        out[f"max_{key}_swing"] = float(val)
        out[f"t_max_{key}_swing"] = float(t[i])
        out[f"side_max_{key}_swing"] = side
    obs = observation_points(solution, static=static)
    t0, t1 = swing_window(solution, swing_half_window, extremes=ext)
    out["swing_window_start"], out["swing_window_end"] = float(t0), float(t1)
    out["dominant_frequency_left_obs_x"] = dominant_frequency(t, obs.left_x, t0, t1)
    out["dominant_frequency_left_obs_z"] = dominant_frequency(t, obs.left_z, t0, t1)
    ok = np.isfinite(obs.left_x)
    out["max_abs_left_obs_x"] = float(np.max(np.abs(obs.left_x[ok]))) if ok.any() else np.nan
    cl = branch_clearance(solution)
    ok = np.isfinite(cl.distance)
    if ok.any():
        i = int(np.nanargmin(cl.distance))
        out["min_branch_clearance"] = float(cl.distance[i])
        out["t_min_branch_clearance"] = float(t[i])
        out["y_min_branch_clearance"] = float(cl.y[i])
        hit = np.flatnonzero(ok & (cl.distance < contact_distance))
        out["t_first_branch_contact"] = float(t[hit[0]]) if hit.size else float("nan")
    info = solution.info
    if "contact_count" in info:
        cnt = np.asarray(info["contact_count"], float)
        hit = np.flatnonzero(cnt > 0)
        out["t_first_contact"] = float(t[hit[0]]) if hit.size else float("nan")
        out["contact_outputs"] = int(hit.size)
        out["max_contact_overlap"] = float(np.max(info["contact_overlap"], initial=0.0))
        out["max_contact_force"] = float(np.max(info["contact_force"], initial=0.0))
    if "chart_switch_count" in info:
        out["chart_switches"] = int(info["chart_switch_count"])
    phi = np.asarray(solution.balance_rope.phi, float)
    it, jn = np.unravel_index(int(np.nanargmax(np.abs(phi))), phi.shape)
    out["max_twist"] = float(phi[it, jn])
    out["t_max_twist"] = float(t[it])
    out["s_max_twist"] = float(solution.balance_rope.node_s(it)[jn])
    out.update(load_summary(solution))
    out.update(section_summary(solution))
    from ..model.clearance import clearance_summary
    out.update(clearance_summary(solution))
    return out


def min_slip_margin(solution):
    """(smallest sheave slip margin, its time [s]) over the run (Solution.sheave_slip_margin);
    (nan, nan) without sheave tensions."""
    m = solution.sheave_slip_margin
    if m is None or not np.isfinite(m).any():
        return float("nan"), float("nan")
    i = int(np.nanargmin(m))
    return float(m[i]), float(solution.t[i])


def load_summary(solution) -> dict:
    """The engineer's channels in the summary: trip profile ("emergency_stop" when a stop cut
    the planned one, trip_planned_profile) and how it ends (trip_stop), largest and
    smallest hoisting-rope tension at the sheave and at the conveyances per side (with times),
    the smallest sheave slip margin and when, the largest conveyance acceleration |a| (what the
    payload feels), the largest pull of the balance rope on each conveyance (|F|). Empty
    entries for a file written without these channels."""
    t = np.asarray(solution.t, float)
    tr = solution.trip
    out = {"trip_profile": tr.profile_name, "trip_planned_profile": tr.planned_profile,
           "trip_stop": tr.stop}
    if "emergency_stop_time" in tr.profile.source:
        out["emergency_stop_time"] = float(tr.profile.source["emergency_stop_time"])
        out["emergency_stop_deceleration"] = float(tr.profile.source["emergency_stop_deceleration"])
    if getattr(solution, "sheave_tension", None) is None:
        return out
    for name, arr in (("sheave_tension", solution.sheave_tension),
                      ("conveyance_tension", solution.conveyance_tension)):
        a = np.asarray(arr, float)
        for j, side in enumerate(("left", "right")):
            i, k = int(np.nanargmax(a[:, j])), int(np.nanargmin(a[:, j]))
            out[f"max_{name}_{side}"] = float(a[i, j])
            out[f"t_max_{name}_{side}"] = float(t[i])
            out[f"min_{name}_{side}"] = float(a[k, j])
            out[f"t_min_{name}_{side}"] = float(t[k])
    m, tm = min_slip_margin(solution)
    out["min_sheave_slip_margin"] = m
    out["t_min_sheave_slip_margin"] = tm
    from ..model.hoisting_rope_set import rope_set_summary
    out.update(rope_set_summary(solution))
    acc = np.asarray(solution.conveyance_acceleration, float)
    F = np.linalg.norm(np.asarray(solution.attachment_force, float), axis=2)
    for j, side in enumerate(("left", "right")):
        i = int(np.nanargmax(np.abs(acc[:, j])))
        out[f"max_conveyance_acceleration_{side}"] = float(acc[i, j])
        out[f"t_max_conveyance_acceleration_{side}"] = float(t[i])
        i = int(np.nanargmax(F[:, j]))
        out[f"max_attachment_force_{side}"] = float(F[i, j])
        out[f"t_max_attachment_force_{side}"] = float(t[i])
    return out


def section_summary(solution) -> dict:
    """The balance rope's section forces in the summary (recovered from the element
    equilibrium, results/sections.py): the smallest and the largest tension
    (``axial_force_min`` / ``_max``) over nodes and outputs, each with its time and material
    coordinate, the largest |bending moment| and curvature, the largest |twisting moment|.
    Empty for a file without them."""
    br = solution.balance_rope
    if getattr(br, "axial_force", None) is None:
        return {}
    t = np.asarray(solution.t, float)
    out = {}

    def at(name, a, pick):
        a = np.asarray(a, float)
        if not np.isfinite(a).any():
            return
        i, j = np.unravel_index(int(pick(a)), a.shape)
        out[name] = float(a[i, j])
        out[f"t_{name}"] = float(t[i])
        out[f"s_{name}"] = float(br.node_s(i)[j])

    at("axial_force_min", br.axial_force, np.nanargmin)
    at("axial_force_max", br.axial_force, np.nanargmax)
    if br.bending_moment is not None:
        at("max_bending_moment", br.bending_moment, np.nanargmax)
    if br.curvature is not None:
        at("max_curvature", br.curvature, np.nanargmax)
    if br.twisting_moment is not None:
        at("max_abs_twisting_moment", np.abs(br.twisting_moment), np.nanargmax)
    return out


def rbrsd_slip_fraction(solution):
    """(left, right): share of the outputs after the first (t = 0, the static state) at which
    each RBRSD slips (MODEL.md s.5: |T| at the limit mu |T_m|, the end turns), from
    ``solution.rbrsd_slip``. A frictionless device (mu |T_m| = 0) leaves the end free to turn
    all the time: 1 (the backends store no slip flag for it). NaN for a run without outputs
    after t = 0."""
    slip = np.asarray(solution.rbrsd_slip, float).reshape(-1, 2)[1:]
    if slip.shape[0] == 0:
        return float("nan"), float("nan")
    rb = solution.scenario.rbrsd
    if rb.mu * abs(rb.T_m) == 0:
        return 1.0, 1.0
    frac = np.mean(slip > 0.5, axis=0)
    return float(frac[0]), float(frac[1])


def _unit(key):
    from .units import unit_of
    return unit_of(key)


def format_summary(summ):
    """A printable two-column table of :func:`summary` (key, value, unit)."""
    w = max(len(k) for k in summ)
    lines = [f"{'quantity':<{w}}  {'value':>12}  unit", "-" * (w + 20)]
    for k, v in summ.items():
        if isinstance(v, float):
            s = f"{v:12.5g}"
        else:
            s = f"{str(v):>12}"
        lines.append(f"{k:<{w}}  {s}  {_unit(k) if not isinstance(v, str) else ''}")
    return "\n".join(lines)
