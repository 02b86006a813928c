"""Linear frame theory by the unit-load method, independent of the finite elements.

A tree of straight members clamped at its root; each member is given from its inboard end (towards
the root) to its outboard end. Loads are point forces at member ends. The displacement of a point
in a direction u is the virtual work sum over members of int (M m / EI + N n / EA) ds, where M, N
are the moment and axial force of the real loads and m, n those of a unit load in direction u.
"""

import numpy as np


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _outboard_loads(members, loads, k):
    """The loads that act on member k's outboard side: at its end and beyond."""
    end = np.array(members[k]["end"])
    found = [(np.array(x), np.array(f)) for x, f in loads if np.allclose(x, end)]
    for j, m in enumerate(members):
        if j != k and np.allclose(m["start"], end):
            found += _outboard_loads(members, loads, j)
    return found


def _section_forces(members, loads, k, s):
    """Axial force (tension positive) and moment at arc length s of member k."""
    m = members[k]
    start, end = np.array(m["start"]), np.array(m["end"])
    t = (end - start) / np.linalg.norm(end - start)
    p = start + s * t
    N, M = 0.0, 0.0
    for x, f in _outboard_loads(members, loads, k):
        N += f @ t
        M += _cross(x - p, f)
    return N, M


def displacement(members, loads, point, direction):
    """Linear displacement of `point` (a member end) along `direction` under `loads`."""
    unit = [(point, np.asarray(direction, dtype=float))]
    total = 0.0
    for k, m in enumerate(members):
        length = np.linalg.norm(np.array(m["end"]) - np.array(m["start"]))
        # N, M are linear in s for point loads, so Simpson's rule integrates the products exactly
        for s, w in zip((0.0, 0.5 * length, length), (1 / 6, 4 / 6, 1 / 6)):
            N, M = _section_forces(members, loads, k, s)
            n, mu = _section_forces(members, unit, k, s)
            total += w * length * (M * mu / m["EI"] + N * n / m["EA"])
    return total
