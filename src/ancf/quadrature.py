"""Quadrature rules on the unit interval [0, 1]."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rule:
    """Points and weights on [0, 1]; `degree` is the highest polynomial degree integrated exactly."""

    name: str
    points: np.ndarray
    weights: np.ndarray
    degree: int


def gauss(n: int) -> Rule:
    """n-point Gauss-Legendre rule on [0, 1], exact for degree 2n - 1."""
    if n < 1:
        raise ValueError(f"a Gauss rule needs at least one point, got {n}")
    x, w = np.polynomial.legendre.leggauss(n)
    return Rule(f"gauss{n}", 0.5 * (x + 1.0), 0.5 * w, 2 * n - 1)


def lobatto3() -> Rule:
    """3-point Gauss-Lobatto (Simpson) rule on [0, 1]: points 0, 1/2, 1; exact for degree 3."""
    return Rule("lobatto3", np.array([0.0, 0.5, 1.0]), np.array([1.0, 4.0, 1.0]) / 6.0, 3)
