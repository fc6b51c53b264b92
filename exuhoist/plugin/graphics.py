"""Renderer set-up for the hoist (Exudyn's renderer; nothing here is needed to simulate).

Frame MODEL.md s.1: Y up, origin = left attachment at t = 0, X towards the right conveyance,
Z out of plane.

Live model (an ``mbs`` built by ``add_hoist``):
``add_hoist_graphics(mbs, items)`` adds one ground object whose graphicsDataUserFunction draws,
from the visualization state:
  * the traction sheave: a cylinder of radius R about Z at the top, centred between the ropes;
  * both hoisting ropes as polylines through their nodes at depth x_j + w_j below the sheave
    (x_j = j l(t)/(2n), w positive down: docs/CONVENTIONS.md);
  * the conveyances as boxes ending at the balance-rope attachments
    (0, s - (q_CL - q_CL0)) and (S_c, H - s - (q_CR - q_CR0));
  * the RBRSD as spheres at the attachments, green while sticking, red while slipping;
  * optionally (``balance_rope_radius``) the balance rope as a tube through its cable nodes,
    thicker than the real 40 mm so that it is visible in the 40 m loop view.
The balance rope is otherwise drawn by Exudyn's own ANCF cable graphics (beams settings).
``start_renderer(SC, mbs, items, view)`` opens Exudyn's OpenGL window on one of the view
presets (interactive desktop use); ``visualization_settings(SC, items, view)`` only sets them.

View presets (``VIEWS``, ``view_camera``): orthographic cameras built from the static shape:
  'shaft'      the whole shaft, front (X right, Y up); tall and thin;
  'loop'       the lowest ~40 m (the U-loop region, ~3 m wide), front: what one watches for swing;
  'bend'       close-up of the U bend (~9 m), front;
  'loop_side'  the loop region seen from -X (Z to the right, Y up): the out-of-plane swing;
  'loop_3d'    the loop region, oblique from the front-left and slightly above.
``Camera`` holds Exudyn's render state of a preset (centre, zoom = HALF the visible height,
model rotation, window size) and maps world points to pixels exactly as Exudyn's orthographic
renderer does (measured on ray-traced images, checked in tests/test_render.py):
    screen = R (p - centre),  column = W/2 + screen_x H/(2 zoom),  row = H/2 - screen_y H/(2 zoom)
with R the rows (screen right, screen up, towards the viewer), Exudyn's modelRotation = R^T and
Exudyn's centerPoint = R centre (Exudyn subtracts its centerPoint AFTER rotating).
``replay_graphics`` draws one stored frame (exuhoist.render builds the frames from a Solution).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import exudyn as exu
import exudyn.graphics as gfx
import exudyn.itemInterface as eii

__all__ = ["add_hoist_graphics", "visualization_settings", "hoist_graphics_data", "VIEWS",
           "VIEW_HELP", "Camera", "view_camera", "apply_camera", "headless_settings",
           "rope_tube", "replay_graphics", "start_renderer", "set_model_view", "ROPE_COLOR",
           "rope_diameter"]

VIEWS = ("shaft", "loop", "bend", "loop_side", "loop_3d")
VIEW_HELP = {"shaft": "whole shaft, front (X-Y)",
             "loop": "lowest ~40 m around the U-loop, front (X-Y)",
             "bend": "close-up of the U bend (~9 m), front (X-Y)",
             "loop_side": "loop region seen from -X (Z-Y): out-of-plane swing",
             "loop_3d": "loop region, oblique from the front-left, slightly above"}

ROPE_COLOR = [0.80, 0.08, 0.08, 1.0]        # balance rope (red: the test finds it by colour)
STATIC_COLOR = [0.65, 0.65, 0.65, 1.0]      # static shape, drawn thin behind the rope
#: ropes 1, 2, ... of a set of balance ropes (rope 0 is ROPE_COLOR)
SET_COLORS = ([0.10, 0.30, 0.85, 1.0], [0.10, 0.60, 0.20, 1.0], [0.85, 0.55, 0.05, 1.0],
              [0.55, 0.15, 0.70, 1.0])
HOIST_COLOR = [0.15, 0.25, 0.85, 1.0]       # hoisting ropes
CONVEYANCE_COLOR = [0.95, 0.65, 0.15, 1.0]
STICK_COLOR = [0.10, 0.65, 0.15, 1.0]       # RBRSD sticking
SLIP_COLOR = [0.75, 0.10, 0.80, 1.0]        # RBRSD slipping (magenta: not confused with the rope)
TEXT_COLOR = [0.0, 0.0, 0.0, 1.0]

_VIEW_DEFAULT_SIZE = {"shaft": (400, 1400), "loop": (600, 1000), "bend": (800, 800),
                      "loop_side": (600, 1000), "loop_3d": (600, 1000)}


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rope_diameter(scenario):
    """Solid-equivalent diameter of the balance rope [m] from J_m = rho d^2 / 16 (README
    defaults: 40 mm); only used for drawing."""
    br = scenario.balance_rope
    try:
        d = float(np.sqrt(16.0 * br.J_m / br.rho))
    except Exception:                                   # pragma: no cover - odd scenario
        d = 0.04
    return d if np.isfinite(d) and d > 0 else 0.04


@dataclass
class Camera:
    """An orthographic view: Exudyn's render state and the exact world -> pixel mapping.

    center (3,) [m]; zoom = half the visible height [m] (Exudyn's renderState 'zoom');
    rotation R (3, 3): rows = screen right, screen up, towards the viewer in world coordinates
    (Exudyn's modelRotation is R^T); size = (width, height) [px]; scene_size [m] (Exudyn's
    maxSceneSize: only the depth clipping depends on it)."""
    view: str
    center: np.ndarray
    zoom: float
    rotation: np.ndarray
    size: tuple
    scene_size: float

    @property
    def px_per_m(self) -> float:
        return self.size[1] / (2.0 * self.zoom)

    @property
    def half_width(self) -> float:
        """Half the visible width [m]."""
        return 0.5 * self.size[0] / self.px_per_m

    @property
    def model_rotation(self) -> np.ndarray:
        """Exudyn's modelRotation (R^T)."""
        return self.rotation.T.copy()

    @property
    def exudyn_center(self) -> np.ndarray:
        """Exudyn's centerPoint: R centre. Exudyn rotates first and then subtracts its
        centerPoint (screen = R p - centerPoint, measured), so it is the centre in screen axes."""
        return self.rotation @ self.center

    def to_screen(self, points):
        """(n, 3) screen coordinates [m] (right, up, towards the viewer) of world points."""
        p = np.atleast_2d(np.asarray(points, float))
        return (p - self.center) @ self.rotation.T

    def from_screen(self, sx, sy, sz=0.0):
        """World point at screen coordinates (sx, sy, sz) [m]."""
        return self.center + self.rotation.T @ np.array([sx, sy, sz], float)

    def to_pixels(self, points):
        """(n, 2) pixel (column, row) of world points: row 0 at the top, pixel (i, j) covers
        [i, i+1) x [j, j+1), so its centre is at (i + 0.5, j + 0.5)."""
        sc = self.to_screen(points)
        W, H = self.size
        k = self.px_per_m
        return np.column_stack([0.5 * W + k * sc[:, 0], 0.5 * H - k * sc[:, 1]])

    def visible(self, points, margin=0.0):
        """Boolean mask: points inside the view (enlarged by margin [m] on each side)."""
        sc = self.to_screen(points)
        return ((np.abs(sc[:, 0]) <= self.half_width + margin)
                & (np.abs(sc[:, 1]) <= self.zoom + margin))


def view_camera(view, scenario, r_static, size=None, top=None) -> Camera:
    """Camera of a view preset (module docstring) for a scenario and its static rope shape
    r_static (n, 3). size: (width, height) [px] (default per view; the visible height stays,
    the width follows the aspect ratio); top: height of the sheave contact [m] (shaft view;
    default l_left_0 + 4 m)."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
    r_static = np.asarray(r_static, float)
    S_c = scenario.geometry.S_c
    x_mid = 0.5 * S_c
    y_low = float(np.min(r_static[:, 1]))
    if size is None:
        size = _VIEW_DEFAULT_SIZE[view]
    size = (int(size[0]), int(size[1]))
    R = np.eye(3)
    if view == "shaft":
        if top is None:
            top = scenario.trip.l_left_0 + 4.0
        top = float(top) + 2.0 * scenario.sheave.R
        bottom = y_low - 2.0
        center = [x_mid, 0.5 * (top + bottom), 0.0]
        zoom = 0.52 * (top - bottom)
    elif view == "bend":
        zoom = 4.5
        center = [x_mid, y_low - 1.0 + zoom, 0.0]
    else:
        zoom = 20.0
        center = [x_mid, y_low - 1.5 + zoom, 0.0]
        if view == "loop_side":
            R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # right = +Z
        elif view == "loop_3d":
            R = _rot_x(0.2) @ _rot_y(0.6)
    return Camera(view, np.array(center, float), float(zoom), R, size,
                  float(max(40.0, 2.0 * zoom)))


def headless_settings(SC, threads=None):
    """Visualization settings for images without a window (ray tracer): no status texts, no
    coordinate system, white background; threads: ray-tracer threads (default: all cores)."""
    import os
    vs = SC.visualizationSettings
    vs.general.autoFitScene = False
    vs.general.showSolverTime = False
    vs.general.showSolverInformation = False
    vs.general.showSolutionInformation = False
    vs.general.useGradientBackground = False
    vs.general.backgroundColor = [1.0, 1.0, 1.0, 1.0]
    vs.view0.window.showComputationInfo = False
    vs.view0.scene.drawCoordinateSystem = 0
    vs.nodes.show = False
    vs.markers.show = False
    vs.loads.show = False
    vs.sensors.show = False
    vs.connectors.show = False
    vs.openGL.multiSampling = 1
    vs.openGL.lineWidth = 2
    vs.raytracer.multiSampling = 2                      # 2 x 2 rays per pixel: thin tubes alias
    vs.openGL.advanced.curvedTriangleTilingAngle = 30.0  # tubes of a few px: coarse tiling is
    vs.openGL.advanced.curvedTriangleMaxTiling = 4       # invisible and faster (bend view)
    vs.openGL.light0.useCameraFrame = True              # the same shading in every view preset
    vs.openGL.light1.useCameraFrame = True
    vs.raytracer.numberOfThreads = int(threads or os.cpu_count() or 1)
    return vs


def apply_camera(SC, camera: Camera, reset_state=True):
    """Set SC's view-0 settings (window size, initial centre, zoom, rotation, scene size) to
    camera; reset_state: also bring the render state in line (needed without a window, for
    RedrawAndGetImage(useRaytracer=True); harmless before SC.renderer.Start())."""
    vs = SC.visualizationSettings
    vs.general.autoFitScene = False
    vs.view0.camera.perspective = 0.0
    vs.view0.window.renderWindowSize = [int(camera.size[0]), int(camera.size[1])]
    adv = vs.openGL.advanced
    adv.initialCenterPoint = [float(v) for v in camera.exudyn_center]
    adv.initialMaxSceneSize = float(camera.scene_size)
    adv.initialZoom = float(camera.zoom)
    adv.initialModelRotation = camera.model_rotation.tolist()
    if reset_state:
        SC.renderer.ResetState()
    return vs


def rope_tube(points, radius, color=ROPE_COLOR, n_tiles=8, mask=None):
    """Graphics data (list) of a rope through points (n, 3) as tubes; mask (n,) bool: draw
    only the segments between kept points (runs of consecutive True make separate tubes)."""
    p = np.asarray(points, float)
    keep = np.isfinite(p).all(axis=1) if mask is None else (np.asarray(mask, bool)
                                                             & np.isfinite(p).all(axis=1))
    out = []
    idx = np.flatnonzero(keep)
    if idx.size < 2:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for run in np.split(idx, breaks + 1):
        if run.size < 2:
            continue
        q = p[run]
        d = np.linalg.norm(np.diff(q, axis=0), axis=1)
        q = q[np.concatenate([[True], d > 1e-9])]         # no repeated points (zero tangent)
        if len(q) < 2:
            continue
        axes = np.gradient(q, axis=0)
        axes /= np.linalg.norm(axes, axis=1)[:, None]
        out.append(gfx.Tube(q.tolist(), axes.tolist(), radius=float(radius), color=list(color),
                            nTiles=int(n_tiles)))
    return out


def _grow(mask):
    """mask with the neighbours of every True entry set as well (no wrap-around)."""
    m = np.asarray(mask, bool).copy()
    m[1:] |= mask[:-1]
    m[:-1] |= mask[1:]
    return m


def _nice_length(x):
    """Largest of 1, 2, 5 x 10^k not above x."""
    e = np.floor(np.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10 ** e <= x:
            return float(m * 10 ** e)
    return float(10 ** e)


def replay_graphics(frame, camera: Camera, font_size=12, rope_radius=None):
    """Graphics data (list) of one replayed frame.

    frame: mapping with (all positions in drawn coordinates, i.e. after any exaggeration)
      'rope' (n, 3) balance-rope node positions; 'static' (n, 3) or None (drawn thin, grey);
      'ends' (2, 3) the attachments; 'slip' (2,) 1 = RBRSD slipping (None: no RBRSD);
      'conveyance_height', 'conveyance_width', 'sheave' ((x, y) of the contact height, R) or None;
      'radius' the rope's drawing radius [m]; 'lines' list of text lines (top left);
      optionally 'others': node positions (n_k, 3) of ropes 1, 2, ... of a set (SET_COLORS).
    rope_radius overrides frame['radius']."""
    out = []
    px = 1.0 / camera.px_per_m                            # one pixel [m]
    margin = 4.0 * camera.zoom / 20.0 + 10 * px
    rope = np.asarray(frame["rope"], float)
    vis = camera.visible(rope, margin=margin)
    vis = _grow(vis)                                      # segments crossing the border
    radius = float(rope_radius if rope_radius is not None else frame["radius"])
    st = frame.get("static")
    if st is not None:
        st = np.asarray(st, float)
        sv = camera.visible(st, margin=margin)
        sv = _grow(sv)
        idx = np.flatnonzero(sv)
        if idx.size >= 2:
            for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
                if run.size >= 2:
                    # well behind the rope (away from the viewer; the same pixels in an
                    # orthographic view), so the rope covers it: lines get a depth bias
                    back = -camera.rotation[2] * max(1.0, 20.0 * radius)
                    out.append(gfx.Lines((st[run] + back).tolist(), color=STATIC_COLOR))
    out += rope_tube(rope, radius, ROPE_COLOR, mask=vis)
    for j, other in enumerate(frame.get("others") or ()):
        other = np.asarray(other, float)
        out += rope_tube(other, radius, SET_COLORS[j % len(SET_COLORS)],
                         mask=_grow(camera.visible(other, margin=margin)))
    hc = float(frame.get("conveyance_height", 4.0))
    wc = float(frame.get("conveyance_width", 1.5))
    ends = np.asarray(frame["ends"], float)
    slip = frame.get("slip")
    sheave = frame.get("sheave")
    r_end = max(0.12, 3.0 * px)
    for k in range(2):
        e = ends[k]
        out.append(gfx.Brick(centerPoint=[e[0], e[1] + 0.5 * hc + r_end, e[2]],
                             size=[wc, hc, wc], color=CONVEYANCE_COLOR))
        col = gfx.color.grey if slip is None else (SLIP_COLOR if slip[k] > 0.5 else STICK_COLOR)
        out.append(gfx.Sphere(point=e.tolist(), radius=r_end, color=col, nTiles=12))
        if sheave is not None:
            y_top = float(sheave[0][1])
            if y_top > e[1] + hc:
                out.append(gfx.Lines([[e[0], e[1] + hc + r_end, e[2]], [e[0], y_top, e[2]]],
                                     color=HOIST_COLOR))
    if sheave is not None:
        (xs, ys), R = sheave
        out.append(gfx.Cylinder(pAxis=[xs, ys + R, -0.3], vAxis=[0.0, 0.0, 0.6], radius=R,
                                color=gfx.color.grey, nTiles=32))
    # text (top left) and a vertical scale bar (bottom left); heights are never exaggerated
    line_h = 1.45 * font_size * px
    x0 = -camera.half_width + 10 * px
    for k, txt in enumerate(frame.get("lines", [])):
        p = camera.from_screen(x0, camera.zoom - 8 * px - (k + 1) * line_h, 0.0)
        out.append(gfx.Text(point=p.tolist(), text=str(txt), color=TEXT_COLOR,
                            fontSize=float(font_size)))
    L = _nice_length(0.2 * camera.zoom)
    xb = -camera.half_width + 14 * px
    yb = -camera.zoom + 14 * px
    p0, p1 = camera.from_screen(xb, yb, 0.0), camera.from_screen(xb, yb + L, 0.0)
    out.append(gfx.Lines([p0.tolist(), p1.tolist()], color=TEXT_COLOR))
    for yy in (yb, yb + L):
        out.append(gfx.Lines([camera.from_screen(xb - 4 * px, yy).tolist(),
                              camera.from_screen(xb + 4 * px, yy).tolist()], color=TEXT_COLOR))
    out.append(gfx.Text(point=camera.from_screen(xb + 8 * px, yb + 0.5 * L - 0.3 * line_h).tolist(),
                        text=f"{L:g} m", color=TEXT_COLOR, fontSize=float(font_size)))
    return out


def hoist_graphics_data(mbs, items, configuration=None, conveyance_height=4.0,
                        conveyance_width=1.5, balance_rope_radius=None):
    """List of Exudyn graphics data (sheave, ropes, conveyances, RBRSD) for one state;
    balance_rope_radius [m]: also draw the balance rope as a tube of that radius."""
    cfg = exu.ConfigurationType.Visualization if configuration is None else configuration
    sd = mbs.systemData
    t = sd.GetTime(cfg)
    q = np.asarray(sd.GetODE2Coordinates(configuration=cfg), float)
    sc, tr = items.scenario, items.trip
    s = float(tr.s(t))
    S_c, H = sc.geometry.S_c, sc.geometry.H
    l = (sc.trip.l_left_0 - s, sc.trip.l_right_0 + s)
    hc = conveyance_height
    y_top = sc.trip.l_left_0 + float(items.q_C0[0]) + hc     # sheave contact height
    R = sc.sheave.R
    out = [gfx.Cylinder(pAxis=[0.5 * S_c, y_top + R, -0.3], vAxis=[0.0, 0.0, 0.6], radius=R,
                        color=gfx.color.grey, nTiles=32)]
    for k, rope in enumerate((items.rope_left, items.rope_right)):
        w = q[np.asarray(mbs.systemData.GetObjectLTGODE2(rope.object))]
        x = np.linspace(0.0, l[k], w.size)
        X = 0.0 if k == 0 else S_c
        pts = [[X, y_top - (xj + wj), 0.0] for xj, wj in zip(x, w)]
        out.append(gfx.Lines(pts, color=gfx.color.blue))
        y_att = (s - (w[-1] - items.q_C0[0])) if k == 0 else (H - s - (w[-1] - items.q_C0[1]))
        y_rope_end = pts[-1][1]
        lo, hi = min(y_att, y_rope_end), max(y_att, y_rope_end, y_att + 0.1)
        out.append(gfx.Brick(centerPoint=[X, 0.5 * (lo + hi), 0.0],
                             size=[conveyance_width, hi - lo, conveyance_width],
                             color=gfx.color.orange))
        dev = items.rbrsd_left if k == 0 else items.rbrsd_right
        col = gfx.color.grey if dev is None else (gfx.color.green if dev.stick else gfx.color.red)
        out.append(gfx.Sphere(point=[X, y_att, 0.0], radius=0.3, color=col, nTiles=12))
    if balance_rope_radius is not None:
        pts = items.balance_rope.coordinates(mbs, configuration=cfg)[:, :3]
        out += rope_tube(pts, balance_rope_radius, ROPE_COLOR)
    return out


def add_hoist_graphics(mbs, items, **options):
    """Add the ground object drawing the hoist (module docstring) to mbs.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the hoist.
    items : HoistItems
        What add_hoist returned.
    **options
        Keywords of hoist_graphics_data: conveyance_height, conveyance_width [m] (default 4.0,
        1.5), balance_rope_radius [m] (default None: not drawn here; the cable's own graphics
        draw it).

    Returns
    -------
    int
        The ground object's number.

    Raises
    ------
    TypeError
        For an option hoist_graphics_data does not take.
    """
    import inspect
    allowed = set(inspect.signature(hoist_graphics_data).parameters) - {"mbs", "items"}
    unknown = sorted(set(options) - allowed)
    if unknown:          # checked now: the renderer would call the drawing function much later
        raise TypeError(f"add_hoist_graphics: unknown option(s) {', '.join(unknown)}; allowed: "
                        f"{', '.join(sorted(allowed))}")

    def uf(mbs, itemNumber):
        return hoist_graphics_data(mbs, items, **options)

    o = int(mbs.AddObject(eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0],
                                           visualization=eii.VObjectGround(
                                               graphicsDataUserFunction=uf))))
    return o


def visualization_settings(SC, items=None, view="shaft", size=None):
    """Set SC.visualizationSettings for the hoist on a view preset (VIEWS); with items (the
    HoistItems of add_hoist) the camera is set from its static shape (view_camera). Returns the
    settings. The initial zoom is HALF the visible height (Exudyn's orthographic projection)."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
    vs = SC.visualizationSettings
    vs.general.autoFitScene = False
    vs.general.circleTiling = 12
    vs.nodes.show = False
    vs.markers.show = False
    vs.loads.show = False
    vs.sensors.show = False
    vs.connectors.show = False
    vs.bodies.beams.axialTiling = 8                      # ANCF cable drawn as a tube
    vs.bodies.beams.crossSectionTiling = 8
    vs.openGL.lineWidth = 2
    vs.view0.camera.perspective = 0.0
    vs.view0.window.renderWindowSize = list(size or _VIEW_DEFAULT_SIZE[view])
    if items is not None:
        sc = items.scenario
        top = sc.trip.l_left_0 + float(items.q_C0[0]) + 4.0
        cam = view_camera(view, sc, items.static.balance_rope.r, size=size, top=top)
        apply_camera(SC, cam, reset_state=False)
    return vs


def start_renderer(SC, mbs, items, view="loop", add_graphics=True, balance_rope_radius=None,
                   size=None):
    """Open Exudyn's OpenGL render window on a view preset, for interactive use on a desktop
    (needs a display):

        SC, mbs, items = exuhoist.plugin.run.build_hoist(scenario)
        start_renderer(SC, mbs, items, view="loop")
        mbs.SolveDynamic(ss)        # e.g. ss = plugin.run.hoist_settings(scenario, t_end)
        SC.renderer.DoIdleTasks()   # keep the window until it is closed
        SC.renderer.Stop()

    add_graphics: add the ground object of add_hoist_graphics first (then mbs is assembled
    again: call this before solving) with the balance rope as a tube of radius
    balance_rope_radius (default: 2 px of the preset's scale, at least the rope's radius).
    Returns the Camera of the preset. Mouse and keys work as usual in Exudyn's window."""
    cam = view_camera(view, items.scenario, items.static.balance_rope.r, size=size,
                      top=items.scenario.trip.l_left_0 + float(items.q_C0[0]) + 4.0)
    if add_graphics:
        if balance_rope_radius is None:
            balance_rope_radius = max(0.5 * rope_diameter(items.scenario), 2.0 / cam.px_per_m)
        add_hoist_graphics(mbs, items, balance_rope_radius=balance_rope_radius)
        mbs.Assemble()
    visualization_settings(SC, items, view, size=size)
    # add_hoist builds throw-away SystemContainers (balance_rope_support); the renderer is
    # linked to the first one created, so link it to SC (else Start raises "No SystemContainer
    # has been attached to renderer")
    attach = getattr(SC.renderer, "Attach", None)
    if attach is not None:
        attach()
    SC.renderer.Start()
    set_model_view(SC, cam)
    return cam


def set_model_view(SC, camera: Camera):
    """Point Exudyn's current render state (view 0) at camera: SC.renderer.SetModelView with the
    camera's zoom, rotation vector and centre (works with or without an open window)."""
    SC.renderer.SetModelView(zoom=float(camera.zoom),
                             rotationVector=_rotation_vector(camera.rotation),
                             centerPoint=[float(v) for v in camera.exudyn_center])


def _rotation_vector(M):
    """Rotation vector of the rotation matrix M (axis times angle)."""
    M = np.asarray(M, float)
    c = np.clip(0.5 * (np.trace(M) - 1.0), -1.0, 1.0)
    ang = float(np.arccos(c))
    if ang < 1e-12:
        return [0.0, 0.0, 0.0]
    if np.pi - ang < 1e-6:                               # half turn: axis from M + I
        B = 0.5 * (M + np.eye(3))
        axis = B[int(np.argmax(np.diag(B)))]
        axis /= np.linalg.norm(axis)
        return (ang * axis).tolist()
    axis = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]]) / (2 * np.sin(ang))
    return (ang * axis).tolist()
