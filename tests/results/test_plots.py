"""Figures from Solutions (exuhoist.results.plots): every figure renders, shows the right data, and a
stored run re-plots after save/load."""
import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import exuhoist
from exuhoist.results import analysis as A
from exuhoist.results import plots
from exuhoist.results.solution import BalanceRopeState, StaticSolution, load

from cases import synthetic

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run():
    mod = lambda t: 0.1 + np.exp(-0.5 * ((t - 20.0) / 4.0) ** 2)  # noqa: E731
    sol, _ = synthetic(t_end=30.0, ds=1.0, modulation=mod)
    r0 = sol.balance_rope.r[0]
    sol.static = BalanceRopeState(s=sol.balance_rope.s.copy(), r=r0.copy(),
                                  phi=sol.balance_rope.phi[0].copy())
    return sol


def _is_png(p):
    data = p.read_bytes()
    return data[:8] == PNG and len(data) > 10_000


@pytest.mark.parametrize("name", plots.FIGURES)
def test_each_figure_writes_a_png(run, tmp_path, name):
    f = getattr(plots, "plot_" + name)
    p = tmp_path / f"{name}.png"
    fig = f(run, path=p)
    assert _is_png(p)
    assert fig.axes and fig.get_suptitle() or fig.axes[0].get_title()


def test_plot_all(run, tmp_path):
    paths = plots.plot_all(run, tmp_path / "figs")
    assert [p.stem for p in paths] == list(plots.FIGURES)
    assert all(_is_png(p) for p in paths)


def test_figures_show_the_data(run):
    fig = plots.plot_fig5(run)
    line = fig.axes[0].lines[0]
    np.testing.assert_allclose(line.get_ydata(), (run.conveyance[:, 0] - run.conveyance[0, 0]) * 1e3)
    assert "mm" in fig.axes[0].get_ylabel() and "s" in fig.axes[2].get_xlabel()
    fig = plots.plot_fig7(run)
    ext = A.lateral_extremes(run)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), ext.x_right)
    np.testing.assert_allclose(fig.axes[1].lines[1].get_ydata(), ext.z_back)
    fig = plots.plot_fig6(run)
    np.testing.assert_allclose(fig.axes[1].lines[0].get_ydata(), run.end_twist_rate[:, 1])
    matplotlib.pyplot.close("all")


def test_fig9_times_outside_the_run_are_flagged(run):
    fig = plots.plot_fig9(run)                      # default 117, 120 s; the run ends at 30 s
    assert "outside the run" in fig.get_suptitle()
    labels = [l.get_label() for l in fig.axes[0].lines]
    assert any("closest to 117, 120" in s for s in labels)   # one curve for the shared time
    assert len(fig.axes[0].lines) == 2                            # static + that curve
    fig = plots.plot_fig9(run, times=(10.0, 20.0))
    assert "outside" not in fig.get_suptitle()
    X = fig.axes[0].lines[1].get_xdata()
    i = int(np.argmin(np.abs(run.t - 10.0)))
    sel = run.balance_rope.r[i, :, 1] <= run.balance_rope.r[:, :, 1].min() + 40.0
    np.testing.assert_allclose(X, run.balance_rope.r[i, sel, 0])
    matplotlib.pyplot.close("all")


def test_campbell_from_a_scenario(tmp_path):
    p = tmp_path / "c.png"
    fig = plots.plot_campbell(exuhoist.Scenario.paper(), path=p)
    assert _is_png(p) and "Hz" in fig.axes[0].get_ylabel()


def test_save_load_keeps_what_the_plots_need(run, tmp_path):
    p = tmp_path / "run.npz"
    run.save(p)
    back = load(p)
    for name in ("t", "conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque"):
        np.testing.assert_array_equal(getattr(back, name), getattr(run, name))
    for name in ("s", "r", "phi"):
        np.testing.assert_array_equal(getattr(back.balance_rope, name),
                                      getattr(run.balance_rope, name))
        np.testing.assert_array_equal(getattr(back.static, name), getattr(run.static, name))
    assert back.scenario == run.scenario and back.backend == run.backend
    s1, s2 = A.summary(run), A.summary(back)
    assert s1.keys() == s2.keys()
    for k in s1:
        assert s1[k] == s2[k] or (isinstance(s1[k], float) and np.isnan(s1[k]) and np.isnan(s2[k]))
    paths = plots.plot_all(back, tmp_path / "figs")
    assert all(_is_png(q) for q in paths)
    # a run stored without the optional static shape still loads (static = first frame)
    run2, _ = synthetic(t_end=2.0, ds=2.0)
    run2.save(tmp_path / "run2.npz")
    back2 = load(tmp_path / "run2.npz")
    assert back2.static is None
    np.testing.assert_array_equal(A.static_reference(back2), run2.balance_rope.r[0])


