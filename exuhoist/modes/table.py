"""The paper's Fig. 3 as a table: the first two longitudinal natural frequencies of the
hoisting ropes and the balance rope versus the attachment height difference H, with the
excitation lines omega = k v(t) / R and 2 omega (``FrequencyTable``, ``frequency_table``).
The table's "first two longitudinal frequencies" are the first two families (classify.py)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ScenarioError
from ..log import progress_line
from .freeze import trip_state
from .search import natural_frequencies

__all__ = ["FrequencyTable", "frequency_table"]


@dataclass
class FrequencyTable:
    """First two longitudinal natural frequencies [Hz] versus H (the paper's Fig. 3).

    Arrays over the states (k,): H, t, s, l_left, l_right; (k, 2): hoisting_left,
    hoisting_right, balance_longitudinal = the first two FAMILIES of these classes
    (``families``: a mode split by an avoided crossing counts once, at its dominant member),
    with their summed energy shares in ``shares`` ({class: (k, 2)}: ~1 for a clean mode, down
    to 0.3 for a strongly mixed one); hoisting (k, 2) = the two lowest of both ropes;
    excitation omega / 2 pi and 2 omega / 2 pi [Hz], omega = k v(t) / R (zero at the ends of
    the trip, where v = 0); spectra: per state (frequencies (m,), potential shares (5, m)) of
    every mode found (for scatter plots); info: per state the Modes.info dicts.
    """
    H: np.ndarray
    t: np.ndarray
    s: np.ndarray
    l_left: np.ndarray
    l_right: np.ndarray
    hoisting_left: np.ndarray
    hoisting_right: np.ndarray
    hoisting: np.ndarray
    balance_longitudinal: np.ndarray
    excitation: np.ndarray
    excitation_2: np.ndarray
    shares: dict = field(default_factory=dict)
    spectra: list = field(default_factory=list)
    backend: str = "exudyn"
    ends: str = "free"
    modes: list = field(default_factory=list)
    info: list = field(default_factory=list)
    wall_time: float = 0.0

    COLUMNS = ("H", "t", "l_left", "l_right", "hoisting_left_1", "hoisting_left_2",
               "hoisting_right_1", "hoisting_right_2", "balance_longitudinal_1",
               "balance_longitudinal_2", "excitation", "excitation_2",
               "share_balance_longitudinal_1", "share_balance_longitudinal_2")

    def rows(self):
        sh = self.shares.get("balance_longitudinal", np.full((self.H.size, 2), np.nan))
        out = []
        for i in range(self.H.size):
            out.append([self.H[i], self.t[i], self.l_left[i], self.l_right[i],
                        *self.hoisting_left[i], *self.hoisting_right[i],
                        *self.balance_longitudinal[i], self.excitation[i], self.excitation_2[i],
                        *sh[i]])
        return np.array(out, float)

    def to_text(self):
        hdr = (f"{'H [m]':>8} {'t [s]':>7} {'l_L':>6} {'l_R':>6} | {'hoist L1':>8} {'L2':>8} "
               f"{'hoist R1':>8} {'R2':>8} | {'BR long1':>8} {'long2':>8} | {'w/2pi':>6} "
               f"{'2w/2pi':>6}  [Hz] | BR share")
        lines = [hdr]
        for r in self.rows():
            lines.append(f"{r[0]:8.1f} {r[1]:7.2f} {r[2]:6.1f} {r[3]:6.1f} | "
                         + " ".join(f"{x:8.4f}" for x in r[4:8]) + " | "
                         + " ".join(f"{x:8.4f}" for x in r[8:10]) + " | "
                         + " ".join(f"{x:6.3f}" for x in r[10:12]) + "      | "
                         + " ".join(f"{x:4.2f}" for x in r[12:14]))
        return "\n".join(lines)

    def save_csv(self, path):
        np.savetxt(path, self.rows(), delimiter=",", header=",".join(self.COLUMNS), comments="")

    def crossings(self, name, line="excitation", mode=0, cruise=True):
        """H values [m] where the tabulated frequency of class ``name`` (family ``mode``)
        crosses an excitation line ('excitation' = omega, 'excitation_2' = 2 omega), by linear
        interpolation between neighbouring states in H order. cruise=True: only between states
        where the line is at its maximum (constant speed; during acceleration and deceleration
        the line sweeps from 0 through every low frequency)."""
        o = np.argsort(self.H)[::-1]                     # along the trip: H decreasing
        H, f = self.H[o], getattr(self, name)[o, mode]
        e = getattr(self, line)[o]
        d = f - e
        at_max = (np.isclose(e, np.nanmax(e), rtol=1e-9, atol=0.0) if cruise
                  else np.ones_like(e, bool))
        out = []
        for i in range(d.size - 1):
            a, b = d[i], d[i + 1]
            if at_max[i] and at_max[i + 1] and np.isfinite(a) and np.isfinite(b) and a * b < 0:
                out.append(float(H[i] + (H[i + 1] - H[i]) * a / (a - b)))
        return out

    def plot(self, path=None, f_max=5.0, scatter=True):
        """Fig. 3: (a) hoisting ropes with omega, (b) balance rope with 2 omega, versus H; with
        ``scatter`` every mode found is a dot sized by its share of the class."""
        from .plot import plot_frequency_table
        return plot_frequency_table(self, path=path, f_max=f_max, scatter=scatter)


def frequency_table(scenario, H_values=None, t_values=None, backend="exudyn", ends="auto",
                    n=40, f_max=5.0, keep_modes=False, progress=False, **options):
    """First two longitudinal frequencies of the hoisting ropes and the balance rope and the
    excitation lines versus H (the paper's Fig. 3; FrequencyTable) at the given H values or trip
    times (default: 13 H values along the trip). Every mode up to f_max [Hz] is computed (the
    scatter of the figure).

    Parameters
    ----------
    scenario : Scenario
        The hoist and its trip.
    H_values : array_like, default None
        Attachment height differences [m] (None and t_values None: 13 along the trip).
    t_values : array_like, default None
        Trip times [s], instead of H_values.
    backend : str, default "exudyn"
        "exudyn" or "numpy".
    ends : {'auto', 'free', 'stuck'}, default 'auto'
        The RBRSD end twists.
    n : int, default 40
        At least the n lowest modes at each state.
    f_max : float, default 5.0
        Every mode up to f_max [Hz] at each state.
    keep_modes : bool, default False
        Keep each state's Modes (with shapes) in the table.
    progress : bool, default False
        Print a line per state.
    **options
        Further keywords of natural_frequencies (conveyances, find, n_find, window, ...).

    Returns
    -------
    FrequencyTable
        The first two families per class and the excitation lines versus H.

    Raises
    ------
    ScenarioError
        When no state is given or one lies outside the trip (checked before any computation).
    """
    import time
    t0 = time.perf_counter()
    if H_values is None and t_values is None:
        H0, tr = scenario.geometry.H, scenario.trip.travel
        H_values = np.linspace(H0, H0 - 2 * tr, 13)
    states = ([dict(H=float(h)) for h in np.atleast_1d(H_values)] if t_values is None
              else [dict(t=float(x)) for x in np.atleast_1d(t_values)])
    if not states:
        raise ScenarioError("frequency_table: no H values or times given")
    for st in states:                    # every state valid before any computation
        trip_state(scenario, **st)
    keys = ("H", "t", "s", "l_left", "l_right", "L", "R", "hoist", "B", "w", "w2", "SL", "SR",
            "SB")
    rows = {k: [] for k in keys}
    kept, spectra, infos = [], [], []
    ends_used = ends
    for st in states:
        m = natural_frequencies(scenario, n=n, f_max=f_max, backend=backend, ends=ends,
                                keep_shapes=keep_modes, **st, **options)
        s = m.state
        w, w2 = s.excitation(scenario)
        (L, SL), (R, SR) = m.longitudinal("hoisting_left"), m.longitudinal("hoisting_right")
        B, SB = m.longitudinal("balance_longitudinal")
        both = np.sort(np.concatenate([L, R]))[:2]
        for k, v in (("H", s.H), ("t", s.t), ("s", s.s), ("l_left", s.l_left),
                     ("l_right", s.l_right), ("L", L), ("R", R), ("hoist", both), ("B", B),
                     ("w", w / (2 * np.pi)), ("w2", w2 / (2 * np.pi)), ("SL", SL), ("SR", SR),
                     ("SB", SB)):
            rows[k].append(v)
        spectra.append((m.frequencies.copy(), m.potential.copy()))
        infos.append(dict(m.info))
        if keep_modes:
            kept.append(m)
        if progress:
            progress_line(f"  H = {s.H:8.2f} m: hoist L {L[0]:.4f}, R {R[0]:.4f}, balance "
                          f"{B[0]:.4f} / {B[1]:.4f} Hz ({m.info['wall_time']:.1f} s)")
        ends_used = m.ends
    a = {k: np.array(v, float) for k, v in rows.items()}
    return FrequencyTable(H=a["H"], t=a["t"], s=a["s"], l_left=a["l_left"], l_right=a["l_right"],
                          hoisting_left=a["L"], hoisting_right=a["R"], hoisting=a["hoist"],
                          balance_longitudinal=a["B"], excitation=a["w"], excitation_2=a["w2"],
                          shares={"hoisting_left": a["SL"], "hoisting_right": a["SR"],
                                  "balance_longitudinal": a["SB"]},
                          spectra=spectra, backend=backend, ends=ends_used, modes=kept,
                          info=infos, wall_time=time.perf_counter() - t0)
