"""MKL PARDISO through its documented C interface, ``pardiso_64``.

The sparse direct solver of Intel's oneMKL (the ``mkl`` package on PyPI ships its runtime,
``libmkl_rt``), called with ``ctypes``: phase 11 (ordering and symbolic factorisation, kept while
the sparsity pattern is unchanged), 22 (numerical factorisation), 33 (solve) and -1 (release).
``pardiso_64`` takes 64-bit integers whatever MKL's interface layer, so nothing depends on how
the process loaded MKL. ``iparm`` holds the solver's own defaults for the matrix type but
for the iterative refinement (:func:`default_iparm`); the matrix's index arrays are kept as
one-based 64-bit copies while the pattern is unchanged.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import importlib.metadata
import weakref
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from activeshell.errors import SolverError

#: real symmetric positive definite (upper triangle given), real non-symmetric
SPD, NONSYMMETRIC = 2, 11
ANALYSE, FACTOR, SOLVE, RELEASE = 11, 22, 33, -1

#: PARDISO's error codes (oneMKL developer reference, "pardiso")
ERRORS = {
    -1: "input inconsistent", -2: "not enough memory", -3: "reordering problem",
    -4: "zero pivot, numerical factorization or iterative refinement problem (the matrix "
        "is singular or, in SPD mode, not positive definite)",
    -5: "unclassified (internal) error", -6: "reordering failed", -7: "diagonal matrix is "
    "singular", -8: "32-bit integer overflow problem", -9: "not enough memory for OOC",
    -10: "error opening OOC files", -11: "read/write error with OOC files",
}


class MklUnavailableError(RuntimeError):
    """MKL's runtime library could not be found or loaded (the message says why)."""


def _candidates() -> list[str]:
    """Paths of ``libmkl_rt`` to try: the files of the installed ``mkl`` package, then the
    system's library search."""
    paths = []
    try:
        for file in importlib.metadata.files("mkl") or []:
            if file.name.startswith(("libmkl_rt", "mkl_rt")):
                path = Path(file.locate()).resolve()
                if path.is_file():
                    paths.append(str(path))
    except importlib.metadata.PackageNotFoundError:
        pass
    for name in ("mkl_rt", "mkl_rt.2", "mkl_rt.1"):
        found = ctypes.util.find_library(name)
        if found:
            paths.append(found)
    return paths


@functools.cache
def mkl_library() -> ctypes.CDLL:
    """MKL's runtime library with ``pardiso_64`` typed; :class:`MklUnavailableError` says why it
    cannot be had."""
    candidates = _candidates()
    if not candidates:
        raise MklUnavailableError("MKL's runtime library (libmkl_rt) was not found: install the "
                             "'mkl' package (pip install mkl)")
    problems = []
    for path in candidates:
        try:
            lib = ctypes.CDLL(path)
            entry = lib.pardiso_64
        except (OSError, AttributeError) as exc:
            problems.append(f"{path}: {exc}")
            continue
        i64 = ctypes.POINTER(ctypes.c_int64)
        entry.argtypes = [ctypes.c_void_p, i64, i64, i64, i64, i64, ctypes.c_void_p, i64, i64,
                          i64, i64, i64, i64, ctypes.c_void_p, ctypes.c_void_p, i64]
        entry.restype = None
        return lib
    raise MklUnavailableError("MKL's runtime library could not be loaded: " + "; ".join(problems))


def default_iparm(mtype: int, refinement_steps: int = 0) -> np.ndarray:
    """The solver's defaults for ``mtype`` (what it fills in for ``iparm[0] = 0``), set
    explicitly (``iparm[0] = 1``) so that the refinement can be chosen: at most
    ``refinement_steps`` steps of iterative refinement (its default is 2; on the SPD systems
    of a solve they leave the residual at round-off, 5e-12, and cost two extra solves).

    ``iparm[1] = 3``: parallel nested dissection (METIS); ``iparm[2] = 1``; one-based indices
    (``iparm[34] = 0``); for a non-symmetric matrix the pivot perturbation 1e-13
    (``iparm[9]``), scaling and weighted matching (``iparm[10]``, ``iparm[12]``)."""
    iparm = np.zeros(64, dtype=np.int64)
    iparm[[0, 1, 2]] = [1, 3, 1]
    iparm[7] = refinement_steps
    iparm[33] = -1
    if mtype == NONSYMMETRIC:
        iparm[[9, 10, 12]] = [13, 1, 1]
    return iparm


