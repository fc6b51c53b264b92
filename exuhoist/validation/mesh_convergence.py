"""Mesh convergence of the meshes that follow the loop: the paper's Table 2 pattern (421
elements) and a 64 m fine part, each either re-meshed with the loop (loop-following) or as
the axially moving mesh (the nodes stay with the loop while the material flows through them,
exuhoist/model/moving_mesh.py), against a fixed mesh that is at least as fine everywhere, with
0.2 m elements over all the rope material that passes through the loop in the window.

    python -m exuhoist.validation.mesh_convergence [--t-end 30] [--only NAME]
        [--out exuhoist-validation/mesh_convergence]

Quantities (each compared as max_t |loop-following - fine| / max_t |fine|, tolerance 2 %; the
loop's extremes against the loop's peak in that direction, either side):
conveyance dynamic displacements q_C - q_C0 (left, right); the lateral displacements at the two
observation points (X and Z, analysis.observation_points); the loop's largest in-plane and
out-of-plane displacements from the static shape (analysis.lateral_extremes, Fig. 7).
Each run measures from its own static equilibrium. Both runs are resumable (out/<name>).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from exuhoist import Scenario, Trip
from exuhoist.results.analysis import conveyance_reference, lateral_extremes, observation_points
from exuhoist.model.mesh import balance_rope_mesh

TOLERANCE = 0.02
# name: (mesh, how it follows the loop)
RUNS = {"loop_following": ("table2", "loop_following"), "fine": ("fine", None),
        "loop_following_long": ("long", "loop_following"),
        "moving_mesh": ("table2", "moving_mesh"), "moving_mesh_long": ("long", "moving_mesh")}


def fine_scenario(scenario, t_end, margin=12.8, h_fine=0.2):
    """Scenario with a fixed mesh: Table 2's transitions around one long 0.2 m part V from
    25.6 m to past the loop's material position at t_end (s_loop(t) = s_loop(0) + s(t)) plus
    a margin; the rest as Table 2 (3.2 m)."""
    base = balance_rope_mesh(scenario)
    lengths = list(scenario.mesh.part_lengths)
    v0 = sum(lengths[:4])
    s_end = 33.6 + float(Trip(scenario).s(t_end)) + margin
    lengths[4] = round(float(np.ceil((s_end - v0) / 3.2) * 3.2), 9)   # the 3.2 m lattice
    lengths[8] = float(scenario.balance_rope.length - sum(lengths[:8]))
    if lengths[8] <= 3.2:
        raise ValueError("window too long for a fixed fine mesh")
    sc = scenario.with_updates({"mesh.mode": "explicit", "mesh.part_lengths": tuple(lengths)})
    assert balance_rope_mesh(sc).n_elements > base.n_elements
    return sc


def long_fine_part(scenario):
    """Table 2's element sizes with a 64.4 m part V (0.2 m) and one element in each left
    transition, so that the loop region (about 33 m up each branch from the bottom) is fine
    while the pattern follows the loop; on the 3.2 m lattice, so loop following works."""
    lengths = (3.2, 1.6, 0.8, 0.4, 64.4, 6.4, 6.4, 6.4)
    rest = round(float(scenario.balance_rope.length - sum(lengths)), 9)
    return scenario.with_updates({"mesh.mode": "explicit", "mesh.part_lengths": lengths + (rest,)})


def _series(sol):
    t = sol.t
    q0 = conveyance_reference(sol)
    out = {"conveyance_left": sol.conveyance[:, 0] - q0[0],
           "conveyance_right": sol.conveyance[:, 1] - q0[1]}
    obs = observation_points(sol)
    for side in ("left", "right"):
        out[f"obs_{side}_x"] = getattr(obs, f"{side}_x")
        out[f"obs_{side}_z"] = getattr(obs, f"{side}_z")
    ext = lateral_extremes(sol)
    for k in ("x_right", "x_left", "z_front", "z_back"):
        out[f"loop_{k}"] = getattr(ext, k)
    return t, out


def compare(sol_lf, sol_fine):
    t1, a = _series(sol_lf)
    t2, b = _series(sol_fine)
    n = min(t1.size, t2.size)
    if not np.allclose(t1[:n], t2[:n]):
        raise ValueError("the two runs have different output times")
    rows = []
    # the peak a difference is measured against: the quantity's own, except for the loop's
    # extremes, measured against the peak of the loop's displacement in that direction (either
    # side): "2 % of the peak lateral displacement"
    family = {"loop_x_right": ("loop_x_right", "loop_x_left"),
              "loop_x_left": ("loop_x_right", "loop_x_left"),
              "loop_z_front": ("loop_z_front", "loop_z_back"),
              "loop_z_back": ("loop_z_front", "loop_z_back")}
    for k in a:
        x, y = np.asarray(a[k][:n]), np.asarray(b[k][:n])
        ok = np.isfinite(x) & np.isfinite(y)
        peak = max(float(np.nanmax(np.abs(np.asarray(b[j][:n])))) for j in family.get(k, (k,)))
        err = float(np.max(np.abs(x[ok] - y[ok]))) if ok.any() else float("nan")
        rows.append(dict(quantity=k, peak_fine=peak, max_difference=err,
                         relative=err / peak if peak > 0 else float("nan"),
                         passed=bool(err <= TOLERANCE * peak)))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--out", default="exuhoist-validation/mesh_convergence")
    ap.add_argument("--only", choices=RUNS, default=None)
    a = ap.parse_args(argv)
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    from exuhoist.results.solution import load
    out = Path(a.out)
    sc = Scenario.paper()
    meshes = {"table2": sc, "fine": fine_scenario(sc, a.t_end), "long": long_fine_part(sc)}
    sols = {}
    for name, (mesh, follow) in RUNS.items():
        s = meshes[mesh]
        d = out / name
        if a.only and name != a.only:
            if (d / "solution.npz").exists():
                sols[name] = load(d / "solution.npz")
            continue
        m = balance_rope_mesh(s)
        print(f"{name}: {m.n_elements} elements, {m.n_coordinates} coordinates, "
              f"following the loop: {follow or 'no'}")
        if (d / "solution.npz").exists() and float(load(d / "solution.npz").t[-1]) >= a.t_end - 1e-9:
            sols[name] = load(d / "solution.npz")
        elif (d / "checkpoint.npz").exists():
            sols[name] = resume(d, t_end=a.t_end)
        else:
            sols[name] = simulate(s, a.t_end, out_dir=d, **({"loop_following": False}
                                                              if follow is None else
                                                              {follow: True}))
        print(f"  wall {sols[name].info['wall_per_simulated_second']:.2f} s per simulated s")
    if "fine" not in sols:
        return 0
    result, ok_all = {}, True
    for name in RUNS:
        if name == "fine" or name not in sols:
            continue
        rows = compare(sols[name], sols["fine"])
        result[name] = rows
        print(f"\n{name} ({balance_rope_mesh(sols[name].scenario).n_elements} elements) vs fine "
              f"({balance_rope_mesh(sols['fine'].scenario).n_elements} elements), 0-{a.t_end:g} s")
        print(f"{'quantity':22s} {'peak (fine)':>12s} {'max diff':>10s} {'relative':>9s}  pass")
        for r in rows:
            print(f"{r['quantity']:22s} {r['peak_fine']:12.4g} {r['max_difference']:10.3g} "
                  f"{r['relative']:9.2%}  {r['passed']}")
        ok_all &= all(r["passed"] for r in rows)
    info = {n: {k: s.info.get(k) for k in ("n_coordinates", "wall_per_simulated_second",
                                           "remesh_count", "remesh_max_energy_jump",
                                           "remesh_max_force_jump")} for n, s in sols.items()}
    out.mkdir(parents=True, exist_ok=True)
    from ..files import write_json
    write_json(out / "mesh_convergence.json", dict(t_end=a.t_end, comparisons=result, runs=info))
    _plot(sols, out / "mesh_convergence.png")
    return 0 if ok_all else 1


def _plot(sols, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, sol in sols.items():
        t, s = _series(sol)
        ls = {"fine": "-", "loop_following": "--", "moving_mesh": "-."}.get(name, ":")
        ax[0].plot(t, s["conveyance_left"], ls, label=f"left, {name}")
        ax[0].plot(t, s["conveyance_right"], ls, label=f"right, {name}")
        ax[1].plot(t, s["obs_left_x"], ls, label=f"X, {name}")
        ax[1].plot(t, s["obs_left_z"], ls, label=f"Z, {name}")
        ax[2].plot(t, s["loop_x_right"], ls, label=f"in plane (+X), {name}")
        ax[2].plot(t, s["loop_z_front"], ls, label=f"out of plane (+Z), {name}")
    ax[0].set_ylabel("conveyance dyn. displ. [m]")
    ax[1].set_ylabel("left observation pt [m]")
    ax[2].set_ylabel("loop largest displ. [m]")
    ax[2].set_xlabel("t [s]")
    for x in ax:
        x.legend(fontsize=7, ncol=2)
        x.grid(alpha=0.3)
    fig.suptitle("Meshes that follow the loop vs a fixed 0.2 m mesh over the swept loop")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
