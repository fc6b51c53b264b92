"""Ropes from their construction (exuhoist.model.ropes): Costello's theory against closed forms,
published strand tests and computations, reciprocity, and the scenario / CLI plumbing."""
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from exuhoist import Scenario, ScenarioError
from exuhoist.cli import main as cli_main
from exuhoist.model.ropes import (Construction, ConstructionError, Core, Layer, Material, Strand,
                            _helical_layer, _wire_rod, catalogue, catalogue_path, costello,
                            load_construction)

STEEL = Material(2.0e11, 0.3, 7850.0)


def strand_1x7(dc, dw, lay_angle, direction="right", mat=STEEL):
    return Construction(mat, Core("wire", dc), (Layer(6, direction, (dw,), lay_angle=lay_angle),))


def mirror(st):
    """The same strand / construction with every lay direction reversed."""
    flip = {"right": "left", "left": "right"}
    core = st.core if st.core.kind != "strand" else replace(st.core, strand=mirror(st.core.strand))
    layers = tuple(replace(L, direction=flip[L.direction],
                           strand=None if L.strand is None else mirror(L.strand))
                   for L in st.layers)
    return replace(st, core=core, layers=layers)


# -- limit cases ------------------------------------------------------------------------------
def test_a_single_wire_is_a_rod():
    """Core wire alone: E A, G J, E I, no coupling, rho A (closed forms, to round-off)."""
    d = 5e-3
    rs = costello(Construction(STEEL, Core("wire", d)))
    A, I = math.pi * d**2 / 4, math.pi * d**4 / 64
    assert rs.Q_a == pytest.approx(STEEL.E * A, rel=1e-14)
    assert rs.Q_d == pytest.approx(STEEL.G * 2 * I, rel=1e-14)
    assert rs.Q_b == 0.0 and rs.Q_c == 0.0
    assert rs.EI == pytest.approx(STEEL.E * I, rel=1e-14) == rs.EI_stick
    assert rs.rho == pytest.approx(STEEL.density * A, rel=1e-14)
    assert rs.diameter == pytest.approx(d, rel=1e-15)


@pytest.mark.parametrize("poisson", [True, False])
def test_straight_wires_limit(poisson):
    """Lay angle -> 90 deg: Q_a -> sum E A, Q_d -> sum G J, the coupling vanishes like
    cos(alpha) with Q_c / cos(alpha) -> 6 (E A_w r - G J_w / r) (wire tension at radius r, less
    the wires' own twisting moment), EI_slip -> sum E I, EI_stick -> sum E (I + A r^2 / 2)
    (a solid section: parallel axes)."""
    dc, dw = 4e-3, 3.8e-3
    r = (dc + dw) / 2
    A = lambda d: math.pi * d**2 / 4                                  # noqa: E731
    J = lambda d: math.pi * d**4 / 32                                 # noqa: E731
    EA, GJ, EI = (STEEL.E * (A(dc) + 6 * A(dw)), STEEL.G * (J(dc) + 6 * J(dw)),
                  STEEL.E * (J(dc) + 6 * J(dw)) / 2)
    rs = costello(strand_1x7(dc, dw, 90.0), poisson=poisson)
    assert rs.Q_a == pytest.approx(EA, rel=1e-12)
    assert rs.Q_d == pytest.approx(GJ, rel=1e-12)
    assert abs(rs.Q_b) < 1e-12 * EA * r and abs(rs.Q_c) < 1e-12 * EA * r
    assert rs.EI == pytest.approx(EI, rel=1e-12)
    assert rs.EI_stick == pytest.approx(EI + STEEL.E * 6 * A(dw) * r**2 / 2, rel=1e-12)
    errors = []
    for a in (89.0, 89.9, 89.99):
        rs = costello(strand_1x7(dc, dw, a), poisson=poisson)
        c = math.cos(math.radians(a))
        errors.append((abs(rs.Q_a / EA - 1), abs(rs.Q_d / GJ - 1),
                       abs(rs.Q_c / c / (6 * (STEEL.E * A(dw) * r - STEEL.G * J(dw) / r)) - 1),
                       abs(rs.Q_b / c / (6 * STEEL.E * A(dw) * r) - 1)))
    errors = np.array(errors)
    assert np.all(np.diff(errors[:, :3], axis=0) < 0)     # converging (O(cos^2) corrections)
    assert np.all(errors[-1, :3] < 1e-5), errors[-1]
    # Q_b has no wire-moment term at first order but its own O(cos^0) Poisson/bending share
    assert errors[-1, 3] < 0.06


