"""Analysis-space SPH operators as sparse matrices (METHOD.md §2).

Every operator is linear in the field it acts on, so it is built once per step as a
``scipy.sparse.csr_matrix`` with one row per owned particle and one column per owned + ghost
particle; applying it is one mat-vec (``D @ phi``). All matrices of one step share the sparsity
pattern of the :class:`~sph2mpi.core.neighbours.NeighborList` (self entry included), so their ``indptr``
and ``indices`` arrays are shared and the row weights are written straight into ``data`` by one
numba-compiled loop over the CSR neighbour list per operator.

Operators (equation numbers of METHOD.md / the seed paper):

=====================  ==================================================================
:func:`interpolation`  0th-order interpolation ``<phi>_i = sum_j V_j phi_j w_ij`` (5)
:func:`gradient0`      standard gradient ``sum_j V_j phi_ij grad w_ij`` (6)
:func:`laplacian0`     standard (Brookshaw/Morris) Laplacian (7)
:func:`sum_gradient`   sum-form pressure gradient ``sum_j V_j (p_j + p_i) grad w_ij`` (8)
:func:`gradient1`      first-order corrected gradient with ``L_i = B_i^-1`` (10)
:func:`sph2`           SPH(2) second derivatives ``phi_xx, phi_zz, phi_xz`` (11-15)
:func:`espanol_revenga` Espanol-Revenga second derivatives (22)
=====================  ==================================================================

Fallbacks (METHOD.md §2.3, §4.3; thresholds are keyword arguments):

* :func:`gradient1`: a row with fewer than ``min_neighbors`` (6) neighbours or with
  ``det(B_i) < det_min`` (0.1; ``B_i = I`` on a full lattice) uses ``L_i = I``, i.e. the standard
  gradient (6) for that row.
* :func:`sph2`: a row with fewer than ``min_neighbors`` (8) neighbours, with
  ``cond_1(M_i) > cond_max`` (1e3, 1-norm condition number of the 3x3 matrix, within a factor 3 of
  the 2-norm one), with a singular or non-finite ``M_i``, or flagged by the caller (splash
  particles) uses the Espanol-Revenga weights (22) for its second derivatives. ``M_i`` is never
  regularised (that would silently destroy the second-order property).

Each returned operator reports ``fallback`` (bool per row), ``n_fallback`` and ``fallback_rows``.
Coincident particles (``|r_ij| < 1e-12 h``) are skipped in every sum, as their direction is undefined.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from sph2mpi.core.kernels import Kernel
from sph2mpi.core.neighbours import NeighborList
from sph2mpi.core.operator_rows import (correction_rows, er_rows, grad1_apply_rows, grad1_rows,
                                        interp_rows, moment_rows, pair_rows,
                                        scan_rows, sph2_rows)

GRAD1_DET_MIN = 0.1
GRAD1_MIN_NEIGHBORS = 6
SPH2_COND_MAX = 1.0e3
SPH2_MIN_NEIGHBORS = 8
_NONE = np.empty(0)        # an output a row builder is not asked for


@dataclass(frozen=True, eq=False)
class Stencil:
    """What every operator build needs: neighbour list, analysis positions and volumes, kernel, h.

    Parameters
    ----------
    nl : neighbour list (rows = owned particles, columns = owned + ghosts).
    pos : (n_total, 2) analysis-space positions.
    vol : (n_total,) analysis-space particle volumes ``V_hat``.
    kernel, h : smoothing kernel and smoothing length (analysis space).
    moment_pos, moment_map : optional (n_total, 2) positions and (n_owned, 2) per-row factors
        ``(s_i, a_i)`` that define the displacements of the Taylor moments of :func:`gradient1`
        and :func:`sph2`: ``d_ij = (x_ij, s_i x_ij + a_i z_ij)`` with ``x_ij, z_ij`` differences of
        ``moment_pos``. Default (None): ``d_ij = r_hat_ij``, the seed's analysis-space moments.
        With real positions and ``(s_i, a_i) = (s(x_i, z_i), alpha(x_i))``, ``d_ij`` is the real
        displacement mapped by the transform linearised at particle i (``J_i^T r_ij``, METHOD.md
        eq. 17): the operators are exact for linear / quadratic fields of the *real* coordinates,
        and ``d_ij = r_hat_ij + O(r^2)`` keeps the moment matrices as well conditioned as the
        analysis ones. Derivatives are then with respect to ``(x, s_i x + a_i z)``: the chain rule
        of eqs. 18-20 holds with ``c0 = 0``. The kernel and its gradient stay in analysis space.
    """

    nl: NeighborList
    pos: np.ndarray
    vol: np.ndarray
    kernel: Kernel
    h: float
    moment_pos: np.ndarray | None = None
    moment_map: np.ndarray | None = None

    def __post_init__(self):
        n = self.nl.n_total
        if self.pos.shape != (n, 2) or self.vol.shape != (n,):
            raise ValueError(f"pos must be ({n}, 2) and vol ({n},) for this neighbour list, "
                             f"got {self.pos.shape} and {self.vol.shape}")
        object.__setattr__(self, "pos", np.ascontiguousarray(self.pos, dtype=float))
        object.__setattr__(self, "vol", np.ascontiguousarray(self.vol, dtype=float))
        if (self.moment_pos is None) != (self.moment_map is None):
            raise ValueError("moment_pos and moment_map go together")
        if self.moment_pos is not None:
            if self.moment_pos.shape != (n, 2) or self.moment_map.shape != (self.nl.n_owned, 2):
                raise ValueError(f"moment_pos must be ({n}, 2) and moment_map ({self.nl.n_owned}, 2), "
                                 f"got {self.moment_pos.shape} and {self.moment_map.shape}")
            object.__setattr__(self, "moment_pos", np.ascontiguousarray(self.moment_pos, dtype=float))
            object.__setattr__(self, "moment_map", np.ascontiguousarray(self.moment_map, dtype=float))

    @property
    def real_moments(self):
        """True when the corrected operators take their Taylor moments from ``moment_pos``."""
        return self.moment_pos is not None

    def _moment_args(self):
        if self.moment_pos is None:
            return self.pos, np.column_stack((np.zeros(self.nl.n_owned), np.ones(self.nl.n_owned)))
        return self.moment_pos, self.moment_map

    @property
    def shape(self):
        return (self.nl.n_owned, self.nl.n_total)

    @cached_property
    def first_pass(self):
        """``(B, div_r, number_density, interp_data)`` of one pass over the pairs
        (:func:`~sph2mpi.core.operator_rows.moment_rows`), made once: the free surface's
        :func:`indicators` and :func:`proposed_set` both read it."""
        n = self.nl.n_owned
        B, d, nd, w = np.empty((n, 4)), np.empty(n), np.empty(n), np.empty(self.nl.nnz)
        moment_rows(*self._args(), *self._moment_args(), B, d, nd, w)
        return B, d, nd, w

    def csr(self, data):
        """A CSR matrix with this stencil's (shared, sorted) pattern and the given weights."""
        m = sp.csr_matrix((data, self.nl.indices, self.nl.indptr), shape=self.shape, copy=False)
        m.has_sorted_indices = True
        return m

    def _args(self):
        nl = self.nl
        return (self.kernel.kid, float(self.h), nl.indptr, nl.indices, nl.diag, self.pos, self.vol)


