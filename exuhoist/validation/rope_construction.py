"""The paper's balance rope from a construction: which real rope gives Table 1's coefficients,
and what the difference does to the trip.

    python -m exuhoist.validation.rope_construction fit        # fit an 18x7 rope to Table 1
    python -m exuhoist.validation.rope_construction run [--t-end 20] [--out DIR]
        [--case table1|fitted]     # the trip with the fitted rope and with Table 1 (Exudyn;
                                   # each case's summary is written when it ends)
    python -m exuhoist.validation.rope_construction compare    # the table from the summaries
    python -m exuhoist.validation.rope_construction catalogue  # the catalogue's TOML (designs)

Fit: the paper gives Q_a, Q_b, Q_c, Q_d, EI and rho of its round balance rope but not the
rope. A rotation-resistant 18x7 rope with a steel core strand (WSC: 1x7 core, 6 strands laid
left, 12 strands laid right; every strand 1+6 wires, centre wire 1.1 x the others) is fitted
with Costello's theory (exuhoist.model.ropes) to the five targets Q_a, Q_bc = (Q_b + Q_c)/2, Q_d, EI,
rho and a diameter of 40 mm (the section behind the scenario's J_m default), in logarithms
(relative errors), the diameter weighted 5x. Free: E (190-210 GPa), the wire diameter, the
two rope lay angles (68-82 deg from the cross-section plane: lay lengths of about 5-11 rope
diameters) and the strands' wire lay angle (72-84 deg); the wire lay directions of the inner
strands and of the core strand are tried both ways (the outer strands are right regular lay:
wires left). nu = 0.3, 7850 kg/m^3. Six-strand ropes (6x19 with a fibre core or an IWRC, either
lay) cannot come near: at 40 mm their coupling is 20-95 % above Table 1's and their Q_d 12-61 %
below it (the script prints them); only a rope whose strand layers are laid against each other has the paper's low
coupling against its torsional stiffness, Q_bc^2 / (Q_a Q_d) = 0.18.

Run: the paper trip's first ``--t-end`` seconds (Exudyn backend) with the fitted rope and with
Table 1, each from its own static equilibrium; compared: conveyance peaks (high-passed), end
twist-rate peaks and the loop's in-plane and out-of-plane extremes (analysis.summary).
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

from exuhoist.model.ropes import Construction, Core, Layer, Material, Strand, catalogue, costello

PAPER = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42)
TARGET_D = 0.040
STEEL = Material(1.96e11, 0.3, 7850.0)
FIT_NAME = "18x7-wsc-40-paper-fit"


def _other(d):
    return "left" if d == "right" else "right"


def strand_1x7(delta, lay_angle, direction):
    """1+6 strand: centre wire 1.1 delta, six wires delta."""
    return Strand(Core("wire", 1.1 * delta), (Layer(6, direction, (delta,), lay_angle=lay_angle),))


def strand_1x19(delta, a1, a2, direction):
    """1+6+12 strand (the 6x19 class's plain construction), centre wire 1.1 delta."""
    return Strand(Core("wire", 1.1 * delta), (Layer(6, direction, (delta,), lay_angle=a1),
                                              Layer(12, direction, (delta,), lay_angle=a2)))


def rope_18x7(delta, a_in, a_out, a_w, inner_wires="right", core_wires="left", material=STEEL,
              name="", source=""):
    """18x7 WSC: core strand, 6 strands laid left, 12 strands laid right (wires left)."""
    return Construction(material, Core("strand", strand=strand_1x7(delta, a_w, core_wires)),
                        (Layer(6, "left", strand=strand_1x7(delta, a_w, inner_wires),
                               lay_angle=a_in),
                         Layer(12, "right", strand=strand_1x7(delta, a_w, "left"),
                               lay_angle=a_out)), name=name, source=source)


def rope_6_fc(strand_of, delta, a_rope, lang=False, fibre_density=900.0, name="", source=""):
    """Six strands right lay on a fibre core that just fills the gap between them."""
    st = strand_of(delta, "right" if lang else "left")
    from exuhoist.model.ropes import _assemble
    R_s = _assemble(st, STEEL, True, True, "costello")[0].R
    alpha = math.radians(a_rope)
    r_nb = R_s * math.sqrt(1.0 + 3.0 / math.sin(alpha) ** 2)
    return Construction(STEEL, Core("fibre", 2.0 * (r_nb - R_s), density=fibre_density),
                        (Layer(6, "right", strand=st, lay_angle=a_rope),), name=name,
                        source=source)


def rope_6x19_iwrc(delta, a_rope=72.5, name="", source=""):
    """6x19 (1+6+12) right regular lay round a 7x7 IWRC laid left whose diameter is 1.1 x
    a strand's (the outer strands rest on it with a small gap between them)."""
    from exuhoist.model.ropes import _assemble
    outer = strand_1x19(delta, 78.0, 75.0, "left")
    R_s = _assemble(outer, STEEL, True, True, "costello")[0].R

    def iwrc(dc):
        return Strand(Core("strand", strand=strand_1x7(dc, 78.0, "right")),
                      (Layer(6, "left", strand=strand_1x7(dc, 76.0, "right"), lay_angle=74.0),))
    R1 = _assemble(iwrc(1e-3), STEEL, True, True, "costello")[0].R      # linear in dc
    dc = 1e-3 * 1.1 * R_s / R1
    return Construction(STEEL, Core("strand", strand=iwrc(dc)),
                        (Layer(6, "right", strand=outer, lay_angle=a_rope),), name=name,
                        source=source)


def _scaled(build, d=TARGET_D):
    """build(delta) with delta chosen so that the rope's diameter is d (geometry is linear)."""
    d1 = costello(build(1e-3)).diameter
    return build(1e-3 * d / d1)


DESIGN = ("designed here, not a datasheet: the EN 12385 class {cls}; wires sized so that each "
          "layer rests on the one below (or closes on its neighbours) at {d} mm; {lays}; "
          "E = 196 GPa, nu = 0.3, 7850 kg/m^3 assumed")


def designs() -> list:
    """The catalogue's designed 40 mm ropes."""
    out = []
    out.append(_scaled(lambda s: rope_6_fc(lambda d, w: strand_1x7(d, 76.0, w), s, 72.5,
               name="6x7-fc-40", source=DESIGN.format(
                   cls="6x7, fibre core (polypropylene, 900 kg/m^3, solid section)", d=40,
                   lays="right regular lay, rope lay angle 72.5 deg (lay length 6.6 d), "
                        "wires 76 deg"))))
    out.append(_scaled(lambda s: rope_6_fc(lambda d, w: strand_1x19(d, 78.0, 75.0, w), s, 72.5,
               name="6x19-fc-40", source=DESIGN.format(
                   cls="6x19 (1-6-12 strands), fibre core (polypropylene, 900 kg/m^3)", d=40,
                   lays="right regular lay, rope lay angle 72.5 deg, wires 78 and 75 deg"))))
    out.append(_scaled(lambda s: rope_6_fc(lambda d, w: strand_1x19(d, 78.0, 75.0, w), s, 72.5,
               lang=True, name="6x19-fc-40-lang", source=DESIGN.format(
                   cls="6x19 (1-6-12 strands), fibre core (polypropylene, 900 kg/m^3)", d=40,
                   lays="right Lang's lay, rope lay angle 72.5 deg, wires 78 and 75 deg"))))
    out.append(_scaled(lambda s: rope_6x19_iwrc(s, name="6x19-iwrc-40", source=DESIGN.format(
        cls="6x19 (1-6-12 strands) with a 7x7 IWRC laid left", d=40,
        lays="right regular lay, rope lay angle 72.5 deg, wires 78 and 75 deg, IWRC 74 deg"))))
    out.append(_scaled(lambda s: rope_18x7(s, 76.0, 74.0, 78.0, name="18x7-wsc-40",
               source=DESIGN.format(cls="18x7 rotation resistant, steel core strand (WSC)",
                                    d=40, lays="inner 6 strands left at 76 deg, outer 12 "
                                    "strands right regular lay at 74 deg, wires 78 deg"))))
    return out


def published() -> list:
    """Catalogue entries whose geometry is published."""
    uj = Material(197.9e9, 0.3, 7850.0)
    feyrer = Material(1.96e11, 0.3, 7850.0)
    return [
        Construction(uj, Core("wire", 3.94e-3), (Layer(6, "right", (3.73e-3,), lay_angle=78.97),),
                     name="1x7-utting-jones-V",
                     source="Utting and Jones (1987), Int. J. Mech. Sci. 29, 605-619, Table 1: "
                            "seven-wire strand V, core 3.94 mm, wires 3.73 mm, lay angle 11.03 "
                            "deg from the axis, E = 197.9 GPa (nu = 0.3 and the density "
                            "assumed)"),
        Construction(feyrer, Core("wire", 1.35e-3),
                     (Layer(6, "right", (1.25e-3,), lay_angle=76.0),
                      Layer(12, "left", (1.25e-3,), lay_angle=76.0),
                      Layer(18, "right", (1.25e-3,), lay_angle=76.0)),
                     name="1x37-feyrer",
                     source="Feyrer, Wire Ropes, 2nd ed. (2015), Example 2.8: open spiral rope "
                            "1x37, centre wire 1.35 mm, 6/12/18 wires of 1.25 mm laid at 14 deg "
                            "from the axis, alternating (E, nu and the density assumed)"),
    ]


# -- the fit ----------------------------------------------------------------------------------
def _residuals(rs):
    Q_bc = 0.5 * (PAPER["Q_b"] + PAPER["Q_c"])
    return np.array([math.log(rs.Q_a / PAPER["Q_a"]), math.log(rs.Q_bc / Q_bc),
                     math.log(rs.Q_d / PAPER["Q_d"]), math.log(rs.EI / PAPER["EI"]),
                     math.log(rs.rho / PAPER["rho"]), 5.0 * math.log(rs.diameter / TARGET_D)])


def fit(verbose=True):
    """Least-squares fit of the 18x7 WSC family (module docstring); returns the best
    Construction and a table of every variant tried."""
    from scipy.optimize import least_squares
    scale = np.array([1e11, 1e-3, 1.0, 1.0, 1.0])
    lo = np.array([1.9e11, 1.5e-3, 68.0, 68.0, 72.0]) / scale
    hi = np.array([2.1e11, 4.0e-3, 82.0, 82.0, 84.0]) / scale
    x0 = np.array([1.96e11, 2.55e-3, 76.0, 74.0, 78.0]) / scale
    best, rows = None, []
    for inner, core in itertools.product(("right", "left"), repeat=2):
        def build(x):
            E, delta, a_in, a_out, a_w = x * scale
            return rope_18x7(delta, a_in, a_out, a_w, inner, core,
                             Material(float(E), 0.3, 7850.0))
        sol = least_squares(lambda x: _residuals(costello(build(x))), x0, bounds=(lo, hi),
                            x_scale=np.ones(5), diff_step=1e-6)
        con = build(sol.x)
        rs = costello(con)
        rows.append(dict(inner_wires=inner, core_wires=core, cost=float(sol.cost),
                         x=(sol.x * scale).tolist(), rel=(np.exp(_residuals(rs)[:5]) - 1).tolist(),
                         diameter=rs.diameter))
        if verbose:
            print(f"  inner strands' wires {inner:5s} core strand's wires {core:5s}: cost "
                  f"{sol.cost:.5f}, " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in
                                                 zip(("Q_a", "Q_bc", "Q_d", "EI", "rho"),
                                                     rows[-1]["rel"]))
                  + f", d {rs.diameter * 1e3:.2f} mm")
        if best is None or sol.cost < best[0]:
            best = (sol.cost, con, rows[-1])
    _, con, row = best
    E, delta, a_in, a_out, a_w = row["x"]
    src = (f"fitted to the paper's Table 1 (Q_a, (Q_b+Q_c)/2, Q_d, EI, rho) and a 40 mm "
           f"diameter by validation/rope_construction.py: 18x7 WSC, E = {E / 1e9:.1f} GPa, "
           f"wires {delta * 1e3:.3f} mm (centre wires 1.1x), inner strands left at "
           f"{a_in:.2f} deg, outer strands right at {a_out:.2f} deg, wires {a_w:.2f} deg")
    return Construction(con.material, con.core, con.layers, name=FIT_NAME, source=src), rows


