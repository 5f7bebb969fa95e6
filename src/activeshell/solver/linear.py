"""Sparse direct solvers behind one small interface, chosen automatically.

* ``pardiso``: Intel MKL PARDISO through pypardiso — SPD (Cholesky-like, upper triangle) or
  general LU; the symbolic analysis (ordering) is kept while the sparsity pattern is unchanged
  and only the numerical factorisation is redone.
* ``scipy``: SuperLU from scipy, portable fallback where MKL is not available (slower).
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from activeshell.enums import LinearSolverName
from activeshell.errors import SolverError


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
    """MKL PARDISO; mtype 2 (real SPD) or 11 (real non-symmetric)."""

    name = LinearSolverName.PARDISO
    wants_upper = True

    def __init__(self) -> None:
        super().__init__()
        self._pardiso = _pypardiso_solver()
        self._pattern_key: tuple | None = None  # (symmetric, indptr, indices) analysed
        self._A: sp.csr_matrix | None = None

    def factor(self, A: sp.csr_matrix, symmetric: bool) -> None:
        A = A if A.dtype == np.float64 else A.astype(np.float64)
        p = self._pardiso
        self.timings = {}
        t0 = time.perf_counter()
        if not self._same_pattern(A, symmetric):
            if self._pattern_key is not None:
                p.free_memory(everything=True)
            p.set_matrix_type(2 if symmetric else 11)
            p.set_phase(11)
            p._check_A(A)
            p._call_pardiso(A, np.zeros((A.shape[0], 1)))
            self._pattern_key = (symmetric, A.indptr.copy(), A.indices.copy())
            self.timings["analyse"] = time.perf_counter() - t0
            t0 = time.perf_counter()
        p.set_phase(22)
        try:
            p._call_pardiso(A, np.zeros((A.shape[0], 1)))
        except Exception as exc:
            self._pattern_key = None
            raise SolverError(f"PARDISO factorisation failed ({exc}); the system is singular "
                              "or, in SPD mode, not positive definite") from exc
        self._A = A
        self.timings["factor"] = time.perf_counter() - t0

    def _same_pattern(self, A: sp.csr_matrix, symmetric: bool) -> bool:
        if self._pattern_key is None:
            return False
        sym, indptr, indices = self._pattern_key
        return (sym == symmetric and np.array_equal(indptr, A.indptr)
                and np.array_equal(indices, A.indices))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        p = self._pardiso
        p.set_phase(33)
        b = np.asfortranarray(rhs, dtype=np.float64)
        x = p._call_pardiso(self._A, b)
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
def mkl_runtime() -> str | None:
    """Path of MKL's runtime library, from the files the ``mkl`` package installed.

    Without it pypardiso searches every folder under ``sys.prefix/lib`` for the library each
    time a solver is made (1.2 s in an environment with the test dependencies, three times per
    run); with it, pypardiso loads the path given by ``PYPARDISO_MKL_RT``.
    """
    try:
        files = importlib.metadata.files("mkl") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in files:
        if file.name.startswith("libmkl_rt") or file.name.startswith("mkl_rt"):
            path = Path(file.locate()).resolve()
            if path.is_file():
                return str(path)
    return None


def _pypardiso_solver():
    """A new pypardiso solver, told where MKL's runtime library is (:func:`mkl_runtime`)
    before pypardiso is imported: importing it makes a solver of its own."""
    runtime = mkl_runtime()
    if runtime is not None and not os.environ.get("PYPARDISO_MKL_RT"):
        os.environ["PYPARDISO_MKL_RT"] = runtime
    import pypardiso

    return pypardiso.PyPardisoSolver()


@functools.cache
def pardiso_available() -> bool:
    try:
        _pypardiso_solver()
    except Exception:
        return False
    return True


def make_solver(name: LinearSolverName | str = LinearSolverName.AUTO) -> LinearSolver:
    """``AUTO`` picks PARDISO when MKL loads, SuperLU otherwise."""
    if name == LinearSolverName.AUTO:
        name = LinearSolverName.PARDISO if pardiso_available() else LinearSolverName.SCIPY
    if name not in SOLVERS:
        raise SolverError(f"unknown linear solver {name!r}; choose one of "
                          f"{', '.join(LinearSolverName)}")
    return SOLVERS[name]()
