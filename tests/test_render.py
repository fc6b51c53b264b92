"""exuhoist render (exuhoist/render.py, plugin/graphics.py): stored solutions replayed through
Exudyn's software ray tracer, headless. The images are checked against the model: the rope's
pixels lie on the camera projection of the stored node positions, and a rope moved sideways
moves in the image by the right number of pixels (times the exaggeration factor)."""
from types import SimpleNamespace

import numpy as np
import pytest

import exudyn as exu
from PIL import Image as PIL  # noqa: N812

from exuhoist import Scenario  # noqa: E402
from exuhoist.render import (Replay, frame_indices, lateral_displacement,  # noqa: E402
                             lateral_exaggeration, render_solution)
from exuhoist.results.solution import (BalanceRopeHistory, BalanceRopeState, Solution,  # noqa: E402
                               load)

SWAY = 0.10      # [m] sideways shift of the lower rope (frame 1)
OUT = 0.05       # [m] out-of-plane shift of the lower rope (frame 2)


def u_curve(sc, s, radius=1.25):
    """Points and unit tangents (n, 3) of the inextensible U (two vertical branches and a half
    circle) at material coordinates s from the left attachment."""
    S_c, H, L = sc.geometry.S_c, sc.geometry.H, sc.balance_rope.length
    a = (L - H - np.pi * radius) / 2.0                     # left branch length
    s = np.asarray(s, float)
    th = np.pi + np.clip((s - a) / radius, 0.0, np.pi)     # pi on the left branch, 2 pi right
    ext = np.maximum(s - a - np.pi * radius, 0.0) + np.maximum(a - s, 0.0)   # along branches
    r = np.column_stack([0.5 * S_c + radius * np.cos(th), -a + radius * np.sin(th) + ext, 0 * s])
    bend = (s > a) & (s < a + np.pi * radius)
    t = np.where(bend[:, None], np.column_stack([-np.sin(th), np.cos(th), 0 * s]),
                 np.column_stack([0 * s, np.where(s <= a, -1.0, 1.0), 0 * s]))
    return r, t


def u_shape(sc):
    """(n, 3) nodes of the U: 1 m apart on the branches, 0.1 m near and in the bend."""
    a = (sc.balance_rope.length - sc.geometry.H - np.pi * 1.25) / 2.0
    s = np.unique(np.concatenate([np.arange(0.0, a - 6.0, 1.0), np.arange(a - 6.0, a + 10.0, 0.1),
                                  np.arange(a + 10.0, a + 70.0, 1.0),
                                  np.arange(a + 70.0, sc.balance_rope.length, 20.0),
                                  [sc.balance_rope.length]]))
    return u_curve(sc, s)[0]


def ramp(y, top=-10.0, full=-20.0):
    """0 above `top`, 1 below `full`, linear between: the lower rope moves as a whole."""
    return np.clip((top - y) / (top - full), 0.0, 1.0)


def synthetic_solution(sc):
    """Three outputs: static (t = 0), lower rope shifted +SWAY in X (t = 0.5), +OUT in Z (1.0)."""
    r0 = u_shape(sc)
    n = len(r0)
    w = ramp(r0[:, 1])
    r1, r2 = r0.copy(), r0.copy()
    r1[:, 0] += SWAY * w
    r2[:, 2] += OUT * w
    r = np.stack([r0, r1, r2])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(r0, axis=0), axis=1))])
    z2 = np.zeros((3, 2))
    return Solution(scenario=sc, t=np.array([0.0, 0.5, 1.0]), conveyance=z2 + [1.07, 0.014],
                    balance_rope=BalanceRopeHistory(s=s, r=r, phi=np.zeros((3, n))),
                    end_twist_rate=z2, rbrsd_slip=np.array([[0, 0], [1, 0], [0, 1.0]]),
                    rbrsd_torque=z2, backend="synthetic", info={"q_CL0": 1.07},
                    static=BalanceRopeState(s=s, r=r0, phi=np.zeros(n)))


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    sc = Scenario.paper()
    path = tmp_path_factory.mktemp("render") / "solution.npz"
    synthetic_solution(sc).save(path)
    return path


