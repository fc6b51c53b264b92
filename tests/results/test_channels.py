"""The engineer's channels: rope tensions, slip margin, conveyance accelerations, the balance
rope's attachment forces (both backends), and their files (xarray / netCDF / CSV / npz).

Truths: the static hand sum at t = 0 (conveyance + hoisting rope + hanging balance-rope
branch), total weight of the balance rope, a rigid-hoist emergency stop against m a by hand,
the other backend, and bit-identical file round trips.

A small hoist (40 m between the attachments, 27 balance-rope elements, as in
test_reference_system.py); the Exudyn runs start from the NumPy static state (the Exudyn
static solve does not converge on this small loop).
"""
import numpy as np
import pytest

from exuhoist import Scenario, simulate, solve_static, load

SMALL = {"geometry.H": 40.0, "balance_rope.length": 50.0,
         "mesh.part_lengths": (1.0, 1.0, 1.0, 1.0, 4.0, 2.0, 2.0, 2.0, 36.0),
         "mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 4.0),
         "trip.l_left_0": 60.0, "trip.l_right_0": 10.0, "trip.travel": 2.0,
         "output.observation_depth": 2.0}


@pytest.fixture(scope="module")
def small():
    sc = Scenario.paper().with_updates(SMALL)
    return sc, solve_static(sc, backend="numpy")


@pytest.fixture(scope="module")
def runs(small):
    sc, st = small
    return {"numpy": simulate(sc, t_end=0.2, backend="numpy", progress=False),
            "exudyn": simulate(sc, t_end=0.2, backend="exudyn", progress=False, static=st)}


def _hand_sheave_tension(sol):
    """(2,) static sheave tensions by hand: M_C g + rho g l + rho_B g L_branch, L_branch the
    rope from the attachment to its lowest point (polyline of the static nodes)."""
    sc = sol.scenario
    r = np.asarray(sol.balance_rope.r[0], float)
    seg = np.linalg.norm(np.diff(r, axis=0), axis=1)
    i = int(np.argmin(r[:, 1]))
    L = np.array([seg[:i].sum(), seg[i:].sum()])
    l = np.array([sc.trip.l_left_0, sc.trip.l_right_0])
    M = np.array([sc.conveyances.M_left, sc.conveyances.M_right])
    rho = np.array([sc.hoisting_ropes.rho_left, sc.hoisting_ropes.rho_right])
    branch = sc.balance_rope.rho * sc.g * L
    return M * sc.g + branch, M * sc.g + rho * sc.g * l + branch, branch


@pytest.mark.parametrize("backend", ["numpy", "exudyn"])
def test_static_tensions_at_t0_against_the_hand_sum(runs, backend):
    sol = runs[backend]
    Tc, Ts, branch = _hand_sheave_tension(sol)
    # tolerance: the branch is what is not exact by hand (the shear EI kappa' at the loop
    # bottom, the polyline length: below 1 % of the branch weight); the quadratic rope
    # elements represent the linear static tension exactly
    tol = 0.01 * branch + 1e-9 * Ts
    assert np.all(np.abs(sol.sheave_tension[0] - Ts) <= tol), (sol.sheave_tension[0], Ts)
    assert np.all(np.abs(sol.conveyance_tension[0] - Tc) <= tol)
    # the balance rope hangs from the two attachments: their vertical forces carry its weight
    F = sol.attachment_force[0]
    sc = sol.scenario
    W = sc.balance_rope.rho * sc.g * sc.balance_rope.length
    assert -F[:, 1].sum() == pytest.approx(W, rel=2e-3)   # Exudyn: |r'|-1 strain (1e-3 at rest)
    np.testing.assert_allclose(-F[:, 1], branch, rtol=0.01)
    assert np.abs(F[:, [0, 2]]).max() < 0.01 * np.abs(F[:, 1]).min()
    # the margin is exp(mu alpha) T_min / T_max of the same numbers
    sh = sc.sheave
    T = sol.sheave_tension[0]
    assert sol.sheave_slip_margin[0] == pytest.approx(np.exp(sh.mu_lining * sh.wrap_angle)
                                                      * T.min() / T.max(), rel=1e-14)
    assert sh.mu_lining == 0.25 and sh.wrap_angle == pytest.approx(np.pi)


