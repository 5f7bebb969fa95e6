"""activeshell: thin viscous active shells for cell-cortex mechanics.

The model is the thin viscous active shell of Borja da Rocha, Bleyer & Turlier; equation labels
in docstrings (``eq:N_composite`` ...) refer to that paper.
"""

from activeshell.activity import make_activity
from activeshell.errors import ActiveShellError, MeshError, ParameterError, SolverError
from activeshell.geometry import (
    SurfaceMesh,
    SymmetryPlane,
    eighth_sphere,
    ellipsoid,
    load_mesh,
    mirror,
    quarter_sphere,
    sphere,
)
from activeshell.io.config import ConfigError, load_config
from activeshell.io.results import RunResults, read_run
from activeshell.model.parameters import Material, Terms
from activeshell.simulation import Simulation, resume
from activeshell.solver.discretisation.triangulated import ShellSolver, solve_step
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import StepResult

__version__ = "0.1.0"

__all__ = [
    "ActiveShellError",
    "ConfigError",
    "Material",
    "MeshError",
    "ParameterError",
    "RunResults",
    "ShellSolver",
    "Simulation",
    "SolveRequest",
    "SolverError",
    "StepResult",
    "SurfaceMesh",
    "SymmetryPlane",
    "Terms",
    "__version__",
    "eighth_sphere",
    "ellipsoid",
    "load_config",
    "load_mesh",
    "make_activity",
    "mirror",
    "quarter_sphere",
    "read_run",
    "resume",
    "solve_step",
    "sphere",
]