def test_plot_static_still_works(tmp_path):
    sol, _ = synthetic(t_end=0.0, ds=1.0)
    br = BalanceRopeState(s=sol.balance_rope.s, r=sol.balance_rope.r[0],
                          phi=sol.balance_rope.phi[0])
    st = StaticSolution(sol.scenario, br, "synthetic")
    p = tmp_path / "static.png"
    st.plot(path=p)
    assert _is_png(p)


def test_rope_set_figure_shows_the_clearance_and_the_closest_approach(tmp_path, monkeypatch):
    """A set made from a coarse synthetic run (equivalent_set, three ropes of the same lay
    0.6 m apart: copies, so every neighbouring pair is 0.6 m apart at rest): plot_all adds the
    set's figure (the single-rope figures, drawn by test_plot_all, are stubbed here), whose
    distance curves are the recorded clearance and whose snapshot is at the neighbours'
    closest approach; a single rope is refused."""
    from exuhoist.results.equivalent_set import equivalent_set
    mod = lambda t: 0.1 + np.exp(-0.5 * ((t - 20.0) / 4.0) ** 2)  # noqa: E731
    coarse, _ = synthetic(t_end=30.0, dt=1.0, ds=2.0, modulation=mod)
    coarse.static = BalanceRopeState(s=coarse.balance_rope.s.copy(), r=coarse.balance_rope.r[0],
                                     phi=coarse.balance_rope.phi[0].copy())
    s3 = equivalent_set(coarse, 3, spacing=0.6, until_contact=False)
    for name in plots.FIGURES:
        monkeypatch.setattr(plots, f"plot_{name}", lambda sol, path: path.write_bytes(b""))
    paths = plots.plot_all(s3, tmp_path / "figs")
    assert [p.stem for p in paths] == list(plots.FIGURES + plots.SET_FIGURES)
    assert _is_png(paths[-1])
    fig = plots.plot_rope_set(s3)
    d = s3.info["rope_clearance"]
    assert np.allclose(d[0], [0.6, 1.2, 0.6], atol=1e-9)
    line = fig.axes[0].get_lines()[0]                      # ropes 0-1
    assert np.allclose(line.get_ydata(), np.maximum(d[:, 0], 1e-4))
    k = int(np.argmin(d[:, [0, 2]].min(axis=1)))
    assert f"t = {s3.t[k]:.2f} s" in fig.axes[2].get_title()
    assert len(fig.axes[3].get_lines()) == 4               # three ropes and the closest points
    with pytest.raises(ValueError, match="several balance ropes"):
        plots.plot_rope_set(coarse)


def test_section_force_figures(tmp_path):
    """The balance rope's section forces along the rope at chosen times and as a space-time
    map at the loop: PNGs that show the stored values; plot_all adds them when the run has
    them, and a run without them is refused by name."""
    sol, _ = synthetic(t_end=4.0, ds=2.0)
    br = sol.balance_rope
    nt, n = br.phi.shape
    s = np.asarray(br.s, float)
    br.axial_force = 6.42 * 9.81 * np.abs(br.r[..., 1] - br.r[..., 1].min(axis=1, keepdims=True))
    br.bending_moment = np.exp(-((s[None, :] - s[np.argmin(br.r[0, :, 1])]) / 3.0) ** 2) * \
        (60.0 + np.sin(sol.t)[:, None])
    br.curvature = br.bending_moment / sol.scenario.balance_rope.EI
    fig = plots.plot_section_forces(sol, times=[0.0, 2.0])
    np.testing.assert_allclose(fig.axes[0].lines[1].get_ydata(),
                               br.axial_force[int(np.argmin(np.abs(sol.t - 2.0)))] * 1e-3)
    assert len(fig.axes[0].lines) == 2
    p = tmp_path / "map.png"
    fig = plots.plot_section_map(sol, path=p, window=10.0)
    assert _is_png(p)
    paths = plots.plot_all(sol, tmp_path / "figs")
    assert [q.stem for q in paths] == list(plots.FIGURES + plots.SECTION_FIGURES)
    assert all(_is_png(q) for q in paths[-2:])
    bare, _ = synthetic(t_end=2.0, ds=2.0)
    with pytest.raises(ValueError, match="stores no section forces"):
        plots.plot_section_map(bare)
