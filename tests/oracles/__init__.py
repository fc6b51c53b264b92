"""Independent evaluators the tests compare the package against (test truths, never run paths):
``torsion``: the torsion object's force, Jacobian and rotary mass."""
