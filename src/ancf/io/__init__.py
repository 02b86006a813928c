"""Model files in; results (HDF5, JSON) and VTK out."""

from ancf.io.model_file import Model, read_model
from ancf.io.results import Results, save, write_hdf5, write_summary
from ancf.io.vtk import write_vtk

__all__ = ["Model", "Results", "read_model", "save", "write_hdf5", "write_summary", "write_vtk"]
