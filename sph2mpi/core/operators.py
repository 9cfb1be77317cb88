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

import numpy as np
import scipy.sparse as sp
from numba import njit

from sph2mpi.core.kernels import Kernel, w_dwdr
from sph2mpi.core.neighbours import NeighborList

GRAD1_DET_MIN = 0.1
GRAD1_MIN_NEIGHBORS = 6
SPH2_COND_MAX = 1.0e3
SPH2_MIN_NEIGHBORS = 8
_R_EPS = 1.0e-12  # coincident-particle guard, in units of h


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

    def csr(self, data):
        """A CSR matrix with this stencil's (shared, sorted) pattern and the given weights."""
        m = sp.csr_matrix((data, self.nl.indices, self.nl.indptr), shape=self.shape, copy=False)
        m.has_sorted_indices = True
        return m

    def _args(self):
        nl = self.nl
        return (self.kernel.kid, float(self.h), nl.indptr, nl.indices, nl.diag, self.pos, self.vol)


@dataclass(frozen=True, eq=False)
class Gradient:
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

    @property
    def n_fallback(self):
        return int(np.count_nonzero(self.fallback))

    @property
    def fallback_rows(self):
        return np.flatnonzero(self.fallback)


@dataclass(frozen=True, eq=False)
class Hessian:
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

    @property
    def n_fallback(self):
        return int(np.count_nonzero(self.fallback))

    @property
    def fallback_rows(self):
        return np.flatnonzero(self.fallback)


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
    _interp_rows(*st._args(), include_self, data)
    return st.csr(data)


def gradient0(st):
    """Standard gradient ``<grad phi>_i = sum_j V_j (phi_j - phi_i) grad w_ij`` (METHOD.md eq. 6)."""
    dx, dz = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    _pair_rows(*st._args(), 0, dx, dz)
    return _uncorrected(st, dx, dz)


def sum_gradient(st):
    """Sum-form pressure gradient ``sum_j V_j (p_j + p_i) grad w_ij`` (METHOD.md eq. 8, equal
    masses and uniform density)."""
    dx, dz = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    _pair_rows(*st._args(), 1, dx, dz)
    return _uncorrected(st, dx, dz)


def laplacian0(st):
    """Standard Laplacian ``2 sum_j V_j phi_ij (r_ij . grad w_ij) / |r_ij|^2`` (METHOD.md eq. 7)."""
    d, unused = np.empty(st.nl.nnz), np.empty(st.nl.nnz)
    _pair_rows(*st._args(), 2, d, unused)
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
    _grad1_rows(*st._args(), *st._moment_args(), float(det_min), int(min_neighbors), force, dx, dz,
                L, fallback)
    return Gradient(st.csr(dx), st.csr(dz), L, fallback)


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
    _sph2_rows(*st._args(), *st._moment_args(), np.ascontiguousarray(grad1.L), force, float(cond_max),
               int(min_neighbors), dxx, dzz, dxz, cond, fallback)
    return Hessian(st.csr(dxx), st.csr(dzz), st.csr(dxz), fallback, cond)


def espanol_revenga(st):
    """Espanol-Revenga second derivatives (METHOD.md eq. 22).

    ``<phi_IJ>_i = sum_j V_j phi_ij F_ij (4 e_I e_J - delta_IJ)``, ``F_ij = r_ij . grad w_ij / |r_ij|^2``.
    Zeroth order: not exact even for linear fields on disordered particles.
    """
    n = st.nl.n_owned
    dxx, dzz, dxz = (np.empty(st.nl.nnz) for _ in range(3))
    _er_rows(*st._args(), dxx, dzz, dxz)
    return Hessian(st.csr(dxx), st.csr(dzz), st.csr(dxz), np.zeros(n, dtype=np.bool_),
                   np.full(n, np.nan))


def indicators(st):
    """Free-surface indicators (METHOD.md §6.2, §5 step 2), one pass over the neighbour list.

    Returns ``(div_r, number_density)``: the position divergence
    ``d_i = sum_j V_j r_ij . grad w_ij`` (2 in the interior, ~1.24 on a flat top row) and
    ``n_i = sum_j V_j w_ij + V_i W(0)`` (self included).
    """
    n = st.nl.n_owned
    d, nd = np.empty(n), np.empty(n)
    _indicator_rows(*st._args(), d, nd)
    return d, nd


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
    _scan_rows(*st._args(), np.ascontiguousarray(fluid, dtype=np.bool_),
               np.ascontiguousarray(real_pos, dtype=float),
               np.ascontiguousarray(np.broadcast_to(s, (n,)), dtype=float),
               np.ascontiguousarray(np.broadcast_to(alpha, (n,)), dtype=float),
               cand, float(np.cos(cone)), float(np.sqrt(2.0) * st.h), out)
    return out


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


