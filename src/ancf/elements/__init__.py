"""The element types: each a module with its declaration and kernels, registered here by the kind
a member names ("beam", "bar", "frame": the torsion-capable beam in space) and the dimension of the structure."""

from ancf.elements.bar import BAR2D, BAR3D
from ancf.elements.base import ElementType
from ancf.elements.beam3d import BEAM3D
from ancf.elements.cable2d import CABLE2D
from ancf.elements.cable3d import CABLE3D
from ancf.errors import ModelError

ELEMENT_TYPES: dict[tuple[str, int], ElementType] = {
    ("beam", 2): CABLE2D,
    ("bar", 2): BAR2D,
    ("beam", 3): CABLE3D,
    ("bar", 3): BAR3D,
    ("frame", 3): BEAM3D,
}
MEMBER_KINDS = tuple(dict.fromkeys(kind for kind, _ in ELEMENT_TYPES))


def element_type(kind: str, dimension: int) -> ElementType:
    """The element type of a member of `kind` in a structure of `dimension`."""
    found = ELEMENT_TYPES.get((kind, dimension))
    if found is None:
        offered = sorted(d for k, d in ELEMENT_TYPES if k == kind)
        raise ModelError(f"no element of kind {kind!r} in {dimension} dimensions (offered in: {offered})")
    return found
