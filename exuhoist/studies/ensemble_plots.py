"""The figures of an ensemble (ensemble.py): the percentile envelopes of its channels with the
nominal run drawn in, the probability of rope-rope contact before each time, the peak swing's
distribution over the members, and how fast the members part (the bands' widths and the loop
positions' spread on a log scale)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_ensemble"]

_PANELS = (("conveyance_left", "conveyance left [m]"),
           ("conveyance_right", "conveyance right [m]"),
           ("twist_rate_left", "end twist rate left [rad/s]"),
           ("twist_rate_right", "end twist rate right [rad/s]"),
           ("swing_in_plane", "loop swing in plane [m]"),
           ("swing_out_of_plane", "loop swing out of plane [m]"),
           ("sheave_tension_left", "sheave tension left [N]"),
           ("sheave_tension_right", "sheave tension right [N]"))


def plot_ensemble(res, out_dir) -> list:
    """``envelopes.png``, ``contact_and_swing.png`` and ``spread.png`` in ``out_dir``;
    returns their paths."""
    from matplotlib.figure import Figure
    percentiles = res.percentiles
    out_dir = Path(out_dir)
    t = res.t
    n = len(res.peak_swing)
    lo, q1, med, q3, hi = range(len(percentiles))
    fig = Figure(figsize=(11, 12))
    axes = fig.subplots(4, 2, sharex=True)
    for ax, (name, label) in zip(axes.flat, _PANELS):
        e = res.envelopes[name]
        ax.fill_between(t, e[lo], e[hi], color="C0", alpha=0.2,
                        label=f"{percentiles[lo]:g}-{percentiles[hi]:g} %")
        ax.fill_between(t, e[q1], e[q3], color="C0", alpha=0.4,
                        label=f"{percentiles[q1]:g}-{percentiles[q3]:g} %")
        ax.plot(t, e[med], color="C0", lw=1.0, label="median")
        ax.plot(t, res.nominal[name], color="k", lw=0.8, ls="--", label="nominal run")
        if np.isfinite(res.divergence_time):
            ax.axvline(res.divergence_time, color="C3", lw=0.8, ls=":")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    div = (f"; loops part by {res.divergence_distance:g} m at {res.divergence_time:.2f} s"
           if np.isfinite(res.divergence_time) else
           f"; loops within {res.divergence_distance:g} m throughout")
    fig.suptitle(f"ensemble of {n} runs (nominal included){div}", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.97, top=0.95, bottom=0.05, hspace=0.25)
    p1 = out_dir / "envelopes.png"
    fig.savefig(p1, dpi=90)
    fig = Figure(figsize=(11, 4))
    a, b = fig.subplots(1, 2)
    a.step(t, res.contact_probability, where="post", color="C3")
    a.set_xlabel("t [s]")
    a.set_ylabel("P(rope-rope contact before t)")
    a.set_ylim(-0.02, 1.02)
    a.grid(alpha=0.3)
    ps = np.sort(res.peak_swing[np.isfinite(res.peak_swing)])
    if ps.size:
        b.step(ps, np.arange(1, ps.size + 1) / ps.size, where="post", color="C0",
               label="members")
        b.axvline(res.peak_swing[0], color="k", ls="--", lw=0.8, label="nominal run")
        b.legend(fontsize=8)
    b.set_xlabel("peak in-plane swing of the loop [m]")
    b.set_ylabel("share of members at or below")
    b.grid(alpha=0.3)
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.15, top=0.92, wspace=0.3)
    p2 = out_dir / "contact_and_swing.png"
    fig.savefig(p2, dpi=90)
    p3 = out_dir / "spread.png"
    plot_spread(res).savefig(p3, dpi=90)
    return [p1, p2, p3]


def plot_spread(res):
    """How the members part: each channel's 5-95 % band width over the nominal run's range,
    and the largest distance of a member's loop (X, Z of the lowest node) from the nominal
    run's, both on a log scale, with the divergence distance."""
    from matplotlib.figure import Figure
    t = res.t
    fig = Figure(figsize=(11, 4))
    a, b = fig.subplots(1, 2)
    with np.errstate(all="ignore"):
        for k, name in enumerate(n for n, _ in _PANELS):
            e = res.envelopes[name]
            rng = np.ptp(res.nominal[name][np.isfinite(res.nominal[name])]) \
                if np.isfinite(res.nominal[name]).any() else np.nan
            a.semilogy(t, (e[-1] - e[0]) / rng, lw=0.9, color=f"C{k}", label=name)
        loop = res.members.get("loop")
        if loop is not None and len(loop) > 1:
            d = np.linalg.norm(loop - loop[0][None], axis=2).max(axis=0)
            b.semilogy(t, d, color="C0", label="largest member - nominal")
    b.axhline(res.divergence_distance, color="C3", ls="--", lw=0.8,
              label=f"divergence distance {res.divergence_distance:g} m")
    a.set_ylim(1e-8, 2.0)          # a stuck end's twist rate: a band of round-off
    a.set_xlabel("t [s]")
    a.set_ylabel("5-95 % band / nominal range")
    a.legend(fontsize=6, ncol=2)
    a.grid(alpha=0.3, which="both")
    b.set_xlabel("t [s]")
    b.set_ylabel("loop position spread [m]")
    b.legend(fontsize=8)
    b.grid(alpha=0.3, which="both")
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.15, top=0.92, wspace=0.3)
    return fig
