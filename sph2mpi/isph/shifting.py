"""Optimised particle shifting, OPS (Khayyer, Gotoh & Shimizu 2017; METHOD.md §7.1, a
reconstruction from Lind et al. 2012, Skillen et al. 2013 and the DualSPHysics+ implementation).

All in analysis space::

    grad C_i = sum_j V_j [1 + R (w_ij / W(dx))^n] grad w_ij              (tensile-corrected)
    n_i      = -gC_i / |gC_i|,  gC = <grad C>^(1),  C_i = sum_j V_j w_ij   (outward normal)
    inner:                      dr_i = -D_i grad C_i
    free surface and vicinity:  dr_i = -D_i (I - n_i n_i^T) grad C_i      (tangential only)
    splash, and surface corners (a surface neighbour's normal more than 30 deg off): dr_i = 0
    D_i = A h |v_hat_i| dt;  |dr_i| <= max_shift * dx

Vicinity: non-surface particles within ``r_c - dx/2`` of a surface particle.

Optionally the velocity is carried to the shifted position by a first-order Taylor expansion,
``v_i += (dr_i . grad_hat) v_i`` (METHOD.md §7.1, last line; Xu et al. 2009, Lind et al. 2012).
"""

from functools import cached_property

import numpy as np
from numba import njit

from sph2mpi.core.kernels import w_dwdr
from sph2mpi.core.operator_rows import pair
from sph2mpi.core.operators import corrected_gradient, gradient1, interpolation
from sph2mpi.core.particles import padded

_COS30 = np.cos(np.pi / 6.0)


class Shifting:
    """OPS at the advected positions (its own neighbour list: the particles moved) in three
    passes over the pairs: :meth:`concentration` (with, in the same pass, the tensile-corrected
    ``grad C_i`` and the vicinity flags of the shift), :meth:`normals` (the corrected gradient of
    ``C``, whose ghost values it needs) and :meth:`shift` (which walks the pairs only of surface
    particles: their corner test needs the neighbours' normals). The stencil ``st``; its
    corrected gradient ``grad1`` and interpolation ``interp`` (self excluded) as matrices are built
    only if asked for (the velocity correction)."""

    def __init__(self, st, surface, dx, cfg):
        """``surface``: (n_total,) free-surface mask (ghosts included); ``cfg``: the case's
        ``stabilisation.ops``."""
        self.st, self.dx, self.cfg = st, float(dx), cfg
        self.surface = np.ascontiguousarray(surface, dtype=np.bool_)
        self._tensile = None

    @cached_property
    def grad1(self):
        return gradient1(self.st)

    @cached_property
    def interp(self):
        return interpolation(self.st, include_self=False)

    def concentration(self):
        """``C_i = sum_{j != i} V_j w_ij`` of the owned rows, padded with zero ghost rows; keeps the
        tensile-corrected gradient and the vicinity flags for :meth:`shift`."""
        st, nl, cfg = self.st, self.st.nl, self.cfg
        conc = np.zeros(nl.n_total)
        grad = np.empty((nl.n_owned, 2))
        near = np.empty(nl.n_owned, dtype=np.bool_)
        w_dx, unused = w_dwdr(st.kernel.kid, self.dx, st.h)
        _tensile_rows(st.kernel.kid, st.h, nl.indptr, nl.indices, st.pos, st.vol, self.surface,
                      float(cfg.R), int(cfg.n), w_dx,
                      st.kernel.support_radius(st.h) - 0.5 * self.dx, conc, grad, near)
        self._tensile = grad, near
        return conc

    def normals(self, conc):
        """Outward normals of the owned rows (``conc`` refreshed on the ghosts), padded:
        :func:`outward` of :func:`~sph2mpi.core.operators.corrected_gradient` of ``conc``."""
        return padded(outward(corrected_gradient(self.st, conc)), self.st.nl.n_total)

    def shift(self, normal, splash, fluid, speed_hat, dt):
        """The analysis shift of the owned rows, :func:`ops_shift`'s (after :meth:`concentration`)."""
        if self._tensile is None:
            raise RuntimeError("Shifting.shift needs Shifting.concentration first")
        st, cfg = self.st, self.cfg
        out = np.zeros((st.nl.n_owned, 2))
        _shift_rows(st.nl.indptr, st.nl.indices, st.pos, self.surface,
                    np.ascontiguousarray(splash, dtype=np.bool_),
                    np.ascontiguousarray(fluid, dtype=np.bool_), np.ascontiguousarray(normal),
                    np.ascontiguousarray(speed_hat, dtype=float), float(cfg.A) * st.h * dt,
                    *self._tensile, cfg.max_shift * self.dx, out)
        return out

    def apply(self, P, shift, fluid, transform):
        """Move the owned fluid rows (``fluid``: owned rows) by the analysis ``shift``."""
        n = P.n_owned
        pos_hat = self.st.pos
        xh = pos_hat[:n, 0] + shift[:, 0]
        zh = pos_hat[:n, 1] + shift[:, 1]
        P.x[:n, 0] = np.where(fluid, xh, P.x[:n, 0])
        P.x[:n, 1] = np.where(fluid, transform.to_real(xh, zh), P.x[:n, 1])


