"""The paper's figures, drawn from Solutions only (never from a backend).

``plot_static`` (Fig. 2) takes StaticSolutions; the trip figures take a dynamic Solution:
``plot_fig5`` conveyance displacements, ``plot_fig6`` end twist rates, ``plot_fig7`` largest
lateral loop displacement, ``plot_fig8`` left observation point and its time-frequency map,
``plot_fig9`` rope configurations, ``plot_fig10`` phase portraits, ``plot_campbell`` rope
frequencies vs excitation lines, ``plot_loads`` rope tensions, slip margin, conveyance
accelerations and the balance rope's pull, ``plot_rope_set`` the clearance and twining of
several balance ropes, ``plot_section_forces`` the balance rope's tension and bending moment
along it at chosen times and ``plot_section_map`` their space-time map at the loop;
``plot_all`` writes them all as PNG. Each returns the Figure
(closed after saving when ``path`` is given). Definitions: :mod:`exuhoist.results.analysis`.
"""
from __future__ import annotations

import numpy as np


def _mpl():
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            import matplotlib.pyplot as plt  # noqa: F401
        except Exception:  # pragma: no cover
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_static(solutions, path=None, labels=None, window=40.0):
    """Fig. 2: X-Y, Z-Y and phi-Y of static configurations, zoomed on the loop.

    ``window``: height range [m] above the lowest point that is shown.
    """
    plt = _mpl()
    fig, axes = plt.subplots(1, 3, figsize=(12, 5), sharey=True)
    y_low = min(float(np.min(s.balance_rope.r[:, 1])) for s in solutions)
    for k, sol in enumerate(solutions):
        br = sol.balance_rope
        sc = sol.scenario
        label = labels[k] if labels else f"{sol.backend}, mu = {sc.rbrsd.mu:g}"
        sel = br.r[:, 1] <= y_low + window
        style = dict(lw=1.5, ls=["-", "--", ":", "-."][k % 4], label=label)
        axes[0].plot(br.r[sel, 0], br.r[sel, 1], **style)
        axes[1].plot(br.r[sel, 2] * 1e3, br.r[sel, 1], **style)
        axes[2].plot(br.phi[sel], br.r[sel, 1], **style)
    axes[0].set_xlabel("X [m]")
    axes[0].set_ylabel("Y [m]")
    axes[1].set_xlabel("Z [mm]")
    axes[2].set_xlabel("twist phi [rad]")
    axes[0].set_aspect("equal", adjustable="datalim")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Balance rope static equilibrium near the loop (cf. paper Fig. 2)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


# -- the trip figures (paper Figs. 5-10 and a Campbell chart), from a Solution only ------------
FIGURES = ("fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "campbell", "clearance", "loads")
#: the figures of a run with several balance ropes, written by plot_all besides FIGURES
SET_FIGURES = ("rope_set",)
#: the figures of the balance rope's section forces, written by plot_all when the run has them
SECTION_FIGURES = ("section_forces", "section_map")
#: line styles of ropes 1, 2, ... of a set where rope 0 is drawn solid
SET_STYLES = ("-", "--", ":", "-.")


def _finish(fig, path, plt):
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def _case(solution):
    sc = solution.scenario
    return (f"{solution.backend or 'run'}, mu = {sc.rbrsd.mu:g}, k = {sc.sheave.k:g}, "
            f"t = {solution.t[0]:g}-{solution.t[-1]:g} s")


def _mark_crossings(ax, solution, side, label=True):
    """Vertical lines at the predicted first-mode resonances (k v / R line) of one hoisting rope."""
    from .analysis import resonance_crossings
    t0, t1 = solution.t[0], solution.t[-1]
    for rope, ls, txt in ((f"hoisting_{side}", "--", "predicted (M_C)"),
                          (f"hoisting_{side}+branch", ":", "predicted (M_C + branch)")):
        for k, c in enumerate(c for c in resonance_crossings(solution.scenario, ropes=(rope,),
                                                             multiples=(1,), trip=solution.trip)
                              if t0 <= c["t"] <= t1):
            ax.axvline(c["t"], color="0.4", ls=ls, lw=1,
                       label=txt if (label and k == 0) else None)


def plot_fig5(solution, path=None, detrend=8.0):
    """Fig. 5: conveyance displacements q_CL, q_CR (positive down) from their static values q_C0
    (:func:`~exuhoist.results.analysis.conveyance_reference`) vs time; right column:
    the oscillating part (high-passed at 1/``detrend`` Hz), its Hilbert envelope, the
    resonance time (envelope peak) and the predicted crossings of the k v / R line."""
    from .analysis import (envelope, highpass, resonance_time, conveyance_reference,
                           _cruise_window, _uniform)
    plt = _mpl()
    t = np.asarray(solution.t, float)
    q0 = conveyance_reference(solution)
    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex=True)
    for j, side in enumerate(("left", "right")):
        q = np.asarray(solution.conveyance[:, j], float)
        ax = axes[j, 0]
        ax.plot(t, (q - q0[j]) * 1e3, lw=0.8, color="C0")
        ax.set_ylabel(f"q_C - q_C0 {side} [mm]")
        ax.set_title(f"{side.capitalize()} conveyance displacement from static "
                     f"(q_C0 = {q0[j] * 1e3:.1f} mm, positive down)")
        tu, qu = _uniform(t, q)
        osc = highpass(tu, qu, detrend)
        env = envelope(tu, qu, detrend=detrend)
        tr, amp = resonance_time(tu, qu, window=_cruise_window(solution), detrend=detrend)
        ax = axes[j, 1]
        ax.plot(tu, osc * 1e3, lw=0.6, color="C0", label=f"q_C high-passed at {1 / detrend:.3g} Hz")
        ax.plot(tu, env * 1e3, lw=1.5, color="C3", label="envelope (Hilbert)")
        ax.plot([tr], [amp * 1e3], "v", color="C3", ms=9, label=f"resonance {tr:.1f} s")
        _mark_crossings(ax, solution, side)
        ax.set_ylabel("oscillating part [mm]")
        ax.set_title(f"{side.capitalize()} conveyance: oscillation, envelope, resonance")
        ax.legend(loc="upper left", fontsize=7)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    fig.suptitle(f"Fig. 5  Conveyance dynamic displacements ({_case(solution)})")
    return _finish(fig, path, plt)