class _Fallbacks:
    """The rows of an operator that fell back to its lower-order form (``fallback``, bool)."""

    @property
    def n_fallback(self):
        return int(np.count_nonzero(self.fallback))

    @property
    def fallback_rows(self):
        return np.flatnonzero(self.fallback)


@dataclass(frozen=True, eq=False)
class FallbackReport(_Fallbacks):
    """What is left of an operator once its weights were used: the rows that fell back."""

    fallback: np.ndarray


@dataclass(frozen=True, eq=False)
class Gradient(_Fallbacks):
    """A gradient operator: ``x @ phi`` and ``z @ phi`` are the two components.

    ``L`` holds the per-row correction matrices (identity for uncorrected operators and fallback
    rows); ``fallback`` flags the rows that fell back to the uncorrected gradient.
    """

    x: sp.csr_matrix
    z: sp.csr_matrix
    L: np.ndarray
    fallback: np.ndarray

    def apply(self, phi):
        """``(n_owned, 2)`` array of the gradient of ``phi`` (owned + ghost values)."""
        return np.column_stack((self.x @ phi, self.z @ phi))


@dataclass(frozen=True, eq=False)
class Hessian(_Fallbacks):
    """Second-derivative operators: ``xx @ phi``, ``zz @ phi``, ``xz @ phi`` (the mixed one is
    ``phi_xz`` itself, not ``2 phi_xz``). ``cond`` is ``cond_1(M_i)`` (nan where not computed)."""

    xx: sp.csr_matrix
    zz: sp.csr_matrix
    xz: sp.csr_matrix
    fallback: np.ndarray
    cond: np.ndarray

    def apply(self, phi):
        """``(n_owned, 3)`` array ``[phi_xx, phi_zz, phi_xz]``."""
        return np.column_stack((self.xx @ phi, self.zz @ phi, self.xz @ phi))

    def laplacian(self):
        """``xx + zz`` as one matrix with the shared sparsity pattern (explicit zeros kept)."""
        m = sp.csr_matrix((self.xx.data + self.zz.data, self.xx.indices, self.xx.indptr),
                          shape=self.xx.shape, copy=False)
        m.has_sorted_indices = True
        return m


