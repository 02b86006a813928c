"""The cable element's bending against independent truth: stretch independence and arc bending.

The element interface's general checks (finite differences, rigid motion, batches, mass) are in
test_elements.py.
"""

import numpy as np
import pytest
from element_kernels import energies, properties

from ancf.elements import cable2d

L, EI = 0.3, 3.0
CABLE = cable2d.CABLE2D


def circular_arc(radius, angle):
    """Element coordinates of a circular arc of the given radius and opening angle, slopes of unit length."""
    return np.array(
        [0.0, 0.0, 1.0, 0.0, radius * np.sin(angle), radius * (1 - np.cos(angle)), np.cos(angle), np.sin(angle)]
    )


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
@pytest.mark.parametrize("stretch", [0.5, 0.9, 1.1, 2.0])
def test_bending_energy_does_not_depend_on_stretch(name, stretch):
    e = circular_arc(radius=L / 0.4, angle=0.4)
    U = energies(CABLE, e, L, name, EA=0.0, EI=EI)[1]
    U_stretched = energies(CABLE, stretch * e, L, name, EA=0.0, EI=EI)[1]  # r' and r'' scale alike: same rotation rate
    assert U > 0
    assert abs(U_stretched - U) < 1e-12 * U


def test_bending_of_an_arc_is_its_curvature_squared():
    radius, angle = 2.0, 0.15
    e = circular_arc(radius, angle)
    arc_length = radius * angle  # the element's undeformed length is the arc length
    U = energies(CABLE, e, arc_length, "gauss", EA=0.0, EI=EI)[1]
    exact = 0.5 * EI * arc_length / radius**2
    assert abs(U - exact) < 1e-4 * exact  # the cubic only approximates the arc
    v = CABLE.section_values(np.stack([e] * 3), np.full(3, arc_length), np.array([0.0, 0.5, 1.0]))
    assert np.allclose(v.curvature, 1 / radius, rtol=1e-2)


def test_uniform_load_has_the_fixed_end_moments():
    w = np.array([0.0, -9.81])
    f = CABLE.load_vectors(CABLE.parameters(np.array([L]), properties(1), "lobatto"), w[None])[0]
    assert np.allclose(f[[2, 3]], w * L**2 / 12, rtol=1e-14)  # the slope rows: the moments w L^2 / 12
    assert np.allclose(f[[6, 7]], -w * L**2 / 12, rtol=1e-14)


def test_unknown_integration_is_refused():
    with pytest.raises(ValueError, match="unknown integration"):
        cable2d.integration("simpson")