def rope_mask(img):
    """Pixels of the balance rope: red (graphics.ROPE_COLOR; the shaded tube stays red)."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return (r > 90) & (r > 1.8 * g) & (r > 1.8 * b)


def seg_distance(px, poly):
    """Distance of pixel centres px (m, 2) to the polyline poly (k, 2)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    L2 = np.maximum((ab ** 2).sum(1), 1e-12)
    best = np.full(len(px), np.inf)
    for i0 in range(0, len(px), 4000):
        p = px[i0:i0 + 4000, None, :]
        u = np.clip(((p - a) * ab).sum(-1) / L2, 0.0, 1.0)
        d = np.linalg.norm(p - (a + u[..., None] * ab), axis=-1)
        best[i0:i0 + 4000] = d.min(1)
    return best


def row_centroids(mask, rows):
    """Mean column of the rope pixels in each of the given rows (nan where none)."""
    out = []
    for j in rows:
        c = np.flatnonzero(mask[j])
        out.append(c.mean() if c.size else np.nan)
    return np.array(out)


# --------------------------------------------------------------------------------------------
def test_frames_show_the_rope_where_the_model_says(stored):
    rp = Replay(load(stored), view="loop", threads=2)
    cam = rp.camera
    img = rp.image(0)
    H, W = cam.size[1], cam.size[0]
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    assert img.std() > 5                                 # not blank
    mask = rope_mask(img)
    assert mask.sum() > 3000                             # ~40 m of two branches, 4 px wide
    r = rp.h.r[0]
    poly = cam.to_pixels(r)
    rad = rp.radius * cam.px_per_m
    px = np.argwhere(mask)[:, ::-1] + 0.5                # (column, row) pixel centres
    d = seg_distance(px, poly)
    assert np.quantile(d, 0.999) < rad + 1.5, (np.quantile(d, 0.999), rad)
    # and the projected rope is drawn: every visible node has rope pixels next to it
    vis = cam.visible(r, margin=-5.0 / cam.px_per_m)
    cols, rows = poly[vis].T
    near = [mask[max(0, int(j) - 2):int(j) + 3, max(0, int(i) - 2):int(i) + 3].any()
            for i, j in zip(cols, rows)]
    assert np.mean(near) > 0.97 and vis.sum() > 100
    # the lowest rope pixel is the projected lowest point plus the tube radius
    y_low_px = poly[np.argmin(r[:, 1]), 1]
    assert abs(np.flatnonzero(mask.any(axis=1)).max() + 0.5 - (y_low_px + rad)) < 1.5
    # the time stamp: the text block (top left, black) differs between t = 0 and t = 0.5
    assert rp.frame(1)["lines"][0] == "t = 0.50 s"
    txt0, txt1 = img[:60, :200].min(axis=2) < 80, rp.image(1)[:60, :200].min(axis=2) < 80
    assert txt0.sum() > 50 and (txt0 != txt1).sum() > 10


def test_sideways_rope_moves_by_exaggerated_pixels(stored):
    sol = load(stored)
    shifts = {}
    for F in (1.0, 10.0):
        rp = Replay(sol, view="loop", exaggerate=F, threads=2)
        cam = rp.camera
        y = np.linspace(-30.0, -22.0, 9)                 # lower branches (ramp = 1)
        rows = np.round(cam.to_pixels(np.column_stack([0 * y, y, 0 * y]))[:, 1]).astype(int)
        m0, m1 = rope_mask(rp.image(0)), rope_mask(rp.image(1))
        left = slice(0, int(cam.to_pixels([[1.25, 0, 0]])[0, 0]))   # the left branch's half
        c0 = row_centroids(m0[:, left], rows)
        c1 = row_centroids(m1[:, left], rows)
        shifts[F] = c1 - c0
        expected = F * SWAY * cam.px_per_m
        assert np.all(np.abs(shifts[F] - expected) < 1.0), (F, shifts[F], expected)
        if F != 1.0:
            assert "lateral displacement x 10" in rp.frame(1)["lines"]
    assert np.all(shifts[10.0] > 5 * shifts[1.0])


def test_out_of_plane_view_and_z_exaggeration(stored):
    rp = Replay(load(stored), view="loop_side", exaggerate=10.0, threads=2)
    cam = rp.camera
    y = np.linspace(-30.0, -22.0, 9)
    rows = np.round(cam.to_pixels(np.column_stack([0 * y, y, 0 * y]))[:, 1]).astype(int)
    c0 = row_centroids(rope_mask(rp.image(0)), rows)
    c2 = row_centroids(rope_mask(rp.image(2)), rows)
    # static rope in the plane Z = 0: where the camera puts it (both branches coincide)
    expect0 = cam.to_pixels(np.column_stack([0 * y + 2.5, y, 0 * y]))[:, 0]
    assert np.all(np.abs(c0 - expect0) < 1.0), (c0, expect0)
    # +Z is to the right in this view: both branches (one behind the other) move right
    assert np.all(np.abs((c2 - c0) - 10.0 * OUT * cam.px_per_m) < 1.0), c2 - c0