# --------------------------------------------------------------------------------------------
# public builders
# --------------------------------------------------------------------------------------------

def interpolation(st, include_self=True):
    """0th-order interpolation ``<phi>_i = sum_j V_j phi_j w_ij`` (METHOD.md eq. 5).

    With ``include_self`` (default) the sum includes ``j = i`` (the usual SPH summation, whose
    value on a constant field is the number density ``n_i`` of METHOD.md §5); eq. 5 as printed
    sums over ``j != i`` only.
    """
    data = np.empty(st.nl.nnz)
    interp_rows(*st._args(), include_self, data)
    return st.csr(data)


def gradient0(st):
    """Standard gradient ``<grad phi>_i = sum_j V_j (phi_j - phi_i) grad w_ij`` (METHOD.md eq. 6)."""
    dx, dz = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    pair_rows(*st._args(), 0, dx, dz)
    return _uncorrected(st, dx, dz)


def sum_gradient(st):
    """Sum-form pressure gradient ``sum_j V_j (p_j + p_i) grad w_ij`` (METHOD.md eq. 8, equal
    masses and uniform density)."""
    dx, dz = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    pair_rows(*st._args(), 1, dx, dz)
    return _uncorrected(st, dx, dz)


def laplacian0(st):
    """Standard Laplacian ``2 sum_j V_j phi_ij (r_ij . grad w_ij) / |r_ij|^2`` (METHOD.md eq. 7)."""
    d, unused = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    pair_rows(*st._args(), 2, d, unused)
    return st.csr(d)


def gradient1(st, det_min=GRAD1_DET_MIN, min_neighbors=GRAD1_MIN_NEIGHBORS, force_fallback=None):
    """First-order corrected gradient (METHOD.md eq. 10).

    ``<grad phi>^(1)_i = sum_j V_j phi_ij L_i grad w_ij`` with ``L_i = B_i^-1`` and
    ``B_i = sum_j V_j grad w_ij r_ij^T``; exact for linear fields wherever ``B_i`` is invertible.
    Rows failing the fallback test (module docstring), or with ``force_fallback[i]`` set (splash
    particles, METHOD.md §6.2), use ``L_i = I``.
    """
    n = st.nl.n_owned
    force = _force_mask(force_fallback, n)
    dx, dz = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    L = np.empty((n, 2, 2))
    fallback = np.empty(n, dtype=np.bool_)
    grad1_rows(*st._args(), *st._moment_args(), float(det_min), int(min_neighbors), force, dx, dz,
                L, fallback)
    return Gradient(st.csr(dx), st.csr(dz), L, fallback)


def proposed_set(st, force_fallback=None):
    """:func:`gradient1`, :func:`sph2` and :func:`interpolation` (self excluded) of one stencil in
    three passes over the pairs after the stencil's :attr:`Stencil.first_pass` (which the free
    surface's :func:`indicators` made) instead of six: the weights of eq. 10 are written by
    SPH(2)'s first pass, ``B_i`` and the interpolation come from the first pass. The same
    numbers, bit for bit (tests/test_operators.py). Returns ``(Gradient, Hessian, interpolation
    matrix)``."""
    n, nnz = st.nl.n_owned, st.nl.nnz
    force, L, fb1, w = _first_pass_correction(st, force_fallback)
    dx, dz, dxx, dzz, dxz = (np.empty(nnz) for _ in range(5))
    cond = np.empty(n)
    fb2 = np.empty(n, dtype=np.bool_)
    sph2_rows(*st._args(), *st._moment_args(), L, force, SPH2_COND_MAX, SPH2_MIN_NEIGHBORS,
              dxx, dzz, dxz, cond, fb2, dx, dz, _NONE, _NONE, _NONE, False)
    return (Gradient(st.csr(dx), st.csr(dz), L, fb1),
            Hessian(st.csr(dxx), st.csr(dzz), st.csr(dxz), fb2, cond), st.csr(w))


