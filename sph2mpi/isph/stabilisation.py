"""Velocity stabilisation after the correction: DS (METHOD.md §5 step 11, §7.2) and XSPH (§5
step 12, §7.3).

Dynamic stabilisation, DS (Tsuruta, Khayyer & Gotoh 2013; METHOD.md §7.2, a reconstruction).

A momentum-conserving pairwise repulsion that restores a minimum pair distance ``d_DS`` within one
step, in analysis space::

    for every pair with |r_ij| < d_ij (e_ij = r_ij / |r_ij|, from i to j):
        dv_hat_i += -(m_j / (m_i + m_j)) (d_ij - |r_ij|) / dt  e_ij

A wall/dummy partner is immovable (factor 1); equal fluid masses give 1/2. Only fluid rows move.

``walls: plane`` (our choice) replaces the dummy partners by the wall lines they stand for: a fluid
particle nearer to the analysis bed ``z_hat = 0`` (or a side wall) than ``c_i = (d_i + d_DS) / 2 -
dx / 2`` (the pair distance to a dummy of the first row, which stands dx / 2 behind the wall) is
pushed back to ``c_i`` along the wall's normal within one step::

    dw_hat_i += (c_i - z_hat_i) / dt   for z_hat_i < c_i     (side walls alike in u_hat)

A particle right above a dummy feels the same push as with ``walls: pair``; the pair direction,
though, tilts whenever a particle sliding over the dummy lattice comes nearer than ``d_ij`` to the
dummy ahead of it, a ratchet that acts as bed friction (measured: a two-row film sliding at 1 m/s
over a flat bed loses 46 % of its momentum in 1 s with ``pair``; docs/validation.md).
The pair distance ``d_ij = (d_i + d_j) / 2`` (our choice) averages the particles' own minimum
distances ``d_i = d_DS l_i / dx`` with ``l_i = min(sqrt(V_hat_i), dx)`` the analysis size: on a
full lattice ``d_ij = d_DS``; the thinner cells the column-fitted layout gives one- to three-row
columns (a shore, a film; :mod:`sph2mpi.scene.layout`) get the distance of their own size, where
the uniform ``d_DS`` pushed their rows apart at 0.9 m/s in the first step (a still 1:19.85 beach,
dx = 1 cm, measured).
The analysis correction is mapped back to real velocities by ``v = J^-T v_hat`` (§3.3).

``stretch: column`` (our choice; sigma maps): a long wave stretches every water column by
``lambda = (D + eta) / D`` and, the water being incompressible, closes its columns up to ``1 /
lambda`` of their width (under a crest) or opens them (under a trough); a fixed ``d_DS`` then holds
the crest's columns apart (docs/validation.md, "What flattens sigma's crest"). With the stretch the
pair distance is measured in the metric of that lattice::

    r_M = sqrt((lambda_ij r_x)^2 + (r_z / lambda_ij)^2),   lambda_ij = (lambda_i + lambda_j) / 2

and DS acts where ``r_M < d_ij``, restoring along ``e_ij`` the real distance ``d_ij |r| / r_M`` at
which ``r_M`` reaches ``d_ij`` (momentum-conserving as before: ``lambda_ij`` is symmetric). Each
particle's ``lambda`` is its column's: in each ``dx``-wide bin (aligned with ``x_min``) the
highest fluid particle, at ``z_hat_top`` with the analysis height ``c = V_hat / dx`` it has in
still water, gives ``lambda = z_hat_top / (Z - c / 2)``, ``Z`` the still level's analysis height
(``H_hat`` where the map is exact, ``alpha D`` where it is blended: a stretched column holds every
cell ``lambda`` times as tall). A particle takes the largest of its bin's and the two beside it
(linear between bin centres, empty bins bridged), clipped to ``[1 / 1.5, 1.5]``; 1 where ``Z <
2 dx`` (thinner water, a shore, dry land) and within 2 dx of a side wall (there the stretched
metric let the surface row beside the upwave wall pair up: 0.25 m/s at the wall column by
t = 4 s against 0.09 with the plain DS; sigma_solitary_wave, N = 12, dx = 2 cm). Still water
has ``lambda = 1`` (the plain DS); ``none`` leaves the plain metric everywhere. The neighbouring
bins matter: a column leaning across a bin edge leaves a bin with only its lower particles, and
the one bin's maximum then read ``lambda`` a row too low (1 / 5.5 with N = 6), a dip that DS
turned into a column-wide fault within 0.5 s (bench/longwave_step.yaml's scene on a 1:20 slope,
measured).

XSPH (Monaghan 1989; METHOD.md §7.3): ``v_i <- v_i + eps sum_j V_j w_ij (v_j - v_i)`` over fluid
neighbours (``walls: none``) or over fluid and dummies carrying the mirrored no-slip velocity
(``walls: mirror``); ``target: velocity`` stores the smoothed velocity, ``advection`` only moves
the particles with it. The average is first-order wrong wherever the kernel is cut (a free
surface, a wall without mirrored dummies): ``sum_j V_j w_ij (v_j - v_i) = m1_i . grad v_i + O(h^2)``
with the first moment ``m1_i = sum_j V_j w_ij (x_j - x_i)`` of the particles present, so every
step pulls a surface particle's velocity towards that of the particles below it, a drag on any
wave. ``correction: linear`` (our choice) subtracts that term::

    v_i <- v_i + eps sum_j V_j w_ij (v_j - v_i - (x_j - x_i) . grad v_i)

with ``grad v`` the step's first-order real gradient (dummies carrying the Shepard copy), so a
linear field is not changed and XSPH acts on the curvature and on particle-scale noise only.
"""

