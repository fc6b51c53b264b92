"""Every exception and warning exuhoist raises, in one place.

Errors of input derive from ValueError, failures of a solve from RuntimeError, so that callers
that catch the built-in classes keep working; the CLI maps each class to its exit code.
Imports nothing of exuhoist."""
from __future__ import annotations

__all__ = ["ScenarioError", "ConstructionError", "ResourceError", "RunFolderError",
           "SolutionFileError", "NotBuiltError", "StaticSolveError", "SimulationError",
           "MassBaseError", "NewtonFailure", "StepFailure", "TimeGridWarning",
           "InconsistentStartWarning", "ScenarioNote", "RecordError",
           "IdentificationError", "IdentifiabilityWarning", "UserLoadError",
           "MissingExtraError"]


# ------------------------------------------------------------------------------ input
class ScenarioError(ValueError):
    """An invalid scenario; the message lists every problem found."""


class ConstructionError(ValueError):
    """Invalid rope construction; the message names the key and what is allowed."""


class ResourceError(ValueError):
    """A run that would not fit in the machine's memory (or disk)."""


class RunFolderError(ValueError):
    """A run folder that cannot be used: not writable, in use by another run, or holding
    another scenario's results."""


class SolutionFileError(ValueError):
    """A solution or checkpoint file that cannot be read (damaged, truncated, of another
    format version)."""


class RecordError(ValueError):
    """A measured record that cannot be used: unreadable, a channel the model does not
    produce, a unit that does not convert, a time range the run does not cover."""


class UserLoadError(ValueError):
    """A load a user added on the hoist's items that its static start does not include (the
    message names the load and the argument or function that takes it)."""


class MissingExtraError(ImportError):
    """A command needs an optional part of the install that is missing (the message names the
    extra: ``pip install 'exuhoist[studies]'``)."""


class NotBuiltError(NotImplementedError):
    """A backend (or a part of one) that does not exist yet."""


# ------------------------------------------------------------------------------ solves
class StaticSolveError(RuntimeError):
    """The static solve did not converge (message: which stage, what to try)."""


class SimulationError(RuntimeError):
    """The time integration stopped before t_end (t_failed [s]). ``partial`` is the Solution
    up to the last output before the failure (t_kept [s]); with an out_dir it is also written
    there as ``solution.partial.npz`` (with the checkpoint, so that ``exuhoist run --resume
    DIR`` can continue after a change of settings)."""

    def __init__(self, message, t_failed, t_kept, partial):
        super().__init__(message)
        self.t_failed, self.t_kept, self.partial = t_failed, t_kept, partial


class IdentificationError(RuntimeError):
    """A fit that could not start: the run at every starting point failed (the message has
    their reasons)."""


class MassBaseError(RuntimeError):
    """A solver started at a time other than the one a split mass's M0 was based for."""


class NewtonFailure(RuntimeError):
    """The NumPy reference's Newton iteration did not converge (after all step halvings)."""

    def __init__(self, t, h, iteration, residual, reason=""):
        self.t, self.h, self.iteration, self.residual = t, h, iteration, residual
        super().__init__(f"generalized-alpha Newton failed at t = {t:.9g} (step h = {h:.3g}): "
                         f"iteration {iteration}, scaled residual {residual:.3e}"
                         + (f" ({reason})" if reason else ""))


class StepFailure(Exception):
    """A backend's integrator could not reach the output time (inside the run driver, which
    turns it into a SimulationError): t_failed [s] where it stopped, info: the partial
    Solution's info entries (failed, t_failed, error), reason: the integrator's message,
    cause: the exception behind it (or None)."""

    def __init__(self, t_failed, info, reason, cause=None):
        super().__init__(reason)
        self.t_failed, self.info, self.reason, self.cause = float(t_failed), dict(info), \
            str(reason), cause


# ------------------------------------------------------------------------------ warnings
class TimeGridWarning(UserWarning):
    """The end time was moved to the step grid."""


class ScenarioNote(UserWarning):
    """A valid scenario value that does nothing (an emergency stop after the trip's end)."""


class InconsistentStartWarning(UserWarning):
    """A run with rho_inf = 1 starts from coordinates or velocities that violate a constraint."""


class IdentifiabilityWarning(UserWarning):
    """A fit whose data cannot separate a combination of the fitted parameters (the scaled
    Jacobian is near singular, or leaves the combination uncertain over its whole range)."""
