"""VTK output for ParaView: XML PolyData files (.vtp, binary) per output instant and .pvd collections.

shape.pvd: each member is one polyline through the deformed positions of its sample points (the
element ends and the axial rule's points, where the axial strain is meaningful); point data are
strain, axial_force, curvature, moment (vectors in space), displacement and the unit tangent,
cell data the member index (the order of the members in the model file). joints.pvd: one vertex
per member end at a joint, with the force-balance joint strain (the one to use), the kinematic
one, the axial force and the moment.
modes.pvd (modal analyses): one file per mode, the mode number as its time step, with the mode's
displacements (largest 1). Open a .pvd file to play the output instants (or modes) as an animation.
"""

import base64
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ancf.io.results import Results

POINT_FIELDS = ("strain", "axial_force", "curvature", "moment")
JOINT_FIELDS = ("force_strain", "strain", "force_axial", "moment")
_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32"}


def _array(name: str, values, components: int = 1) -> str:
    """A binary DataArray: base64 of a UInt64 byte count followed by the little-endian data."""
    values = np.ascontiguousarray(np.ravel(values))
    data = values.astype(values.dtype.newbyteorder("<"), copy=False).tobytes()
    encoded = base64.b64encode(np.uint64(len(data)).tobytes() + data).decode("ascii")
    return (
        f'<DataArray type="{_TYPES[values.dtype]}" Name={quoteattr(name)} NumberOfComponents="{components}" '
        f'NumberOfTuples="{values.size // components}" format="binary">{encoded}</DataArray>'
    )


def _document(time: float, piece: str) -> str:
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f"<PolyData>\n<FieldData>{_array('TimeValue', np.array([time]))}</FieldData>\n{piece}</PolyData>\n</VTKFile>\n"
    )


def _xyz(points: np.ndarray) -> np.ndarray:
    """Points (p, 2) of the plane at z = 0, or points (p, 3) in space as they are."""
    return points if points.shape[1] == 3 else np.column_stack([points, np.zeros(len(points))])


def _field(name: str, values: np.ndarray) -> str:
    """A point field: numbers (p,), or vectors (p, 3) (the curvature and moment in space)."""
    return _array(name, values, components=1 if values.ndim == 1 else values.shape[-1])


def _polylines(position: np.ndarray, counts: list[int], point_data: str) -> str:
    """A PolyData piece of one polyline per member (counts: its points), with the member index as cell data."""
    members = np.arange(len(counts), dtype=np.int64)
    return (
        f'<Piece NumberOfPoints="{len(position)}" NumberOfVerts="0" NumberOfLines="{len(counts)}" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f"{point_data}\n<CellData>{_array('member', members)}</CellData>\n"
        f"<Points>{_array('Points', _xyz(position), components=3)}</Points>\n"
        f"<Lines>{_array('connectivity', np.arange(len(position), dtype=np.int64))}"
        f"{_array('offsets', np.cumsum(counts).astype(np.int64))}</Lines>\n"
        "</Piece>\n"
    )


def _shape(results: Results, i: int) -> str:
    """The members at output instant i, through their sample points."""
    members = results.system.structure.members
    values = [results.members[m.name] for m in members]
    position = np.vstack([v.position[i] for v in values])
    reference = np.vstack([results.reference_position(m.name, v.s) for m, v in zip(members, values)])
    fields = "".join(_field(name, np.concatenate([getattr(v, name)[i] for v in values])) for name in POINT_FIELDS)
    displacement = _array("displacement", _xyz(position - reference), components=3)
    tangent = _array("tangent", _xyz(np.vstack([v.tangent[i] for v in values])), components=3)
    point_data = f'<PointData Scalars="strain" Vectors="displacement">{fields}{displacement}{tangent}</PointData>'
    return _polylines(position, [len(v.s) for v in values], point_data)


def _mode(results: Results, i: int) -> str:
    """Mode i: the shape's points in the state the modes are about, with the mode's displacements
    (largest 1; warp by them with a scale factor to see the mode)."""
    names = [m.name for m in results.system.structure.members]
    position = np.vstack([results.shapes[name].position[0] for name in names])
    u = np.vstack([results.mode_displacements[name][i] for name in names])
    point_data = (
        f'<PointData Vectors="mode_displacement">{_array("mode_displacement", _xyz(u), components=3)}</PointData>'
    )
    return _polylines(position, [len(results.shapes[name].s) for name in names], point_data)


def _joints(results: Results, i: int) -> str:
    """The PolyData piece of the joint sides at output instant i (their positions: the joint's)."""
    table, system = results.sides, results.system
    ends = [end for joint in system.cmap.joints for end in joint.ends]
    names = [m.name for m in system.structure.members]
    at_ends = [results.members[names[e.member]].position[i, 0 if e.at_start else -1] for e in ends]
    position = np.array(at_ends).reshape(-1, system.structure.dimension)
    n = len(position)
    fields = "".join(_field(name, getattr(table, name)[i]) for name in JOINT_FIELDS)
    member = np.array([names.index(m) for m in table.member], dtype=np.int64)
    return (
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">\n'
        f'<PointData Scalars="force_strain">{fields}{_array("member", member)}{_array("joint", table.joint)}'
        "</PointData>\n"
        f"<Points>{_array('Points', _xyz(position), components=3)}</Points>\n"
        f"<Verts>{_array('connectivity', np.arange(n, dtype=np.int64))}"
        f"{_array('offsets', np.arange(1, n + 1, dtype=np.int64))}</Verts>\n"
        "</Piece>\n"
    )


def _collection(directory: Path, stem: str, piece, results: Results, steps=None) -> Path:
    """directory/vtk/<stem>_NNNN.vtp, one per step (default: the output instants), and <stem>.pvd."""
    entries = []
    for i, t in enumerate(results.t if steps is None else steps):
        name = f"vtk/{stem}_{i:04d}.vtp"
        (directory / name).write_text(_document(float(t), piece(results, i)), encoding="ascii")
        entries.append(f'<DataSet timestep="{t:.12g}" part="0" file="{name}"/>')
    pvd = directory / f"{stem}.pvd"
    pvd.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
        + "\n".join(entries)
        + "\n</Collection>\n</VTKFile>\n",
        encoding="utf-8",
    )
    return pvd


def write_vtk(results: Results, directory: Path, stem: str = "shape") -> Path:
    """Write directory/vtk/<stem>_NNNN.vtp (members) and, if the structure has joints,
    directory/vtk/joints_NNNN.vtp for every output instant, with their .pvd collections, and for
    modes vtk/modes_NNNN.vtp with modes.pvd (the mode number as its time step); return the members' .pvd."""
    directory = Path(directory)
    (directory / "vtk").mkdir(parents=True, exist_ok=True)
    if len(results.sides.member):
        _collection(directory, "joints", _joints, results)
    if results.modes is not None:
        _collection(directory, "modes", _mode, results, steps=np.arange(1, len(results.modes.omega) + 1))
    return _collection(directory, stem, _shape, results)