def test_exaggeration_geometry():
    sc = Scenario.paper()
    r0 = u_shape(sc)
    r = r0.copy()
    r[:, 1] -= 0.3                                        # the loop bounces down 0.3 m
    assert np.abs(lateral_displacement(r, r0)).max() < 1e-9   # no lateral motion read from it
    r[:, 0] += 0.02 * ramp(r0[:, 1])
    r[:, 2] = 0.01
    d = lateral_exaggeration(r, r0, 20.0)
    low = r0[:, 1] < -20.0
    assert np.allclose(d[low, 0] - r0[low, 0], 20 * 0.02, atol=1e-9)   # sway incl. the bend
    assert np.allclose(d[:, 1], r[:, 1]) and np.allclose(d[:, 2], 0.2)
    assert np.array_equal(lateral_exaggeration(r, r0, 1.0), r)


def test_frame_selection():
    t = np.arange(0.0, 10.001, 0.05)
    assert frame_indices(t, times=[0.0, 1.01, 1.02]) == [0, 20]
    assert len(frame_indices(t, max_frames=50)) == 50
    assert frame_indices(t, t_start=2, t_end=3, every=0.5) == [40, 50, 60]
    with pytest.raises(ValueError):
        frame_indices(t, times=[11.0])


def test_cli_writes_frames_and_gif(stored, tmp_path):
    from exuhoist.cli import main
    out = tmp_path / "r"
    assert main(["render", str(stored.parent), "--out", str(out), "--view", "bend",
                 "--times", "0", "0.5", "1", "--exaggerate", "5", "--size", "300x300",
                 "--threads", "2"]) == 0
    pngs = sorted(out.glob("bend_*.png"))
    assert [p.name for p in pngs] == ["bend_0000.png", "bend_0001.png", "bend_0002.png"]
    with PIL.open(out / "bend.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (300, 300)
    assert (out / "bend_frames.csv").read_text().splitlines()[2] == "1,0.5,bend_0001.png"
    assert rope_mask(np.asarray(PIL.open(pngs[0]).convert("RGB"))).sum() > 300
    assert main(["render", str(tmp_path / "nothing_here")]) == 2


def test_static_solution_renders(tmp_path):
    from exuhoist.results.solution import StaticSolution
    sc = Scenario.paper()
    r0 = u_shape(sc)
    st = StaticSolution(sc, BalanceRopeState(s=np.arange(len(r0)), r=r0, phi=0 * r0[:, 0]),
                        "synthetic", {"rbrsd_left": "slip", "rbrsd_right": "slip"})
    res = render_solution(st, tmp_path, view="bend", size=(200, 200), threads=2)
    assert len(res.frames) == 1 and res.gif is None
    img = np.asarray(PIL.open(res.frames[0]).convert("RGB"))
    assert rope_mask(img).sum() > 100


class _FakeRenderer:
    """Stands in for SC.renderer where no display exists: records Start and SetModelView."""

    def __init__(self):
        self.calls = []

    def Attach(self):
        self.calls.append(("Attach",))
        return True

    def Start(self):
        self.calls.append(("Start",))

    def SetModelView(self, **kw):
        self.calls.append(("SetModelView", kw))


def test_live_renderer_presets(stored):
    """start_renderer (interactive use) cannot open a window here: with a stand-in renderer it
    must call Start and SetModelView, and those view parameters, given to a real renderer,
    must give the preset's pixel mapping (checked with the ray tracer)."""
    from exuhoist.plugin import graphics as g
    sc = Scenario.paper()
    r0 = u_shape(sc)
    items = SimpleNamespace(scenario=sc, q_C0=np.array([1.07, 0.014]),
                            static=SimpleNamespace(balance_rope=SimpleNamespace(r=r0)))
    real = exu.SystemContainer()
    fake = SimpleNamespace(visualizationSettings=real.visualizationSettings,
                           renderer=_FakeRenderer())
    cam = g.start_renderer(fake, None, items, view="loop_3d", add_graphics=False)
    assert [c[0] for c in fake.renderer.calls] == ["Attach", "Start", "SetModelView"]
    vs = real.visualizationSettings
    assert vs.openGL.advanced.initialZoom == pytest.approx(cam.zoom)
    assert list(vs.view0.window.renderWindowSize) == list(cam.size)
    # replay the recorded view on a real (windowless) renderer: a sphere lands where cam says
    mbs = real.AddSystem()
    p = cam.center + np.array([1.5, -4.0, 2.0])
    import exudyn.graphics as gfx
    import exudyn.itemInterface as eii
    mbs.AddObject(eii.ObjectGround(visualization=eii.VObjectGround(graphicsDataUserFunction=(
        lambda mbs, i: [gfx.Sphere(point=p.tolist(), radius=0.3, color=[0, 0, 0, 1],
                                   nTiles=12)]))))
    mbs.Assemble()
    g.headless_settings(real, threads=2)
    real.renderer.SetModelView(**fake.renderer.calls[2][1])
    img = real.renderer.RedrawAndGetImage(useRaytracer=True)
    dark = np.argwhere(img.sum(axis=2) < 200)[:, ::-1] + 0.5
    assert np.abs(dark.mean(axis=0) - cam.to_pixels([p])[0]).max() < 1.0
    st = real.renderer.GetState()
    assert np.allclose(st["modelRotation"], cam.model_rotation, atol=1e-6)
    assert st["zoom"] == pytest.approx(cam.zoom)



def test_live_hoist_draws_the_balance_rope_tube():
    """add_hoist_graphics(balance_rope_radius=...) on a real hoist mbs (the live path),
    rendered headless with the loop preset: the rope is where its cable nodes are."""
    from exuhoist.model.mesh import balance_rope_mesh
    from exuhoist.plugin import graphics as g
    from exuhoist.plugin.hoist import add_hoist
    from exuhoist.results.solution import StaticSolution
    sc = Scenario.paper()
    mesh = balance_rope_mesh(sc)
    r, t = u_curve(sc, mesh.node_s)
    q = np.column_stack([r, 0 * r[:, 0], t, 0 * r[:, 0]]).ravel()   # exuhoist order, 8/node
    # a hand-made U in the place of the Exudyn static state (add_hoist takes the states of its
    # backends only): no solve, the U is only drawn
    static = StaticSolution(sc, BalanceRopeState(s=mesh.node_s, r=r, phi=0 * r[:, 0], q=q),
                            "exudyn", {})
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, sc, static)
    cam = g.view_camera("loop", sc, r)
    rad = 2.0 / cam.px_per_m
    g.add_hoist_graphics(mbs, items, balance_rope_radius=rad)
    mbs.Assemble()
    g.visualization_settings(SC, items, "loop")
    g.headless_settings(SC, threads=2)
    SC.renderer.ResetState()
    img = SC.renderer.RedrawAndGetImage(useRaytracer=True)
    assert img.shape == (cam.size[1], cam.size[0], 3)
    mask = rope_mask(img)
    assert mask.sum() > 1500
    d = seg_distance(np.argwhere(mask)[:, ::-1] + 0.5, cam.to_pixels(r))
    assert np.quantile(d, 0.999) < 2.0 + 1.5


