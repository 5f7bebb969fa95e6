"""Sparse direct solvers behind one small interface, chosen automatically.

* ``pardiso``: Intel MKL PARDISO through its C interface (:mod:`.mkl_pardiso`) — SPD
  (Cholesky-like, upper triangle) or general LU; the symbolic analysis (ordering) is kept while
  the sparsity pattern is unchanged and only the numerical factorisation is redone.
* ``scipy``: SuperLU from scipy, portable fallback where MKL is not available (slower).
"""

from __future__ import annotations

import functools
import time

import numpy as np
import scipy.sparse as sp

from activeshell.enums import LinearSolverName
from activeshell.errors import SolverError
from activeshell.solver.mkl_pardiso import (
    NONSYMMETRIC,
    SPD,
    MklUnavailableError,
    Pardiso,
    mkl_library,
)


class LinearSolver:
    """Interface: ``factor(A, symmetric)`` then ``solve(rhs)``; timings in ``timings``.

    For ``symmetric=True`` the matrix holds the upper triangle only (``row <= col``).
    """

    name = "abstract"
    wants_upper = False

    def __init__(self) -> None:
        self.timings: dict[str, float] = {}

    def factor(self, A: sp.csr_matrix, symmetric: bool) -> None:
        raise NotImplementedError

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class PardisoSolver(LinearSolver):
    """MKL PARDISO (:mod:`activeshell.solver.mkl_pardiso`): mtype 2 (real SPD, upper triangle)
    or 11 (real non-symmetric), the analysis kept while the pattern is unchanged, with at most
    ``refinement_steps`` steps of iterative refinement (none by default: on these systems the
    direct solve's residual is already at round-off, and each step costs a solve)."""

    name = LinearSolverName.PARDISO
    wants_upper = True

    def __init__(self, refinement_steps: int = 0) -> None:
        super().__init__()
        self.refinement_steps = refinement_steps
        self._handles: dict[bool, Pardiso] = {}

    def factor(self, A: sp.csr_matrix, symmetric: bool) -> None:
        self.timings = {}
        handle = self._handles.get(symmetric)
        if handle is None:
            handle = self._handles[symmetric] = Pardiso(SPD if symmetric else NONSYMMETRIC,
                                                         self.refinement_steps)
        t0 = time.perf_counter()
        if not handle.same_pattern(A):
            handle.analyse(A)
            self.timings["analyse"] = time.perf_counter() - t0
            t0 = time.perf_counter()
        handle.factor(A)
        self._active = handle
        self.timings["factor"] = time.perf_counter() - t0

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        x = self._active.solve(rhs)
        self.timings["solve"] = time.perf_counter() - t0
        return x


class ScipySolver(LinearSolver):
    """SuperLU (scipy) on the full matrix; portable, for small and medium problems."""

    name = LinearSolverName.SCIPY
    wants_upper = False

    def factor(self, A: sp.csr_matrix, symmetric: bool) -> None:
        from scipy.sparse.linalg import splu

        t0 = time.perf_counter()
        try:
            self._lu = splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A")
        except RuntimeError as exc:
            raise SolverError(f"SuperLU factorisation failed: {exc}") from exc
        self.timings["factor"] = time.perf_counter() - t0

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        x = self._lu.solve(np.asarray(rhs, dtype=np.float64))
        self.timings["solve"] = time.perf_counter() - t0
        return x


SOLVERS = {LinearSolverName.PARDISO: PardisoSolver, LinearSolverName.SCIPY: ScipySolver}


@functools.cache
def pardiso_unavailable() -> str | None:
    """Why MKL PARDISO cannot be used here (None: it can): its runtime library is missing or
    does not load."""
    try:
        mkl_library()
    except MklUnavailableError as exc:
        return str(exc)
    return None


def pardiso_available() -> bool:
    """MKL PARDISO can be used (:func:`pardiso_unavailable` says why not)."""
    return pardiso_unavailable() is None


def make_solver(name: LinearSolverName | str = LinearSolverName.AUTO) -> LinearSolver:
    """``AUTO`` picks PARDISO when MKL loads, SuperLU otherwise."""
    if name == LinearSolverName.AUTO:
        name = LinearSolverName.PARDISO if pardiso_available() else LinearSolverName.SCIPY
    if name not in SOLVERS:
        raise SolverError(f"unknown linear solver {name!r}; choose one of "
                          f"{', '.join(LinearSolverName)}")
    return SOLVERS[name]()
