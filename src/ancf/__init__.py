"""ancf: planar ANCF beam structures with slope discontinuities at rigid joints.

The names below are imported on first use (`ancf.Structure`, `from ancf import solve_dynamic`):
importing ancf, or its command line (`ancf --help`), loads neither Numba nor SciPy.
"""

# first of all, before anything imports Numba: where Numba caches the compiled kernels
from ancf import compile_cache as _compile_cache

_compile_cache.configure_cache_dir(__path__[0])

import importlib as _importlib  # noqa: E402

__version__ = "0.1.0"

# the API: name -> the module it comes from (imported in this order on first use); a new name of
# the API goes here, not into an import at the top (that would load Numba with `import ancf`)
_API = {
    "MechanismWarning": "ancf.errors",
    "ModelError": "ancf.errors",
    "ObjectivityWarning": "ancf.errors",
    "SolverError": "ancf.errors",
    "rigid_velocity": "ancf.initial",
    "FreeMotion": "ancf.mechanisms",
    "free_motion": "ancf.mechanisms",
    "rigid_rotation": "ancf.initial",
    "Material": "ancf.model",
    "Section": "ancf.model",
    "Structure": "ancf.model",
    "JointSide": "ancf.post",
    "SectionValues": "ancf.post",
    "along_member": "ancf.post",
    "joint_sides": "ancf.post",
    "member_nodes": "ancf.post",
    "member_values": "ancf.post",
    "point_position": "ancf.post",
    "sample_points": "ancf.post",
    "Trajectory": "ancf.solution",
    "GeneralizedAlpha": "ancf.solvers.generalized_alpha",
    "StepControl": "ancf.solvers.generalized_alpha",
    "solve_dynamic": "ancf.solvers.generalized_alpha",
    "Modes": "ancf.solvers.modal",
    "linear_modes": "ancf.solvers.modal",
    "Newton": "ancf.solvers.newton",
    "StaticSolution": "ancf.solvers.static",
    "solve_static": "ancf.solvers.static",
    "System": "ancf.system",
    "TimeFunction": "ancf.time_functions",
    "save": "ancf.io.results",
}

__all__ = sorted(_API, key=lambda name: (name[0].islower(), name))


def __getattr__(name):
    """Import the API at the first use of one of its names (every name of it is then an attribute,
    with the submodules it imports, as if imported at the top)."""
    if name not in _API:  # a submodule not imported yet, say: the import system imports it
        raise AttributeError(f"module 'ancf' has no attribute {name!r}")
    names = globals()
    for module in dict.fromkeys(_API.values()):
        _importlib.import_module(module)
    for api_name, module in _API.items():
        names.setdefault(api_name, getattr(_importlib.import_module(module), api_name))
    return names[name]


def __dir__():
    return sorted(set(globals()) | set(__all__))
