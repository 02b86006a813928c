"""Exceptions that tell the user what went wrong and where."""


class ModelError(ValueError):
    """The structure as described cannot be built: the message names the item and the problem."""


class SolverError(RuntimeError):
    """A solver could not converge: the message says where, how far it got, and the likely cause."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a dynamic analysis between two compiled stretches of steps; `trajectory`
    holds the output instants reached (a KeyboardInterrupt, so code that stops on it still does)."""
