"""Replay a stored solution through Exudyn's renderer: PNG frames and a GIF.

``exuhoist render SOLUTION`` reads a ``solution.npz`` written by ``exuhoist run`` (also a
``solution.partial.npz`` or a ``static.npz``, or the folder holding one), builds a small Exudyn
system whose only object is a ground object with a graphicsDataUserFunction drawing the stored
state of the current frame (plugin/graphics.py: ``replay_graphics``), and renders each frame with
Exudyn's software ray tracer (``SC.renderer.RedrawAndGetImage(useRaytracer=True)``: no window,
no OpenGL, no display needed). Each frame carries its time stamp, the travel and speed, and the
exaggeration factor when there is one.

Drawn: the balance rope as a red tube through the stored node positions (a polyline between
nodes; its radius is at least 2 px, so it is thicker than 40 mm in the far views), the static
shape as a thin grey line, the attachments as spheres (green: RBRSD sticking, magenta:
slipping), the conveyances as boxes above the attachments, the hoisting ropes as blue lines up
to the sheave (grey cylinder), a vertical scale bar. Frames use the stored output nearest to
each requested time (no interpolation between outputs).

Exaggeration (``--exaggerate F``), for lateral motion too small to see: the in-plane lateral
displacement dx of each node is measured from the static shape at the same height, on the same
branch (left of the current lowest point: the left static branch), and drawn as
x_static + F dx; Z is drawn as F z; heights are never exaggerated. The frame says "lateral
displacement x F". Two refinements keep vertical motion from reading as lateral:
  * inside the bend (below the height where both static branches become steep, |dx/dy| < 0.05,
    about 2 m above the lowest point in the paper case) "the same height" has no meaning, so
    there dx is bridged by a cubic Hermite in arc length that matches the value and slope of dx
    on both branches where the rope leaves the bend: the bend is drawn carried along by the
    exaggerated sway of its ends, with its own shape;
  * the static shape is first moved vertically with the loop's lowest point, so a vertical
    bounce of the loop is not lateral motion near the bend (on the steep branches it makes no
    difference).

From Python::

    from .render import render_solution, Replay
    res = render_solution("trip_run/solution.npz", "trip_run/render", view="loop",
                          exaggerate=20, every=0.5)
    rp = Replay(exuhoist.load(path), view="bend");  img = rp.image(0)   # (H, W, 3) uint8

A live ``mbs`` (interactive, needs a display): ``live(SC, mbs, items, view="loop")`` opens
Exudyn's OpenGL window on the same view presets (plugin/graphics.py: start_renderer).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .results.analysis import conveyance_reference

__all__ = ["Replay", "render_solution", "lateral_exaggeration",
           "lateral_displacement", "bend_top", "frame_indices", "write_gif", "live",
           "resolve_solution_path", "RenderResult"]

BEND_SLOPE = 0.05        # |dx/dy| above which a static branch counts as part of the bend
VIEWS = ("shaft", "loop", "bend", "loop_side", "loop_3d")   # = plugin.graphics.VIEWS (tested);
                                                             # here without importing exudyn


# --------------------------------------------------------------------------------------------
# exaggeration (NumPy only)
# --------------------------------------------------------------------------------------------
def _branches(r_static):
    """(left, right) static branches as (y increasing, x) arrays, from the lowest node up."""
    st = np.asarray(r_static, float)
    i0 = int(np.argmin(st[:, 1]))
    return st[: i0 + 1][::-1], st[i0:]


def bend_top(r_static, slope=BEND_SLOPE):
    """Height [m] above which both static branches are steep (|dx/dy| <= slope on every
    segment up to the attachments): the top of the bend."""
    st = np.asarray(r_static, float)
    y_low = float(np.min(st[:, 1]))
    tops = []
    for b in _branches(st):
        if len(b) < 2:
            tops.append(y_low)
            continue
        d = np.diff(b[:, :2], axis=0)
        flat = np.abs(d[:, 0]) > slope * np.maximum(d[:, 1], 0.0)   # not steep, or not rising
        k = np.flatnonzero(flat)
        tops.append(float(b[k[-1] + 1, 1]) if k.size else y_low)
    return max(tops)


def lateral_displacement(r, r_static, y_cut=None):
    """(n,) in-plane lateral displacement dx of each node of r (n, 3) from the static shape
    r_static (n', 3): x - x_static(y) on the node's branch (left / right of the current lowest
    node) above the bend (y >= y_cut, default bend_top); inside the bend a cubic Hermite in arc
    length between the nodes where the rope leaves it (module docstring). The static shape (and
    y_cut) first moves vertically with the loop's lowest point, so that a vertical bounce of the
    loop reads as no lateral motion (on the steep branches this changes nothing)."""
    r = np.asarray(r, float)
    n = len(r)
    st = np.asarray(r_static, float).copy()
    y_cut = bend_top(st) if y_cut is None else float(y_cut)
    dy = float(np.min(r[:, 1]) - np.min(st[:, 1]))
    st[:, 1] += dy
    y_cut += dy
    ref = []
    for b in _branches(st):
        b = b[b[:, 1] >= y_cut - 1e-12]
        if len(b) == 0:
            b = st[[int(np.argmin(st[:, 1]))]]
        y = np.maximum.accumulate(b[:, 1])                   # monotone for np.interp
        ref.append((y, b[:, 0]))
    j = int(np.argmin(r[:, 1]))
    yq = np.maximum(r[:, 1], y_cut)
    left = np.arange(n) <= j
    xref = np.where(left, np.interp(yq, *ref[0]), np.interp(yq, *ref[1]))
    dx = r[:, 0] - xref
    lo, hi = j, j
    while lo > 0 and r[lo, 1] < y_cut:
        lo -= 1
    while hi < n - 1 and r[hi, 1] < y_cut:
        hi += 1
    if hi - lo >= 2:
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(r, axis=0), axis=1))])
        # cubic Hermite in arc length: value and slope of dx match the branches at both ends
        # (a linear bridge leaves a kink there, visible once exaggerated)
        mL = (dx[lo] - dx[lo - 1]) / max(arc[lo] - arc[lo - 1], 1e-12) if lo > 0 else 0.0
        mR = (dx[hi + 1] - dx[hi]) / max(arc[hi + 1] - arc[hi], 1e-12) if hi < n - 1 else 0.0
        L = max(arc[hi] - arc[lo], 1e-12)
        u = (arc[lo + 1:hi] - arc[lo]) / L
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
        dx[lo + 1:hi] = h00 * dx[lo] + h10 * L * mL + h01 * dx[hi] + h11 * L * mR
    return dx


def lateral_exaggeration(r, r_static, factor, y_cut=None):
    """Drawn positions (n, 3): X = x_static + F dx (lateral_displacement), Y unchanged,
    Z = F z. factor 1 returns a copy of r."""
    r = np.asarray(r, float)
    out = r.copy()
    F = float(factor)
    if F == 1.0:
        return out
    out[:, 0] = r[:, 0] + (F - 1.0) * lateral_displacement(r, r_static, y_cut)
    out[:, 2] = F * r[:, 2]
    return out


# --------------------------------------------------------------------------------------------
# stored solutions
# --------------------------------------------------------------------------------------------
def resolve_solution_path(path):
    """The .npz file of a SOLUTION argument: a file, or a folder holding solution.npz,
    solution.partial.npz or static.npz (first found)."""
    p = Path(path)
    if p.is_dir():
        _one_scenario(p)
        for name in ("solution.npz", "solution.partial.npz", "static.npz"):
            if (p / name).is_file():
                return p / name
        raise FileNotFoundError(f"{p}: no solution.npz, solution.partial.npz or static.npz in "
                                "this folder")
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    return p


def _one_scenario(folder):
    """Refuse (ValueError) a folder whose solution files hold different scenarios: which of them
    is meant is not clear (runfolder.claim keeps runs from making such folders)."""
    from .run.runfolder import stored_scenario
    found = {}
    for name in ("solution.npz", "solution.partial.npz"):
        if (folder / name).is_file():
            try:
                found[name] = stored_scenario(folder / name)
            except ValueError:
                found[name] = None
    if len(found) == 2 and found["solution.npz"] != found["solution.partial.npz"]:
        raise ValueError(f"{folder} holds solution.npz and solution.partial.npz of different "
                         f"scenarios (or one is unreadable): name the file to render")


@dataclass
class _History:
    """What the replay needs of a Solution / StaticSolution."""
    scenario: object
    t: np.ndarray               # (nt,)
    r: np.ndarray               # (nt, n, 3)
    r_static: np.ndarray        # (n, 3)
    slip: np.ndarray | None     # (nt, 2) or None (no RBRSD)
    q_CL0: float
    kind: str = "dynamic"
    others: tuple = ()          # (nt, n_k, 3) of ropes 1, 2, ... of a set of balance ropes


def _history(sol) -> _History:
    sc = sol.scenario
    has_rbrsd = sc.rbrsd.mu * abs(sc.rbrsd.T_m) > 0
    if getattr(sol, "kind", "") == "static":
        r = np.asarray(sol.balance_rope.r, float)
        slip = None
        if has_rbrsd:
            slip = np.array([[float(sol.info.get("rbrsd_left", "stick") == "slip"),
                              float(sol.info.get("rbrsd_right", "stick") == "slip")]])
        others = tuple(np.asarray(o.r, float)[None] for o in sol.balance_ropes[1:])
        return _History(sc, np.zeros(1), r[None], r, slip, float(sol.info.get("q_CL0", 0.0)),
                        "static", others)
    r = np.asarray(sol.balance_rope.r, float)
    r_static = (np.asarray(sol.static.r, float) if getattr(sol, "static", None) is not None
                and np.shape(sol.static.r) == r.shape[1:] else r[0])
    slip = np.asarray(sol.rbrsd_slip, float) if has_rbrsd and sol.rbrsd_slip is not None else None
    q0 = conveyance_reference(sol)[0]
    others = tuple(np.asarray(o.r, float) for o in sol.balance_ropes[1:])
    return _History(sc, np.asarray(sol.t, float), r, r_static, slip, float(q0), "dynamic", others)


def frame_indices(t, times=None, t_start=None, t_end=None, every=None, max_frames=200):
    """Indices of the stored outputs t (nt,) to render: the nearest output to each of times;
    else from t_start to t_end every `every` seconds (default: the output interval, widened so
    that there are at most max_frames frames). Duplicates are dropped, order kept."""
    t = np.asarray(t, float)
    if t.size == 0:
        raise ValueError("the solution has no outputs")
    if times is not None and len(times):
        want = np.asarray(times, float)
    else:
        a = t[0] if t_start is None else float(t_start)
        b = t[-1] if t_end is None else float(t_end)
        if b < a:
            raise ValueError(f"t_end = {b} is before t_start = {a}")
        dt_out = float(np.median(np.diff(t))) if t.size > 1 else 1.0
        if every is None:
            every = dt_out
            if max_frames and (b - a) / every + 1 > max_frames:
                every = (b - a) / max(1, max_frames - 1)
        every = float(every)
        if not every > 0:
            raise ValueError(f"every = {every}: must be positive")
        want = a + every * np.arange(int(np.floor((b - a) / every + 1e-9)) + 1)
    lo_ok = want >= t[0] - 1e-9
    hi_ok = want <= t[-1] + 1e-9
    if not np.all(lo_ok & hi_ok):
        bad = want[~(lo_ok & hi_ok)]
        raise ValueError(f"times {bad.tolist()} are outside the stored outputs "
                         f"[{t[0]:g}, {t[-1]:g}] s")
    idx = np.abs(t[None, :] - want[:, None]).argmin(axis=1)
    out, seen = [], set()
    for i in idx.tolist():
        if i not in seen:
            seen.add(i)
            out.append(i)
    return out


# --------------------------------------------------------------------------------------------
# the replay system
# --------------------------------------------------------------------------------------------
class Replay:
    """A small Exudyn system that draws frames of a stored solution (module docstring).

    solution: a Solution / StaticSolution (or a path to one); view: a graphics.VIEWS preset;
    exaggerate: the lateral factor F; size (width, height) [px]; threads: ray-tracer threads;
    conveyance_height / _width [m]; multisampling: rays per pixel and axis (1..4; 1 is about
    twice as fast, thin ropes then alias). ``camera`` maps world points to the image's pixels;
    ``frame(i)`` gives the drawn geometry of output i, ``image(i)`` renders it."""

    def __init__(self, solution, view="loop", exaggerate=1.0, size=None, threads=None,
                 font_size=12, conveyance_height=4.0, conveyance_width=1.5, multisampling=2):
        import exudyn as exu
        import exudyn.itemInterface as eii
        from .plugin import graphics as g
        from .model.trip import Trip
        if isinstance(solution, (str, Path)):
            from .results.solution import load
            solution = load(resolve_solution_path(solution))
        self.h = _history(solution)
        self.view = view
        self.exaggerate = float(exaggerate)
        if not (np.isfinite(self.exaggerate) and self.exaggerate > 0):
            raise ValueError(f"exaggerate = {exaggerate!r}: must be a positive number")
        self.font_size = font_size
        self.hc, self.wc = float(conveyance_height), float(conveyance_width)
        sc = self.h.scenario
        # the trip the run used (stored with it); a static solution has no trip: the scenario's
        self.trip = getattr(solution, "trip", None)
        if not isinstance(self.trip, Trip):
            self.trip = Trip(sc)
        self.y_top = sc.trip.l_left_0 + self.h.q_CL0 + self.hc      # sheave contact height
        self.camera = g.view_camera(view, sc, self.h.r_static, size=size, top=self.y_top)
        self.radius = max(0.5 * g.rope_diameter(sc), 2.0 / self.camera.px_per_m)
        self.y_cut = bend_top(self.h.r_static)
        self.static_drawn = lateral_exaggeration(self.h.r_static, self.h.r_static,
                                                 self.exaggerate, self.y_cut)
        self.index = 0
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()

        def uf(mbs, itemNumber):
            return g.replay_graphics(self.frame(self.index), self.camera,
                                     font_size=self.font_size)

        self.mbs.AddObject(eii.ObjectGround(visualization=eii.VObjectGround(
            graphicsDataUserFunction=uf)))
        self.mbs.Assemble()
        g.headless_settings(self.SC, threads=threads)
        self.SC.visualizationSettings.raytracer.multiSampling = int(multisampling)
        g.apply_camera(self.SC, self.camera, reset_state=True)

    @property
    def t(self):
        return self.h.t

    def __len__(self):
        return len(self.h.t)

    def frame(self, i):
        """Drawn geometry of output i (a dict for graphics.replay_graphics)."""
        h = self.h
        t = float(h.t[i])
        rope = lateral_exaggeration(h.r[i], h.r_static, self.exaggerate, self.y_cut)
        # the rest of a set, each exaggerated about its own Z offset (a set's static shapes
        # differ only by it and, for the opposite lay, by a mirror image in Z)
        others = []
        for o in h.others:
            dz = np.array([0.0, 0.0, float(o[0][0, 2] - h.r[0][0, 2])])
            others.append(lateral_exaggeration(o[i] - dz, h.r_static, self.exaggerate,
                                               self.y_cut) + dz)
        ends = rope[[0, -1]].copy()
        lines = [f"t = {t:.2f} s" if h.kind == "dynamic" else "static equilibrium (t = 0)"]
        if h.kind == "dynamic":
            s, v = float(self.trip.s(t)), float(self.trip.v(t))
            lines.append(f"travel {s:.1f} m, v = {v:.2f} m/s")
        if self.exaggerate != 1.0:
            lines.append(f"lateral displacement x {self.exaggerate:g}")
        return {"rope": rope, "others": others, "static": self.static_drawn, "ends": ends,
                "slip": None if h.slip is None else h.slip[i], "radius": self.radius,
                "conveyance_height": self.hc, "conveyance_width": self.wc,
                "sheave": ((0.5 * h.scenario.geometry.S_c, self.y_top), h.scenario.sheave.R),
                "lines": lines, "t": t}

    def image(self, i):
        """Ray-traced image (H, W, 3) uint8 of output i."""
        self.index = int(i)
        self.SC.renderer.SendRedrawSignal()
        return np.asarray(self.SC.renderer.RedrawAndGetImage(useRaytracer=True), np.uint8)


@dataclass
class RenderResult:
    frames: list          # PNG paths
    times: list           # stored output time of each frame [s]
    gif: Path | None
    wall_per_frame: float
    camera: object


def write_gif(images, path, fps=10):
    """Animated GIF of a list of (H, W, 3) uint8 images with Pillow (a dependency of
    matplotlib); loops forever."""
    from PIL import Image
    frames = [Image.fromarray(np.asarray(im, np.uint8)).convert("P", palette=Image.ADAPTIVE,
                                                                 colors=128) for im in images]
    if not frames:
        raise ValueError("no frames")
    frames[0].save(path, save_all=True, append_images=frames[1:], loop=0,
                   duration=max(20, int(round(1000.0 / float(fps)))), disposal=1)
    return Path(path)


def render_solution(solution, out, view="loop", times=None, t_start=None, t_end=None,
                    every=None, max_frames=200, fps=10, exaggerate=1.0, size=None, threads=None,
                    gif=True, prefix=None, progress=False, font_size=12, multisampling=2):
    """Render frames of a stored solution (path or object) into the folder out:
    ``<prefix>_0000.png ...``, ``<prefix>.gif`` (gif=True, more than one frame) and
    ``<prefix>_frames.csv`` (frame, t, file). prefix defaults to the view name.
    Frame selection: frame_indices. Returns a RenderResult."""
    from PIL import Image
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rp = Replay(solution, view=view, exaggerate=exaggerate, size=size, threads=threads,
                font_size=font_size, multisampling=multisampling)
    idx = frame_indices(rp.t, times, t_start, t_end, every, max_frames)
    prefix = prefix or view
    paths, imgs, ts = [], [], []
    wall0 = time.perf_counter()
    from tqdm import tqdm
    bar = tqdm(total=len(idx), desc="  frames", unit="frame", file=sys.stderr,
               disable=not progress, leave=True, mininterval=0.5)
    for k, i in enumerate(idx):
        img = rp.image(i)
        p = out / f"{prefix}_{k:04d}.png"
        Image.fromarray(img).save(p)
        paths.append(p)
        ts.append(float(rp.t[i]))
        if gif:
            imgs.append(img)
        bar.set_postfix_str(f"t = {rp.t[i]:.2f} s", refresh=False)
        bar.update(1)
    bar.close()
    wall = (time.perf_counter() - wall0) / max(1, len(idx))
    (out / f"{prefix}_frames.csv").write_text(
        "frame,t,file\n" + "".join(f"{k},{t:.6g},{p.name}\n" for k, (t, p) in
                                   enumerate(zip(ts, paths))))
    gif_path = write_gif(imgs, out / f"{prefix}.gif", fps) if gif and len(imgs) > 1 else None
    return RenderResult(paths, ts, gif_path, wall, rp.camera)


def live(SC, mbs, items, view="loop", **options):
    """Open Exudyn's render window on a view preset for a live hoist mbs (interactive desktop
    use; plugin/graphics.py: start_renderer, options as there). Returns the Camera."""
    from .plugin.graphics import start_renderer
    return start_renderer(SC, mbs, items, view=view, **options)