@dataclass(frozen=True, eq=False)
class RealOperators:
    """:func:`proposed_real`'s result: the real Laplacian ``lap``, the real first derivatives
    ``dx``, ``dz``, the interpolation ``interp`` (self excluded) and which rows of eq. 10 and of
    SPH(2) fell back (``grad1``, ``hessian``)."""

    lap: sp.csr_matrix
    dx: sp.csr_matrix
    dz: sp.csr_matrix
    interp: sp.csr_matrix
    grad1: FallbackReport
    hessian: FallbackReport


def proposed_real(st, alpha, s, c0, force_fallback=None):
    """:func:`proposed_set` with the transform's chain rule (METHOD.md eqs. 18-21; per owned row
    ``alpha``, ``s`` and ``c0``) applied to each row as it is made, so that the analysis second
    derivatives are never stored: the real Laplacian ``xx + (alpha^2 + s^2) zz + 2 s xz + c0 g1z``
    and derivatives ``(g1x + s g1z, alpha g1z)``. With real moments (``Stencil.real_moments``)
    ``c0`` applies to the rows whose second derivatives fell back only (the others hold the
    map's curvature in their moments). The numbers of :func:`proposed_set` followed by
    :func:`sph2mpi.isph.schemes.chain_rule`, bit for bit (tests/test_transformed_operators.py),
    with two fewer arrays of weights and one pass fewer."""
    n, nnz = st.nl.n_owned, st.nl.nnz
    force, L, fb1, w = _first_pass_correction(st, force_fallback)
    lap, dx, dz = (np.empty(nnz) for _ in range(3))
    cond = np.empty(n)
    fb2 = np.empty(n, dtype=np.bool_)
    rows = [np.array(np.broadcast_to(a, (n,)), dtype=float) for a in (alpha, s, c0)]  # writable:
    # the types of proposed_set's call, so one compiled builder serves both
    sph2_rows(*st._args(), *st._moment_args(), L, force, SPH2_COND_MAX, SPH2_MIN_NEIGHBORS,
              lap, _NONE, _NONE, cond, fb2, dx, dz, *rows, st.real_moments)
    return RealOperators(st.csr(lap), st.csr(dx), st.csr(dz), st.csr(w), FallbackReport(fb1),
                         FallbackReport(fb2))


def corrected_gradient(st, phi, det_min=GRAD1_DET_MIN, min_neighbors=GRAD1_MIN_NEIGHBORS):
    """``(n_owned, 2)`` first-order corrected gradient (eq. 10) of one field ``phi`` (owned +
    ghost values) with analysis moments, computed row by row without building the matrices:
    :func:`gradient1` applied to ``phi``, to round-off, for a field needed only once."""
    if st.real_moments:
        raise ValueError("corrected_gradient takes analysis moments only")
    out = np.empty((st.nl.n_owned, 2))
    grad1_apply_rows(*st._args(), np.ascontiguousarray(phi, dtype=float), float(det_min),
                     int(min_neighbors), out)
    return out


def sph2(st, grad1, cond_max=SPH2_COND_MAX, min_neighbors=SPH2_MIN_NEIGHBORS, force_fallback=None):
    """SPH(2) second derivatives, exact for quadratic fields (METHOD.md eqs. 11-15, linear form §2.4).

    ``b_i = [phi_xx, phi_zz, 2 phi_xz]_i = sum_j c_ij (phi_j - phi_i)`` with
    ``c_ij = 2 M_i^-1 V_j (kappa_ij q_ij - Q_i Lgrad w_ij)``, ``M_i = sum_j V_j kappa_ij q_ij p_ij^T``
    (12), ``p_ij`` from the moments (13-14), ``q_ij`` (15), ``kappa_ij = r_ij . Lgrad w_ij / |r_ij|^4``
    and ``Q_i = sum_j V_j kappa_ij q_ij r_ij^T``. The corrected kernel gradient uses ``grad1.L``.

    Rows failing the fallback test (module docstring), or with ``force_fallback[i]`` set, get the
    Espanol-Revenga weights of eq. 22 instead.
    """
    n = st.nl.n_owned
    force = _force_mask(force_fallback, n)
    dxx, dzz, dxz = (np.empty(st.nl.nnz) for _ in range(3))
    cond = np.empty(n)
    fallback = np.empty(n, dtype=np.bool_)
    sph2_rows(*st._args(), *st._moment_args(), np.ascontiguousarray(grad1.L), force, float(cond_max),
               int(min_neighbors), dxx, dzz, dxz, cond, fallback, _NONE, _NONE, _NONE, _NONE, _NONE,
               False)
    return Hessian(st.csr(dxx), st.csr(dzz), st.csr(dxz), fallback, cond)


