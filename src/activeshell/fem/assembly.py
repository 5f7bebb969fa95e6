"""Scatter of element arrays into global vectors and a CSR pattern built once per topology.

The pattern keeps every structural entry (explicit zeros included), so successive matrices on the
same mesh connectivity share ``indptr``/``indices`` exactly and a direct solver can reuse its
symbolic analysis.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class MatrixPattern:
    """CSR structure of ``sum_e P_e^T K_e P_e`` for the element dof maps ``l2g (ne, nloc)``.

    With ``upper=True`` only entries with ``row <= col`` are stored (the form symmetric direct
    solvers take); element blocks must then be symmetric.
    """

    def __init__(self, l2g: np.ndarray, n_dofs: int, upper: bool = False) -> None:
        l2g = np.asarray(l2g, dtype=np.int64)
        nloc = l2g.shape[1]
        rows = np.repeat(l2g, nloc, axis=1).ravel()
        cols = np.tile(l2g, (1, nloc)).ravel()
        keep = rows <= cols if upper else np.ones(rows.size, dtype=bool)
        key = rows[keep] * n_dofs + cols[keep]
        unique, inverse = np.unique(key, return_inverse=True)
        self.n_dofs = n_dofs
        self.upper = upper
        self.keep = np.flatnonzero(keep) if upper else None
        self.target = inverse.ravel().astype(np.int64)
        self.rows = unique // n_dofs
        self.cols = unique % n_dofs
        self.indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(self.rows, minlength=n_dofs))]).astype(np.int32)
        self.indices = self.cols.astype(np.int32)
        self.nnz = unique.size
        self.diagonal = np.flatnonzero(self.rows == self.cols)  # data index of (i, i), sorted by i
        if self.diagonal.size != n_dofs:
            raise ValueError("some dofs belong to no element")

    def assemble(self, local: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices ``(ne, nloc, nloc)`` into a CSR matrix with this pattern."""
        vals = local.reshape(-1)
        if self.keep is not None:
            vals = vals[self.keep]
        data = np.bincount(self.target, weights=vals, minlength=self.nnz)
        return self.matrix(data)

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        m = sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n_dofs, self.n_dofs))
        m.has_sorted_indices = True
        return m

    def entries_touching(self, dofs: np.ndarray) -> np.ndarray:
        """Data indices of the entries in the rows or columns of ``dofs``."""
        mask = np.zeros(self.n_dofs, dtype=bool)
        mask[dofs] = True
        return np.flatnonzero(mask[self.rows] | mask[self.cols])


def assemble_vector(l2g: np.ndarray, local: np.ndarray, n_dofs: int) -> np.ndarray:
    """Sum element vectors ``(ne, nloc[, k])`` into a global ``(n_dofs[, k])`` array."""
    if local.ndim == 2:
        return np.bincount(l2g.ravel(), weights=local.ravel(), minlength=n_dofs)
    out = np.zeros((n_dofs, local.shape[2]))
    np.add.at(out, l2g.ravel(), local.reshape(-1, local.shape[2]))
    return out