def test_mass_and_diameter_of_a_strand():
    """rho = density (A_core + 6 A_wire / sin(alpha)); diameter = d_core + 2 d_wire (the
    wires rest on the core)."""
    dc, dw, a = 3.94e-3, 3.73e-3, 79.0
    rs = costello(strand_1x7(dc, dw, a))
    A = lambda d: math.pi * d**2 / 4                                  # noqa: E731
    assert rs.rho == pytest.approx(STEEL.density * (A(dc) + 6 * A(dw) / math.sin(math.radians(a))),
                                   rel=1e-13)
    assert rs.diameter == pytest.approx(dc + 2 * dw, rel=1e-13)
    assert rs.layers[0]["contact"] == "below"
    # equal wires round a thinner core close on each other: the ellipse condition sets r
    rs = costello(strand_1x7(3.0e-3, 3.73e-3, 75.0))
    s = math.sin(math.radians(75.0))
    assert rs.layers[0]["contact"] == "neighbours"
    assert rs.layers[0]["helix_radius"] == pytest.approx(
        3.73e-3 / 2 * math.sqrt(1 + 3.0 / s**2), rel=1e-13)


def test_lay_length_and_lay_angle_agree():
    """lay_length = 2 pi r tan(alpha) gives the same rope as the lay angle."""
    a = strand_1x7(3.94e-3, 3.73e-3, 78.0)
    p = a.layers[0]
    r = (3.94e-3 + 3.73e-3) / 2
    b = replace(a, layers=(replace(p, lay_angle=None,
                                   lay_length=2 * math.pi * r * math.tan(math.radians(78.0))),))
    ra, rb = costello(a), costello(b)
    for k in ("Q_a", "Q_b", "Q_c", "Q_d", "EI", "rho", "diameter"):
        assert getattr(rb, k) == pytest.approx(getattr(ra, k), rel=1e-12), k


# -- the theory's equations against exact geometry and Love's helical spring ------------------
def test_kinematics_against_the_exact_helix():
    """Element strain, lay-angle change and (Costello) twist per (eps, tau) against finite
    differences of the exact deformed helix (radius held: poisson off)."""
    alpha, r = math.radians(73.0), 3.8e-3
    w = _wire_rod(3.73e-3, STEEL, poisson=False)
    _, resp = _helical_layer(w, 6, alpha, r, 1.0, np.zeros(2), "below")

    def exact(eps, tau):          # unit length of strand: z = 1 + eps, angle theta0 + tau
        th0 = 1.0 / (r * math.tan(alpha))
        z, th = 1.0 + eps, th0 + tau
        a = math.atan2(z, r * th)
        xi = math.hypot(z, r * th) / math.hypot(1.0, r * th0) - 1.0
        return xi, a, math.sin(a) * math.cos(a) / r
    for j, (de, dt) in enumerate(((1e-6, 0.0), (0.0, 1e-4))):   # central differences
        p, m = np.array(exact(de, dt)), np.array(exact(-de, -dt))
        fd = (p - m) / (2 * (de + dt))
        assert resp["xi"][j] == pytest.approx(fd[0], rel=1e-7)
        assert resp["d_alpha"][j] == pytest.approx(fd[1], rel=1e-7)
        assert resp["tau_e"][j] == pytest.approx(fd[2], rel=1e-7)


