"""Neighbour lists in analysis space (METHOD.md §4.2).

Points are one rank's particles: the first ``n_owned`` rows are owned, any rows after them are
ghosts. Ghosts are columns only: the list has one row per owned particle, holding every particle
(owned or ghost) within the support radius, **including the particle itself**, with the columns of
each row sorted. That is exactly the sparsity pattern of every SPH operator matrix, so the operator
builders write their weights straight into CSR arrays that share ``indptr``/``indices``.

Two searches give identical lists (the tests check it):

* ``method="cells"`` (default): a numba-compiled cell list (cells of size ``radius``, counting sort
  of the particles by cell, a 3x3-cell scan per owned particle, two sweeps: count, then fill).
  Measured on this machine (``./run bench operators``): 0.56-0.59 us/particle from 1e4 to 4e5
  particles, strictly linear.
* ``method="kdtree"``: scipy's ``cKDTree.query_pairs`` (METHOD.md §4.2) and a numba counting sort
  of the pairs into rows: 1.1-1.4 us/particle, growing with N (tree depth, and a pair array of
  ~85 MB at 4e5 particles). Used automatically when the particles are so spread out that the
  cell grid would have more than ``4 N + 1024`` cells (a far-flung splash).

Neither has an interpreted loop over particles or pairs.
"""

from dataclasses import dataclass
from functools import cached_property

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

    @cached_property
    def rows(self):
        """``(nnz,)`` row (owned particle) of every entry: the CSR ``indptr`` expanded, made once
        per list (row-wise weights such as ``alpha_i`` broadcast to the entries with it)."""
        return np.repeat(np.arange(self.n_owned, dtype=np.int32), np.diff(self.indptr))

    def pairs(self):
        """``(i, j)`` arrays of all neighbour pairs (row i owned, j != i), for numpy reference code."""
        rows = self.rows.astype(np.int64)
        cols = self.indices.astype(np.int64)
        keep = rows != cols
        return rows[keep], cols[keep]


METHODS = ("cells", "kdtree")


def build_neighbors(points, radius, n_owned=None, method="cells"):
    """All pairs with ``|r_i - r_j| < radius`` for owned rows (METHOD.md §4.2, analysis space).

    Parameters
    ----------
    points : (N, 2) analysis-space positions, owned rows first, then ghosts.
    radius : support radius ``r_c`` (> 0).
    n_owned : number of owned rows (default: all of them).
    method : ``"cells"`` (numba cell list, default) or ``"kdtree"`` (scipy cKDTree).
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
    if method not in METHODS:
        raise ValueError(f"unknown neighbour search method {method!r}; known: {', '.join(METHODS)}")
    radius = float(radius)
    if method == "cells" and n_total > 0:
        extent = (pts.max(axis=0) - pts.min(axis=0)) / radius + 1.0
        if extent[0] * extent[1] > 4 * n_total + 1024:
            method = "kdtree"
    if method == "cells" and n_total > 0:
        indptr, indices = _cell_search(pts, n_owned, radius)
    else:
        pairs = cKDTree(pts).query_pairs(radius, output_type="ndarray")
        indptr, indices = _pairs_to_csr(pairs.astype(np.int64, copy=False), n_owned, pts,
                                        radius ** 2)
    diag = _sort_rows(indptr, indices)
    return NeighborList(n_owned, n_total, radius, indptr, indices, diag)


class VerletSearch:
    """Neighbour lists filtered from a list of candidates within ``radius + skin`` (Verlet 1967),
    searched again only when a particle moved more than ``skin / 2`` since, or the rows changed.

    A pair within ``radius`` now was within ``radius + skin`` when the candidates were found, as
    neither particle moved more than ``skin / 2``: the filtered list is exactly the list a new
    search gives (same pairs, same sorted columns; tests/test_neighbors.py). The rows are known
    to be the same particles when their ``ids`` (global ids, owned then ghosts) are the same
    array. ``searches`` and ``reuses`` count what :meth:`find` did.
    """

    def __init__(self, radius, skin):
        if not radius > 0 or not skin >= 0:
            raise ValueError(f"radius must be > 0 and skin >= 0, got {radius} and {skin}")
        self.radius, self.skin = float(radius), float(skin)
        self.searches = self.reuses = 0
        self._cand = self._ref = self._ids = None

    def find(self, points, ids, n_owned=None):
        """The :class:`NeighborList` of ``points`` within ``radius`` (as :func:`build_neighbors`)."""
        pts = np.ascontiguousarray(points, dtype=float)
        n_owned = pts.shape[0] if n_owned is None else int(n_owned)
        if not self._reusable(pts, ids, n_owned):
            self._cand = build_neighbors(pts, self.radius + self.skin, n_owned)
            self._ref, self._ids = pts.copy(), np.array(ids, copy=True)
            self.searches += 1
        else:
            self.reuses += 1
        c = self._cand
        indptr, indices, diag = _within(c.indptr, c.indices, pts, self.radius * self.radius)
        return NeighborList(n_owned, pts.shape[0], self.radius, indptr, indices, diag)

    def _reusable(self, pts, ids, n_owned):
        c = self._cand
        if c is None or c.n_owned != n_owned or self._ref.shape != pts.shape or \
                not np.array_equal(self._ids, ids):
            return False
        moved = _max_displacement2(pts, self._ref)
        # strictly inside half the skin, with a margin for the rounding of the distances
        return moved <= (0.5 * self.skin) ** 2 * (1.0 - 1e-9)


@njit(cache=True)
def _max_displacement2(pts, ref):
    m = 0.0
    for k in range(pts.shape[0]):
        d = (pts[k, 0] - ref[k, 0]) ** 2 + (pts[k, 1] - ref[k, 1]) ** 2
        if d != d:                # non-finite positions: search again (which reports them)
            return np.inf
        m = max(m, d)
    return m


@njit(cache=True)
def _within(indptr_c, indices_c, pts, r2):
    """The candidates' entries with ``|r_ij|^2 < r2`` (the search's own test), rows kept sorted,
    and the position of each row's self entry."""
    n_owned = indptr_c.shape[0] - 1
    indptr = np.zeros(n_owned + 1, dtype=np.int32)
    indices = np.empty(indices_c.shape[0], dtype=np.int32)
    diag = np.empty(n_owned, dtype=np.int64)
    p = 0
    for i in range(n_owned):
        xi = pts[i, 0]
        zi = pts[i, 1]
        for q in range(indptr_c[i], indptr_c[i + 1]):
            j = indices_c[q]
            dx = pts[j, 0] - xi
            dz = pts[j, 1] - zi
            if dx * dx + dz * dz < r2:
                if j == i:
                    diag[i] = p
                indices[p] = j
                p += 1
        indptr[i + 1] = p
    return indptr, indices[:p].copy(), diag