def plot_fig6(solution, path=None):
    """Fig. 6: torsional angular velocities phi_dot of the balance-rope ends (RBRSD) vs time;
    shaded where the swivel slips."""
    plt = _mpl()
    t = np.asarray(solution.t, float)
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    for j, side in enumerate(("left", "right")):
        ax = axes[j]
        w = np.asarray(solution.end_twist_rate[:, j], float)
        slip = np.asarray(solution.rbrsd_slip[:, j]) > 0.5
        if slip.any():
            ax.fill_between(t, 0, 1, where=slip, transform=ax.get_xaxis_transform(),
                            color="C1", alpha=0.15, lw=0, label="RBRSD slipping")
        ax.plot(t, w, lw=0.8, color="C0", label="phi_dot at the end")
        i = int(np.nanargmax(np.abs(w)))
        ax.plot(t[i], w[i], "o", color="C3", label=f"peak {w[i]:.3g} rad/s at {t[i]:.1f} s")
        ax.set_ylabel("angular velocity [rad/s]")
        ax.set_title(f"{side.capitalize()} end (RBRSD) torsional angular velocity")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    fig.suptitle(f"Fig. 6  End torsional angular velocities ({_case(solution)})")
    return _finish(fig, path, plt)


def plot_fig7(solution, path=None, y_top=0.0, static=None):
    """Fig. 7: largest lateral displacement of the loop region from the static shape at the same
    height: in plane (X: right = max, left = min) and out of plane (Z: front = max, back = min)."""
    from .analysis import lateral_extremes
    plt = _mpl()
    ext = lateral_extremes(solution, y_top=y_top, static=static)
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    for ax, (a, b, la, lb, name) in zip(axes, (
            (ext.x_right, ext.x_left, "right (+X)", "left (-X)", "in plane, X"),
            (ext.z_front, ext.z_back, "front (+Z)", "back (-Z)", "out of plane, Z"))):
        ax.plot(ext.t, a, lw=1, color="C0", label=la)
        ax.plot(ext.t, b, lw=1, color="C3", label=lb)
        for d in (a, b):
            if np.isfinite(d).any():
                i = int(np.nanargmax(np.abs(d)))
                ax.plot(ext.t[i], d[i], "o", color="k", ms=4)
                ax.annotate(f"{d[i]:.2f} m at {ext.t[i]:.1f} s", (ext.t[i], d[i]), fontsize=8,
                            xytext=(5, 5), textcoords="offset points")
        ax.axhline(0, color="0.5", lw=0.5)
        ax.set_ylabel("displacement [m]")
        ax.set_title(f"Maximum lateral displacement of the loop region (Y < {y_top:g} m), {name}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    fig.suptitle(f"Fig. 7  Balance-rope loop: largest lateral displacement from the static shape "
                 f"({_case(solution)})")
    return _finish(fig, path, plt)


