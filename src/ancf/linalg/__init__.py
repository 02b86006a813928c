"""Direct solvers of Newton's matrix (symmetric, indefinite with multipliers), chosen once per
system from an estimate of their cost.

A solver plan (`Banded`, `Sparse`) is made once per pattern: the order of the unknowns, the
symbolic analysis, where each matrix entry goes in its storage (`positions`) and what one
factorization costs. `state()` gives the compiled arrays that a Newton loop factors and solves
with (ancf.linalg.interface).
"""

from typing import Protocol

import numpy as np
from numba import njit

from ancf.linalg.banded import Banded, chain_order
from ancf.linalg.interface import OK, PERTURBED, RETRY, SINGULAR, factor, factor_pivoting, solve
from ancf.linalg.sparse import Sparse

KINDS = ("auto", "banded", "sparse")


class LinearSolver(Protocol):
    name: str
    size: int  # of the storage array
    flops: float  # multiply-adds of one factorization
    nnz: int  # entries of the factor

    def positions(self, rows, cols) -> np.ndarray: ...
    def state(self): ...
    def describe(self) -> str: ...


class SingularMatrixError(ArithmeticError):
    """Newton's matrix could not be factorized."""


# The cost model of the choice, fitted to factorizations and solves measured on chains and grid
# frames (docs/performance.md): seconds per flop of the factorization (as each solver counts its
# flops), per supernode, and per entry of the factor in a solve (forward and back).
BAND_FLOP, SPARSE_FLOP, SUPERNODE, SOLVE_ENTRY = 0.15e-9, 0.15e-9, 0.25e-6, 0.9e-9


def estimated_time(solver: LinearSolver) -> float:
    """Seconds for one factorization and one solve, by the cost model above."""
    if isinstance(solver, Banded):
        return solver.flops * BAND_FLOP + 2 * solver.nnz * SOLVE_ENTRY
    return solver.flops * SPARSE_FLOP + solver.supernodes * SUPERNODE + 2 * solver.nnz * SOLVE_ENTRY


def choose_solver(pattern, groups, element_dofs, constraint_dofs, kind: str = "auto") -> LinearSolver:
    """The banded solver in the chain order of the unknowns (elements in mesh order, each
    multiplier after its coordinates), or the sparse one in nested-dissection order, whichever
    the cost model says is faster ("auto"), or the one asked for.

    A band at most twice as wide as an element's coordinates is taken without analyzing the
    sparse solver: every ordering must factor blocks of about an element's size, so none does
    much better, and the banded kernels are faster per flop."""
    if kind not in KINDS:
        raise ValueError(f"linear solver must be one of {KINDS}, got {kind!r}")
    n = pattern.N - constraint_dofs.shape[0]
    banded = Banded(pattern, chain_order(element_dofs, constraint_dofs, n)) if kind != "sparse" else None
    if kind == "auto" and banded.w <= 2 * element_dofs.shape[1]:
        banded.reason = f"a band of half-width {banded.w}, at most twice an element's coordinates"
        return banded
    free = np.zeros(pattern.N, dtype=bool)  # coordinates no element uses: a joint's own
    free[:n] = True
    free[element_dofs[element_dofs >= 0]] = False
    sparse = Sparse(pattern, groups, free) if kind != "banded" else None
    if kind == "banded" or (kind == "auto" and estimated_time(banded) <= estimated_time(sparse)):
        chosen, other = banded, sparse
    else:
        chosen, other = sparse, banded
    if kind != "auto":
        chosen.reason = "asked for"
    else:
        chosen.reason = (
            f"estimated {1e3 * estimated_time(chosen):.3g} ms a factorization and solve, against "
            f"{1e3 * estimated_time(other):.3g} ms for the {other.name} one"
        )
    return chosen


@njit(cache=True)
def _factor_matrix(state):
    return factor(state)


@njit(cache=True)
def _factor_pivoting(state):
    return factor_pivoting(state)


@njit(cache=True)
def _solve(state, rhs, x):
    solve(state, rhs, x)


def factor_and_solve(solver: LinearSolver, assemble, rhs: np.ndarray) -> np.ndarray:
    """A^-1 rhs for a one-off solve from Python: assemble(storage) fills the storage with A."""
    state = solver.state()
    assemble(state.storage)
    status = _factor_matrix(state)
    if status == RETRY:
        assemble(state.storage)
        status = _factor_pivoting(state)
    if status != OK:  # PERTURBED too: a one-off solve has no Newton iteration to absorb it
        raise SingularMatrixError("the matrix is singular to working precision")
    x = np.empty_like(rhs)
    _solve(state, rhs, x)
    return x


__all__ = [
    "KINDS",
    "OK",
    "PERTURBED",
    "RETRY",
    "SINGULAR",
    "Banded",
    "LinearSolver",
    "SingularMatrixError",
    "Sparse",
    "choose_solver",
    "estimated_time",
    "factor_and_solve",
]