@pytest.mark.parametrize("alpha_deg", [10.0, 45.0, 80.0])
@pytest.mark.parametrize("hand", [1.0, -1.0])
def test_free_helix_is_loves_helical_spring(alpha_deg, hand):
    """One helical wire with no core (line load X = 0): the layer equations give the
    closed-form stiffness of a helical spring (Love; inverse of the compliance per unit axial
    length (1/s) [[r^2 (c^2/GJ + s^2/EI) + s^2/EA, r s c (1/GJ - 1/EI)], [., s^2/GJ + c^2/EI]]);
    exactly with the material strain measure, and with Costello's as EA/EI -> infinity.
    A left-hand helix has the opposite coupling."""
    a, r = math.radians(alpha_deg), 0.02
    s, c = math.sin(a), math.cos(a)
    for scale in (1.0, 1e4):
        w = _wire_rod(2e-3, STEEL, poisson=False)
        w = replace(w, K=np.diag([w.K[0, 0] * scale, w.K[1, 1]]))
        EA, GJ, EI = w.K[0, 0], w.K[1, 1], w.EI
        S = np.array([[r * r * (c * c / GJ + s * s / EI) + s * s / EA, r * s * c * (1 / GJ - 1 / EI)],
                      [r * s * c * (1 / GJ - 1 / EI), s * s / GJ + c * c / EI]]) / s
        K_love = np.linalg.inv(S) * np.array([[1, hand], [hand, 1]])
        K_mat, _ = _helical_layer(w, 1, a, r, hand, np.zeros(2), "free", measure="material")
        np.testing.assert_allclose(K_mat, K_love, rtol=1e-10)
        K_cos, _ = _helical_layer(w, 1, a, r, hand, np.zeros(2), "free")
        np.testing.assert_allclose(K_cos, K_love, rtol=3e-3 / scale)   # O(EI / (EA r^2))


# -- published strand tests and computations --------------------------------------------------
# Utting and Jones (1987), Int. J. Mech. Sci. 29: seven-wire strands, core 3.94 mm, helical
# wires 3.73 mm, E = 197.9 GPa (Part I, Table 1); lay angle from the strand axis [deg];
# fixed-end torque per tension [N m/kN]: Machida-Durelli theory (Part II, Table 1, column ii)
# and test (column vii). The values are as tabulated in a public transcription of the two
# tables; the papers themselves could not be read here.
UTTING_JONES = {"I": (17.03, 0.923, 0.86), "II": (13.99, 0.757, 0.72),
                "III": (12.92, 0.699, 0.69), "IV": (12.20, 0.659, 0.65),
                "V": (11.03, 0.596, 0.58), "VI": (9.23, 0.498, 0.47)}


@pytest.mark.parametrize("name", list(UTTING_JONES))
def test_utting_jones_torque_per_tension(name):
    """Fixed-end torque per tension Q_c/Q_a of the six Utting-Jones strands.

    Against the Machida-Durelli theory (another frictionless thin-rod theory of the same
    strand): 1.5 % (the two theories treat the Poisson contraction differently, a 0.5 % effect
    here, and the table gives three digits). Against the tests: 8 %, the frictionless theory
    sits above them by 1-7 %, as the Machida-Durelli column does (0.923/0.86 = 1.073 for
    strand I); the measured values have two digits.
    """
    lay, md, test = UTTING_JONES[name]
    mat = Material(197.9e9, 0.3, 7850.0)
    rs = costello(strand_1x7(3.94e-3, 3.73e-3, 90.0 - lay, mat=mat))
    k = rs.torque_per_tension * 1e3
    assert k == pytest.approx(md, rel=0.015)
    assert 1.0 <= k / test <= 1.08
    left = costello(strand_1x7(3.94e-3, 3.73e-3, 90.0 - lay, "left", mat=mat))
    assert left.torque_per_tension == pytest.approx(-rs.torque_per_tension, rel=1e-13)


