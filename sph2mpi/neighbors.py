"""Neighbour lists in analysis space (METHOD.md §4.2).

Points are one rank's particles: the first ``n_owned`` rows are owned, any rows after them are
ghosts. Ghosts are columns only: the list has one row per owned particle, holding every particle
(owned or ghost) within the support radius, **including the particle itself**, with the columns of
each row sorted. That is exactly the sparsity pattern of every SPH operator matrix, so the operator
builders write their weights straight into CSR arrays that share ``indptr``/``indices``.

The pair search is scipy's ``cKDTree.query_pairs``; turning the pairs into sorted CSR rows is one
numba-compiled counting sort (no interpreted loop over particles or pairs).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import cKDTree


@dataclass(frozen=True, eq=False)
class NeighborList:
    """Owned rows x (owned + ghost) columns within ``radius`` (self included, columns sorted).

    Attributes
    ----------
    n_owned, n_total : number of rows (owned particles) and of columns (owned + ghosts).
    radius : support radius used (strict ``|r_ij| < radius``).
    indptr : ``(n_owned + 1,)`` int32 CSR row pointer.
    indices : ``(nnz,)`` int32 column indices, sorted within each row.
    diag : ``(n_owned,)`` int64 position of the self entry ``(i, i)`` in ``indices``.
    """

    n_owned: int
    n_total: int
    radius: float
    indptr: np.ndarray
    indices: np.ndarray
    diag: np.ndarray

    @property
    def nnz(self):
        return int(self.indptr[-1])

    @property
    def counts(self):
        """Number of neighbours of each owned particle, self excluded."""
        return np.diff(self.indptr) - 1

    def pairs(self):
        """``(i, j)`` arrays of all neighbour pairs (row i owned, j != i), for numpy reference code."""
        rows = np.repeat(np.arange(self.n_owned), np.diff(self.indptr))
        cols = self.indices.astype(np.int64)
        keep = rows != cols
        return rows[keep], cols[keep]


def build_neighbors(points, radius, n_owned=None):
    """All pairs with ``|r_i - r_j| < radius`` for owned rows (METHOD.md §4.2, analysis space).

    Parameters
    ----------
    points : (N, 2) analysis-space positions, owned rows first, then ghosts.
    radius : support radius ``r_c`` (> 0).
    n_owned : number of owned rows (default: all of them).
    """
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {pts.shape}")
    n_total = pts.shape[0]
    n_owned = n_total if n_owned is None else int(n_owned)
    if not 0 <= n_owned <= n_total:
        raise ValueError(f"n_owned must be in [0, {n_total}], got {n_owned}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    if not np.all(np.isfinite(pts)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
        raise ValueError(f"non-finite position at particle {bad}: {pts[bad]}")
    if n_total > np.iinfo(np.int32).max:
        raise ValueError("more than 2**31 particles on one rank")
    pairs = cKDTree(pts).query_pairs(radius, output_type="ndarray")
    indptr, indices, diag = _pairs_to_csr(pairs.astype(np.int64, copy=False), n_owned, pts,
                                          float(radius) ** 2)
    return NeighborList(n_owned, n_total, float(radius), indptr, indices, diag)


@njit(cache=True)
def _pairs_to_csr(pairs, n_owned, pts, r2max):
    """Counting sort of undirected pairs (i < j) into sorted CSR rows of owned particles + self."""
    npair = pairs.shape[0]
    count = np.ones(n_owned, dtype=np.int64)          # the self entry
    keep = np.zeros(npair, dtype=np.bool_)
    for k in range(npair):
        i = pairs[k, 0]
        j = pairs[k, 1]
        if i >= n_owned and j >= n_owned:
            continue
        dx = pts[j, 0] - pts[i, 0]
        dz = pts[j, 1] - pts[i, 1]
        if dx * dx + dz * dz >= r2max:
            continue
        keep[k] = True
        if i < n_owned:
            count[i] += 1
        if j < n_owned:
            count[j] += 1
    indptr = np.zeros(n_owned + 1, dtype=np.int32)
    for i in range(n_owned):
        indptr[i + 1] = indptr[i] + count[i]
    indices = np.empty(indptr[n_owned], dtype=np.int32)
    fill = np.empty(n_owned, dtype=np.int64)
    for i in range(n_owned):
        indices[indptr[i]] = i
        fill[i] = indptr[i] + 1
    for k in range(npair):
        if not keep[k]:
            continue
        i = pairs[k, 0]
        j = pairs[k, 1]
        if i < n_owned:
            indices[fill[i]] = j
            fill[i] += 1
        if j < n_owned:
            indices[fill[j]] = i
            fill[j] += 1
    diag = np.empty(n_owned, dtype=np.int64)
    for i in range(n_owned):
        a = indptr[i]
        b = indptr[i + 1]
        for p in range(a + 1, b):            # insertion sort: rows are short (~30 entries)
            v = indices[p]
            q = p - 1
            while q >= a and indices[q] > v:
                indices[q + 1] = indices[q]
                q -= 1
            indices[q + 1] = v
        for p in range(a, b):
            if indices[p] == i:
                diag[i] = p
                break
    return indptr, indices, diag