def test_cli_views_are_the_graphics_presets():
    from exuhoist import render
    from exuhoist.plugin import graphics as g
    assert render.VIEWS == g.VIEWS and set(g.VIEW_HELP) == set(g.VIEWS)


def test_a_set_of_ropes_is_drawn_each_where_the_model_says(stored):
    """Two ropes 0.6 m apart in Z (the second a copy of the first: equivalent_set) seen from
    the side (loop_side: Z to the right): the second rope's pixels (graphics.SET_COLORS[0],
    blue) lie on the projection of its own nodes, 0.6 m to the right of the first rope's."""
    from exuhoist.results.equivalent_set import equivalent_set
    from exuhoist.plugin.graphics import SET_COLORS
    two = equivalent_set(load(stored), 2, spacing=0.6, until_contact=False)
    rp = Replay(two, view="loop_side", threads=2)
    cam = rp.camera
    img = rp.image(0).astype(float)
    r, g, b = (img[..., k] for k in range(3))
    assert SET_COLORS[0][2] > 2 * SET_COLORS[0][0]
    blue = (b > 90) & (b > 1.8 * r) & (b > 1.3 * g)
    assert blue.sum() > 1000
    rad = rp.radius * cam.px_per_m
    px = np.argwhere(blue)[:, ::-1] + 0.5
    d_own = seg_distance(px, cam.to_pixels(two.balance_ropes[1].r[0]))
    d_first = seg_distance(px, cam.to_pixels(two.balance_ropes[0].r[0]))
    assert np.quantile(d_own, 0.999) < rad + 1.5
    assert np.median(d_first) > 0.5 * 0.6 * cam.px_per_m