class Pardiso:
    """One PARDISO handle for a sequence of matrices of one type: ``analyse(A)`` when the
    pattern is new, ``factor(A)``, then ``solve(b)``. ``A`` is CSR with sorted indices (for
    ``SPD`` its upper triangle, diagonal included)."""

    def __init__(self, mtype: int, refinement_steps: int = 0) -> None:
        self._lib = mkl_library()
        self.mtype = mtype
        self.iparm = default_iparm(mtype, refinement_steps)
        self._pt = np.zeros(64, dtype=np.int64)   # the solver's opaque handle
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None  # int64 ia, ja
        self._data: np.ndarray | None = None
        self._n = 0
        weakref.finalize(self, _release, self._lib, self._pt, mtype)

    @property
    def analysed(self) -> bool:
        return self._pattern is not None

    def same_pattern(self, A: sp.csr_matrix) -> bool:
        """``A`` has the pattern of the last analysis."""
        if self._pattern is None:
            return False
        ia, ja = self._pattern
        return (A.shape[0] == self._n and ia.size == A.indptr.size and ja.size == A.indices.size
                and np.array_equal(ia - 1, A.indptr) and np.array_equal(ja - 1, A.indices))

    def analyse(self, A: sp.csr_matrix) -> None:
        """Ordering and symbolic factorisation of ``A``'s pattern (phase 11)."""
        self.release()
        self._n = A.shape[0]
        # one-based (the defaults' indexing), in 64-bit integers: kept for every call
        self._pattern = (A.indptr.astype(np.int64) + 1, A.indices.astype(np.int64) + 1)
        self._call(ANALYSE, np.ascontiguousarray(A.data, dtype=np.float64), None)

    def factor(self, A: sp.csr_matrix) -> None:
        """Numerical factorisation of ``A`` (phase 22), on the analysed pattern."""
        self._data = np.ascontiguousarray(A.data, dtype=np.float64)
        self._call(FACTOR, self._data, None)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """``A⁻¹ rhs`` for ``rhs (n,)`` or ``(n, k)`` (phase 33)."""
        b = np.asfortranarray(rhs, dtype=np.float64)
        return np.ascontiguousarray(self._call(SOLVE, self._data, b))

    def release(self) -> None:
        """Free the factors and the analysis (phase -1)."""
        if self._pattern is not None:
            _release(self._lib, self._pt, self.mtype)
            self._pattern = None

    def _call(self, phase: int, data: np.ndarray, b: np.ndarray | None) -> np.ndarray | None:
        ia, ja = self._pattern
        nrhs = 1 if b is None or b.ndim == 1 else b.shape[1]
        x = None if b is None else np.zeros_like(b)
        error = ctypes.c_int64(0)
        i64 = ctypes.c_int64
        p = ctypes.POINTER(i64)
        self._lib.pardiso_64(
            self._pt.ctypes.data, ctypes.byref(i64(1)), ctypes.byref(i64(1)),
            ctypes.byref(i64(self.mtype)), ctypes.byref(i64(phase)), ctypes.byref(i64(self._n)),
            data.ctypes.data, ia.ctypes.data_as(p), ja.ctypes.data_as(p), None,
            ctypes.byref(i64(nrhs)), self.iparm.ctypes.data_as(p), ctypes.byref(i64(0)),
            None if b is None else b.ctypes.data, None if x is None else x.ctypes.data,
            ctypes.byref(error))
        if error.value != 0:
            if phase == ANALYSE:
                self._pattern = None
            raise SolverError(f"PARDISO phase {phase} failed: error {error.value}, "
                              f"{ERRORS.get(error.value, 'unknown error')}")
        return x


def _release(lib: ctypes.CDLL, pt: np.ndarray, mtype: int) -> None:
    """Phase -1 on the handle ``pt`` (a no-op on a handle that holds nothing)."""
    if not pt.any():
        return
    i64 = ctypes.c_int64
    p = ctypes.POINTER(i64)
    iparm = default_iparm(mtype)
    error = i64(0)
    one = i64(1)
    lib.pardiso_64(pt.ctypes.data, ctypes.byref(one), ctypes.byref(one), ctypes.byref(i64(mtype)),
                   ctypes.byref(i64(RELEASE)), ctypes.byref(i64(0)), None, None, None, None,
                   ctypes.byref(one), iparm.ctypes.data_as(p), ctypes.byref(i64(0)), None, None,
                   ctypes.byref(error))
    pt[:] = 0
