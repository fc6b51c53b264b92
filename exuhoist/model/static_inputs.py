"""Which scenario keys feed the static state at t = 0, and the identity of that state.

The static solve (plugin/static.py, reference/static.py) finds the balance rope's
equilibrium (the energy of MODEL.md s.4) hanging from its attachments at t = 0, (0, 0, 0) and
(S_c, H, 0) (s.5, g5-g10 with s(0) = 0 and no conveyance displacement), under gravity,
the Costello coupling switched on by continuation, then the RBRSD stage with the end-torque
limit mu |T_m|. It reads the balance rope (section, length, count and spacing of a set), the
geometry, g, the mesh, rbrsd.mu and rbrsd.T_m and solver.static_load_steps. It never reads
the keys of :data:`DYNAMIC_ONLY`:

- the trip (s(t), v(t), a(t) and the rope lengths enter only the dynamic build: the
  hoisting ropes' static stretch is computed there, from the static state);
- the hoisting ropes, conveyances and sheave (the groove excitation e(t) = A0 sin(k s / R),
  the traction check mu_lining, wrap_angle): the hoist around the balance rope, added when
  the dynamic system is built;
- rope-rope contact (the static states are solved without it), the time integration's
  settings and the outputs, and the scenario's name.

Not listed, hence counted as static inputs though they act on the motion only: balance_rope
zeta_B and J_m (the static solve builds the rope's items with them; at zero velocity they add
nothing, but they are read), and hoisting_ropes.ropes and trip.table (per-rope tables and a
speed-table file, which the test below has no value for). A key missing from DYNAMIC_ONLY only costs a static solve; a key
wrongly in it would give a wrong start: tests/model/test_static_inputs.py solves the static
state with each key changed and asks for a bit-identical state.
"""
from __future__ import annotations

import hashlib
import json
import tomllib

__all__ = ["DYNAMIC_ONLY", "static_inputs", "static_key"]

#: scenario keys the static solve never reads (module docstring)
DYNAMIC_ONLY = frozenset({
    "name",
    "hoisting_ropes.Q_a_left", "hoisting_ropes.Q_a_right", "hoisting_ropes.rho_left",
    "hoisting_ropes.rho_right", "hoisting_ropes.zeta_v", "hoisting_ropes.n_elements",
    "hoisting_ropes.count", "hoisting_ropes.tension_balancing",
    "conveyances.M_left", "conveyances.M_right",
    "sheave.R", "sheave.A0", "sheave.k", "sheave.mu_lining", "sheave.wrap_angle",
    "trip.l_left_0", "trip.l_right_0", "trip.travel", "trip.v_max", "trip.a_max",
    "trip.l_min", "trip.profile", "trip.jerk", "trip.creep_speed",
    "trip.creep_distance", "trip.emergency_stop",
    "contact.enabled", "contact.diameter", "contact.stiffness", "contact.damping",
    "contact.min_arc", "contact.smoothing",
    "solver.h", "solver.rho_inf", "solver.newton_rtol", "solver.newton_atol",
    "solver.newton_max_iterations", "solver.t_end",
    "output.interval", "output.observation_depth", "output.configuration_times",
})


def static_inputs(scenario) -> dict:
    """The scenario's entries that feed the static state: its TOML content less the
    :data:`DYNAMIC_ONLY` keys, as nested plain data.

    Parameters
    ----------
    scenario : Scenario
        The hoist.

    Returns
    -------
    dict
        {section: {field: value}} (top-level fields as {field: value}).
    """
    data = tomllib.loads(scenario.to_toml())
    for key in DYNAMIC_ONLY:
        section, _, name = key.rpartition(".")
        table = data.get(section, {}) if section else data
        if isinstance(table, dict):
            table.pop(name, None)
    return data


def static_key(scenario, backend) -> str:
    """The identity of a scenario's static state on a backend: 16 hex digits of the SHA-256 of
    its static inputs and the backend's name. Scenarios of equal key have bit-identical
    static states.

    Parameters
    ----------
    scenario : Scenario
        The hoist.
    backend : str
        "exudyn" or "numpy".

    Returns
    -------
    str
        The key.
    """
    text = json.dumps({"inputs": static_inputs(scenario), "backend": str(backend)},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
