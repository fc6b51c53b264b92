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
from .classify import (CLASSES, FAMILY_GAP, FAMILY_GAP_DEFAULT, FAMILY_MIN, FAMILY_SHARE, SHORT,
                       EnergySplit, classify, families)
from .eigen import ReducedPencil, constrained_modes, null_space_basis
from .freeze import TripState, frozen_scenario, trip_state
from .linear import ENDS, LinearSystem, constraint_matrix, linear_system
from .result import Modes
from .search import natural_frequencies, rope_end_mass_roots
from .table import FrequencyTable, frequency_table

__all__ = ["CLASSES", "TripState", "LinearSystem", "Modes", "FrequencyTable", "trip_state",
           "families", "frozen_scenario", "linear_system", "constraint_matrix",
           "null_space_basis", "constrained_modes", "natural_frequencies", "frequency_table",
           "rope_end_mass_roots",
           "SHORT", "ENDS", "FAMILY_MIN", "FAMILY_SHARE", "FAMILY_GAP", "FAMILY_GAP_DEFAULT",
           "EnergySplit", "classify", "ReducedPencil"]