def test_feyrer_example_2_8_torque_constant():
    """Feyrer, Wire Ropes (2015), Example 2.8: 1x37 spiral rope (centre 1.35 mm, 6/12/18 wires
    of 1.25 mm at 14 deg from the axis, alternating), torque constant c = M/(F d) = 0.0345 with
    d = 8.85 mm, from wire tensions alone, Poisson contraction neglected: Costello's theory
    with those two parts switched off, within the 3 digits given (0.2 %)."""
    rs = costello("1x37-feyrer", poisson=False, wire_moments=False)
    assert rs.diameter == pytest.approx(8.85e-3, rel=1e-12)
    assert rs.Q_c / (rs.Q_a * rs.diameter) == pytest.approx(0.0345, rel=0.002)


# Kim and Lee (2017), Constr. Build. Mater. 151: 1+6+12 strand (core 3.66 mm, wires 3.33 mm,
# layer 1 right, layer 2 left), pairs of helix angles (from the cross-section) with zero
# fixed-end torque from their beam finite-element model (Fig. 19 legend, Section 5.1).
KIM_LEE = ((72.5, 86.3), (75.0, 86.7), (77.5, 87.1), (80.0, 87.6), (82.5, 88.2), (85.0, 88.8),
           (78.85, 87.41))


def test_kim_lee_torque_balanced_strands():
    """The outer lay angle that balances the torque of a two-layer strand: Costello's theory
    within 0.2 deg of the finite-element pairs (given to 0.1 deg; the FE model has contact and
    friction the theory leaves out)."""
    def Qc(a1, a2):
        return costello(Construction(STEEL, Core("wire", 3.66e-3),
                                     (Layer(6, "right", (3.33e-3,), lay_angle=a1),
                                      Layer(12, "left", (3.33e-3,), lay_angle=a2)))).Q_c
    for a1, a2 in KIM_LEE:
        assert brentq(lambda x: Qc(a1, x), 80.0, 89.99) == pytest.approx(a2, abs=0.2)


# -- reciprocity ------------------------------------------------------------------------------
CASES = ("1x7-utting-jones-V", "1x37-feyrer", "6x19-fc-40", "6x19-iwrc-40", "18x7-wsc-40")


@pytest.mark.parametrize("name", CASES)
def test_energy_consistent_linearisation_is_reciprocal(name):
    """Maxwell-Betti: with the wires' curvature and twist measured per unit length of the
    unloaded wire and no Poisson contraction, the theory is the linearisation of an energy,
    so Q_b = Q_c to round-off (strands, stranded ropes, steel and fibre cores)."""
    rs = costello(name, poisson=False, measure="material")
    assert rs.Q_b == pytest.approx(rs.Q_c, rel=1e-10)


def test_poisson_asymmetry_closed_form():
    """Tension only, one layer on a core wire: the Poisson contraction of the radius makes
    Q_b/Q_c - 1 = nu c^2 R_1 / (r s^2 - nu c^2 R_1) (s, c of the lay angle, R_1 the core
    radius): Costello's theory is not reciprocal by its own kinematic Poisson assumption."""
    dc, dw = 3.94e-3, 3.73e-3
    for a_deg in (76.0, 79.0, 85.0):
        rs = costello(strand_1x7(dc, dw, a_deg), wire_moments=False)
        assert rs.layers[0]["contact"] == "below"     # (a closed ring scales: reciprocal)
        s, c = math.sin(math.radians(a_deg)), math.cos(math.radians(a_deg))
        r, R1, nu = (dc + dw) / 2, dc / 2, STEEL.nu
        assert rs.asymmetry == pytest.approx(nu * c * c * R1 / (r * s * s - nu * c * c * R1),
                                             rel=1e-9)


def test_mirrored_construction_flips_the_coupling_only():
    """Every lay direction reversed: Q_b, Q_c change sign; Q_a, Q_d, EI, rho do not."""
    for name in ("6x19-iwrc-40", "18x7-wsc-40"):
        con = load_construction(name)
        a, b = costello(con), costello(mirror(con))
        assert b.Q_b == pytest.approx(-a.Q_b, rel=1e-12)
        assert b.Q_c == pytest.approx(-a.Q_c, rel=1e-12)
        for k in ("Q_a", "Q_d", "EI", "EI_stick", "rho", "diameter"):
            assert getattr(b, k) == pytest.approx(getattr(a, k), rel=1e-12), k


