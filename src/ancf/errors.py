"""Exceptions that tell the user what went wrong and where."""


class ModelError(ValueError):
    """The structure as described cannot be built: the message names the item and the problem."""


class SolverError(RuntimeError):
    """A solver could not converge: the message says where, how far it got, and the likely cause."""