def plot_fig8(solution, path=None, window=20.0, fmax=2.0, static=None):
    """Fig. 8: lateral displacement (X, Z) at the left observation point vs time and its
    time-frequency map (spectrogram, ``window`` s Hann), dominant frequency in the swing window."""
    from .analysis import observation_points, time_frequency, dominant_frequency, swing_window
    plt = _mpl()
    obs = observation_points(solution, static=static)
    t0, t1 = swing_window(solution, static=static)
    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), sharex=True)
    for k, (x, name) in enumerate(((obs.left_x, "in plane X"), (obs.left_z, "out of plane Z"))):
        ax = axes[0, k]
        ax.plot(obs.t, x, lw=0.8)
        ax.axvspan(t0, t1, color="C1", alpha=0.15, label="swing window")
        ax.set_ylabel("displacement [m]")
        ax.set_title(f"Left observation point (Y = {obs.y:g} m), {name}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
        ax = axes[1, k]
        f, tc, S = time_frequency(obs.t, x, window=window, fmax=fmax)
        if tc.size > 1:
            m = ax.pcolormesh(tc, f, S, shading="nearest", cmap="viridis")
            fig.colorbar(m, ax=ax, label="amplitude [m]")
        fd = dominant_frequency(obs.t, x, t0, t1)
        if np.isfinite(fd):
            ax.plot([t0, t1], [fd, fd], "w--", lw=1.5)
            ax.text(t0, fd, f" {fd:.2f} Hz", color="w", va="bottom", fontsize=9)
        ax.set_ylim(0, fmax)
        ax.set_ylabel("frequency [Hz]")
        ax.set_xlabel("time t [s]")
        ax.set_title(f"Time-frequency map ({window:g} s Hann window), {name}")
    fig.suptitle(f"Fig. 8  Lateral vibration at the left observation point, "
                 f"{solution.scenario.output.observation_depth:g} m below the left attachment "
                 f"at t = 0 ({_case(solution)})")
    return _finish(fig, path, plt)


def plot_fig9(solution, path=None, times=None, window=40.0, static=None):
    """Fig. 9: rope configuration X-Y and Z-Y near the loop at ``times`` (default
    output.configuration_times); times outside the run are replaced by the closest stored one."""
    from .analysis import closest_times, static_reference
    plt = _mpl()
    times = solution.scenario.output.configuration_times if times is None else times
    idx, inside = closest_times(solution.t, times)
    r = np.asarray(solution.balance_rope.r, float)
    r_s = static_reference(solution, static)
    y_low = min(r_s[:, 1].min(), r[idx][:, :, 1].min())
    fig, axes = plt.subplots(1, 2, figsize=(11, 7), sharey=True)
    sel = r_s[:, 1] <= y_low + window
    for ax, c in zip(axes, (0, 2)):
        ax.plot(r_s[sel, c], r_s[sel, 1], "k--", lw=1, label="static")
    notes = []
    drawn = {}
    for i, ok, want in zip(idx, inside, np.atleast_1d(times)):
        if not ok:
            notes.append(f"{want:g} s")
        drawn.setdefault(int(i), []).append("" if ok else f"{want:g}")
    for k, (i, wants) in enumerate(drawn.items()):
        ri = r[i]
        sel = ri[:, 1] <= y_low + window
        far = [w for w in wants if w]
        lab = f"t = {solution.t[i]:.2f} s" + (f" (closest to {', '.join(far)} s)" if far else "")
        for ax, c in zip(axes, (0, 2)):
            ax.plot(ri[sel, c], ri[sel, 1], lw=1.5, color=f"C{k}", label=lab)
        for j, rope in enumerate(solution.balance_ropes[1:], start=1):   # the rest of a set
            rj = np.asarray(rope.r[i], float)
            sj = rj[:, 1] <= y_low + window
            for ax, c in zip(axes, (0, 2)):
                ax.plot(rj[sj, c], rj[sj, 1], lw=1.0, color=f"C{k}", ls=SET_STYLES[j % 4],
                        label=f"rope {j}" if k == 0 else None)
    axes[0].set_xlabel("X (in plane) [m]")
    axes[1].set_xlabel("Z (out of plane) [m]")
    axes[0].set_ylabel("Y (height) [m]")
    axes[0].set_title("In plane, X-Y")
    axes[1].set_title("Out of plane, Z-Y")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    title = f"Fig. 9  Balance-rope configuration near the loop ({_case(solution)})"
    if notes:
        title += f"\nrequested {', '.join(notes)} outside the run: closest stored time shown"
    fig.suptitle(title)
    return _finish(fig, path, plt)


def plot_fig10(solution, path=None, static=None):
    """Fig. 10: phase portraits (lateral displacement vs velocity) at both observation points,
    in plane (X) and out of plane (Z), coloured by time."""
    from matplotlib.collections import LineCollection
    from .analysis import observation_points
    plt = _mpl()
    obs = observation_points(solution, static=static)
    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    norm = plt.Normalize(obs.t[0], obs.t[-1])
    lc = None
    for ax, (x, v, name) in zip(axes.ravel(), (
            (obs.left_x, obs.left_vx, "left point, in plane X"),
            (obs.left_z, obs.left_vz, "left point, out of plane Z"),
            (obs.right_x, obs.right_vx, "right point, in plane X"),
            (obs.right_z, obs.right_vz, "right point, out of plane Z"))):
        pts = np.stack([x, v], axis=1)
        seg = np.stack([pts[:-1], pts[1:]], axis=1)
        ok = np.isfinite(seg).all(axis=(1, 2))
        lc = LineCollection(seg[ok], cmap="viridis", norm=norm, lw=0.8)
        lc.set_array(obs.t[:-1][ok])
        ax.add_collection(lc)
        if ok.any():
            ax.set_xlim(*_pad(seg[ok][:, :, 0]))
            ax.set_ylim(*_pad(seg[ok][:, :, 1]))
        ax.plot([0], [0], "k+", ms=10)
        ax.set_xlabel("displacement [m]")
        ax.set_ylabel("velocity [m/s]")
        ax.set_title(name)
        ax.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.08, right=0.86, wspace=0.35, hspace=0.35, top=0.9)
    if lc is not None:
        fig.colorbar(lc, cax=fig.add_axes([0.89, 0.15, 0.02, 0.7]), label="time t [s]")
    fig.suptitle(f"Fig. 10  Phase portraits at the observation points (Y = {obs.y:g} m) "
                 f"({_case(solution)})")
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def _pad(a):
    lo, hi = float(np.min(a)), float(np.max(a))
    d = 0.05 * (hi - lo) or 1e-6
    return lo - d, hi + d


