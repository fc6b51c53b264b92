"""simulate(): the NumPy reference trip dynamics (MODEL.md s.6) -> exuhoist.results.solution.Solution.

The coupled hoist (system.HoistSystem) is started from its static equilibrium at t = 0 (zero
velocities, the static RBRSD state) and integrated by the reference generalized-alpha
(genalpha.GeneralizedAlpha, GGL index-2 stabilised form, semismooth Coulomb friction on the two
end twist angles). Solver settings come from scenario.solver (h, rho_inf, Newton tolerances),
the output interval from scenario.output.interval.
Loop following (default when the mesh allows it): at output times the fine part V is
moved onto the U-loop (remesh_loop_following); q, v and the integrator's acc / algorithmic a
are remapped with the same linear Hermite map, so the integration continues without a restart.
Several balance ropes (reference/rope_set.py): the set's system, each rope remeshed and its
chart switched on its own (its RopeView), ropes 1..N-1 and the clearance recorded per output.
The output loop (progress, partial saves and checkpoints, failures, Ctrl-C) is run_loop.drive
with this backend's stepper (ReferenceStepper). A checkpoint (checkpoint.npz, snapshot_state) holds
the whole state the next step depends on, so that resume() continues an interrupted run as the
uninterrupted one would have gone on (bit for bit with the default full Newton).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NotBuiltError
from ..model.kinematics import chart_schedule
from ..model.mesh import loop_following_available
from ..model.rope_set import is_rope_set
from ..model.trip import stored_trip
from ..run.driver import Recorder
from ..run.trip_run import Backend
from .adapt import consistent_acceleration
from .checkpoint import read_checkpoint
from .genalpha import GeneralizedAlpha, NewtonOptions
from .stepper import ReferenceStepper
from .system import HoistSystem

__all__ = ["NumpyBackend", "simulate", "make_integrator"]


def make_integrator(scenario, system=None, initial=None, *, h=None, rho_inf=None,
                    reuse_jacobian=False, formulation="ggl", initial_friction="static",
                    start="consistent", **system_options):
    """(system, integrator, initial state) ready to run from the static state at t = 0.

    Parameters
    ----------
    scenario : Scenario
        The hoist; scenario.solver gives h, rho_inf and the Newton tolerances.
    system : HoistSystem, default None
        A system built by the caller (None: from the scenario: HoistSystem, or the set's
        system for separate hoisting ropes or several balance ropes).
    initial : InitialState, default None
        The start state (None: the system's static state).
    h : float, default None
        Time step [s] (None: scenario.solver.h).
    rho_inf : float, default None
        Spectral radius at infinity (None: scenario.solver.rho_inf).
    reuse_jacobian : bool, default False
        Modified Newton: keep the LU while it converges (genalpha.NewtonOptions).
    formulation : {'ggl', 'index3'}, default 'ggl'
        The constraints' form in genalpha.GeneralizedAlpha.
    initial_friction : {'static', 'consistent'}, default 'static'
        "static": the friction state is the static RBRSD state (both ends slipping at
        -+mu|T_m| when the static solve found them at the limit: a zero-rate end at its limit
        is stick/slip ambiguous and the static loading path decides); the consistent
        accelerations are computed with those torques. "consistent": genalpha's own stick test
        at t = 0 (an end whose holding torque does not exceed the limit sticks).
    start : {'consistent', 'perturbed'}, default 'consistent'
        The initial algorithmic accelerations: the consistent ones, or those of the state
        shifted by (alpha_m - alpha_f) h.
    **system_options
        Keywords of the system built here (e.g. quadratic_velocity=False, static=...).

    Returns
    -------
    system : HoistSystem
        The system (or the set's system).
    integrator : GeneralizedAlpha
        Initialised at t = 0.
    initial : InitialState
        The start state.

    Raises
    ------
    ValueError
        A bad initial_friction, start or formulation.
    StaticSolveError
        When the system's static solve does not converge.
    """
    if system is None and not scenario.hoisting_ropes.tension_balancing:
        from .hoisting_rope_set import HoistRopeSetSystem      # separate hoisting ropes
        system = HoistRopeSetSystem(scenario, **system_options)
    if system is None and is_rope_set(scenario):
        from .rope_set import BalanceRopeSetSystem            # several balance ropes
        system = BalanceRopeSetSystem(scenario, **system_options)
    S = HoistSystem(scenario, **system_options) if system is None else system
    ini = S.initial_state() if initial is None else initial
    sv = scenario.solver
    newton = NewtonOptions(rtol=sv.newton_rtol, atol=sv.newton_atol,
                           max_iter=sv.newton_max_iterations, reuse_jacobian=reuse_jacobian)
    ga = GeneralizedAlpha(S, sv.h if h is None else h, sv.rho_inf if rho_inf is None else rho_inf,
                          friction=S.friction(), newton=newton, formulation=formulation)
    if initial_friction not in ("static", "consistent"):
        raise ValueError("initial_friction must be 'static' or 'consistent'")
    if start not in ("consistent", "perturbed"):
        raise ValueError("start must be 'consistent' or 'perturbed'")
    # start="perturbed": a0 = acc(t0 + (alpha_m - alpha_f) h) of the Taylor-shifted state, with
    # the forcing of t = 0+ (the trip is at rest for t < 0). Measured on the paper case (60
    # steps): 115 Newton iterations against 69 with a0 = acc0 ("consistent", default) -- the
    # shifted state wakes the stiff, light torsional modes -- and the same q to 1e-8 m.
    am, af = ga.params[:2]
    s = (am - af) * ga.h
    shift = lambda acc: (ini.q + s * ini.v + 0.5 * s * s * acc, ini.v + s * acc)
    if initial_friction == "static" and np.any(ini.friction_state != 0):
        # the static RBRSD state: ends at the limit slip, with the limit torque as a known force
        lamT = -S.friction_bound() * ini.friction_state.astype(float)
        acc, lam, _ = consistent_acceleration(S, ini.q, ini.v, 0.0, lamT)
        a0 = consistent_acceleration(S, *shift(acc), 0.0, lamT)[0] if start == "perturbed" else acc
        ga.initialize(ini.q, ini.v, 0.0, acc0=acc, lam0=lam, a0=a0)
        ga.friction_state = ini.friction_state.copy()
        ga.lam_T = lamT
    else:                                          # stick test |lam_T| <= mu |T_m| at t = 0
        ga.initialize(ini.q, ini.v, 0.0, start="consistent")
        if start == "perturbed":
            ga.initialize(*shift(ga.acc.copy()), 0.0, start="consistent")
            a0 = ga.acc.copy()
            ga.initialize(ini.q, ini.v, 0.0, a0=a0)
    return S, ga, ini


def _events(trip, t_end):
    """Times where the trip's acceleration jumps (phase boundaries, an emergency stop, the
    ends of a table): steps end there exactly and the integrator restarts there (cross_acceleration_jump).
    A trip object without ``acceleration_jumps``: the boundaries of its ``phases``."""
    if hasattr(trip, "acceleration_jumps"):
        return trip.acceleration_jumps(t_end)
    ph = getattr(trip, "phases", None)
    if ph is None:
        return []
    ts = np.cumsum([ph.t_acc, ph.t_cruise, ph.t_dec])
    return sorted({float(t) for t in ts if 0 < t < t_end})


@dataclass(frozen=True)
class NumpyBackend(Backend):
    """The NumPy reference as the backend of ``simulate`` (with the options of
    run/trip_run.py ``Backend``: loop_following, remesh_interval, chart_following).

    Parameters
    ----------
    reuse_jacobian : bool, default False
        Modified Newton: keep the LU while it converges (genalpha.NewtonOptions).
    remesh_acceleration : {'remap', 'consistent'}, default 'remap'
        How a loop-following remesh carries the accelerations (adapt.remesh_loop_following).
    initial_friction : {'static', 'consistent'}, default 'static'
        The RBRSD state at t = 0 (make_integrator).
    start : {'consistent', 'perturbed'}, default 'consistent'
        The initial algorithmic accelerations (make_integrator).
    system : HoistSystem, default None
        A system built by the caller (None: from the scenario); its run writes no checkpoint.
    initial : InitialState, default None
        The start state (None: the system's static state); its run writes no checkpoint.
    system_options : dict, default None
        Keywords for the HoistSystem (e.g. quadratic_velocity=False).
    """
    reuse_jacobian: bool = False
    remesh_acceleration: str = "remap"
    initial_friction: str = "static"
    start: str = "consistent"
    system: object = None
    initial: object = None
    system_options: dict | None = None

    name = "numpy"
    state_options = Backend.state_options + ("remesh_acceleration", "system_options")

    def __post_init__(self):
        super().__post_init__()
        if self.remesh_acceleration not in ("remap", "consistent"):
            raise ValueError("remesh_acceleration must be 'remap' or 'consistent'")
        if self.initial_friction not in ("static", "consistent"):
            raise ValueError("initial_friction must be 'static' or 'consistent'")
        if self.start not in ("consistent", "perturbed"):
            raise ValueError("start must be 'consistent' or 'perturbed'")

    @classmethod
    def read_checkpoint(cls, run_dir):
        return read_checkpoint(run_dir)

    @classmethod
    def from_meta(cls, meta):
        if "backend_options" in meta:
            return super().from_meta(meta)
        return cls(**{k: meta[k] for k in ("loop_following", "remesh_interval",
                                           "chart_following", "reuse_jacobian",
                                           "remesh_acceleration") if k in meta},
                   system_options=dict(meta.get("system_options") or {}) or None)

    def check(self, scenario):
        """Several balance ropes with separate hoisting ropes are not built here."""
        if is_rope_set(scenario) and not scenario.hoisting_ropes.tension_balancing:
            raise NotBuiltError("several balance ropes (balance_rope.count > 1 or "
                                "balance_rope.ropes) together with separate hoisting ropes "
                                "(hoisting_ropes.tension_balancing = false) are not built in "
                                "the numpy backend: use backend=\"exudyn\"")

    def build(self, scenario, grid, *, rho_inf=None, static=None):
        """The reference system and its integrator from the static state (make_integrator)
        and the stepper (reference/stepper.py)."""
        system_options = dict(self.system_options or {})
        if static is not None:
            system_options["static"] = static
        # a given trip: not resumable; a given static state is (the checkpoint keeps it)
        resumable = (self.system is None and self.initial is None and not is_rope_set(scenario)
                     and scenario.hoisting_ropes.tension_balancing
                     and all(isinstance(v, (bool, int, float, str, type(None)))
                             for k, v in system_options.items() if k != "static"))
        S, ga, ini = make_integrator(scenario, self.system, self.initial, h=grid.h,
                                     rho_inf=rho_inf, reuse_jacobian=self.reuse_jacobian,
                                     initial_friction=self.initial_friction, start=self.start,
                                     **system_options)
        views = getattr(S, "rope_views", None) or [S]   # each rope of a set (reference/rope_set.py)
        loop_following = self.loop_following
        if loop_following is None:
            loop_following = all(loop_following_available(V.mesh) for V in views)
        elif loop_following and not all(loop_following_available(V.mesh) for V in views):
            raise ValueError("loop_following needs equal element lengths in parts I and IX")
        meshes0 = [V.mesh for V in views]
        recorder = Recorder(scenario, "numpy", meshes0[0].node_s,
                            trip=lambda: stored_trip(S.trip, scenario, grid.t_end, ga.h),
                            other_ropes=[(m.node_s, V.el.n_nodes)
                                         for V, m in zip(views[1:], meshes0[1:])])
        base_info = dict(q_CL0=float(ini.q_C0[0]), q_CR0=float(ini.q_C0[1]),
                         balance_load_left=float(ini.P[0]), balance_load_right=float(ini.P[1]),
                         static_end_torque_left=float(ini.end_torques[0]),
                         static_end_torque_right=float(ini.end_torques[1]),
                         rho_inf=float(ga.rho_inf), n_coordinates=int(S.n))
        settings = dict(backend="numpy", rho_inf=float(ga.rho_inf),
                        reuse_jacobian=bool(self.reuse_jacobian),
                        remesh_acceleration=str(self.remesh_acceleration),
                        system_options=dict(self.system_options or {}), finished=False,
                        n_coordinates=int(S.n))
        stepper = ReferenceStepper(S, ga, _events(S.trip, grid.t_end), views=views,
                                   chart_following=self.chart_following,
                                   forced_chart=chart_schedule(self.chart_following),
                                   loop_following=bool(loop_following),
                                   remesh_acceleration=self.remesh_acceleration,
                                   recorder=recorder, base_info=base_info, settings=settings,
                                   t_end=grid.t_end, resumable=resumable)
        stepper.static = getattr(ini, "static", None)   # a checkpoint keeps it
        return stepper


def simulate(scenario, t_end=None, backend=None, **run):
    """``exuhoist.simulate`` on the NumPy backend.

    Parameters
    ----------
    scenario : Scenario
        The hoist, its trip, solver and output settings.
    t_end : float, default None
        End time [s] (None: scenario.t_end).
    backend : NumpyBackend, default None
        The backend with its options (None: NumpyBackend()).
    **run
        The run keywords of exuhoist.simulate (progress, out_dir, force, h, rho_inf,
        output_interval, save_every, save_every_wall, static).

    Returns
    -------
    Solution
        As exuhoist.simulate.

    Raises
    ------
    TypeError
        When backend is not a NumpyBackend (or None); otherwise as exuhoist.simulate.
    """
    if backend is not None and not isinstance(backend, NumpyBackend):
        raise TypeError(f"reference.simulate takes a NumpyBackend, got {type(backend).__name__}")
    return (backend or NumpyBackend()).simulate(scenario, t_end, **run)
