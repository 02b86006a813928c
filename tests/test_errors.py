"""Bad input gets a clear error that names the problem and the member or joint."""

import pytest

import ancf
from ancf import ModelError, SolverError

STEEL = dict(E=2.0e11, density=7800.0)


def l_frame(**joint):
    s = ancf.Structure()
    s.add_member("AB", (0, 0), (1, 0), elements=2, width=0.01, height=0.01, **STEEL)
    s.add_member("BC", (1, 0), (1, 1), elements=2, width=0.01, height=0.01, **STEEL)
    return s


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(width=-0.01, height=0.01, **STEEL), "member 'AB': section width must be positive"),
        (dict(width=0.01, height=0.0, **STEEL), "member 'AB': section height must be positive"),
        (dict(width=0.01, height=0.01, E=0.0, density=7800.0), "member 'AB': Young's modulus E must be positive"),
        (dict(width=0.01, height=0.01, E=2e11, density=-1.0), "member 'AB': density must be positive"),
        (dict(width=0.01, height=float("nan"), **STEEL), "member 'AB': section height must be positive and finite"),
        (dict(width=0.01, height=0.01, elements=0, **STEEL), "member 'AB': number of elements must be a positive"),
        (dict(width=0.01, **STEEL), "member 'AB': give a section, or its width and height"),
    ],
)
def test_impossible_member_parameters(kwargs, message):
    kwargs.setdefault("elements", 2)
    with pytest.raises(ModelError, match=message):
        ancf.Structure().add_member("AB", (0, 0), (1, 0), **kwargs)


def test_section_and_material_checks():
    with pytest.raises(ModelError, match="section area A must be positive"):
        ancf.Section(A=0.0, I=1.0)
    with pytest.raises(ModelError, match="density must be a number"):
        ancf.Material(E=1e9, density="heavy")


def test_zero_length_member():
    with pytest.raises(ModelError, match="member 'AB': zero length"):
        ancf.Structure().add_member("AB", (1, 2), (1, 2), elements=2, width=0.01, height=0.01, **STEEL)


def test_duplicate_member_name():
    s = l_frame()
    with pytest.raises(ModelError, match="member 'AB': a member of that name already exists"):
        s.add_member("AB", (5, 0), (6, 0), elements=1, width=0.01, height=0.01, **STEEL)


def test_joint_whose_members_do_not_meet():
    s = l_frame()
    s.add_member("DE", (3, 0), (4, 0), elements=1, width=0.01, height=0.01, **STEEL)
    s.add_joint((1, 0), "constraint", members=["AB", "DE"])
    s.add_support((0, 0), "clamped")
    with pytest.raises(ModelError, match=r"joint at \(1.0, 0.0\): member 'DE' does not end there"):
        ancf.System(s)


def test_joint_where_no_members_meet():
    s = l_frame()
    s.add_joint((0.5, 0.5), "constraint")
    with pytest.raises(ModelError, match=r"joint at \(0.5, 0.5\): no member ends there"):
        ancf.System(s)


def test_unknown_joint_method_and_support_kind():
    with pytest.raises(ModelError, match="method must be one of"):
        l_frame().add_joint((1, 0), "glue")
    with pytest.raises(ModelError, match="kind must be one of"):
        l_frame().add_support((0, 0), "sliding")


def test_support_and_load_away_from_nodes():
    s = l_frame()
    s.add_support((0.3, 0.1), "pinned")
    with pytest.raises(ModelError, match=r"pinned support at \(0.3, 0.1\): no mesh node there"):
        ancf.System(s)
    s = l_frame()
    s.add_support((0, 0), "clamped")
    s.add_point_load((0.3, 0.1), (0, -1))
    with pytest.raises(ModelError, match=r"point load at \(0.3, 0.1\): no mesh node there"):
        ancf.System(s)


@pytest.mark.parametrize("supports", [[], [((0, 0), "pinned")]])
def test_unsupported_structure_in_statics(supports):
    s = l_frame()
    for point, kind in supports:
        s.add_support(point, kind)
    s.add_point_load((1, 1), (0, -1))
    with pytest.raises(ModelError, match="not supported against rigid motion \\(members 'AB', 'BC'\\)"):
        ancf.solve_static(ancf.System(s))


def test_a_free_part_is_named():
    s = l_frame()
    s.add_support((0, 0), "clamped")
    s.add_member("loose", (5, 0), (6, 0), elements=1, width=0.01, height=0.01, **STEEL)
    with pytest.raises(ModelError, match="members 'loose'\\)"):
        ancf.solve_static(ancf.System(s))


def test_diverging_newton_says_which_load_step():
    s = ancf.Structure()
    s.add_member("AB", (0, 0), (1, 0), elements=4, width=0.01, height=0.001, **STEEL)
    s.add_support((0, 0), "clamped")
    s.add_point_load((1, 0), (0, -1e4))  # alpha = P L^2 / EI of about 6e3
    with pytest.raises(SolverError, match=r"statics: the load step to load factor 0.\d+ failed.*relative residual"):
        ancf.solve_static(ancf.System(s), load_steps=1, newton=ancf.Newton(max_iterations=5), max_bisections=2)