def test_backends_agree_on_the_new_channels(runs):
    a, b = runs["numpy"], runs["exudyn"]
    np.testing.assert_allclose(a.t, b.t)
    # at the start of the trip (0.2 s) the ropes' transients dominate; tolerances: the
    # difference of the conveyance displacements times the rope stiffness Q_a / l, and the
    # balance-rope support (Green vs |r'| - 1 strain: 0.3 N at rest)
    dq = np.abs(a.conveyance - b.conveyance).max()
    k = a.scenario.hoisting_ropes.Q_a_left / a.scenario.trip.l_right_0
    for name in ("sheave_tension", "conveyance_tension"):
        d = np.abs(getattr(a, name) - getattr(b, name)).max()
        assert d <= 2 * k * dq + 1.0, (name, d, k * dq)
    assert np.abs(a.conveyance_acceleration - b.conveyance_acceleration).max() < 0.02
    # the balance rope's pull: the short branch's axial mode (about 200 Hz, far above 1/h) is
    # damped differently by the two generalized-alpha forms (Exudyn's index 3 vs the GGL
    # index 2) and rings in the multipliers (7 N on 330 N at 0.1 s) while the conveyances they
    # pull agree to 1e-8 m: 1 % of the rope's weight
    sc = a.scenario
    W = sc.balance_rope.rho * sc.g * sc.balance_rope.length
    assert np.abs(a.attachment_force - b.attachment_force).max() <= 0.01 * W
    assert np.abs(a.conveyance - b.conveyance).max() < 1e-6
    assert a.trip.profile.source == b.trip.profile.source


def test_rigid_hoist_emergency_stop_against_m_a(small):
    """Very stiff hoisting ropes (Q_a = 1e12 N): the conveyances move with the sheave, so
    during an emergency stop (1.5 s, 3 m/s^2, from 1 m/s) T_conveyance = M_C (g + a_up) + the
    balance rope's pull, T_sheave - T_conveyance = rho l (g + a_up), the conveyance
    acceleration = a_up = +-a(t), all by hand. Windows start 0.2 s after each jump of a: a
    step ends on the jump and the solver is carried across it with the jump of the consistent
    accelerations, which rings in the stiff ropes' axial modes (omega h ~ 1e2, far beyond what
    the step resolves); generalized-alpha damps that at rho_inf per step, so rho_inf = 0.5
    here (0.5^20 = 1e-6 after 0.2 s; at the paper's 0.8 it is 1 % of M_C times the jump, the
    test's whole budget); tolerance 1 % of the jump of the m a term (the residual ringing of
    the stiff rope)."""
    sc0, st = small
    sc = sc0.with_updates({"trip.travel": 10.0, "trip.v_max": 1.0, "trip.a_max": 1.0,
                           "trip.emergency_stop": {"time": 1.5, "deceleration": 3.0},
                           "hoisting_ropes.Q_a_left": 1e12, "hoisting_ropes.Q_a_right": 1e12,
                           "sheave.A0": 0.0, "solver.rho_inf": 0.5})
    sol = simulate(sc, t_end=1.85, backend="exudyn", progress=False, static=st)
    tr = sol.trip
    assert tr.duration == pytest.approx(1.5 + 1.0 / 3.0)
    t = sol.t
    a = tr.a(t)
    a_up = np.stack([a, -a], axis=1)                  # left rises, right descends
    g, M = sc.g, np.array([sc.conveyances.M_left, sc.conveyances.M_right])
    rho = np.array([sc.hoisting_ropes.rho_left, sc.hoisting_ropes.rho_right])
    l = np.stack([tr.l_left(t), tr.l_right(t)], axis=1)
    pull = -sol.attachment_force[:, :, 1]
    quiet = np.zeros(t.size, bool)
    for t0, t1 in ((0.2, 0.999), (1.2, 1.499), (1.7, 1.83)):
        quiet |= (t >= t0) & (t <= t1)
    stop = (t >= 1.7) & (t <= 1.83)
    assert np.all(a[stop] == -3.0)
    dM = 0.01 * M * 3.0                               # 1 % of M_C times the jump 3 m/s^2
    err = np.abs(sol.conveyance_tension - (M * (g + a_up) + pull))[quiet]
    assert np.all(err <= dM), err.max(axis=0)
    err = np.abs(sol.sheave_tension - sol.conveyance_tension - rho * l * (g + a_up))[quiet]
    assert np.all(err <= 0.01 * rho * l[quiet] * 3.0), err.max(axis=0)
    assert np.abs(sol.conveyance_acceleration - a_up)[quiet].max() <= 0.03
    # the whole sheave tension by hand, the balance-rope branch as a rigid hanging mass
    # (its pull differs by its own axial and loop dynamics: inside the same 1 % budget)
    L = np.stack([st.balance_rope.lowest_point()[0] + tr.s(t),
                  sc.balance_rope.length - st.balance_rope.lowest_point()[0] - tr.s(t)], 1)
    hand = (M + rho * l + sc.balance_rope.rho * L) * (g + a_up)
    assert np.abs(sol.sheave_tension - hand)[stop].max() <= dM.max()
    # the stop shows: the left (rising) rope unloads, the right one loads, the margin drops
    i0, i1 = np.searchsorted(t, 1.45), np.searchsorted(t, 1.75)
    dT = sol.sheave_tension[i1] - sol.sheave_tension[i0]
    np.testing.assert_allclose(dT, [-1, 1] * (M + rho * l[i1] + sc.balance_rope.rho * L[i1]) * 3.0,
                               rtol=0.01)
    assert sol.sheave_slip_margin[i1] < sol.sheave_slip_margin[i0]
    summ = sol.summary()
    assert summ["emergency_stop_time"] == 1.5
    assert summ["t_min_sheave_slip_margin"] == pytest.approx(
        t[int(np.argmin(sol.sheave_slip_margin))])


