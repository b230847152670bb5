"""Sparse assembly helpers for the axisymmetric model: fixed pattern, refilled values.

The global Jacobian is the sum of a few blocks of COO triplets whose (row, col) indices
never change. :class:`SparsePattern` computes the CSC structure once and maps every triplet
onto its CSC slot, so each Newton iteration only sums values with ``np.bincount``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy import sparse


class SparsePattern:
    """Fixed CSC pattern built from blocks of triplet indices.

    Parameters
    ----------
    blocks : sequence of (rows, cols)
        Integer arrays of the same shape per block (broadcast together).
    n : int
        Size of the square system.
    """

    def __init__(self, blocks: Sequence[tuple[np.ndarray, np.ndarray]], n: int) -> None:
        rows, cols = [], []
        for r, c in blocks:
            r, c = np.broadcast_arrays(np.asarray(r), np.asarray(c))
            rows.append(r.ravel())
            cols.append(c.ravel())
        self.sizes = [r.size for r in rows]
        self.block_rows = rows
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        key = cols.astype(np.int64) * n + rows
        ukey, self.slot = np.unique(key, return_inverse=True)
        self.indices = (ukey % n).astype(np.int32)
        counts = np.bincount(ukey // n, minlength=n)
        self.indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self.nnz, self.n = ukey.size, n

    def matrix(self, data: Sequence[np.ndarray]) -> sparse.csc_matrix:
        """CSC matrix with the block values ``data`` (same order and shapes as the blocks)."""
        vals = np.concatenate([np.broadcast_to(d, (s,)) if np.ndim(d) == 0 else
                               np.asarray(d, dtype=float).ravel()
                               for d, s in zip(data, self.sizes)])
        summed = np.bincount(self.slot, weights=vals, minlength=self.nnz)
        return sparse.csc_matrix((summed, self.indices, self.indptr), shape=(self.n, self.n))


def scatter(n: int, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Sum element values into a global vector of length ``n`` (vectorised np.bincount)."""
    return np.bincount(np.asarray(rows).ravel(), weights=np.asarray(values).ravel(),
                       minlength=n)