def six_strand_comparison():
    """The designed six-strand 40 mm ropes against Table 1 (why the fit is an 18x7)."""
    out = {}
    for con in designs():
        rs = costello(con)
        out[con.name] = dict(zip(("Q_a", "Q_bc", "Q_d", "EI", "rho"),
                                 (np.exp(_residuals(rs)[:5]) - 1).tolist()))
    return out


# -- the trip ---------------------------------------------------------------------------------
COMPARED = ("peak_conveyance_left", "peak_conveyance_right", "peak_twist_rate_left",
            "peak_twist_rate_right", "max_inplane_swing", "max_outofplane_swing")


def _extremes(sol):
    from exuhoist.results.analysis import lateral_extremes, summary
    s = summary(sol)
    ext = lateral_extremes(sol)
    s.update(loop_x_right=float(np.nanmax(ext.x_right)), loop_x_left=float(np.nanmin(ext.x_left)),
             loop_z_front=float(np.nanmax(ext.z_front)), loop_z_back=float(np.nanmin(ext.z_back)))
    return s


CASES = ("table1", "fitted")


def run_case(case, t_end=20.0, out=Path("exuhoist-validation/rope_construction")):
    """One trip of the comparison; its summary goes to out/<case>.json at once."""
    import exuhoist
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = exuhoist.Scenario.paper()
    if case == "fitted":
        sc = sc.with_updates({"balance_rope.construction": FIT_NAME})
    t0 = time.time()
    sol = exuhoist.simulate(sc, t_end=t_end, backend="exudyn", progress=True)
    s = _extremes(sol)
    s.update(wall_s=time.time() - t0, t_end=t_end,
             coefficients={k: getattr(sc.balance_rope, k) for k in PAPER})
    from ..files import write_json
    write_json(out / f"{case}.json", s)
    print(f"{case}: {s['wall_s']:.0f} s wall")
    return s


