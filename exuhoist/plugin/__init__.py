"""The Exudyn plugin: the hoist as native Exudyn items (add_hoist, add_balance_rope,
add_hoisting_rope, add_rbrsd), its static solve, simulate() and solve_dynamic() (Exudyn's
solver on an mbs composed with them); the balance rope's energy on a running mbs; and what a
rope model of one's own is composed with: a cable (add_cable on a u_loop_curve), its supports
(pin_end, attach_cable_end, prescribe_coordinate) and their reactions (reaction_force),
Exudyn settings for a rope (dynamic_settings), a start check (check_consistent_start) and the
linearisation about a state at rest (linearise; its modes: exuhoist.modes.constrained_modes).
Names are imported on first use, so that ``import exuhoist.plugin`` stays light; docs/api.md
lists them."""
from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

#: the Exudyn releases the plugin is written and tested against (pyproject.toml: >=1.13,<2)
EXUDYN_RANGE = ((1, 13), (2, 0))


def _check_exudyn():
    """ImportError naming the installed and the supported Exudyn when it is outside
    EXUDYN_RANGE (the plugin relies on 1.13's item and solver names)."""
    try:
        found = version("exudyn")
    except PackageNotFoundError:
        raise ImportError("exuhoist's Exudyn backend needs Exudyn >= 1.13, < 2: pip install "
                          "'exudyn>=1.13,<2'") from None
    parts = tuple(int(x) for x in found.split(".")[:2] if x.isdigit())
    lo, hi = EXUDYN_RANGE
    if not lo <= parts < hi:
        raise ImportError(f"exuhoist's Exudyn backend supports Exudyn >= 1.13, < 2; Exudyn "
                          f"{found} is installed: pip install 'exudyn>=1.13,<2'")


_check_exudyn()

from .energy import BalanceRopeEnergy, balance_rope_energy  # noqa: E402
# imported here, not on first use: the function shares its module's name, and a lazy import of
# the module would bind the module to this package's attribute
from .linearise import Linearisation, linearise  # noqa: E402

_LAZY = {
    "add_hoist": "hoist", "HoistItems": "hoist",
    "add_balance_rope": "balance_rope", "rebase_rotary_mass": "balance_rope",
    "BalanceRopeItems": "balance_rope", "RopeSection": "balance_rope",
    "add_hoisting_rope": "hoisting_rope", "HoistingRopeItems": "hoisting_rope",
    "rebase_rope_mass": "hoisting_rope",
    "add_conveyance": "conveyance", "ConveyanceItems": "conveyance",
    "add_rbrsd": "rbrsd", "RBRSDItems": "rbrsd", "add_post_newton": "rbrsd",
    "add_rbrsd_sensor": "rbrsd",
    "add_cable": "cable", "CableItems": "cable", "u_loop_curve": "cable", "pin_end": "cable",
    "attach_cable_end": "cable", "cable_state": "cable", "dynamic_settings": "cable",
    "prescribe_coordinate": "hoisting_rope",
    "reaction_force": "reactions",
    "check_consistent_start": "initial_conditions",
    "add_rope_contact": "contact",
    "add_hoist_graphics": "graphics",
    "solve_static": "static", "StaticSolveError": "static",
    "simulate": "run", "ExudynBackend": "run", "hoist_settings": "solver",
    "solve_dynamic": "solver_start", "MassBaseError": "split_mass",
}

__all__ = ["BalanceRopeEnergy", "balance_rope_energy", "linearise", "Linearisation", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
