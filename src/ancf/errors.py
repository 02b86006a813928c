"""Exceptions that tell the user what went wrong and where."""


class ModelError(ValueError):
    """The structure as described cannot be built: the message names the item and the problem."""


class SolverError(RuntimeError):
    """A solver could not converge: the message says where, how far it got, and the likely cause."""


class ObjectivityWarning(UserWarning):
    """A joint method that a rigid rotation of the structure strains (method T at a kink in space);
    `point` is the joint's."""

    def __init__(self, message: str, point: tuple[float, ...] = ()):
        super().__init__(message)
        self.point = point


class MechanismWarning(UserWarning):
    """A structure with a free motion (ancf.mechanisms) in a dynamic or modal analysis, where it may be
    intended (statics refuses it)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a dynamic analysis between two compiled stretches of steps; `trajectory`
    holds the output instants reached (a KeyboardInterrupt, so code that stops on it still does)."""


def caused_by_ctrl_c(err: BaseException) -> bool:
    """Whether err is a Ctrl-C: a KeyboardInterrupt, or the SystemErrors Numba raises, one for each
    compiled caller, when the KeyboardInterrupt arrives in Python code that compiled code called."""
    while isinstance(err, SystemError):
        err = err.__cause__
    return isinstance(err, KeyboardInterrupt)