def compare(out=Path("exuhoist-validation/rope_construction")):
    """The comparison table from out/table1.json and out/fitted.json."""
    out = Path(out)
    res = {c: json.loads((out / f"{c}.json").read_text()) for c in CASES}
    keys = COMPARED + ("loop_x_right", "loop_x_left", "loop_z_front", "loop_z_back")
    table = []
    for k in keys:
        a, b = res["table1"].get(k), res["fitted"].get(k)
        rel = abs(b) / abs(a) - 1.0 if a else float("nan")    # of the magnitudes
        table.append((k, a, b, rel))
        print(f"  {k:26s} Table 1 {a:+.4g}   fitted {b:+.4g}   |fitted|/|Table 1| - 1 "
              f"{100 * rel:+.1f} %")
    from ..files import write_json
    write_json(out / "comparison.json", dict(runs=res, table=table))
    return table


def run(t_end=20.0, out=Path("exuhoist-validation/rope_construction"), cases=CASES):
    for c in cases:
        run_case(c, t_end, out)
    return compare(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("what", choices=("fit", "run", "compare", "catalogue"))
    p.add_argument("--t-end", type=float, default=20.0)
    p.add_argument("--case", choices=CASES, default=None,
                   help="run only this trip (then `compare` when both are done)")
    p.add_argument("--out", default="exuhoist-validation/rope_construction")
    a = p.parse_args(argv)
    if a.what == "fit":
        print("six-strand 40 mm designs against Table 1:")
        for name, rel in six_strand_comparison().items():
            print(f"  {name:18s} " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in rel.items()))
        print("18x7 WSC fit:")
        con, _ = fit()
        rs = costello(con)
        print(f"best: {con.source}")
        print(rs.report())
        print("\ncatalogue entry:\n" + con.to_toml(FIT_NAME))
    elif a.what == "catalogue":
        for con in published() + designs():
            print(con.to_toml(con.name))
        if FIT_NAME in catalogue():
            print(catalogue()[FIT_NAME].to_toml(FIT_NAME))
    elif a.what == "compare":
        compare(a.out)
    else:
        run(a.t_end, a.out, CASES if a.case is None else (a.case,))


if __name__ == "__main__":
    main()