def test_bending_bounds_and_costello_factor():
    """EI_slip < EI_stick; a strand's slipping bound is Costello's E I_core + m E I_w
    2 sin(a) / (2 + nu cos^2(a))."""
    dc, dw, a = 3.94e-3, 3.73e-3, math.radians(79.0)
    rs = costello(strand_1x7(dc, dw, 79.0))
    I = lambda d: math.pi * d**4 / 64                                 # noqa: E731
    ref = STEEL.E * (I(dc) + 6 * I(dw) * 2 * math.sin(a) / (2 + STEEL.nu * math.cos(a) ** 2))
    assert rs.EI == pytest.approx(ref, rel=1e-12)
    for name in CASES:
        r = costello(name)
        assert 0 < r.EI == r.EI_slip < r.EI_stick


# -- files, catalogue, errors -----------------------------------------------------------------
def test_catalogue_entries_round_trip_and_cite_a_source(tmp_path):
    cat = catalogue()
    assert {"1x7-utting-jones-V", "6x7-fc-40", "6x19-fc-40", "6x19-iwrc-40", "18x7-wsc-40"} <= set(cat)
    for name, con in cat.items():
        assert con.source, name
        p = tmp_path / f"{name}.toml"
        p.write_text(con.to_toml())
        assert load_construction(p) == replace(con, name=con.name)
        assert costello(p) == costello(name)
    assert catalogue_path().is_file()


def test_catalogue_is_package_data():
    """pyproject ships exuhoist/model/data/*.toml, and the module reads it as package data."""
    py = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    assert "data/*.toml" in py["tool"]["setuptools"]["package-data"]["exuhoist.model"]


def _write(tmp_path, text):
    p = tmp_path / "rope.toml"
    p.write_text(text)
    return p


GOOD = """
[material]
E = 2.0e11
nu = 0.3
density = 7850.0
[core]
kind = "wire"
diameter = 3.94e-3
[[layer]]
count = 6
wire_diameter = 3.73e-3
lay_angle = 79.0
direction = "right"
"""


@pytest.mark.parametrize("old, new, key", [
    ("E = 2.0e11", "", "material.E: missing"),
    ("lay_angle = 79.0", "lay_angle = 95.0", "layer[1].lay_angle = 95.0"),
    ("lay_angle = 79.0", "lay_angle = 79.0\nlay_length = 0.1", "lay_angle / layer[1].lay_length"),
    ('direction = "right"', 'direction = "Z"', "layer[1].direction = 'Z'"),
    ("wire_diameter = 3.73e-3", "wire_diameter = 3.73", "metres"),
    ('kind = "wire"', 'kind = "steel"', "core.kind = 'steel'"),
    ("count = 6", "count = 6\nlay_angel = 3", "lay_angel: unknown key (did you mean 'lay_angle'?)"),
    ("count = 6", "count = 6.0", "layer[1].count = 6.0"),
    ("nu = 0.3", "nu = 0.7", "material.nu = 0.7"),
])
def test_bad_files_name_the_key(tmp_path, old, new, key):
    assert costello(_write(tmp_path, GOOD)).Q_a > 0
    p = _write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ConstructionError, match="invalid rope construction") as e:
        costello(p)
    assert key in str(e.value) and str(p) in str(e.value)


def test_nested_strands_in_a_file(tmp_path):
    """A strand core and strand layers from a file (tables and catalogue names) equal the
    same construction built in Python."""
    text = GOOD.replace('[core]\nkind = "wire"\ndiameter = 3.94e-3\n', """[core]
kind = "strand"
strand = "1x7-utting-jones-V"
""").replace("wire_diameter = 3.73e-3", "").replace("lay_angle = 79.0", "lay_angle = 72.0") + """
[layer.strand.core]
kind = "wire"
diameter = 3.94e-3
[[layer.strand.layer]]
count = 6
wire_diameter = 3.73e-3
lay_angle = 78.97
direction = "left"
"""
    uj = load_construction("1x7-utting-jones-V").strand
    ref = Construction(STEEL, Core("strand", strand=uj),
                       (Layer(6, "right", strand=mirror(uj), lay_angle=72.0),))
    got = costello(_write(tmp_path, text))
    assert got == replace(costello(ref), name=got.name)


