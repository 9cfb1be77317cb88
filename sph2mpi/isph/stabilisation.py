"""Dynamic stabilisation, DS (Tsuruta, Khayyer & Gotoh 2013; METHOD.md §7.2, a reconstruction).

A momentum-conserving pairwise repulsion that restores a minimum pair distance ``d_DS`` within one
step, in analysis space::

    for every pair with |r_ij| < d_DS (e_ij = r_ij / |r_ij|, from i to j):
        dv_hat_i += -(m_j / (m_i + m_j)) (d_DS - |r_ij|) / dt  e_ij

A wall/dummy partner is immovable (factor 1); equal fluid masses give 1/2. Only fluid rows move.
"""

import numpy as np
from numba import njit


def ds_velocity(st, mass, movable, d_ds, dt):
    """Analysis-space velocity correction ``(n_owned, 2)`` of METHOD.md §7.2.

    Parameters
    ----------
    st : analysis-space stencil (positions, neighbour list).
    mass : (n_total,) particle masses; movable : (n_total,) bool (fluid).
    d_ds : minimum distance (analysis space, absolute); dt : time step.
    """
    out = np.zeros((st.nl.n_owned, 2))
    _ds_rows(st.nl.indptr, st.nl.indices, st.pos, np.ascontiguousarray(mass, dtype=float),
             np.ascontiguousarray(movable, dtype=np.bool_), float(d_ds), float(dt), out)
    return out


@njit(cache=True)
def _ds_rows(indptr, indices, pos, mass, movable, d_ds, dt, out):
    for i in range(indptr.shape[0] - 1):
        if not movable[i]:
            continue
        ax = 0.0
        az = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx = pos[j, 0] - pos[i, 0]
            rz = pos[j, 1] - pos[i, 1]
            r = np.sqrt(rx * rx + rz * rz)
            if r >= d_ds or r <= 0.0:
                continue
            share = mass[j] / (mass[i] + mass[j]) if movable[j] else 1.0
            f = share * (d_ds - r) / (dt * r)
            ax -= f * rx
            az -= f * rz
        out[i, 0] = ax
        out[i, 1] = az


#: what XSPH smooths (METHOD.md §7.3): the stored velocity, or only the advection velocity
XSPH_TARGETS = ("velocity", "advection")
#: what the dummies contribute to XSPH: nothing, or the mirrored (no-slip) fluid velocity
XSPH_WALLS = ("none", "mirror")
