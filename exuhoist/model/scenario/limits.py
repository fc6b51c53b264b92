"""The limits of a scenario's values, each with its reason (the reason is part of the message
of a value beyond it): upper and lower bounds of single fields, the mesh, the step count and
the trip's duration, cross-field margins."""

_STEEL_EA = "the axial stiffness of a solid steel bar of 4.8 m^2 (E = 2.1e11 Pa); the paper's ropes: 1.1e8 N"
_STEEL_RHO = "a solid steel bar of 1.3 m^2; the paper's ropes: 6.42 kg/m"
_DAMPING = ("stiffness-proportional damping: zeta = zeta_v omega / 2 is 2.4 times critical at the "
            "paper's 4.8 rad/s excitation with 1 s, and more at every higher mode")
_SHAFT = "ten kilometres; the deepest single-lift shafts are about 3 km"

#: Upper bounds of single fields, inclusive: generous, each physical or a plain resource limit;
#: the reason is part of the message. Cross-field rules are in checks.py.
UPPER_BOUNDS = {
    "g": (100.0, "ten times standard gravity"),
    "hoisting_ropes.Q_a_left": (1e12, _STEEL_EA),
    "hoisting_ropes.Q_a_right": (1e12, _STEEL_EA),
    "hoisting_ropes.rho_left": (1e4, _STEEL_RHO),
    "hoisting_ropes.rho_right": (1e4, _STEEL_RHO),
    "hoisting_ropes.zeta_v": (1.0, _DAMPING),
    "hoisting_ropes.count": (12, "real Koepe hoists hang 4-6 ropes per side, the largest "
                             "up to 10"),
    "hoisting_ropes.n_elements": (1000, "1000 elements are 1 mm long on a 1 m rope (the "
                                  "shortest trip.l_min allows); 10 give the first two "
                                  "frequencies to 1e-7 and 1e-5"),
    "conveyances.M_left": (1e6, "1000 t; the heaviest skips carry about 50 t"),
    "conveyances.M_right": (1e6, "1000 t; the heaviest skips carry about 50 t"),
    "sheave.R": (20.0, "a sheave 40 m across; Koepe sheaves are up to about 8 m"),
    "sheave.k": (100.0, "groove wear repeats a few times per turn (the paper: k = 2)"),
    "trip.l_left_0": (1e4, _SHAFT),
    "trip.l_right_0": (1e4, _SHAFT),
    "trip.v_max": (100.0, "hoisting speeds reach about 20 m/s"),
    "geometry.S_c": (100.0, "the attachments hang below the two sides of one sheave (the "
                     "paper: 2.5 m)"),
    "balance_rope.length": (2e4, "twice the longest hoisting rope (trip lengths up to 1e4 m)"),
    "balance_rope.Q_a": (1e12, _STEEL_EA),
    "balance_rope.Q_d": (1e10, "GJ of a solid steel bar 1 m across is 8e9 N m^2"),
    "balance_rope.EI": (1e10, "EI of a solid steel bar 1 m across is 1.0e10 N m^2"),
    "balance_rope.rho": (1e4, _STEEL_RHO),
    "balance_rope.zeta_B": (1.0, _DAMPING),
    "balance_rope.count": (8, "real Koepe hoists hang 2-4 round balance ropes"),
    "balance_rope.spacing": (20.0, "the attachments sit under one conveyance, a few metres "
                             "wide (the paper: 0.6 m)"),
    "rbrsd.mu": (10.0, "Coulomb friction coefficients of metal pairs are below about 1.5"),
    "contact.diameter": (1.0, "a rope a metre thick"),
    "solver.h": (1.0, "the rope motion of interest (0.38-1.5 Hz, the 4.8 rad/s excitation) "
                 "needs steps far below 1 s"),
    "solver.newton_rtol": (0.1, "a relative tolerance above 0.1 accepts an unconverged iterate"),
    "solver.newton_max_iterations": (1000, "a Newton iteration that has not converged in 1000 "
                                     "iterations will not; the step is halved instead"),
    "solver.static_load_steps": (1000, "each load step is a Newton solve of the whole hoist "
                                 "(0.3-1.5 s on the paper mesh): 1000 are up to 25 min"),
    "output.interval": (1000.0, "longer than six whole trips"),
}

#: Lower bounds of single fields, inclusive, where "positive" is not enough: below them the
#: value is unphysical or the run's arithmetic breaks down; the reason is part of the message.
LOWER_BOUNDS = {
    "solver.h": (1e-6, "a million steps per simulated second; the rope motion of interest "
                 "(0.38-1.5 Hz) is resolved by steps of milliseconds"),
    "trip.a_max": (1e-3, "1 mm/s^2: 17 minutes to reach 1 m/s; hoists accelerate at 0.5-1.2 "
                   "m/s^2"),
    "trip.jerk": (1e-3, "1 mm/s^3: 17 minutes to reach 1 m/s^2; hoists ramp at 0.3-2 m/s^3"),
    "balance_rope.EI": (1e-3, "the bending stiffness of a single 1 mm steel wire is 0.01 N m^2; "
                        "a rope bends no more easily than its wires (the paper's: 52 N m^2)"),
}

#: most time steps of a run (t_end / h): at milliseconds of wall time per step, more than a day
MAX_STEPS = 100_000_000
#: longest trip [s] (the planned profile's duration): a trip of a 3 km shaft takes minutes
MAX_TRIP_DURATION = 1e6

#: shortest balance-rope element: the ANCF cable is a slender-beam model, and an element of
#: 1 mm is a fortieth of the paper rope's 40 mm diameter
MIN_ELEMENT_LENGTH = 1e-3
#: most balance-rope elements (memory: about 0.1-0.2 MB each in a run, resources.py)
MAX_BALANCE_ROPE_ELEMENTS = 100_000
#: largest difference of the attachments' depths below their conveyances' rope ends [m]
ATTACHMENT_OFFSET = 30.0
#: largest |length_offset| [m] of balance_rope.ropes and hoisting_ropes.ropes: the ropes of a
#: set are cut to the same length within a few metres
MAX_LENGTH_OFFSET = 50.0