import numpy as np
from numba import njit

#: what XSPH smooths (METHOD.md §7.3): the stored velocity, or only the advection velocity
XSPH_TARGETS = ("velocity", "advection")
#: what the dummies contribute to XSPH: nothing, or the mirrored (no-slip) fluid velocity
XSPH_WALLS = ("none", "mirror")
#: XSPH's average as it is, or without its first-moment term (exact for linear fields)
XSPH_CORRECTIONS = ("none", "linear")
#: what DS keeps a fluid particle from: each dummy (the pair direction), or the wall line
DS_WALLS = ("pair", "plane")
#: DS's metric: the plain analysis distance, or the one of the local column stretch (sigma)
DS_STRETCHES = ("none", "column")
#: the column stretch's clip: lambda in [1 / STRETCH_MAX, STRETCH_MAX]
STRETCH_MAX = 1.5
#: the columns beside a side wall (within this many dx) keep the plain metric
WALL_BAND = 2.0


def ds_distances(vol_hat, d_ds, dx):
    """Each particle's minimum distance ``d_i = d_DS min(sqrt(V_hat_i), dx) / dx`` (analysis
    space; exactly ``d_DS`` for ``V_hat >= dx^2``)."""
    small = vol_hat < dx * dx
    return np.where(small, d_ds * np.sqrt(np.where(small, vol_hat, 0.0)) / dx, d_ds)


def column_stretch(pos_hat, vol_hat, fluid, n_owned, sigma, x_min, dx, x_max=np.inf):
    """Each owned particle's column stretch ``lambda`` (module docstring, ``stretch: column``) as an
    array over all rows (ghost rows 1: refresh them). ``pos_hat``, ``vol_hat``: analysis positions
    and volumes, owned and ghost; ``sigma``: the :class:`sph2mpi.core.sigma.Sigma` map; ``x_min``,
    ``x_max``: the side walls (the columns within ``WALL_BAND`` dx of one keep 1)."""
    lam = np.ones(pos_hat.shape[0])
    idx = np.flatnonzero(fluid)
    if n_owned == 0 or idx.size == 0:
        return lam
    xf, zf = pos_hat[idx, 0], pos_hat[idx, 1]
    k = np.floor((xf - x_min) / dx).astype(np.int64)
    order = np.lexsort((zf, k))
    last = np.append(k[order][1:] != k[order][:-1], True)
    top = order[last]                                   # each bin's highest fluid particle
    kb = k[top]
    still = _still_height(sigma, x_min + (kb + 0.5) * dx)
    cell = vol_hat[idx[top]] / dx                       # its analysis height in still water
    k0 = int(kb.min())
    bins = np.full(int(kb.max()) - k0 + 3, -np.inf)     # a bin of padding each side
    bins[kb - k0 + 1] = np.where(still >= 2.0 * dx, zf[top] / (still - 0.5 * cell), 1.0)
    bins = np.maximum(np.maximum(bins[:-2], bins[1:-1]), bins[2:])   # the bin and both beside it
    filled = np.isfinite(bins)
    centres = x_min + (np.arange(bins.size) + k0 + 0.5) * dx
    x = pos_hat[:n_owned, 0]
    own = np.clip(np.interp(x, centres[filled], bins[filled]), 1.0 / STRETCH_MAX, STRETCH_MAX)
    walls = (x - x_min < WALL_BAND * dx) | (x_max - x < WALL_BAND * dx)
    lam[:n_owned] = np.where((_still_height(sigma, x) >= 2.0 * dx) & ~walls, own, 1.0)
    return lam


def _still_height(sigma, x):
    """Analysis height of the still level above the bed (``z_hat = 0``) at ``x``; negative on dry
    land."""
    x = np.asarray(x, dtype=float)
    return sigma.to_analysis(x, np.full(x.shape, sigma.eta0))


def ds_real_velocity(st, ops, P, fluid, transform, rho, d_ds, dx, dt, planes=None, stretch=None):
    """DS's correction as real velocities ``(n_owned, 2)`` (``d_ds`` absolute, analysis space, for
    a particle of analysis size dx: :func:`ds_distances`; masses ``rho V_hat / alpha``; ``fluid``:
    the movable rows, owned and ghost; ``planes``: ``(x_min, x_max)`` of the side walls for
    ``walls: plane`` (:func:`ds_wall_planes`), None for ``walls: pair``; ``stretch``: each row's
    column stretch (:func:`column_stretch`, refreshed), None for the plain metric)."""
    mass = rho * P.vol / transform.alpha(P.x[:, 0])
    d_i = ds_distances(P.vol, d_ds, dx)
    dvh = ds_velocity(st, mass, fluid, d_i, dt, wall_pairs=planes is None, stretch=stretch)
    if planes is not None:
        n = st.nl.n_owned
        dvh += ds_wall_planes(st.pos[:n], fluid[:n], 0.5 * (d_i[:n] + d_ds) - 0.5 * dx, *planes, dt)
    return np.column_stack((dvh[:, 0], (dvh[:, 1] - ops.s * dvh[:, 0]) / ops.alpha))