@njit(cache=True)
def _cell_search(pts, n_owned, r):
    """Cell-list search: sorted-by-cell particle order, then one 3x3-cell scan per owned row
    into a buffer grown as needed (a row never holds more than its nine cells' particles)."""
    n = pts.shape[0]
    xmin = pts[:, 0].min()
    zmin = pts[:, 1].min()
    ncx = int((pts[:, 0].max() - xmin) / r) + 1
    ncz = int((pts[:, 1].max() - zmin) / r) + 1
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(ncx * ncz + 1, dtype=np.int64)
    for k in range(n):
        c = int((pts[k, 0] - xmin) / r) * ncz + int((pts[k, 1] - zmin) / r)
        cell[k] = c
        start[c + 1] += 1
    for c in range(ncx * ncz):
        start[c + 1] += start[c]
    order = np.empty(n, dtype=np.int64)
    fill = start[:-1].copy()
    for k in range(n):
        c = cell[k]
        order[fill[c]] = k
        fill[c] += 1
    r2 = r * r
    indptr = np.zeros(n_owned + 1, dtype=np.int32)
    # a disc of radius r covers pi/9 of its 3x3 cells of side r: start at 0.4 of the cells'
    # particles (the nine-cell sums first, cheap), grow by a quarter when short
    total = 0
    for i in range(n_owned):
        cx = cell[i] // ncz
        cz = cell[i] % ncz
        z0, z1 = max(cz - 1, 0), min(cz + 2, ncz)
        for ax in range(max(cx - 1, 0), min(cx + 2, ncx)):
            total += start[ax * ncz + z1] - start[ax * ncz + z0]
    indices = np.empty(int(0.4 * total) + 64, dtype=np.int32)
    p = 0
    for i in range(n_owned):
        cx = cell[i] // ncz
        cz = cell[i] % ncz
        x0, x1 = max(cx - 1, 0), min(cx + 2, ncx)
        z0, z1 = max(cz - 1, 0), min(cz + 2, ncz)
        bound = 0
        for ax in range(x0, x1):
            bound += start[ax * ncz + z1] - start[ax * ncz + z0]
        if p + bound > indices.shape[0]:
            grown = np.empty(max(int(1.25 * indices.shape[0]), p + bound), dtype=np.int32)
            grown[:p] = indices[:p]
            indices = grown
        xi = pts[i, 0]
        zi = pts[i, 1]
        for ax in range(x0, x1):
            for q in range(start[ax * ncz + z0], start[ax * ncz + z1]):
                j = order[q]
                dx = pts[j, 0] - xi
                dz = pts[j, 1] - zi
                if dx * dx + dz * dz < r2:
                    indices[p] = j
                    p += 1
        indptr[i + 1] = p
    return indptr, indices[:p].copy()


@njit(cache=True)
def _pairs_to_csr(pairs, n_owned, pts, r2max):
    """Counting sort of undirected pairs (i < j) into CSR rows of owned particles + self (unsorted)."""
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
    return indptr, indices


@njit(cache=True)
def _sort_rows(indptr, indices):
    """Sort the columns of every row in place; return the position of each row's self entry."""
    n_owned = indptr.shape[0] - 1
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
    return diag
