"""Domain exceptions of activeshell, kept in one place so callers can catch them precisely."""


class ActiveShellError(Exception):
    """Base class of every error raised on purpose by activeshell."""


class MeshError(ActiveShellError):
    """The surface mesh is unusable: non-manifold, open where closed is expected, mis-oriented."""


class ParameterError(ActiveShellError, ValueError):
    """A physical or numerical parameter is out of its admissible range."""


class SolverError(ActiveShellError):
    """The linear solve failed or produced a non-finite solution."""


class RunDirectoryError(ActiveShellError):
    """A run directory is missing, is not a run, or already holds a run that would be lost."""