# ------------------------------------------------------------------------------- files
def test_to_xarray_netcdf_round_trip_bit_identical(runs, tmp_path):
    import tomllib
    import xarray as xr
    from exuhoist.results.channels import VARIABLES, write_netcdf
    sol = runs["numpy"]
    ds = sol.to_xarray()
    assert {"time", "node", "side", "rope", "component"} <= set(ds.dims)
    for name in ("sheave_tension", "conveyance_tension"):
        assert ds[name].dims == ("time", "side") and ds[name].attrs["units"] == "N"
    assert ds["sheave_slip_margin"].dims == ("time",)
    for name, v in ds.data_vars.items():
        assert v.attrs["units"] and v.attrs["long_name"], name
        assert VARIABLES[name][0] == v.dims
    assert Scenario.from_dict(tomllib.loads(ds.attrs["scenario_toml"])) == sol.scenario
    for pkg in ("exuhoist", "exudyn", "numpy"):
        assert ds.attrs[f"{pkg}_version"] not in ("", "unknown")
    np.testing.assert_array_equal(ds["sheave_tension"].sel(side="right"), sol.sheave_tension[:, 1])
    path = write_netcdf(sol, tmp_path / "run.nc")
    back = xr.load_dataset(path, engine="h5netcdf")
    xr.testing.assert_identical(ds, back)
    for name, v in ds.data_vars.items():         # the same bits, NaN patterns included
        assert np.array_equal(np.asarray(v).view(np.uint64), np.asarray(back[name]).view(np.uint64))


def test_csv_columns_named_with_units(runs, tmp_path):
    import csv
    from exuhoist.results.channels import write_csv
    sol = runs["exudyn"]
    path = write_csv(sol, tmp_path / "channels.csv")
    with open(path) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    assert head[0] == "time [s]"
    for col in ("sheave_tension_left [N]", "sheave_tension_right [N]",
                "conveyance_tension_left [N]", "sheave_slip_margin [1]",
                "conveyance_acceleration_right [m/s^2]", "balance_rope_attachment_force_left_Y [N]",
                "rbrsd_torque_left [N m]", "end_twist_rate_right [rad/s]", "speed [m/s]"):
        assert col in head, col
    assert all(h.endswith("]") and " [" in h for h in head)
    data = np.array(rows[1:], float)
    np.testing.assert_array_equal(data[:, 0], sol.t)
    np.testing.assert_array_equal(data[:, head.index("sheave_tension_left [N]")],
                                  sol.sheave_tension[:, 0])
    df = sol.to_dataframe()
    assert df.attrs["units"]["sheave_slip_margin"] == "1" and df.index.name == "time"
    np.testing.assert_array_equal(df["conveyance_tension_right"], sol.conveyance_tension[:, 1])


