"""The equations linearized at a state, as SciPy matrices: the tangent stiffness and the constraint
Jacobian, for the modes (ancf.solvers.modal) and the constraints' velocity terms (ancf.initial)."""

import numpy as np
import scipy.sparse as sp

from ancf.system import System, evaluate


def tangent_and_constraints(
    system: System, q: np.ndarray, lam: np.ndarray, t: float = 0.0, load_factor: float = 0.0
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The tangent stiffness K(q, t) + lam C_qq (n x n), with the loads' stiffness times load_factor
    (the moments'), and the constraint Jacobian C_q (m x n) at q, lam (unscaled, as in
    StaticSolution) and time t."""
    n = system.n
    data, R = np.zeros(system.pattern.nnz), np.zeros(system.N)
    evaluate(system.equations(), q, q, lam, 1.0, 0.0, load_factor, t, R, data, True, False)
    full = system.csr(data)
    return full[:n, :n], full[n:, :n]