def espanol_revenga(st):
    """Espanol-Revenga second derivatives (METHOD.md eq. 22).

    ``<phi_IJ>_i = sum_j V_j phi_ij F_ij (4 e_I e_J - delta_IJ)``, ``F_ij = r_ij . grad w_ij / |r_ij|^2``.
    Zeroth order: not exact even for linear fields on disordered particles.
    """
    n = st.nl.n_owned
    dxx, dzz, dxz = (np.empty(st.nl.nnz) for _ in range(3))
    er_rows(*st._args(), dxx, dzz, dxz)
    return Hessian(st.csr(dxx), st.csr(dzz), st.csr(dxz), np.zeros(n, dtype=np.bool_),
                   np.full(n, np.nan))


def indicators(st):
    """Free-surface indicators (METHOD.md §6.2, §5 step 2), from the stencil's first pass.

    Returns ``(div_r, number_density)``: the position divergence
    ``d_i = sum_j V_j r_ij . grad w_ij`` (2 in the interior, ~1.24 on a flat top row) and
    ``n_i = sum_j V_j w_ij + V_i W(0)`` (self included).
    """
    return st.first_pass[1], st.first_pass[2]


def surface_scan(st, candidates, fluid, real_pos, s, alpha, cone=np.pi / 4):
    """Confirm free-surface candidates by a scan for fluid above them, in real space.

    The umbrella test of Marrone et al. (2010) (METHOD.md §6.2, optional refinement), made
    independent of the transform: with the outward normal ``n_i = -grad C / |grad C|``, where
    ``grad_hat C = sum_j V_j grad_hat w_ij`` (all neighbours) is mapped to real space by eq. 18
    (``s``, ``alpha`` per owned row), candidate ``i`` is *not* a free-surface particle if some
    fluid neighbour ``j`` with ``|r_hat_ij| < sqrt(2) h`` lies within ``cone`` (45 deg) of
    ``n_i`` seen from ``i`` in real space (``e_ij . n_i > cos(cone)``, ``e_ij`` the real unit
    vector). Wall dummies are not scanned: above a side wall's last fluid particle they would
    hide it (METHOD.md §6.2). Over a sloping bed the analysis-space surface is tilted and the
    second fluid row's ``div r_hat`` drops to the threshold (1.58 over a 1:1 cosine slope); the
    particle right above it in real space confirms it as interior.

    Returns the bool mask of confirmed candidates (owned rows).
    """
    n = st.nl.n_owned
    cand = np.ascontiguousarray(candidates, dtype=np.bool_)
    out = np.zeros(n, dtype=np.bool_)
    scan_rows(*st._args(), np.ascontiguousarray(fluid, dtype=np.bool_),
               np.ascontiguousarray(real_pos, dtype=float),
               np.ascontiguousarray(np.broadcast_to(s, (n,)), dtype=float),
               np.ascontiguousarray(np.broadcast_to(alpha, (n,)), dtype=float),
               cand, float(np.cos(cone)), float(np.sqrt(2.0) * st.h), out)
    return out


def _first_pass_correction(st, force_fallback):
    """``(force, L, fallback, interpolation weights)`` of eq. 10 from the stencil's first pass."""
    n = st.nl.n_owned
    force = _force_mask(force_fallback, n)
    L = np.empty((n, 2, 2))
    fb = np.empty(n, dtype=np.bool_)
    B, unused, unused, w = st.first_pass
    correction_rows(st.nl.indptr, B, force, GRAD1_DET_MIN, GRAD1_MIN_NEIGHBORS, L, fb)
    return force, L, fb, w


def _force_mask(force_fallback, n):
    force = np.zeros(n, dtype=np.bool_) if force_fallback is None else \
        np.ascontiguousarray(force_fallback, dtype=np.bool_)
    if force.shape != (n,):
        raise ValueError(f"force_fallback must have shape ({n},), got {force.shape}")
    return force


def _uncorrected(st, dx, dz):
    n = st.nl.n_owned
    L = np.broadcast_to(np.eye(2), (n, 2, 2))
    return Gradient(st.csr(dx), st.csr(dz), L, np.zeros(n, dtype=np.bool_))