# --------------------------------------------------------------------------------------------
# numba row builders: one pass (or three, for SPH(2)) over each owned particle's neighbours
# --------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _pair(kid, h, pos, i, j):
    """``r_ij = r_j - r_i``, ``|r_ij|``, ``w_ij`` and ``F_ij = -W'(r)/r`` (so grad w_ij = F r_ij)."""
    rx = pos[j, 0] - pos[i, 0]
    rz = pos[j, 1] - pos[i, 1]
    r = np.sqrt(rx * rx + rz * rz)
    w, dw = w_dwdr(kid, r, h)
    f = -dw / r if r > _R_EPS * h else 0.0
    return rx, rz, r, w, f


@njit(cache=True)
def _interp_rows(kid, h, indptr, indices, diag, pos, vol, include_self, out):
    w0, unused = w_dwdr(kid, 0.0, h)
    for i in range(indptr.shape[0] - 1):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                out[p] = vol[i] * w0 if include_self else 0.0
            else:
                rx, rz, r, w, f = _pair(kid, h, pos, i, j)
                out[p] = vol[j] * w


@njit(cache=True)
def _pair_rows(kid, h, indptr, indices, diag, pos, vol, mode, out_a, out_b):
    """mode 0: gradient (6); 1: sum-form gradient (8); 2: Laplacian (7) into out_a."""
    sign = 1.0 if mode == 1 else -1.0
    for i in range(indptr.shape[0] - 1):
        sa = 0.0
        sb = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            if mode == 2:
                a = 2.0 * vol[j] * f
                b = 0.0
            else:
                a = vol[j] * f * rx
                b = vol[j] * f * rz
            out_a[p] = a
            out_b[p] = b
            sa += a
            sb += b
        out_a[diag[i]] = sign * sa
        out_b[diag[i]] = sign * sb


@njit(cache=True)
def _indicator_rows(kid, h, indptr, indices, diag, pos, vol, d, nd):
    w0, unused = w_dwdr(kid, 0.0, h)
    for i in range(indptr.shape[0] - 1):
        sd = 0.0
        sn = vol[i] * w0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            sd += vol[j] * f * r * r
            sn += vol[j] * w
        d[i] = sd
        nd[i] = sn


@njit(cache=True)
def _scan_rows(kid, h, indptr, indices, diag, pos, vol, fluid, rpos, s, alpha, cand, cmin, rnear,
               out):
    for i in range(indptr.shape[0] - 1):
        if not cand[i]:
            continue
        cx = 0.0
        cz = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            cx += vol[j] * f * rx        # grad_hat C = sum V grad w = sum V F r_ij
            cz += vol[j] * f * rz
        nx = -(cx + s[i] * cz)           # -grad C in real space (eq. 18): out of the fluid
        nz = -alpha[i] * cz
        nn = np.sqrt(nx * nx + nz * nz)
        if not nn > 0.0:
            out[i] = True
            continue
        nx /= nn
        nz /= nn
        covered = False
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i or not fluid[j]:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            if r >= rnear:
                continue
            ex = rpos[j, 0] - rpos[i, 0]
            ez = rpos[j, 1] - rpos[i, 1]
            er = np.sqrt(ex * ex + ez * ez)
            if er > 0.0 and ex * nx + ez * nz > cmin * er:
                covered = True
                break
        out[i] = not covered


@njit(cache=True)
def _grad1_rows(kid, h, indptr, indices, diag, pos, vol, mpos, mmap, det_min, min_nb, force,
                out_x, out_z, L, fb):
    for i in range(indptr.shape[0] - 1):
        b00 = 0.0
        b01 = 0.0
        b10 = 0.0
        b11 = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            gx = vol[j] * f * rx
            gz = vol[j] * f * rz
            # moment displacement d_ij (= r_hat_ij for analysis moments)
            mx = mpos[j, 0] - mpos[i, 0]
            mz = mmap[i, 0] * mx + mmap[i, 1] * (mpos[j, 1] - mpos[i, 1])
            b00 += gx * mx
            b01 += gx * mz
            b10 += gz * mx
            b11 += gz * mz
        det = b00 * b11 - b01 * b10
        nnb = indptr[i + 1] - indptr[i] - 1
        if force[i] or nnb < min_nb or not det >= det_min:
            fb[i] = True
            l00, l01, l10, l11 = 1.0, 0.0, 0.0, 1.0
        else:
            fb[i] = False
            l00, l01, l10, l11 = b11 / det, -b01 / det, -b10 / det, b00 / det
        L[i, 0, 0] = l00
        L[i, 0, 1] = l01
        L[i, 1, 0] = l10
        L[i, 1, 1] = l11
        sx = 0.0
        sz = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            gx = vol[j] * f * rx
            gz = vol[j] * f * rz
            ax = l00 * gx + l01 * gz
            az = l10 * gx + l11 * gz
            out_x[p] = ax
            out_z[p] = az
            sx += ax
            sz += az
        out_x[diag[i]] = -sx
        out_z[diag[i]] = -sz