# -- scenario and CLI -------------------------------------------------------------------------
FIT = "18x7-wsc-40-paper-fit"


def test_scenario_construction_sets_the_coefficients(tmp_path):
    sc = Scenario.paper().with_updates({"balance_rope.construction": FIT})
    rs = costello(FIT)
    for k, v in rs.coefficients().items():
        assert getattr(sc.balance_rope, k) == v
    assert Scenario.from_dict(sc.to_dict()) == sc
    p = tmp_path / "sc.toml"
    sc.to_toml(p)
    assert Scenario.from_toml(p) == sc
    assert sc.with_updates({"rbrsd.mu": 0.0}).balance_rope.Q_a == rs.Q_a
    # a construction file named relative to the scenario file
    (tmp_path / "ropes").mkdir()
    (tmp_path / "ropes" / "mine.toml").write_text(GOOD)
    (tmp_path / "s2.toml").write_text('[balance_rope]\nconstruction = "ropes/mine.toml"\n')
    sc2 = Scenario.from_toml(tmp_path / "s2.toml")
    assert sc2.balance_rope.Q_a == costello(tmp_path / "ropes" / "mine.toml").Q_a


@pytest.mark.parametrize("data", [
    {"construction": FIT, "Q_a": 1.0e8},
    {"construction": FIT, "EI": 52.12},            # the paper's value, written explicitly
])
def test_scenario_giving_both_is_an_error(data):
    with pytest.raises(ScenarioError) as e:
        Scenario.from_dict({"balance_rope": data})
    k = [x for x in data if x != "construction"][0]
    assert "balance_rope.construction" in str(e.value) and f"balance_rope.{k}" in str(e.value)
    sc = Scenario.paper().with_updates({"balance_rope.construction": FIT})
    with pytest.raises(ScenarioError, match="balance_rope.Q_d"):
        sc.with_updates({"balance_rope.Q_d": 3000.0})
    with pytest.raises(ScenarioError, match="balance_rope.construction = 'no-such-rope'"):
        Scenario.paper().with_updates({"balance_rope.construction": "no-such-rope"})


def test_cli_rope_and_info(tmp_path, capsys):
    assert cli_main(["rope", "6x19-iwrc-40"]) == 0
    out = capsys.readouterr().out
    for s in ("Q_a", "Q_d", "lay angle", "helix radius", "each strand", "core: strand"):
        assert s in out
    assert cli_main(["rope", str(tmp_path / "none.toml")]) == 2
    assert "neither a construction file nor a catalogue name" in capsys.readouterr().err
    p = tmp_path / "sc.toml"
    p.write_text(f'[balance_rope]\nconstruction = "{FIT}"\n')
    assert cli_main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    line = [x for x in out.splitlines() if x.strip().startswith("balance_rope.Q_d")][0]
    assert "Costello's theory from the construction" in line
    assert "EI bounds" in out


def test_stored_scenario_keeps_its_coefficients_when_the_file_is_gone(tmp_path):
    """A run stored with a construction file that later moved still loads, with the
    coefficients it ran with (never lost results)."""
    f = tmp_path / "mine.toml"
    f.write_text(GOOD)
    sc = Scenario.paper().with_updates({"balance_rope.construction": str(f)})
    data = tomllib.loads(sc.to_toml())
    assert Scenario.from_stored(data) == sc
    f.write_text(GOOD.replace("lay_angle = 79.0", "lay_angle = 75.0"))
    with pytest.warns(UserWarning, match="keeping the stored coefficients"):
        back = Scenario.from_stored(data)
    assert back.balance_rope.construction == ""
    assert back.balance_rope.Q_a == sc.balance_rope.Q_a