def test_npz_version_key_old_and_new_files(runs, tmp_path):
    from exuhoist.results.format import FORMAT_VERSION
    sol = runs["exudyn"]
    p = tmp_path / "solution.npz"
    sol.save(p)
    with np.load(p) as z:
        d = {k: z[k] for k in z.files}
    assert int(d["format_version"]) == FORMAT_VERSION == 3
    back = load(p)
    for name in ("sheave_tension", "conveyance_tension", "conveyance_acceleration",
                 "attachment_force"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name))
    tt = np.linspace(0, 3, 301)
    np.testing.assert_array_equal(back.trip.s(tt), sol.trip.s(tt))
    assert back.versions == sol.versions
    for name in ("velocity", "axial_force", "bending_moment", "twisting_moment", "curvature",
                 "shear_force"):
        np.testing.assert_array_equal(getattr(back.balance_rope, name),
                                      getattr(sol.balance_rope, name))
    # a file of format 2 (no velocities, no recovered section forces) still loads without them
    two = {k: v for k, v in d.items() if not k.startswith("balance_rope/") or
           k.split("/")[1] in ("s", "r", "phi")}
    two["format_version"] = np.array(2)
    np.savez(tmp_path / "two.npz", **two)
    o = load(tmp_path / "two.npz")
    assert o.balance_rope.axial_force is None and o.balance_rope.velocity is None
    np.testing.assert_array_equal(o.balance_rope.r, sol.balance_rope.r)
    assert "axial_force_min" not in o.summary()
    # a file of format 1 (no version key, no channels, no trip) still loads
    old = {k: v for k, v in d.items() if k == "kind" or not (
        k.startswith(("trip/", "versions/")) or k in ("format_version", "sheave_tension",
                                                     "conveyance_tension", "conveyance_acceleration",
                                                     "attachment_force"))}
    np.savez(tmp_path / "old.npz", **old)
    o = load(tmp_path / "old.npz")
    assert o.sheave_tension is None and o.sheave_slip_margin is None
    np.testing.assert_array_equal(o.trip.s(tt), sol.trip.s(tt))     # the scenario's trapezoid
    assert "min_sheave_slip_margin" not in o.summary()
    # a newer format is refused, saying so
    np.savez(tmp_path / "new.npz", **dict(d, format_version=np.array(FORMAT_VERSION + 1)))
    with pytest.raises(ValueError, match="newer exuhoist"):
        load(tmp_path / "new.npz")


def test_export_cli_summary_and_plot(runs, tmp_path, capsys):
    import xarray as xr
    from exuhoist.cli import main
    sol = runs["numpy"]
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    sol.save(run_dir / "solution.npz")
    assert main(["export", str(run_dir)]) == 0
    assert main(["export", str(run_dir), "--format", "csv"]) == 0
    ds = xr.load_dataset(run_dir / "solution.nc", engine="h5netcdf")
    np.testing.assert_array_equal(ds["sheave_tension"].values, sol.sheave_tension)
    assert (run_dir / "channels.csv").read_text().startswith("time [s],")
    assert main(["export", str(tmp_path / "nowhere")]) == 2
    assert "cannot export" in capsys.readouterr().err
    summ = sol.summary()
    m = sol.sheave_slip_margin
    assert summ["min_sheave_slip_margin"] == m.min()
    assert summ["t_min_sheave_slip_margin"] == sol.t[int(np.argmin(m))]
    assert summ["max_sheave_tension_left"] == sol.sheave_tension[:, 0].max()
    fig = sol.plot(tmp_path / "loads.png")
    assert (tmp_path / "loads.png").stat().st_size > 10000 and fig is not None


