"""Model files in; results (HDF5, JSON) and VTK out."""

from ancf.io.model_file import DynamicAnalysis, ModalAnalysis, Model, StaticAnalysis, read_model
from ancf.io.results import Results, save, write_hdf5, write_summary
from ancf.io.vtk import write_vtk

__all__ = [
    "DynamicAnalysis",
    "ModalAnalysis",
    "Model",
    "Results",
    "StaticAnalysis",
    "read_model",
    "save",
    "write_hdf5",
    "write_summary",
    "write_vtk",
]