def plot_campbell(solution, path=None, fmax=3.0):
    """Campbell chart: hoisting-rope first/second longitudinal frequencies (end mass M_C, and
    M_C + hanging balance-rope branch), balance-rope branch estimates, the excitation lines
    k v / R and 2 k v / R (in Hz) over the trip; first-mode crossings marked. ``solution`` may
    also be a Scenario (then its own trip is drawn; a Solution's stored trip otherwise)."""
    from .analysis import campbell
    from ..model.trip import Trip
    plt = _mpl()
    sc = getattr(solution, "scenario", solution)
    trip = getattr(solution, "trip", None)
    if not isinstance(trip, Trip):          # a Scenario (its .trip is the TripSpec)
        trip = Trip(sc)
    cb = campbell(sc, trip=trip)
    fig, ax = plt.subplots(figsize=(12, 8.5))
    for key, color, name in (("left", "C0", "hoisting left"), ("right", "C3", "hoisting right")):
        f = getattr(cb, f"f_hoisting_{key}")
        fb = getattr(cb, f"f_hoisting_{key}_branch")
        ax.plot(cb.t, f[:, 0], color=color, lw=2, label=f"{name}, mode 1 (end mass M_C)")
        if f.shape[1] > 1:
            ax.plot(cb.t, f[:, 1], color=color, lw=1, label=f"{name}, mode 2")
        ax.plot(cb.t, fb[:, 0], color=color, lw=1.5, ls="--",
                label=f"{name}, mode 1 (M_C + branch)")
    for key, color in (("left", "C2"), ("right", "C4")):
        ax.plot(cb.t, getattr(cb, f"f_balance_{key}")[:, 0], color=color, lw=1.5, ls=":",
                label=f"balance rope {key} branch, mode 1 (estimate)")
    for j, m in enumerate(cb.multiples):
        ax.plot(cb.t, cb.f_excitation[:, j], color="k", lw=1.5, ls="-" if j == 0 else "-.",
                label=f"excitation {m:g} k v / R")
    cw = trip.cruise_window() or (np.nan, np.nan)
    for c in cb.crossings:
        if c["f"] <= fmax:
            ax.plot(c["t"], c["f"], "o", mfc="none", mec="k", ms=7)
            if cw[0] <= c["t"] <= cw[1]:                     # label the cruise crossings only
                ax.annotate(f"{c['t']:.1f} s", (c["t"], c["f"]), fontsize=8, xytext=(3, 5),
                            textcoords="offset points")
    if hasattr(solution, "t"):
        ax.axvspan(solution.t[0], solution.t[-1], color="0.95", zorder=0, label="simulated span")
    ax.set_ylim(0, fmax)
    ax.set_xlim(cb.t[0], cb.t[-1])
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("frequency [Hz]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, ncol=3)
    ax.set_title(f"Campbell chart: longitudinal rope frequencies along the trip vs the excitation "
                 f"lines (k = {sc.sheave.k:g}, R = {sc.sheave.R:g} m)\ncircles: crossings "
                 f"(times labelled in the cruise phase); balance-rope branches: fixed-free "
                 f"estimate")
    return _finish(fig, path, plt)


def plot_clearance(solution, path=None, contact_distance=None):
    """The loop's clearance to itself over time (analysis.branch_clearance): the collision
    check. With rope-rope contact on (scenario.contact, exuhoist/model/contact.py) a third panel
    shows the total contact force; without it, a clearance below the rope diameter means the
    rope passed through itself and the result after that time is not physical."""
    from .analysis import branch_clearance
    plt = _mpl()
    if contact_distance is None:
        contact_distance = solution.scenario.contact.diameter
    cl = branch_clearance(solution)
    force = solution.info.get("contact_force")
    rows = 3 if force is not None else 2
    fig, ax = plt.subplots(rows, 1, figsize=(11, 5.5 + 2 * (rows - 2)), sharex=True,
                           gridspec_kw=dict(height_ratios=(2, 1, 1)[:rows]))
    ax[0].semilogy(cl.t, np.maximum(cl.distance, 1e-3), lw=1, color="C0",
                   label="smallest distance between points > %g m apart along the rope" % cl.min_arc)
    ax[0].axhline(contact_distance, color="C3", ls="--", lw=1,
                  label=f"contact: {contact_distance * 1e3:g} mm (rope diameter)")
    ok = np.isfinite(cl.distance)
    if ok.any():
        i = int(np.nanargmin(cl.distance))
        ax[0].plot(cl.t[i], max(cl.distance[i], 1e-3), "ko")
        ax[0].annotate(f"{cl.distance[i]:.3f} m at {cl.t[i]:.2f} s (y = {cl.y[i]:.1f} m)",
                       (cl.t[i], max(cl.distance[i], 1e-3)), textcoords="offset points",
                       xytext=(-200, 10), fontsize=8)
        hit = np.flatnonzero(ok & (cl.distance < contact_distance))
        if hit.size:
            for a in ax:
                a.axvspan(cl.t[hit[0]], cl.t[-1], color="C3", alpha=0.1)
    ax[0].set_ylabel("clearance [m]")
    ax[0].legend(fontsize=8, loc="lower left")
    ax[0].grid(alpha=0.3, which="both")
    ax[1].plot(cl.t, cl.y, lw=1, color="C2")
    ax[1].set_ylabel("height of the\nclosest pair [m]")
    ax[1].grid(alpha=0.3)
    if force is not None:
        f = np.asarray(force, float)
        ax[2].plot(solution.t[:f.size], f * 1e-3, lw=1, color="C3")
        ov = np.asarray(solution.info.get("contact_overlap", [0.0]), float)
        ax[2].set_ylabel("contact force\n[kN]")
        ax[2].set_title(f"rope-rope contact (penalty): largest overlap {1e3 * ov.max():.1f} mm "
                        f"of the {1e3 * contact_distance:g} mm diameter", fontsize=9)
        ax[2].grid(alpha=0.3)
    ax[-1].set_xlabel("time t [s]")
    fig.suptitle(f"Balance-rope loop: clearance between its branches (the loop region, Y < "
                 f"{cl.y_top:g} m) ({_case(solution)})", fontsize=11)
    fig.tight_layout()
    return _finish(fig, path, plt)


def plot_rope_set(solution, path=None, window=20.0):
    """Several balance ropes (clearance.py): the distance between each pair of ropes over time
    (neighbours bold) against the rope diameter, with the first contact; the linking integral
    of each pair over the loop region (twining); and the ropes near the loop, X-Y and Z-Y, at
    the neighbours' closest approach (the closest points marked), ``window`` m above the
    lowest node."""
    from ..model.clearance import clearance_history, polyline_distance
    plt = _mpl()
    cl = clearance_history(solution)
    if cl is None:
        raise ValueError("plot_rope_set needs a solution with several balance ropes")
    fig = plt.figure(figsize=(12, 10))
    gs = fig.add_gridspec(3, 2, height_ratios=(1.3, 0.8, 1.6))
    ax_d, ax_l = fig.add_subplot(gs[0, :]), fig.add_subplot(gs[1, :])
    nb = set(cl.neighbours.tolist())
    for c, (i, j) in enumerate(cl.pairs):
        style = dict(lw=1.2 if c in nb else 0.7, alpha=1.0 if c in nb else 0.6)
        ax_d.semilogy(cl.t, np.maximum(cl.distance[:, c], 1e-4), label=f"ropes {i}-{j}", **style)
        ax_l.plot(cl.t, cl.linking[:, c], label=f"ropes {i}-{j}", **style)
    ax_d.axhline(cl.diameter, color="k", ls="--", lw=1,
                 label=f"contact: {1e3 * cl.diameter:g} mm (rope diameter)")
    hit = np.argwhere(cl.distance < cl.diameter)
    if hit.size:
        k, c = hit[0]
        ax_d.plot(cl.t[k], max(cl.distance[k, c], 1e-4), "ko")
        ax_d.annotate(f"first contact {cl.t[k]:.2f} s, ropes {cl.pairs[c][0]}-{cl.pairs[c][1]}, "
                      f"{cl.height[k, c]:.1f} m above the loop bottom",
                      (cl.t[k], max(cl.distance[k, c], 1e-4)), textcoords="offset points",
                      xytext=(10, -14), fontsize=8)
        touching = cl.touching > 0
        for a in (ax_d, ax_l):
            a.fill_between(cl.t, 0, 1, where=touching, color="C3", alpha=0.12,
                           transform=a.get_xaxis_transform(), lw=0)
    ax_d.set_ylabel("distance between\ncentre lines [m]")
    ax_d.legend(fontsize=8, loc="lower left", ncol=2)
    ax_l.set_ylabel("linking integral\n(loop region)")
    ax_l.set_xlabel("time t [s]")
    for a in (ax_d, ax_l):
        a.grid(alpha=0.3, which="both")
    cols = sorted(nb)
    k, c = np.unravel_index(int(np.argmin(cl.distance[:, cols])), (cl.t.size, len(cols)))
    c = cols[c]
    R = [np.asarray(rope.r[k], float) for rope in solution.balance_ropes]
    y_low = min(float(r[:, 1].min()) for r in R)
    a, b = cl.pairs[c]
    _, A, B = polyline_distance(R[a], R[b])
    for ax, comp, name in ((fig.add_subplot(gs[2, 0]), 0, "X (in plane)"),
                           (fig.add_subplot(gs[2, 1]), 2, "Z (out of plane)")):
        for j, r in enumerate(R):
            sel = r[:, 1] <= y_low + window
            ax.plot(r[sel, comp], r[sel, 1], lw=1.3, ls=SET_STYLES[j % 4], label=f"rope {j}")
        ax.plot([A[comp], B[comp]], [A[1], B[1]], "ko", ms=4, label="closest points")
        ax.set_xlabel(f"{name} [m]")
        ax.set_ylabel("Y (height) [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"t = {cl.t[k]:.2f} s: ropes {a}-{b} {cl.distance[k, c]:.3f} m apart",
                     fontsize=9)
    fig.suptitle(f"{len(R)} balance ropes, {solution.scenario.balance_rope.spacing:g} m apart: "
                 f"clearance and twining ({_case(solution)})", fontsize=11)
    return _finish(fig, path, plt)


def _loop_frame(solution, i):
    """(s (n,), arc from the lowest node (n,)) of output i."""
    s = np.asarray(solution.balance_rope.node_s(i), float)
    low = int(np.argmin(np.asarray(solution.balance_rope.r[i])[:, 1]))
    return s, s - s[low]


def _need_sections(solution):
    if getattr(solution.balance_rope, "axial_force", None) is None:
        raise ValueError("this solution stores no section forces of the balance rope (a file "
                         "of format 1-2, or a run of a backend that does not record them)")


def plot_section_forces(solution, path=None, times=None, window=30.0):
    """The balance rope's section forces (recovered from the element equilibrium:
    results/sections.py) along the rope at ``times`` (default: four spread over the run; the
    closest stored outputs are drawn): tension along the whole rope; tension and |bending
    moment| within ``window`` m of arc of the loop's lowest node, against the arc length from
    it."""
    from .analysis import closest_times
    _need_sections(solution)
    plt = _mpl()
    t = np.asarray(solution.t, float)
    times = np.linspace(t[0], t[-1], 4) if times is None else np.atleast_1d(times)
    idx, _ = closest_times(t, times)
    idx = list(dict.fromkeys(int(i) for i in idx))
    br = solution.balance_rope
    fig, axes = plt.subplots(3, 1, figsize=(10, 11))
    for k, i in enumerate(idx):
        s, d = _loop_frame(solution, i)
        N = np.asarray(br.axial_force[i], float)
        M = np.asarray(br.bending_moment[i], float)
        sel = np.abs(d) <= window
        lab = f"t = {t[i]:.2f} s"
        axes[0].plot(s, N * 1e-3, color=f"C{k}", lw=1.2, label=lab)
        axes[1].plot(d[sel], N[sel], color=f"C{k}", lw=1.2, marker=".", ms=3, label=lab)
        axes[2].plot(d[sel], M[sel], color=f"C{k}", lw=1.2, marker=".", ms=3, label=lab)
    axes[0].set_xlabel("material coordinate s from the left end [m]")
    axes[0].set_ylabel("tension N [kN]")
    axes[0].set_title("along the whole rope")
    for ax, y in ((axes[1], "tension N [N]"), (axes[2], "|bending moment| [N m]")):
        ax.set_xlabel("arc length from the loop's lowest node [m]")
        ax.set_ylabel(y)
    axes[1].set_title(f"near the loop (+-{window:g} m of arc)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Balance-rope section forces ({_case(solution)})")
    return _finish(fig, path, plt)


def plot_section_map(solution, path=None, window=30.0, n_arc=241):
    """Space-time maps of the balance rope's tension and |bending moment| (results/sections.py)
    within ``window`` m of arc of the loop's lowest node (the loop's own frame: the arc length
    from the lowest node of each output, ``n_arc`` points, linear between nodes) over time."""
    _need_sections(solution)
    plt = _mpl()
    t = np.asarray(solution.t, float)
    br = solution.balance_rope
    grid = np.linspace(-window, window, int(n_arc))
    maps = np.full((2, t.size, grid.size), np.nan)
    for i in range(t.size):
        _, d = _loop_frame(solution, i)
        for k, f in enumerate((br.axial_force, br.bending_moment)):
            maps[k, i] = np.interp(grid, d, np.asarray(f[i], float), left=np.nan, right=np.nan)
    fig, axes = plt.subplots(2, 1, figsize=(11, 9), sharex=True)
    for ax, m, name, cmap in ((axes[0], maps[0], "tension N [N]", "viridis"),
                              (axes[1], maps[1], "|bending moment| [N m]", "magma")):
        pc = ax.pcolormesh(t, grid, m.T, shading="nearest", cmap=cmap)
        fig.colorbar(pc, ax=ax, label=name)
        ax.set_ylabel("arc from the lowest node [m]")
    axes[1].set_xlabel("time t [s]")
    axes[0].set_title("tension")
    axes[1].set_title("bending moment")
    fig.suptitle(f"Balance-rope section forces at the loop over time ({_case(solution)})")
    return _finish(fig, path, plt)


def plot_loads(solution, path=None):
    """The hoist loads over the run, from the stored channels and the stored trip: travel speed
    and acceleration; hoisting-rope tensions at the sheave and at the conveyances; the sheave's
    slip margin exp(mu alpha) / (T_max / T_min) (slip below 1) with its smallest value; the
    conveyances' vertical accelerations (positive up) against the rigid hoist's +-a(t); the
    balance rope's pull on each conveyance (vertical, and its horizontal part). Emergency stops
    and creep phases are marked."""
    from .analysis import min_slip_margin
    plt = _mpl()
    t = np.asarray(solution.t, float)
    tr = solution.trip
    fig, ax = plt.subplots(5, 1, figsize=(11, 13), sharex=True,
                           gridspec_kw=dict(height_ratios=(1, 1.4, 1, 1, 1.2)))
    tt = np.linspace(t[0], t[-1], max(2000, t.size))
    ax[0].plot(tt, tr.v(tt), color="C0", lw=1.5, label="speed v")
    ax0b = ax[0].twinx()
    ax0b.plot(tt, tr.a(tt), color="C1", lw=1, label="acceleration a")
    ax0b.set_ylabel("a [m/s^2]", color="C1")
    ax[0].set_ylabel("v [m/s]", color="C0")
    ax[0].set_title(f"Trip ({tr.profile.source.get('profile', '')}): travel speed and "
                    f"acceleration", fontsize=10)
    for name, a, b in tr.segments:
        if name in ("emergency stop", "creep"):
            for x in ax:
                x.axvspan(a, b, color="C3" if name == "emergency stop" else "C2", alpha=0.08,
                          lw=0)
            ax[0].text(a, 0.0, f" {name}", fontsize=8, va="bottom",
                       color="C3" if name == "emergency stop" else "C2")
    missing = "not in this solution (written without these channels)"
    if getattr(solution, "sheave_tension", None) is None:
        for x in ax[1:]:
            x.text(0.5, 0.5, missing, transform=x.transAxes, ha="center", va="center")
        ax[-1].set_xlabel("time t [s]")
        fig.suptitle(f"Hoist loads ({_case(solution)})", fontsize=11)
        return _finish(fig, path, plt)
    Ts = np.asarray(solution.sheave_tension, float)
    Tc = np.asarray(solution.conveyance_tension, float)
    for j, side in enumerate(("left", "right")):
        ax[1].plot(t, Ts[:, j] * 1e-3, color=f"C{3 * j}", lw=1.2, label=f"{side}, at the sheave")
        ax[1].plot(t, Tc[:, j] * 1e-3, color=f"C{3 * j}", lw=1, ls="--",
                   label=f"{side}, at the conveyance")
        i = int(np.nanargmax(Ts[:, j]))
        ax[1].plot(t[i], Ts[i, j] * 1e-3, "v", color=f"C{3 * j}")
        ax[1].annotate(f"{Ts[i, j] * 1e-3:.1f} kN at {t[i]:.2f} s", (t[i], Ts[i, j] * 1e-3),
                       fontsize=8, xytext=(5, 3), textcoords="offset points")
    ax[1].set_ylabel("tension [kN]")
    ax[1].set_title("Hoisting-rope tension (static + dynamic)", fontsize=10)
    ax[1].legend(fontsize=8, ncol=2, loc="best")
    m = solution.sheave_slip_margin
    sh = solution.scenario.sheave
    ax[2].plot(t, m, color="C4", lw=1.2)
    if getattr(solution, "rope_sheave_tension", None) is not None:    # separate hoisting ropes
        for k, mk in enumerate(np.asarray(solution.rope_slip_margin, float).T):
            ax[2].plot(t, mk, color="C7", lw=0.6, alpha=0.8,
                       label="each hoisting rope in its groove" if k == 0 else None)
    ax[2].axhline(1.0, color="C3", ls="--", lw=1, label="slip (T_max / T_min = exp(mu alpha))")
    mm, tm = min_slip_margin(solution)
    if np.isfinite(mm):
        ax[2].plot(tm, mm, "o", color="k")
        ax[2].annotate(f"smallest {mm:.3f} at {tm:.2f} s", (tm, mm), fontsize=8, xytext=(5, -12),
                       textcoords="offset points")
    ax[2].set_ylabel("slip margin [-]")
    ax[2].set_title(f"Sheave traction margin exp(mu alpha) / (T_max / T_min), mu = "
                    f"{sh.mu_lining:g}, alpha = {np.degrees(sh.wrap_angle):g} deg", fontsize=10)
    ax[2].set_ylim(bottom=0)
    ax[2].legend(fontsize=8, loc="lower left")
    acc = np.asarray(solution.conveyance_acceleration, float)
    for j, (side, sg) in enumerate((("left", 1.0), ("right", -1.0))):
        ax[3].plot(t, acc[:, j], color=f"C{3 * j}", lw=1, label=f"{side} conveyance")
        ax[3].plot(tt, sg * tr.a(tt), color=f"C{3 * j}", lw=0.8, ls=":",
                   label=f"{side}, rigid hoist ({'+' if sg > 0 else '-'}a)")
    ax[3].set_ylabel("acceleration [m/s^2]")
    ax[3].set_title("Conveyance vertical acceleration (positive up)", fontsize=10)
    ax[3].legend(fontsize=8, ncol=2, loc="best")
    F = np.asarray(solution.attachment_force, float)
    ax4b = ax[4].twinx()
    for j, side in enumerate(("left", "right")):
        ax[4].plot(t, -F[:, j, 1] * 1e-3, color=f"C{3 * j}", lw=1.2,
                   label=f"{side}: downward pull [kN]")
        ax4b.plot(t, np.hypot(F[:, j, 0], F[:, j, 2]), color=f"C{3 * j}", lw=0.8, ls=":",
                  label=f"{side}: horizontal [N]")
    ax[4].set_ylabel("downward pull [kN]")
    ax4b.set_ylabel("horizontal force [N]")
    ax[4].set_title("Balance rope's force on the conveyances at the attachments", fontsize=10)
    h1, l1 = ax[4].get_legend_handles_labels()
    h2, l2 = ax4b.get_legend_handles_labels()
    ax[4].legend(h1 + h2, l1 + l2, fontsize=8, ncol=2, loc="best")
    ax[-1].set_xlabel("time t [s]")
    for x in ax:
        x.grid(True, alpha=0.3)
    fig.suptitle(f"Hoist loads ({_case(solution)})", fontsize=11)
    return _finish(fig, path, plt)


def plot_all(solution, out_dir, prefix=""):
    """Write all trip figures (FIGURES, SET_FIGURES for several balance ropes, SECTION_FIGURES
    when the run stored the balance rope's section forces) as PNG into ``out_dir``; returns
    the paths."""
    from pathlib import Path
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    funcs = {"fig5": plot_fig5, "fig6": plot_fig6, "fig7": plot_fig7, "fig8": plot_fig8,
             "fig9": plot_fig9, "fig10": plot_fig10, "campbell": plot_campbell,
             "clearance": plot_clearance, "loads": plot_loads, "rope_set": plot_rope_set,
             "section_forces": plot_section_forces, "section_map": plot_section_map}
    paths = []
    names = FIGURES + (SET_FIGURES if len(solution.balance_ropes) > 1 else ()) + (
        SECTION_FIGURES if getattr(solution.balance_rope, "axial_force", None) is not None
        else ())
    for name in names:
        p = out / f"{prefix}{name}.png"
        funcs[name](solution, path=p)
        paths.append(p)
    return paths