def taylor_velocity(grad1, v, shift):
    """``v_i + (dr_i . grad_hat) v_i`` for the owned rows (METHOD.md §7.1): the velocity at the
    shifted position to first order, with ``grad1`` the corrected analysis-space gradient
    (eq. 10, exact for linear fields) of the stencil the shift was computed on.

    ``v`` is ``(n_total, 2)`` (owned + ghosts; each component a field of the analysis positions),
    ``shift`` the ``(n_owned, 2)`` analysis-space shift. Rows with a zero shift are unchanged.
    """
    n = shift.shape[0]
    out = np.array(v[:n], dtype=float)
    for k in range(2):
        d = grad1.apply(np.ascontiguousarray(v[:, k]))
        out[:, k] += shift[:, 0] * d[:, 0] + shift[:, 1] * d[:, 1]
    return out


def outward(gC):
    """Outward unit normals ``n_i = -gC_i / |gC_i|`` (METHOD.md §7.1, DualSPHysics+ form) from
    the corrected gradient of the concentration; zero where ``gC`` vanishes."""
    norm = np.linalg.norm(gC, axis=1)
    return np.where(norm[:, None] > 0, -gC / np.where(norm > 0, norm, 1.0)[:, None], 0.0)


def ops_shift(st, normal, surface, splash, movable, speed_hat, dt, dx, cfg):
    """Analysis-space shift ``(n_owned, 2)`` of METHOD.md §7.1 for the owned rows
    (:class:`Shifting`'s first and last passes; ``normal`` made beforehand).

    Parameters
    ----------
    st : stencil at the current positions.
    normal : (n_total, 2) outward normals (:meth:`Shifting.normals`, ghosts included).
    surface, splash, movable : (n_total,) bool masks (free surface, splash, fluid).
    speed_hat : (n_owned,) analysis-space speed |v_hat|; dt, dx : step and spacing.
    cfg : ``stabilisation.ops``: ``A`` (D = A h |v_hat| dt), the tensile term ``R (w/W(dx))^n``
        and ``max_shift``, the limiter in units of dx.
    """
    ops = Shifting(st, surface, dx, cfg)
    ops.concentration()
    return ops.shift(normal, splash, movable, speed_hat, dt)


@njit(cache=True, inline="always")
def _ipow(x, n):
    """``x ** n`` for an integer ``n >= 1``: by two squarings for the usual n = 4, else by
    repeated squaring (libm's ``pow`` costs more than the rest of the tensile pair term)."""
    if n == 4:
        x2 = x * x
        return x2 * x2
    out = 1.0
    while n > 0:
        if n & 1:
            out *= x
        x *= x
        n >>= 1
    return out


@njit(cache=True)
def _tensile_rows(kid, h, indptr, indices, pos, vol, surface, R, npow, w_dx, vicinity, conc,
                  grad, near):
    """Per owned row i: ``C_i`` (the interpolation of 1, self excluded), the tensile-corrected
    ``grad C_i = sum_j V_j [1 + R (w_ij / W(dx))^n] grad w_ij`` and whether a surface particle
    lies within ``vicinity``: one pass (coincident particles, whose direction is undefined, add
    to C only)."""
    iw_dx = 1.0 / w_dx
    for i in range(indptr.shape[0] - 1):
        c = 0.0
        gx = 0.0
        gz = 0.0
        nearby = False
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
            c += vol[j] * w
            f *= vol[j] * (1.0 + R * _ipow(w * iw_dx, npow))
            gx += f * rx
            gz += f * rz
            nearby |= surface[j] & (r < vicinity) & (f != 0.0)
        conc[i] = c
        grad[i, 0] = gx
        grad[i, 1] = gz
        near[i] = nearby


@njit(cache=True)
def _shift_rows(indptr, indices, pos, surface, splash, movable, normal, speed, coef, grad, near,
                limit, out):
    """``dr_i = -D_i grad C_i`` (tangential on and near the surface, zero at splash and surface
    corners, limited to ``limit``) from :func:`_tensile_rows`' gradient and flags; only surface
    rows walk their pairs (the corner test)."""
    for i in range(indptr.shape[0] - 1):
        if not movable[i] or splash[i]:
            continue
        if surface[i]:
            corner = False
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if j == i or not surface[j]:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                rz = pos[j, 1] - pos[i, 1]
                if rx * rx + rz * rz <= 0.0:
                    continue
                if normal[i, 0] * normal[j, 0] + normal[i, 1] * normal[j, 1] < _COS30:
                    corner = True
                    break
            if corner:
                continue
        d = coef * speed[i]
        sx = -d * grad[i, 0]
        sz = -d * grad[i, 1]
        if surface[i] or near[i]:
            nx = normal[i, 0]
            nz = normal[i, 1]
            dot = sx * nx + sz * nz
            sx -= dot * nx
            sz -= dot * nz
        mag = np.sqrt(sx * sx + sz * sz)
        if mag > limit:
            sx *= limit / mag
            sz *= limit / mag
        out[i, 0] = sx
        out[i, 1] = sz
