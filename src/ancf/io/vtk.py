"""VTK output for ParaView: one XML PolyData file (.vtp) per output instant and a .pvd collection.

Each member is one polyline through the deformed positions of its sample points; point data are
strain, curvature, axial_force, moment and displacement, cell data the member index (the order of
the members in the model file). Open the .pvd file to play the output instants as an animation.
"""

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ancf.io.results import Results

POINT_FIELDS = ("strain", "curvature", "axial_force", "moment")


def _array(name: str, values, kind: str = "Float64", components: int = 1) -> str:
    values = np.ravel(values)
    text = " ".join(f"{v:.12g}" for v in values)
    return (
        f'<DataArray type="{kind}" Name={quoteattr(name)} NumberOfComponents="{components}" '
        f'NumberOfTuples="{values.size // components}" format="ascii">{text}</DataArray>'
    )


def _polydata(results: Results, i: int) -> str:
    """The VTK XML PolyData document of output instant i."""
    members = results.system.structure.members
    values = [results.members[m.name][i] for m in members]
    position = np.vstack([v.position for v in values])
    reference = np.vstack([results.reference_position(m.name) for m in members])
    counts = [len(v.s) for v in values]
    points = np.column_stack([position, np.zeros(len(position))])
    displacement = np.column_stack([position - reference, np.zeros(len(position))])
    fields = "".join(_array(name, np.concatenate([getattr(v, name) for v in values])) for name in POINT_FIELDS)
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f"<PolyData>\n<FieldData>{_array('TimeValue', [results.t[i]])}</FieldData>\n"
        f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="0" NumberOfLines="{len(members)}" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f'<PointData Scalars="strain" Vectors="displacement">{fields}'
        f"{_array('displacement', displacement, components=3)}</PointData>\n"
        f"<CellData>{_array('member', np.arange(len(members)), 'Int32')}</CellData>\n"
        f"<Points>{_array('Points', points, components=3)}</Points>\n"
        f"<Lines>{_array('connectivity', np.arange(len(points)), 'Int64')}"
        f"{_array('offsets', np.cumsum(counts), 'Int64')}</Lines>\n"
        "</Piece>\n</PolyData>\n</VTKFile>\n"
    )


def write_vtk(results: Results, directory: Path, stem: str = "shape") -> Path:
    """Write directory/vtk/<stem>_NNNN.vtp for every output instant and directory/<stem>.pvd; return the .pvd."""
    directory = Path(directory)
    (directory / "vtk").mkdir(parents=True, exist_ok=True)
    entries = []
    for i, t in enumerate(results.t):
        name = f"vtk/{stem}_{i:04d}.vtp"
        (directory / name).write_text(_polydata(results, i), encoding="utf-8")
        entries.append(f'<DataSet timestep="{t:.12g}" part="0" file="{name}"/>')
    pvd = directory / f"{stem}.pvd"
    pvd.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
        + "\n".join(entries)
        + "\n</Collection>\n</VTKFile>\n",
        encoding="utf-8",
    )
    return pvd
