"""Renderer set-up for the hoist (Exudyn's OpenGL window; nothing here is needed to simulate).

``add_hoist_graphics(mbs, items)`` adds one ground object whose graphicsDataUserFunction draws,
from the visualization state (frame MODEL.md s.1, Y up, origin = left attachment at t = 0):
  * the traction sheave: a cylinder of radius R about Z at the top, centred between the ropes;
  * both hoisting ropes as polylines through their nodes at depth x_j + w_j below the sheave
    (x_j = j l(t)/(2n), w positive down: docs/CONVENTIONS.md);
  * the conveyances as boxes ending at the balance-rope attachments
    (0, s - (q_CL - q_CL0)) and (S_c, H - s - (q_CR - q_CR0));
  * the RBRSD as spheres at the attachments, green while sticking, red while slipping.
The balance rope is drawn by Exudyn's own ANCF cable graphics (tubes: beams settings).
``visualization_settings(SC, items, view)`` sets scales for a 900 m shaft: view 'shaft' (whole
shaft) or 'loop' (close-up of the U-loop, centred on the static lowest point).
Usage: ``SC.renderer.Start(); mbs.SolveDynamic(ss); SC.renderer.Stop()`` (exudyn >= 1.9).
"""
from __future__ import annotations

import numpy as np
import exudyn as exu
import exudyn.graphics as gfx
import exudyn.itemInterface as eii

__all__ = ["add_hoist_graphics", "visualization_settings", "hoist_graphics_data", "VIEWS"]

VIEWS = ("shaft", "loop")


def hoist_graphics_data(mbs, items, configuration=None, conveyance_height=4.0,
                        conveyance_width=1.5):
    """List of Exudyn graphics data (sheave, ropes, conveyances, RBRSD) for one state."""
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
    return out


def add_hoist_graphics(mbs, items, **options):
    """Add the ground object drawing the hoist (module docstring); returns its number.
    options: conveyance_height, conveyance_width (m)."""
    def uf(mbs, itemNumber):
        return hoist_graphics_data(mbs, items, **options)

    o = int(mbs.AddObject(eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0],
                                           visualization=eii.VObjectGround(
                                               graphicsDataUserFunction=uf))))
    return o


def visualization_settings(SC, items=None, view="shaft"):
    """Set SC.visualizationSettings for the hoist; view 'shaft' or 'loop'. Returns the settings."""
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
    vs.view0.window.renderWindowSize = [1024, 1400] if view == "shaft" else [1200, 900]
    if items is not None:
        sc = items.scenario
        S_c, H = sc.geometry.S_c, sc.geometry.H
        if view == "shaft":
            top = sc.trip.l_left_0 + float(items.q_C0[0])
            bottom = float(np.min(items.static.balance_rope.r[:, 1]))
            center, size = [0.5 * S_c, 0.5 * (top + bottom), 0.0], 1.1 * (top - bottom)
        else:
            _, r_low = items.static.balance_rope.lowest_point()
            center, size = [float(r_low[0]), float(r_low[1]) + 8.0, 0.0], 30.0
        vs.openGL.advanced.initialCenterPoint = center
        vs.openGL.advanced.initialMaxSceneSize = size
        vs.openGL.advanced.initialZoom = 1.0
    return vs