@njit(cache=True, inline="always")
def _er_row(kid, h, indptr, indices, diag, pos, vol, i, out_xx, out_zz, out_xz):
    sxx = 0.0
    szz = 0.0
    sxz = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        if j == i:
            continue
        rx, rz, r, w, f = _pair(kid, h, pos, i, j)
        if f == 0.0:
            out_xx[p] = 0.0
            out_zz[p] = 0.0
            out_xz[p] = 0.0
            continue
        ex = rx / r
        ez = rz / r
        vf = vol[j] * f
        a = vf * (4.0 * ex * ex - 1.0)
        b = vf * (4.0 * ez * ez - 1.0)
        c = vf * 4.0 * ex * ez
        out_xx[p] = a
        out_zz[p] = b
        out_xz[p] = c
        sxx += a
        szz += b
        sxz += c
    out_xx[diag[i]] = -sxx
    out_zz[diag[i]] = -szz
    out_xz[diag[i]] = -sxz


@njit(cache=True)
def _er_rows(kid, h, indptr, indices, diag, pos, vol, out_xx, out_zz, out_xz):
    for i in range(indptr.shape[0] - 1):
        _er_row(kid, h, indptr, indices, diag, pos, vol, i, out_xx, out_zz, out_xz)


@njit(cache=True)
def _sph2_rows(kid, h, indptr, indices, diag, pos, vol, mpos, mmap, L, force, cond_max, min_nb,
               out_xx, out_zz, out_xz, cond, fb):
    M = np.empty((3, 3))
    Mi = np.empty((3, 3))
    Q = np.empty((3, 2))
    nmax = 0
    for i in range(indptr.shape[0] - 1):
        nmax = max(nmax, indptr[i + 1] - indptr[i])
    # per-row scratch: r_ij, corrected kernel gradient Lgrad w_ij, kappa_ij (one kernel call/pair)
    RX = np.empty(nmax)
    RZ = np.empty(nmax)
    TX = np.empty(nmax)
    TZ = np.empty(nmax)
    KA = np.empty(nmax)
    for i in range(indptr.shape[0] - 1):
        l00 = L[i, 0, 0]
        l01 = L[i, 0, 1]
        l10 = L[i, 1, 0]
        l11 = L[i, 1, 1]
        a0 = indptr[i]
        # moments  m_ab = sum_k V_k a_ik b_ik Lgrad w_ik   (eq. 14), ab in {xx, zz, xz}
        mxx0 = mxx1 = mzz0 = mzz1 = mxz0 = mxz1 = 0.0
        for p in range(a0, indptr[i + 1]):
            j = indices[p]
            k = p - a0
            if j == i:
                KA[k] = 0.0
                continue
            rx, rz, r, w, f = _pair(kid, h, pos, i, j)
            gx = f * rx
            gz = f * rz
            tx = l00 * gx + l01 * gz
            tz = l10 * gx + l11 * gz
            # Taylor moments with the displacement d_ij (= r_hat_ij for analysis moments);
            # kappa keeps the analysis distance, so constant alpha gives the analysis operator
            rx = mpos[j, 0] - mpos[i, 0]
            rz = mmap[i, 0] * rx + mmap[i, 1] * (mpos[j, 1] - mpos[i, 1])
            RX[k] = rx
            RZ[k] = rz
            TX[k] = tx
            TZ[k] = tz
            r2 = r * r
            KA[k] = (rx * tx + rz * tz) / (r2 * r2) if f != 0.0 else 0.0
            tx *= vol[j]
            tz *= vol[j]
            mxx0 += rx * rx * tx
            mxx1 += rx * rx * tz
            mzz0 += rz * rz * tx
            mzz1 += rz * rz * tz
            mxz0 += rx * rz * tx
            mxz1 += rx * rz * tz
        # M_i = sum_j V_j kappa q p^T (eq. 12),  Q_i = sum_j V_j kappa q r^T
        M[:, :] = 0.0
        Q[:, :] = 0.0
        for p in range(a0, indptr[i + 1]):
            k = p - a0
            if KA[k] == 0.0:
                continue
            rx = RX[k]
            rz = RZ[k]
            vk = vol[indices[p]] * KA[k]
            q0 = rx * rx
            q1 = rz * rz
            q2 = rx * rz
            p0 = q0 - (rx * mxx0 + rz * mxx1)
            p1 = q1 - (rx * mzz0 + rz * mzz1)
            p2 = q2 - (rx * mxz0 + rz * mxz1)
            M[0, 0] += vk * q0 * p0
            M[0, 1] += vk * q0 * p1
            M[0, 2] += vk * q0 * p2
            M[1, 0] += vk * q1 * p0
            M[1, 1] += vk * q1 * p1
            M[1, 2] += vk * q1 * p2
            M[2, 0] += vk * q2 * p0
            M[2, 1] += vk * q2 * p1
            M[2, 2] += vk * q2 * p2
            Q[0, 0] += vk * q0 * rx
            Q[0, 1] += vk * q0 * rz
            Q[1, 0] += vk * q1 * rx
            Q[1, 1] += vk * q1 * rz
            Q[2, 0] += vk * q2 * rx
            Q[2, 1] += vk * q2 * rz
        c = _inv3_cond(M, Mi)
        cond[i] = c
        nnb = indptr[i + 1] - a0 - 1
        if force[i] or nnb < min_nb or not c <= cond_max:
            fb[i] = True
            _er_row(kid, h, indptr, indices, diag, pos, vol, i, out_xx, out_zz, out_xz)
            continue
        fb[i] = False
        # c_ij = 2 M^-1 V_j (kappa q - Q Lgrad w)   (linear form of eq. 11); b = [xx, zz, 2xz]
        sxx = 0.0
        szz = 0.0
        sxz = 0.0
        for p in range(a0, indptr[i + 1]):
            k = p - a0
            if KA[k] == 0.0:
                out_xx[p] = 0.0
                out_zz[p] = 0.0
                out_xz[p] = 0.0
                continue
            rx = RX[k]
            rz = RZ[k]
            tx = TX[k]
            tz = TZ[k]
            kap = KA[k]
            y0 = kap * rx * rx - (Q[0, 0] * tx + Q[0, 1] * tz)
            y1 = kap * rz * rz - (Q[1, 0] * tx + Q[1, 1] * tz)
            y2 = kap * rx * rz - (Q[2, 0] * tx + Q[2, 1] * tz)
            s = 2.0 * vol[indices[p]]
            a = s * (Mi[0, 0] * y0 + Mi[0, 1] * y1 + Mi[0, 2] * y2)
            b = s * (Mi[1, 0] * y0 + Mi[1, 1] * y1 + Mi[1, 2] * y2)
            d = 0.5 * s * (Mi[2, 0] * y0 + Mi[2, 1] * y1 + Mi[2, 2] * y2)
            out_xx[p] = a
            out_zz[p] = b
            out_xz[p] = d
            sxx += a
            szz += b
            sxz += d
        out_xx[diag[i]] = -sxx
        out_zz[diag[i]] = -szz
        out_xz[diag[i]] = -sxz