def ds_wall_planes(pos_hat, fluid, c, x_min, x_max, dt):
    """``walls: plane`` (module docstring): the analysis-space push ``(n, 2)`` keeping the ``fluid``
    rows at least ``c`` (per row) from the bed ``z_hat = 0`` and the side walls ``x_min``, ``x_max``."""
    gaps = (pos_hat[:, 1], pos_hat[:, 0] - x_min, x_max - pos_hat[:, 0])
    bed, left, right = (np.where(fluid & (g < c), (c - g) / dt, 0.0) for g in gaps)
    return np.column_stack((left - right, bed))


def xsph(interp, v, fluid, eps, mirrored=None, linear=None):
    """The XSPH-smoothed velocity of the owned rows (fluid rows only change).

    ``v``: (n_total, 2) velocity refreshed on the ghosts; ``mirrored``: ``v`` with the dummies
    carrying the mirrored velocity (``walls: mirror``, refreshed), or None (fluid neighbours only).
    ``linear``: None, or ``(x, grad_u, grad_w)`` for ``correction: linear`` (module docstring):
    the real positions ``(n_total, 2)`` and the owned rows' real velocity gradients
    ``(n_owned, 2)`` each.
    """
    n = interp.shape[0]
    if mirrored is not None:
        others = mirrored
        present = np.ones(interp.shape[1])
        wsum = np.asarray(interp.sum(axis=1)).ravel()
    else:
        others = np.where(fluid[:, None], v, 0.0)
        present = fluid.astype(float)
        wsum = interp @ present
    smooth = np.column_stack((interp @ others[:, 0] - wsum * v[:n, 0],
                              interp @ others[:, 1] - wsum * v[:n, 1]))
    if linear is not None:
        x, grad_u, grad_w = linear
        m1 = np.column_stack((interp @ (present * x[:, 0]) - wsum * x[:n, 0],
                              interp @ (present * x[:, 1]) - wsum * x[:n, 1]))
        smooth -= np.column_stack((np.sum(m1 * grad_u, axis=1), np.sum(m1 * grad_w, axis=1)))
    out = v[:n].copy()
    fo = fluid[:n]
    out[fo] += eps * smooth[fo]
    return out


def ds_velocity(st, mass, movable, d_min, dt, wall_pairs=True, stretch=None):
    """Analysis-space velocity correction ``(n_owned, 2)`` of METHOD.md §7.2.

    Parameters
    ----------
    st : analysis-space stencil (positions, neighbour list).
    mass : (n_total,) particle masses; movable : (n_total,) bool (fluid).
    d_min : (n_total,) minimum distances d_i (analysis space, absolute; a pair's is the mean),
        or one number for all; dt : time step.
    wall_pairs : False leaves the immovable partners out (``walls: plane``).
    stretch : (n_total,) column stretches ``lambda`` (``stretch: column``), or None (plain metric).
    """
    out = np.zeros((st.nl.n_owned, 2))
    d_min = np.ascontiguousarray(np.broadcast_to(np.asarray(d_min, dtype=float), mass.shape))
    lam = np.ones(1) if stretch is None else np.ascontiguousarray(stretch, dtype=float)
    _ds_rows(st.nl.indptr, st.nl.indices, st.pos, np.ascontiguousarray(mass, dtype=float),
             np.ascontiguousarray(movable, dtype=np.bool_), d_min, float(dt), bool(wall_pairs),
             stretch is not None, lam, out)
    return out


@njit(cache=True)
def _ds_rows(indptr, indices, pos, mass, movable, d_min, dt, wall_pairs, stretched, lam, out):
    for i in range(indptr.shape[0] - 1):
        if not movable[i]:
            continue
        ax = 0.0
        az = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i or not (wall_pairs or movable[j]):
                continue
            rx = pos[j, 0] - pos[i, 0]
            rz = pos[j, 1] - pos[i, 1]
            r = np.sqrt(rx * rx + rz * rz)
            d_ij = 0.5 * (d_min[i] + d_min[j])
            if stretched and r > 0.0:          # the distance at which r_M reaches d_ij
                l_ij = 0.5 * (lam[i] + lam[j])
                r_m = np.sqrt((l_ij * rx) ** 2 + (rz / l_ij) ** 2)
                d_ij = d_ij * r / r_m
            if r >= d_ij or r <= 0.0:
                continue
            share = mass[j] / (mass[i] + mass[j]) if movable[j] else 1.0
            f = share * (d_ij - r) / (dt * r)
            ax -= f * rx
            az -= f * rz
        out[i, 0] = ax
        out[i, 1] = az

