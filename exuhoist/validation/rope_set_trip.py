"""The paper trip with 2 and 3 balance ropes 0.6 m apart: do neighbours collide, when and where,
and does the lay direction change it?

    python -m exuhoist.validation.rope_set_trip RUN [--spacing 0.6] [--out DIR]

RUN is a stored single-rope run of the paper trip (a run folder or its solution.npz; made by
``exuhoist run examples/paper_case.toml --out RUN``). The paper models the set of balance ropes
as one equivalent rope; split into N ropes of 1/N section each, the set moves exactly as that
rope, each rope moved to its Z offset and, for the opposite lay, mirrored in Z
(exuhoist/results/equivalent_set.py, checked against a run of the set itself in
tests/results/test_equivalent_set.py), until two ropes first touch. So the run answers, at the cost of
the clearance measures only:
  * the first contact between ropes (time, height above the loop bottom, pair): exact;
  * after it, how often and where the equivalent rope's motion would bring the ropes together
    (they then pass through each other in the construction, so this part is an indication of
    the paper's warning, not the set's motion: a run of the set itself starts from there).
Lay layouts: all the same lay, alternating (+1, -1, ...) and alternating the other way round
(-1, +1, ...; the rope at the most negative Z first). Writes ``rope_set_trip.json`` (the
summary of every case), ``rope_set_trip.png`` (neighbours' distance over the trip) and, for
each case, ``<case>.png`` (plots.plot_rope_set) and a ray-traced snapshot of the loop at the
first contact, oblique and from the side (``<case>_first_contact_loop_3d_0000.png``,
``..._loop_side_0000.png``; render.render_solution) into DIR.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from exuhoist.model.clearance import clearance_summary, rope_pairs
from exuhoist.results.equivalent_set import equivalent_set, lay_layouts

COUNTS = (2, 3)


def cases():
    """{name: (count, lays)} of the studied sets."""
    out = {}
    for n in COUNTS:
        for name, lays in lay_layouts(n).items():
            out[f"{n}_ropes_{name}"] = (n, lays)
    return out


def study(solution, spacing=0.6, progress=True):
    """{case: (set Solution with every output, summary dict)} for every case of ``cases()``."""
    cache, out = {}, {}
    for name, (n, lays) in cases().items():
        wall = time.perf_counter()
        s = equivalent_set(solution, n, spacing=spacing, lays=lays, until_contact=False,
                           cache=cache)
        summ = clearance_summary(s)
        d = np.asarray(s.info["rope_clearance"], float)
        D = float(s.scenario.contact.diameter)
        touching = np.any(d < D, axis=1)
        dt = float(np.median(np.diff(s.t)))
        summ.update(count=n, lays=list(lays), spacing=spacing,
                    static_clearance=d[0].tolist(),
                    seconds_touching=float(touching.sum() * dt),
                    outputs_touching=int(touching.sum()))
        out[name] = (s, summ)
        if progress:
            print(f"  {name}: {time.perf_counter() - wall:.0f} s", flush=True)
    return out


def _table(results):
    rows = ["| case | lays | static clearance [m] | first contact [s] | height above the "
            "loop bottom [m] | pair | time touching [s] | max abs linking |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, (_, s) in results.items():
        t0 = s["t_first_rope_contact"]
        rows.append(f"| {name} | {', '.join(f'{v:+d}' for v in s['lays'])} | "
                    f"{min(s['static_clearance']):.3f} | "
                    f"{'none' if not np.isfinite(t0) else f'{t0:.2f}'} | "
                    f"{s['y_first_rope_contact']:.2f} | {s['pair_first_rope_contact']} | "
                    f"{s['seconds_touching']:.2f} | {s['max_abs_rope_linking']:.2f} |")
    return "\n".join(rows)


def plot_overview(results, path):
    from exuhoist.results.plots import _mpl
    plt = _mpl()
    fig, axes = plt.subplots(len(COUNTS), 1, figsize=(12, 4 * len(COUNTS)), sharex=True)
    for ax, n in zip(np.atleast_1d(axes), COUNTS):
        for k, (name, (s, summ)) in enumerate(x for x in results.items() if x[1][1]["count"] == n):
            d = np.asarray(s.info["rope_clearance"], float)
            pairs = rope_pairs(n)
            nb = np.flatnonzero(pairs[:, 1] == pairs[:, 0] + 1)
            lab = f"lays {', '.join(f'{v:+d}' for v in summ['lays'])}"
            ax.semilogy(s.t, np.maximum(d[:, nb].min(axis=1), 1e-3), lw=0.8, color=f"C{k}",
                        label=lab)
            t0 = summ["t_first_rope_contact"]
            if np.isfinite(t0):
                ax.axvline(t0, color=f"C{k}", ls=":", lw=1)
        D = float(s.scenario.contact.diameter)
        ax.axhline(D, color="k", ls="--", lw=1, label=f"contact ({1e3 * D:g} mm)")
        ax.set_ylabel("smallest distance of\nneighbouring ropes [m]")
        ax.set_title(f"{n} ropes, {summ['spacing']:g} m apart (first contact dotted)", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="lower left")
    np.atleast_1d(axes)[-1].set_xlabel("time t [s]")
    fig.suptitle("The paper trip's equivalent balance rope split into ropes of equal section",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a single-rope run of the paper trip (folder or solution.npz)")
    ap.add_argument("--spacing", type=float, default=0.6)
    ap.add_argument("--out", default="exuhoist-validation/rope_set_trip")
    ap.add_argument("--no-render", action="store_true", help="skip the ray-traced snapshots")
    a = ap.parse_args(argv)
    from exuhoist.results.plots import plot_rope_set
    from exuhoist.render import render_solution, resolve_solution_path
    from exuhoist.results.solution import load
    sol = load(resolve_solution_path(a.run))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    results = study(sol, a.spacing)
    summary = {k: s for k, (_, s) in results.items()}
    from ..files import write_json
    write_json(out / "rope_set_trip.json", summary, indent=1)
    plot_overview(results, out / "rope_set_trip.png")
    for name, (s, summ) in results.items():
        plot_rope_set(s, out / f"{name}.png")
        t0 = summ["t_first_rope_contact"]
        if not a.no_render and np.isfinite(t0):
            for view in ("loop_3d", "loop_side"):
                render_solution(s, out, view=view, times=[t0], gif=False,
                                prefix=f"{name}_first_contact_{view}")
    print(_table(results))
    print(f"written to {out}")


if __name__ == "__main__":
    main()