@njit(cache=True)
def _inv3_cond(M, Mi):
    """Inverse of a 3x3 matrix by cofactors into ``Mi``; returns ``cond_1(M)`` (inf if singular)."""
    c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    c01 = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    c02 = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    det = M[0, 0] * c00 + M[0, 1] * c01 + M[0, 2] * c02
    n1 = 0.0
    for k in range(3):
        n1 = max(n1, abs(M[0, k]) + abs(M[1, k]) + abs(M[2, k]))
    if not (abs(det) > 1e-300 and np.isfinite(det)) or n1 == 0.0:
        return np.inf
    inv = 1.0 / det
    Mi[0, 0] = c00 * inv
    Mi[1, 0] = c01 * inv
    Mi[2, 0] = c02 * inv
    Mi[0, 1] = (M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]) * inv
    Mi[1, 1] = (M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]) * inv
    Mi[2, 1] = (M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]) * inv
    Mi[0, 2] = (M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]) * inv
    Mi[1, 2] = (M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]) * inv
    Mi[2, 2] = (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]) * inv
    m1 = 0.0
    for k in range(3):
        m1 = max(m1, abs(Mi[0, k]) + abs(Mi[1, k]) + abs(Mi[2, k]))
    c = n1 * m1
    return c if np.isfinite(c) else np.inf
