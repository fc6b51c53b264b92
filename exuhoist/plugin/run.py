"""The Exudyn backend of ``simulate``: the hoist trip with Exudyn's generalized-alpha
(MODEL.md s.6).

The system of plugin/hoist.py (add_hoist) starts from its static equilibrium at t = 0 (zero
velocities, static RBRSD state). Exudyn's implicit second-order solver (generalized-alpha,
spectral radius scenario.solver.rho_inf, step scenario.solver.h, modified Newton with one
Jacobian per step: docs/design.md "Generalized-alpha and Newton") is initialised ONCE and
advanced output interval by output interval (MainSolverImplicitSecondOrder.SolveSteps with
it.endTime moved on: the integrator state, incl. the algorithmic accelerations, carries over
exactly -- checked against one SolveSystem call to round-off); the stepper
(plugin/stepper.py) reads the outputs from the state.
Outputs as the NumPy reference: conveyance = total q_C (static + dynamic, positive down,
relative to the rigid motion); hoisting_left/right = nodal w; balance rope r, phi; end twist
rates; RBRSD slip flags and the friction torque on the rope ends.
The balance rope's mesh: the axially moving mesh by default (moving_mesh_default; re-split at
output times, adapt.resplit_moving_mesh), or loop following (at output times the fine part V
is moved onto the loop: adapt.remesh_loop_following, remap, new cable lengths and torsion
operators, Assemble). Either change, a chart switch of the torsion frame and a jump of the
trip's acceleration re-initialise the solver at that time (solver.start_solver: the split
masses re-based first); there are no other re-initialisations during a run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import exudyn as exu

from ..model.kinematics import chart_schedule
from ..model.mesh import loop_following_available
from ..model.trip import stored_trip
from ..results.sections import FIELDS as SECTION_FIELDS
from ..results.solution import BalanceRopeState
from ..run.driver import Recorder
from ..run.trip_run import Backend
from .checkpoint import read_checkpoint
from .hoist import add_hoist
from .newton import DivergenceCut, NewtonPolicy
from .predictor import AccelerationPredictor
from . import lu_pattern
from .solver import hoist_settings
from .stepper import ExudynStepper

__all__ = ["ExudynBackend", "simulate", "build_hoist", "moving_mesh_default"]


@dataclass(frozen=True)
class ExudynBackend(Backend):
    """The Exudyn plugin as the backend of ``simulate`` (with the options of
    run/trip_run.py ``Backend``: loop_following, remesh_interval, chart_following).

    Parameters
    ----------
    moving_mesh : bool or None, default None
        True: the balance rope on the axially moving mesh (exuhoist/model/moving_mesh.py: the
        loop's fine part stays put while the rope's material flows through it; the whole rope
        in one Exudyn object, plugin/rope_element.py; no Jacobian update forced per step).
        None: the moving mesh wherever :func:`moving_mesh_default` allows it, else Exudyn's
        cable elements. False: Exudyn's cable elements (on the loop-following mesh where the
        mesh allows it). The two converge to the same motion as the bend is refined
        (docs/mesh.md).
    modified_newton : {True, False, 'adaptive'}, default 'adaptive'
        True: modified Newton, a Jacobian per step (one kept over steps on the moving mesh);
        False: full Newton; 'adaptive' (plugin/newton.py): modified, and full Newton for a
        while wherever more than 30 % of an output interval's steps had to fall back to it
        or the rope touched itself, with a Jacobian per step or one kept over steps, whichever
        the interval's counts say is cheaper.
    newton_rtol : float, default None
        Relative Newton tolerance (None: scenario.solver.newton_rtol).
    newton_atol : float, default 1e-4
        Absolute Newton tolerance (an N-scale residual).
    newton_options : dict, default None
        Exudyn Newton settings (ss.timeIntegration.newton attribute names) set after
        hoist_settings.
    hoist_options : dict, default None
        Keywords for add_hoist.
    verbose : int, default 0
        Exudyn's timeIntegration.verboseMode; < 0: timers only (show.computationTime).
    cut_diverging : bool, default True
        End a full-Newton solve whose residual has grown a thousandfold, or is still above its
        first after 6 iterations, so that the step is halved at once (plugin/newton.py
        DivergenceCut); False: Exudyn's newton.maxIterations only.
    keep_lu_analysis : bool, default True
        Keep the sparse LU's symbolic analysis from one Newton matrix to the next while its
        pattern stays (plugin/lu_pattern.py), where the hoist allows it (the moving mesh with
        the rope-rope contact); False: a new analysis with every factorisation.
    extrapolate_start : bool, default True
        Start each step's Newton iteration from the last two step starts' accelerations
        extrapolated linearly in time (plugin/predictor.py); False: from the last ones.
    """
    moving_mesh: bool | None = None
    modified_newton: object = "adaptive"
    newton_rtol: float | None = None
    newton_atol: float = 1e-4
    newton_options: dict | None = None
    hoist_options: dict | None = None
    verbose: int = 0
    cut_diverging: bool = True
    keep_lu_analysis: bool = True
    extrapolate_start: bool = True

    name = "exudyn"
    state_options = Backend.state_options + ("moving_mesh", "hoist_options")

    def __post_init__(self):
        super().__post_init__()
        if self.modified_newton not in (True, False, "adaptive"):
            raise ValueError(f"modified_newton must be True, False or 'adaptive', got "
                             f"{self.modified_newton!r}")
        if self.moving_mesh and self.loop_following:
            raise ValueError("moving_mesh replaces loop_following: give one of them")

    @classmethod
    def read_checkpoint(cls, run_dir):
        return read_checkpoint(run_dir)

    @classmethod
    def from_meta(cls, meta):
        backend = super().from_meta(meta)
        if "backend_options" not in meta and "moving_mesh" in meta:
            from dataclasses import replace
            backend = replace(backend, moving_mesh=meta["moving_mesh"])
        return backend

    def check(self, scenario):
        pass

    def build(self, scenario, grid, *, rho_inf=None, static=None):
        """The hoist built from its static state (add_hoist), Exudyn's settings and the
        stepper (plugin/stepper.py)."""
        loop_following, hoist_options = self.loop_following, self.hoist_options
        moving_mesh = self.moving_mesh
        if moving_mesh is None:
            moving_mesh = moving_mesh_default(scenario, loop_following, hoist_options)
        moving_mesh = bool(moving_mesh)
        if moving_mesh:
            loop_following = False
            hoist_options = dict(hoist_options or {}, moving_mesh=True)
        SC, mbs, items = build_hoist(scenario, static=static, **(hoist_options or {}))
        hh, t_end = grid.h, grid.t_end
        ss = hoist_settings(scenario, t_end, h=hh, rho_inf=rho_inf, newton_atol=self.newton_atol,
                            newton_rtol=self.newton_rtol,
                            modified_newton=bool(self.modified_newton),
                            verbose=self.verbose, jacobian_each_step=not moving_mesh)
        for key, value in (self.newton_options or {}).items():
            if not hasattr(ss.timeIntegration.newton, key):
                raise ValueError(f"newton_options: {key!r} is not an Exudyn Newton setting")
            setattr(ss.timeIntegration.newton, key, value)
        ss.timeIntegration.verboseMode = self.verbose
        if self.verbose < 0:              # timers only
            ss.timeIntegration.verboseMode = 0
            ss.show.computationTime = True
        if self.keep_lu_analysis and lu_pattern.applies(items):
            lu_pattern.enable(mbs, ss, items)
        newton_policy = NewtonPolicy(ss, self.modified_newton == "adaptive", grid.steps_per_output)
        ss.timeIntegration.numberOfSteps = grid.n_steps
        br = items.balance_rope
        # a singular frame in a Newton iterate (a diverging first step after a restart, say)
        # gives a NaN force, so that Exudyn halves the step instead of stopping the run; a
        # state that really reaches the chart's axis then ends in the minimum step size (and
        # chart_following switches charts long before that)
        for b in items.balance_ropes:
            b.coupling.nan_on_singular = True
        loop_following = _loop_following(loop_following, items)
        st = items.static.balance_rope
        static_state = BalanceRopeState(s=np.asarray(st.s), r=np.asarray(st.r),
                                        phi=np.asarray(st.phi),
                                        q=None if st.q is None else np.asarray(st.q),
                                        **{k: getattr(st, k, None) for k in SECTION_FIELDS})
        recorder = Recorder(scenario, "exudyn", br.node_s, static=static_state,
                            trip=lambda: stored_trip(items.trip, scenario, t_end, hh),
                            other_ropes=[(v.balance_rope.node_s, v.balance_rope.n_nodes)
                                         for v in items.views[1:]])
        rho = float(ss.timeIntegration.generalizedAlpha.spectralRadius)
        base_info = dict(q_CL0=float(items.q_C0[0]), q_CR0=float(items.q_C0[1]),
                         balance_load_left=float(items.P[0]), balance_load_right=float(items.P[1]),
                         static_end_torque_left=float(items.end_torques[0]),
                         static_end_torque_right=float(items.end_torques[1]),
                         rho_inf=rho, n_coordinates=int(mbs.systemData.ODE2Size()))
        settings = dict(moving_mesh=moving_mesh, rho_inf=rho,
                        n_coordinates=int(mbs.systemData.ODE2Size()))
        # each step's Newton iteration starts from the last steps' accelerations, extrapolated
        predictor = AccelerationPredictor(
            mbs, contact=items.contact.contact if items.contact is not None else None,
            extrapolate=self.extrapolate_start)
        stepper = ExudynStepper(mbs, items, ss, hh, t_end, newton_policy, moving_mesh=moving_mesh,
                                chart_following=self.chart_following,
                                forced_chart=chart_schedule(self.chart_following),
                                loop_following=loop_following, recorder=recorder,
                                base_info=base_info, settings=settings, SC=SC,
                                predictor=predictor,
                                cut=DivergenceCut(mbs) if self.cut_diverging else None)
        stepper.static = items.static           # a checkpoint keeps it (no solve on resume)
        return stepper


def _loop_following(loop_following, items):
    """The run's loop_following (None: where every rope's mesh allows it and the rotary mass is
    not frozen to the initial mesh); ValueError where it cannot be had."""
    br = items.balance_rope
    frozen_mass = br.coupling.mass_update == "constant" and br.coupling.J_m > 0
    if loop_following is None:
        # the frozen rotary mass matrix (mass_update="constant") belongs to the initial mesh
        return bool(all(loop_following_available(v.mesh) for v in items.views)
                    and not frozen_mass)
    if loop_following and not all(loop_following_available(v.mesh) for v in items.views):
        raise ValueError("loop_following needs equal element lengths in parts I and IX")
    if loop_following and frozen_mass:
        raise ValueError("loop_following does not support mass_update='constant' (the frozen "
                         "rotary mass matrix belongs to the initial mesh)")
    return bool(loop_following)


def simulate(scenario, t_end=None, backend=None, **run):
    """``exuhoist.simulate`` on the Exudyn backend.

    Parameters
    ----------
    scenario : Scenario
        The hoist, its trip, solver and output settings.
    t_end : float, default None
        End time [s] (None: scenario.t_end).
    backend : ExudynBackend, default None
        The backend with its options (None: ExudynBackend()).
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
        When backend is not an ExudynBackend (or None); otherwise as exuhoist.simulate.
    """
    if backend is not None and not isinstance(backend, ExudynBackend):
        raise TypeError(f"plugin.simulate takes an ExudynBackend, got {type(backend).__name__}")
    return (backend or ExudynBackend()).simulate(scenario, t_end, **run)


def build_hoist(scenario, static=None, **hoist_options):
    """(SC, mbs, HoistItems): a new SystemContainer with the assembled hoist (add_hoist) in
    the static state ``static`` (None: plugin.static.solve_static(scenario))."""
    if static is None:
        from .static import solve_static
        static = solve_static(scenario)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, scenario, static=static, **hoist_options)
    mbs.Assemble()
    if hasattr(SC, "renderer") and hasattr(SC.renderer, "Attach"):
        SC.renderer.Attach()     # the renderer links to the first SystemContainer made (the
                                 # static solve makes its own): SC.renderer.Start() needs this one
    return SC, mbs, items


def moving_mesh_default(scenario, loop_following=None, hoist_options=None) -> bool:
    """simulate(moving_mesh=None): the axially moving mesh for balance ropes whose meshes
    allow it (parts I and IX of equal elements, as the re-split needs; each rope of a set on
    its own), unless a
    loop-following or fixed mesh is asked for (loop_following not None), the rope's element
    is chosen (hoist_options balance_rope_options element) or its rotary mass is frozen
    (mass_update="constant") or given by a callback (mass="callback")."""
    from ..model.mesh import balance_rope_mesh, loop_following_available
    ho = dict(hoist_options or {})
    bro = dict(ho.get("balance_rope_options") or {})
    br = scenario.balance_rope
    if (loop_following is not None or "moving_mesh" in ho or "element" in bro
            or bro.get("mass_update") == "constant" or ho.get("mass", "split") != "split"
            or bro.get("mass", "split") != "split"):
        return False
    from ..model.rope_set import rope_scenario
    return all(loop_following_available(balance_rope_mesh(rope_scenario(scenario, k)))
               for k in range(br.count))


