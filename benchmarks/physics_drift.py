"""Does a faster setting move the physics? Two runs of the same trip compared on the
quantities engineers read off it, each against a stated bound.

    python benchmarks/physics_drift.py BASE_RUN NEW_RUN [--t-end 110]

BASE_RUN, NEW_RUN: run folders (``exuhoist run --out DIR``) or solution files of the same
scenario, BASE_RUN with the settings to keep (e.g. the default step), NEW_RUN with the one
tried. Compared up to ``--t-end`` (both runs must reach it), with the bounds:

- resonance times of the two conveyances (the Hilbert envelope's peak of the high-passed
  conveyance displacement in the cruise phase, results/analysis.py ``resonance_peak``):
  within 0.5 s;
- those envelope peaks: within 2 %;
- the peaks of |end twist rate| at both RBRSDs: within 5 %;
- the loop's lateral extremes (``lateral_extremes``: largest dX right and left, dZ front and
  back over the record): within 5 cm.

Prints one line per quantity (base, new, difference, bound, pass) and exits 1 if any fails.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import exuhoist
from exuhoist.results import analysis

BOUNDS = {"time": 0.5, "envelope": 0.02, "twist": 0.05, "extreme": 0.05}


def _load(path):
    p = Path(path)
    return exuhoist.load(p / "solution.npz" if p.is_dir() else p)


def quantities(sol, t_end):
    """The compared quantities of one run up to t_end: {name: (value, kind)}."""
    t = np.asarray(sol.t, float)
    keep = t <= t_end + 1e-9
    cw = sol.trip.cruise_window()
    win = (max(cw[0] + 8.0, t[0]), min(cw[1] - 8.0, t_end)) if cw else (t[0], t_end)
    out = {}
    for j, side in enumerate(("left", "right")):
        tr, amp, _ = analysis.resonance_peak(t[keep], sol.conveyance[keep, j], window=win)
        out[f"resonance_time_{side} [s]"] = (tr, "time")
        out[f"resonance_envelope_{side} [m]"] = (amp, "envelope")
        out[f"peak_abs_twist_rate_{side} [rad/s]"] = (
            float(np.nanmax(np.abs(sol.end_twist_rate[keep, j]))), "twist")
    ext = analysis.lateral_extremes(sol)
    k = np.asarray(ext.t, float) <= t_end + 1e-9
    for name, arr, f in (("x_right", ext.x_right, np.nanmax), ("x_left", ext.x_left, np.nanmin),
                         ("z_front", ext.z_front, np.nanmax), ("z_back", ext.z_back, np.nanmin)):
        out[f"loop_{name} [m]"] = (float(f(arr[k])), "extreme")
    return out


def compare(base, new, t_end):
    """Rows (name, base, new, difference, bound, ok); relative differences for the envelope
    and twist-rate peaks, absolute ones for times and extremes."""
    qb, qn = quantities(base, t_end), quantities(new, t_end)
    rows = []
    for name, (b, kind) in qb.items():
        n = qn[name][0]
        if kind in ("envelope", "twist"):
            d = abs(n - b) / abs(b) if b else abs(n - b)
        else:
            d = abs(n - b)
        ok = bool(np.isfinite(d) and d <= BOUNDS[kind]) or (np.isnan(b) and np.isnan(n))
        rows.append((name, b, n, d, BOUNDS[kind], ok, kind))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--t-end", type=float, default=110.0)
    a = ap.parse_args(argv)
    base, new = _load(a.base), _load(a.new)
    for s, p in ((base, a.base), (new, a.new)):
        if s.t[-1] < a.t_end - 1e-9:
            sys.exit(f"{p} ends at {s.t[-1]:g} s, before --t-end {a.t_end:g} s")
    rows = compare(base, new, a.t_end)
    print(f"{'quantity':38s} {'base':>12s} {'new':>12s} {'diff':>10s} {'bound':>8s}")
    for name, b, n, d, bound, ok, kind in rows:
        rel = "%" if kind in ("envelope", "twist") else ""
        dd, bb = (100 * d, 100 * bound) if rel else (d, bound)
        print(f"{name:38s} {b:12.6g} {n:12.6g} {dd:9.3g}{rel or ' '} {bb:7.3g}{rel or ' '} "
              f"{'ok' if ok else 'FAIL'}")
    bad = [r[0] for r in rows if not r[5]]
    print("all within bounds" if not bad else f"outside the bounds: {', '.join(bad)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
