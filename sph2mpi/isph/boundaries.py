"""Wall dummies (METHOD.md §5 steps 3-8, §6.1): Shepard copies of the fluid onto the dummy rows.

``domain.wall_source`` takes one of :data:`WALL_SOURCES`.
"""

import numpy as np
from numba import njit

#: the dummies' velocity in the PPE source: the Shepard copy of ``v*`` (METHOD.md §5 step 6), or
#: that copy with the wall-normal part of ``v^N`` mirrored (:func:`wall_normal_mirror`)
WALL_SOURCES = ("copy", "impermeable")

def wall_normal_mirror(T, x, z, pos_hat, v_wall, walls, x_min, x_max):
    """Velocity added to the dummies' copied ``v*`` by ``domain.wall_source: impermeable``: minus
    twice the wall-normal component of the Shepard-copied flow velocity ``v_wall`` (METHOD.md §5
    step 6 with the normal part of ``v^N`` mirrored; §3.3 ``v_hat = (u, s u + alpha w)``).

    The normal is that of the analysis wall the dummy lies behind: ``u_hat`` for ``x < x_min`` or
    ``x > x_max`` (side columns), ``w_hat`` for ``z_hat < 0`` (bed rows), both in the corners.
    Returns real components ``(n, 2)``; zero on rows not in ``walls``.
    """
    uh, wh = T.velocity_to_analysis(x, z, v_wall[:, 0], v_wall[:, 1])
    side = walls & ((pos_hat[:, 0] < x_min) | (pos_hat[:, 0] > x_max))
    bed = walls & (pos_hat[:, 1] < 0.0)
    du, dw = T.velocity_to_real(x, z, np.where(side, -2.0 * uh, 0.0), np.where(bed, -2.0 * wh, 0.0))
    return np.column_stack((du, dw))


def shepard_scale(interp, fluid_cols, wall_rows):
    """The Shepard weights ``w_wf = V_f w_wf / sum_f V_f w_wf`` of wall rows over fluid columns
    (METHOD.md §5 step 3; volume-weighted) as one factor per row: ``w_wf = scale_w * interp_wf``
    on fluid columns, with ``scale = 1 / sum_f V_f w_wf`` on wall rows with fluid in reach and 0
    elsewhere. The interpolation ``interp`` holds the pairs' weights, so no matrix of its size is
    stored (:class:`Dummies` applies the weights over the wall rows only)."""
    scale = np.empty(interp.shape[0])
    _shepard_scale_rows(interp.indptr, interp.indices, interp.data,
                        np.ascontiguousarray(fluid_cols, dtype=np.bool_),
                        np.ascontiguousarray(wall_rows, dtype=np.bool_), scale)
    return scale


@njit(cache=True)
def _shepard_scale_rows(indptr, indices, interp, fluid_cols, wall_rows, out):
    """Row by row: one over the sum of the fluid columns' weights on wall rows, 0 on the other
    rows and where no fluid is in reach. tests/test_isph.py checks it against numpy."""
    for i in range(indptr.shape[0] - 1):
        if not wall_rows[i]:
            out[i] = 0.0
            continue
        total = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            total += interp[p] if fluid_cols[indices[p]] else 0.0
        out[i] = 1.0 / total if total > 0 else 0.0


@njit(cache=True)
def _shepard_apply(indptr, indices, interp, fluid_cols, scale, rows, f, out):
    """``out[i] = sum_f (scale_i interp_if) f_f`` over the fluid columns for the listed rows
    (``f`` and ``out`` 2D: one column per component), summed in column order as a CSR product."""
    for i in rows:
        s = scale[i]
        for k in range(f.shape[1]):
            acc = 0.0
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if fluid_cols[j]:
                    acc += (interp[p] * s) * f[j, k]
            out[i, k] = acc


class Dummies:
    """The wall/dummy rows of one step and their Shepard weights over the fluid (METHOD.md §5
    steps 3, 6, 8): ``interp`` is the step's interpolation matrix ``V_j w_ij``; the weights are
    its fluid columns scaled per row (:func:`shepard_scale`)."""

    def __init__(self, interp, fluid):
        n = interp.shape[0]
        self.n = n
        self.interp = interp
        self.fluid = np.ascontiguousarray(fluid, dtype=np.bool_)   # (n_total,) fluid columns
        self.rows = ~self.fluid[:n]                                  # (n_owned,) dummy rows
        self.scale = shepard_scale(interp, self.fluid, self.rows)
        self._reached = np.flatnonzero(self.scale > 0)

    def apply(self, f):
        """``sum_f w_wf f_f`` at the dummy rows with fluid in reach, zero rows elsewhere; ``f``
        (n_total,) or (n_total, k)."""
        f = np.asarray(f, dtype=float)
        f2 = np.ascontiguousarray(f.reshape(f.shape[0], -1))
        out = np.zeros((self.n, f2.shape[1]))
        m = self.interp
        _shepard_apply(m.indptr, m.indices, m.data, self.fluid, self.scale, self._reached, f2, out)
        return out.reshape((self.n,) + f.shape[1:])

    def copy(self, v):
        """The Shepard copy ``sum_f w_wf v_f`` at the dummy rows (zero rows elsewhere)."""
        return self.apply(v)

    def no_slip(self, v, copied=None):
        """``v`` with the dummies carrying ``-sum_f w_wf v_f`` (no-slip, METHOD.md §5 steps 3-4;
        the mirrored velocity of XSPH ``walls: mirror``); ``copied`` is :meth:`copy` of ``v``."""
        copied = self.copy(v) if copied is None else copied
        out = v.copy()
        out[:self.n][self.rows] = -copied[self.rows]
        return out

    def extended(self, v):
        """``v`` with the dummies carrying its Shepard copy (zero normal gradient); needs ``v``
        refreshed on the fluid ghosts."""
        out = v.copy()
        out[:self.n][self.rows] = self.copy(v)[self.rows]
        return out

    def source(self, vstar, v_copy, wall_source, transform, real_pos, pos_hat, x_min, x_max):
        """``v*`` with the dummies carrying their PPE-source velocity (METHOD.md §5 step 6):
        :meth:`extended` ``v*``; ``impermeable`` adds :func:`wall_normal_mirror` of the copied
        ``v^N`` (``v_copy``)."""
        n = self.n
        out = self.extended(vstar)
        if wall_source == "impermeable":
            x, z = real_pos[:n, 0], real_pos[:n, 1]
            out[:n] += wall_normal_mirror(transform, x, z, pos_hat[:n], v_copy, self.rows,
                                          x_min, x_max)
        return out

    def fluid_rows(self):
        """Dummy rows with fluid within reach (their weights sum to one): the PPE's wall rows."""
        return self.scale > 0