# ------------------------------------------------------------------ balance-rope section forces
@pytest.mark.parametrize("backend", ["numpy", "exudyn"])
def test_recorded_section_forces_and_velocities(runs, backend):
    """Every output records the balance rope's material velocity and its section forces
    recovered from the element equilibrium (results/sections.py); at the rope's ends the
    section force is the force on the conveyances, an independent output (the multipliers of
    the attachment constraints), to the Newton tolerance; the channels carry their units."""
    sol = runs[backend]
    br = sol.balance_rope
    nt, n = br.phi.shape
    assert br.velocity.shape == (nt, n, 3)
    for name in ("axial_force", "bending_moment", "twisting_moment", "curvature",
                 "shear_force"):
        assert getattr(br, name).shape == (nt, n) and np.isfinite(getattr(br, name)).all()
    end = np.hypot(br.axial_force[:, [0, -1]], br.shear_force[:, [0, -1]])
    F = np.linalg.norm(sol.attachment_force, axis=2)
    assert np.abs(end - F).max() < 1e-6 * F.max()
    EI = sol.scenario.balance_rope.EI
    np.testing.assert_allclose(br.curvature, br.bending_moment / EI, rtol=1e-12)
    ds = sol.to_xarray()
    for name, unit in (("balance_rope_axial_force", "N"), ("balance_rope_bending_moment", "N m"),
                       ("balance_rope_twisting_moment", "N m"), ("balance_rope_curvature", "1/m"),
                       ("balance_rope_shear_force", "N"), ("balance_rope_velocity", "m/s")):
        assert ds[name].attrs["units"] == unit and ds[name].dims[:2] == ("time", "node")
    np.testing.assert_array_equal(ds["balance_rope_axial_force"].values, br.axial_force)
    summ = sol.summary()
    assert summ["axial_force_min"] == br.axial_force.min()
    assert summ["axial_force_max"] == br.axial_force.max()
    assert summ["max_bending_moment"] == br.bending_moment.max()


@pytest.mark.parametrize("backend", ["numpy", "exudyn"])
def test_netcdf_loads_back_as_the_same_solution(runs, backend, tmp_path, capsys):
    """exuhoist export writes solution.nc; exuhoist.load reads it back as the Solution of the
    .npz: every entry of the solution file the same, bit for bit; compare and export take it."""
    from exuhoist.cli import main
    from exuhoist.results.format import entries
    sol = runs[backend]
    sol.save(tmp_path / "solution.npz")
    assert main(["export", str(tmp_path)]) == 0
    a, b = load(tmp_path / "solution.npz"), load(tmp_path / "solution.nc")
    ea, eb = entries(a), entries(b)
    assert ea.keys() == eb.keys()
    for k in ea:
        x, y = np.asarray(ea[k]), np.asarray(eb[k])
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), k
    assert b.info == a.info and b.scenario == a.scenario and b.versions == a.versions
    (tmp_path / "other").mkdir()
    (tmp_path / "solution.nc").replace(tmp_path / "other" / "solution.nc")
    assert main(["export", str(tmp_path / "other"), "--format", "csv"]) == 0   # from the .nc
    t = np.linspace(sol.t[0], sol.t[-1], 21)           # a reference sampled finer than the run
    T = np.interp(t, sol.t, sol.sheave_tension[:, 1])
    (tmp_path / "ref.csv").write_text("time [s],sheave_tension_right [N]\n" + "".join(
        f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, T)))
    assert main(["compare", str(tmp_path / "other" / "solution.nc"), str(tmp_path / "ref.csv"),
                 "--check"]) == 0
    assert (tmp_path / "other" / "channels.csv").read_text() == \
        (write_csv_text(sol, tmp_path / "direct.csv"))
    capsys.readouterr()


def write_csv_text(sol, path):
    from exuhoist.results.channels import write_csv
    return write_csv(sol, path).read_text()


def test_a_foreign_netcdf_file_is_refused_by_name(tmp_path):
    import xarray as xr
    from exuhoist.errors import SolutionFileError
    p = tmp_path / "foreign.nc"
    xr.Dataset({"x": ("t", np.arange(3.0))}).to_netcdf(p, engine="h5netcdf")
    with pytest.raises(SolutionFileError, match="foreign.nc: a netCDF file without exuhoist"):
        load(p)
    (tmp_path / "text.nc").write_text("not netCDF")
    with pytest.raises(SolutionFileError, match="text.nc: not a readable netCDF-4 file"):
        load(tmp_path / "text.nc")


