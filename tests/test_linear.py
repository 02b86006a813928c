"""The banded solver against dense solves: LDL^T, its LU fallback, renumbering, singular matrices."""

import numpy as np
import pytest

from ancf.assembly import Pattern
from ancf.solvers.linear import BandedLU, SingularMatrixError


def banded_system(N, w, rng, indefinite=False):
    """A random symmetric matrix of half-bandwidth w, stored in a shuffled numbering.

    Returns the pattern, its data array, the dense matrix (shuffled numbering) and the order
    that makes it banded again (order[new] = old).
    """
    A = np.zeros((N, N))
    for j in range(w + 1):
        v = rng.uniform(-1.0, 1.0, N - j)
        A[np.arange(N - j), np.arange(j, N)] = v
        A[np.arange(j, N), np.arange(N - j)] = v
    A += np.diag(np.full(N, 0.0 if indefinite else 2.0 * (w + 1)))
    if indefinite:
        A[0, 0] = 0.0  # LDL^T without pivoting cannot start
    order = rng.permutation(N)
    inverse = np.argsort(order)
    shuffled = A[inverse][:, inverse]  # shuffled[old_i, old_j] = A[new_i, new_j]
    rows, cols = np.nonzero(shuffled)
    pattern = Pattern(N, [(rows, cols)])
    r, c = np.divmod(pattern.keys, N)
    return pattern, shuffled[r, c], shuffled, order


@pytest.mark.parametrize("w", [7, 8, 4])  # the two compiled-constant widths and a generic one
@pytest.mark.parametrize("indefinite", [False, True])
def test_banded_solve_matches_dense(w, indefinite):
    rng = np.random.default_rng(w)
    pattern, data, A, order = banded_system(60, w, rng, indefinite)
    lu = BandedLU(pattern, order)
    assert lu.kl == lu.ku == w
    lu.factor(data)
    assert lu._ldlt is not indefinite  # the zero leading pivot sends LDL^T to LU
    b = rng.standard_normal(60)
    x = lu.solve(b)
    expected = np.linalg.solve(A, b)
    assert np.abs(x - expected).max() <= 1e-11 * np.abs(expected).max()
    # the factors are reused: a second right-hand side
    b2 = rng.standard_normal(60)
    assert np.abs(A @ lu.solve(b2) - b2).max() <= 1e-11 * np.abs(A).max() * np.abs(lu.solve(b2)).max()


def test_singular_band_matrix_is_reported():
    rng = np.random.default_rng(1)
    pattern, data, A, order = banded_system(30, 7, rng)
    # make the matrix singular: zero one row and column (kept in the pattern)
    N = A.shape[0]
    r, c = np.divmod(pattern.keys, N)
    data = np.where((r == 5) | (c == 5), 0.0, data)
    with pytest.raises(SingularMatrixError):
        BandedLU(pattern, order).factor(data)


@pytest.mark.parametrize(("method", "half_band"), [("transformation", 7), ("constraint", 8)])
def test_chain_order_of_the_stepped_beam(method, half_band):
    """The band of a two-member chain: 7 (4 coordinates a node), 8 with the slope constraint at the
    joint; every multiplier comes after the coordinates it couples, so LDL^T needs no pivoting."""
    from ancf.joints import constraint_dofs
    from ancf.solvers.linear import choose_solver
    from ancf.studies.benchmarks import stepped_beam
    from ancf.system import System

    system = System(stepped_beam(method, 0.004, 6))
    solver = choose_solver(system)
    assert isinstance(solver, BandedLU) and solver.ku == half_band
    position = solver.inverse  # new place of each unknown
    for i, dofs in enumerate(constraint_dofs(system.cmap)):
        assert position[system.n + i] > position[dofs].max()
