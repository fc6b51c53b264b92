"""Scenarios and hand-built results that several test modules share: the small hoist of the
reference's tests, a synthetic run, N copies of one rope."""
import numpy as np

import exuhoist
from exuhoist import Scenario
from exuhoist.results.equivalent_set import SCALED_ROPE as SCALED
from exuhoist.results.solution import BalanceRopeHistory, Solution


SMALL = {"geometry.H": 40.0, "balance_rope.length": 50.0,
         "mesh.part_lengths": (1.0, 1.0, 1.0, 1.0, 4.0, 2.0, 2.0, 2.0, 36.0),
         "mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 4.0),
         "trip.l_left_0": 60.0, "trip.l_right_0": 10.0, "trip.travel": 2.0,
         "output.observation_depth": 2.0}


def small(**updates):
    return Scenario.paper().with_updates({**SMALL, **updates})


AT_REST = {"trip.travel": 0.0, "sheave.A0": 0.0}

# a 90 m shaft (the studies' tests): attachments 90 m apart, the loop about 20 m below the
# left one; its static solve costs about 2 s, a 0.3 s window a few more
SHORT_SHAFT = {"name": "short shaft", "geometry.H": 90.0, "balance_rope.length": 130.0,
               "mesh.part_lengths": (9.0, 2.0, 2.0, 2.0, 10.0, 2.0, 2.0, 2.0, 99.0),
               "mesh.element_lengths": (2.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1.0, 1.0, 4.0),
               "trip.l_left_0": 120.0, "trip.l_right_0": 10.0, "trip.travel": 2.0,
               "output.observation_depth": 5.0}


def short_shaft(**updates):
    return Scenario.paper().with_updates({**SHORT_SHAFT, **updates})


def paper_run_full_newton(out, t_end=0.1):
    """The paper trip's first ``t_end`` s in full Newton, run into the folder ``out`` (with its
    checkpoint: the benchmarks' window tools resume copies of it); returns ``out``."""
    exuhoist.simulate(Scenario.paper(), t_end=t_end, progress=False, out_dir=out,
                      backend=exuhoist.ExudynBackend(modified_newton=False))
    return out


# -- a synthetic run: a U-loop whose material slides through it, branches swinging by a known law
def synthetic(t_end=30.0, dt=0.05, ds=0.5, amp=(0.3, 0.2, 0.15), freq=(0.38, 0.5, 0.7),
              z_slope=1e-3, scenario=None, t0=0.0, modulation=None):
    """A Solution on the paper geometry. Static: left branch X = 0, Z = z_slope (y - y_c); a half
    circle of radius S_c/2 below y_c; right branch X = S_c, Z = 0. Dynamic: the left branch gets
    dX = a0 sin(w0 t) g(y), dZ = a1 sin(w1 t) g(y), the right branch dX = a2 sin(w2 t) g_r(y), with
    g linear in height: 0 at the attachment, 1 at y_c. Nodes sit at fixed material coordinates
    while the travel s(t) pulls the rope through the loop. ``modulation(t)`` (optional) scales
    the three amplitudes over time. Returns (solution, truth(t, y)) (truth without modulation)."""
    sc = scenario or exuhoist.Scenario.paper()
    trip = exuhoist.Trip(sc)
    L, H, Sc = sc.balance_rope.length, sc.geometry.H, sc.geometry.S_c
    a = 0.5 * Sc
    d0 = 0.5 * (L - H - np.pi * a)
    yc = -d0
    t = np.arange(t0, t_end + 0.5 * dt, dt)
    sig = np.linspace(0.0, L, int(round(L / ds)) + 1)
    s = trip.s(t)[:, None]
    w = 2 * np.pi * np.asarray(freq)
    d = d0 + s                                   # left branch length
    r = np.zeros((t.size, sig.size, 3))
    left = sig[None, :] <= d
    arc = (sig[None, :] > d) & (sig[None, :] < d + np.pi * a)
    right = ~left & ~arc
    y_left = s - sig[None, :]
    ang = (sig[None, :] - d) / a
    y_right = yc + (sig[None, :] - d - np.pi * a)
    Y = np.where(left, y_left, np.where(arc, yc - a * np.sin(ang), y_right))
    g_l = (s - Y) / (s - yc)
    g_r = (H - s - Y) / (H - s - yc)
    tt = t[:, None]
    am = [a_ * (1.0 if modulation is None else modulation(tt)) for a_ in amp]
    X = np.where(left, am[0] * np.sin(w[0] * tt) * g_l,
                 np.where(arc, a - a * np.cos(ang), Sc + am[2] * np.sin(w[2] * tt) * g_r))
    Z = np.where(left, z_slope * (Y - yc) + am[1] * np.sin(w[1] * tt) * g_l, 0.0)
    r[..., 0], r[..., 1], r[..., 2] = X, Y, Z
    nt = t.size
    wave = np.exp(-0.5 * ((t - 0.6 * t_end) / (0.1 * t_end + 1e-9)) ** 2)
    conv = np.stack([0.02 * wave * np.sin(2 * np.pi * 0.76 * t),
                     0.01 * np.sin(2 * np.pi * 0.6 * t)], 1)
    sol = Solution(scenario=sc, t=t, conveyance=conv,
                   balance_rope=BalanceRopeHistory(
                       s=sig, r=r, phi=0.01 * np.sin(sig / 50.0)[None, :] * np.cos(0.3 * t)[:, None]),
                   end_twist_rate=np.stack([0.1 * np.sin(t), 0.05 * np.cos(2 * t)], 1),
                   rbrsd_slip=np.zeros((nt, 2)), rbrsd_torque=np.zeros((nt, 2)),
                   backend="synthetic")

    def truth(tq, y):
        sq = trip.s(tq)
        return (amp[0] * np.sin(w[0] * tq) * (sq - y) / (sq - yc),
                amp[1] * np.sin(w[1] * tq) * (sq - y) / (sq - yc),
                amp[2] * np.sin(w[2] * tq) * (H - sq - y) / (H - sq - yc))
    return sol, truth


def n_fold(base, N):
    """The single rope with N times the section coefficients, mass, rotary inertia, RBRSD
    torque and contact law."""
    br, rb, ct = base.balance_rope, base.rbrsd, base.contact
    return base.with_updates({f"balance_rope.{k}": N * getattr(br, k) for k in SCALED}
                             | {"rbrsd.T_m": N * rb.T_m, "contact.stiffness": N * ct.stiffness,
                                "contact.damping": N * ct.damping})


def assert_copies_of_one_rope(many, one, sc, N, rtol=1e-9):
    """The N ropes of the set run ``many`` are the rope of N-fold section of run ``one``,
    moved to their Z offsets: positions (rtol of their size), twist, conveyances and
    attachment forces; and the run moved (not a rest state)."""
    from exuhoist.model.rope_set import rope_offsets
    assert len(many.balance_ropes) == N and many.balance_ropes[0] is many.balance_rope
    r1 = one.balance_rope.r
    size = np.abs(r1).max()
    assert np.abs(r1[-1] - r1[0]).max() > 1e-3             # the run is not a rest state
    for z, rope in zip(rope_offsets(sc), many.balance_ropes):
        assert np.abs(rope.r - r1 - [0.0, 0.0, z]).max() <= rtol * size
        assert np.abs(rope.phi - one.balance_rope.phi).max() <= rtol
    assert np.abs(many.conveyance - one.conveyance).max() <= rtol * np.abs(one.conveyance).max()
    F = one.attachment_force
    assert np.abs(many.attachment_force - F).max() <= rtol * np.abs(F).max()
