"""Natural frequencies and mode shapes of the hoist linearised about its static state (the
paper's Fig. 3).

The hoist is frozen at a trip time t (freeze.py: rope lengths and attachment height difference
H = H0 - 2 s(t) of that instant, sheave fixed), linearised about its static state by the
chosen backend (linear.py; the backends' own linearise modules: M0 dq'' + K0 dq + G^T dlambda
= 0, G dq = 0, undamped), the constraints eliminated by a null-space basis and the modes found
by shift-invert Lanczos (eigen.py) in windows placed where they are expected (search.py), each
mode classified by its share of the potential energy (classify.py: hoisting ropes, balance
rope longitudinal / torsional / lateral) and the split modes grouped into families; the
result is a ``Modes`` (result.py), and the Fig. 3 table of the first two longitudinal families
versus H with the excitation lines a ``FrequencyTable`` (table.py, plot.py).

Options: ``backend`` "exudyn" (plugin; default) | "numpy" (reference); ``ends`` (RBRSD) "auto" (as the
static state; default) | "free" (twist free: a zero-frequency spin mode) | "stuck" (twist
fixed); ``conveyances`` "free" | "fixed". The paper's Fig. 3 is for mu = 0 (free).
The command line is ``exuhoist modes`` (cli.py).
"""
from .classify import CLASSES, families
from .eigen import constrained_modes, null_space_basis
from .freeze import TripState, frozen_scenario, trip_state
from .linear import ENDS, LinearSystem, constraint_matrix, linear_system
from .result import Modes
from .search import natural_frequencies, rope_end_mass_roots
from .table import FrequencyTable, frequency_table

__all__ = [
    # the hoist's modes at a trip state, and the Fig. 3 table
    "natural_frequencies", "Modes", "frequency_table", "FrequencyTable",
    # the trip frozen at an instant
    "trip_state", "TripState", "frozen_scenario",
    # the linearised hoist
    "linear_system", "LinearSystem", "constraint_matrix", "ENDS",
    # the constrained eigenproblem, for any K, M, G (a rope composed in Exudyn, linearised by
    # exuhoist.plugin.linearise)
    "constrained_modes", "null_space_basis",
    # mode classes and families
    "CLASSES", "families",
    # a closed form: a rope with an end mass
    "rope_end_mass_roots",
]