def test_vtk_export_reads_back(runs, tmp_path, capsys):
    """exuhoist export --format vtk: a .pvd collection whose times are the run's, each .vtp
    read back by VTK's own reader; the balance rope's points are the node positions and its
    tension the recovered one; the hoisting ropes end at the attachments."""
    import vtk as vtk
    import xml.etree.ElementTree as ET
    from vtk.util.numpy_support import vtk_to_numpy
    from exuhoist.cli import main
    sol = runs["numpy"]
    sol.save(tmp_path / "solution.npz")
    assert main(["export", str(tmp_path), "--format", "vtk"]) == 0
    pvd = tmp_path / "vtk" / "solution.pvd"
    sets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    names = sorted({d.attrib["name"] for d in sets})
    assert names == ["balance_rope", "conveyances", "hoisting_ropes"]
    times = [float(d.attrib["timestep"]) for d in sets if d.attrib["name"] == "balance_rope"]
    np.testing.assert_array_equal(times, sol.t)

    def read(name, i):
        f = [d.attrib["file"] for d in sets if d.attrib["name"] == name][i]
        rd = vtk.vtkXMLPolyDataReader()
        rd.SetFileName(str(pvd.parent / f))
        rd.Update()
        return rd.GetOutput()

    for i in (0, sol.t.size - 1):
        out = read("balance_rope", i)
        np.testing.assert_array_equal(vtk_to_numpy(out.GetPoints().GetData()),
                                      sol.balance_rope.r[i])
        pd = out.GetPointData()
        np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("axial_force")),
                                      sol.balance_rope.axial_force[i])
        np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("velocity")),
                                      sol.balance_rope.velocity[i])
        assert vtk_to_numpy(out.GetFieldData().GetArray("TimeValue"))[0] == sol.t[i]
        assert out.GetNumberOfLines() == 1
        hoist = read("hoisting_ropes", i)
        P = vtk_to_numpy(hoist.GetPoints().GetData())
        m = P.shape[0] // 2
        np.testing.assert_allclose(P[[m - 1, -1]], sol.balance_rope.r[i][[0, -1]] * [1, 1, 0],
                                   atol=1e-9)
    capsys.readouterr()


def test_compare_csv_units_and_the_tension_tolerance(runs, tmp_path, capsys):
    """compare against a CSV (as ANSYS or a FEMLC code would write it): a column in [kN] is
    converted and agrees; tensions 3 % off fail --check (the force tolerance is 2 %), and
    pass with a wider tolerance given for that channel; a unit of another dimension is
    refused, naming the column."""
    from exuhoist.cli import main
    sol = runs["numpy"]
    sol.save(tmp_path / "solution.npz")
    t = np.linspace(sol.t[0], sol.t[-1], 21)     # the reference's samples: finer than the run
    T = np.interp(t, sol.t, sol.sheave_tension[:, 0])

    def csv(name, head, values):
        p = tmp_path / name
        p.write_text(f"time [s],{head}\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, values)))
        return str(p)

    kn = csv("kn.csv", "sheave_tension_left [kN]", T / 1000.0)
    assert main(["compare", str(tmp_path), kn, "--check"]) == 0
    out = capsys.readouterr().out
    assert "sheave_tension_left [N]: largest difference / peak" in out
    off = csv("off.csv", "sheave_tension_left [N]", 1.03 * T)
    assert main(["compare", str(tmp_path), off, "--check"]) == 1
    assert "NO" in capsys.readouterr().out
    assert main(["compare", str(tmp_path), off, "--check", "--rtol-force", "0.04"]) == 0
    assert main(["compare", str(tmp_path), off, "--check",
                 "--tolerance", "sheave_tension_left=0.035"]) == 0
    bad = csv("bad.csv", "sheave_tension_left [kg]", T)
    assert main(["compare", str(tmp_path), bad]) == 2
    assert "column 'sheave_tension_left' is in [kg]" in capsys.readouterr().err
