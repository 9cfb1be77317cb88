"""Adaptive particle resolution in analysis space (issue 19; our choice): particles split and merge
so that their analysis volume stays near dx^2 as they carry a constant real mass to where alpha
differs (METHOD.md §8 item 2 (b): ``V_hat = alpha(x) V``).

A fluid particle whose analysis volume exceeds ``split_above dx^2`` splits into two children,
each with half its real volume (mass), its velocity and pressure, at ``+- V_hat / (4 dx)`` from
it: a quarter of its cell's analysis height ``V_hat / dx`` above and below, along z_hat or tilted
from it by 30 or 60 degrees, whichever leaves the children the most room, ``|c - x_j| - d_cj``,
from every other particle j (fluid or wall; ``d_cj`` DS's minimum distance of the pair,
:func:`~sph2mpi.isph.stabilisation.ds_distances`); both lifted together if the lower one would
lie nearer the bed than its own half height. DS restores a pair closer than ``d_cj`` within one
step, so a child put nearer than that to a neighbour is thrown off at ``(d_cj - r) / dt``: in a
dam-break flood on sigma particles vertical children took up to 11 m/s in one step, and a lower
child an eighth of its cell over the bed kicked its neighbour from 1.1 to 4.9 m/s (measured).
When no direction leaves room the split waits, a step at a time, until ``V_hat`` exceeds
:data:`FORCE` times the bound; then it takes the best direction.

A fluid particle whose analysis volume is below ``merge_below dx^2`` (a candidate) proposes to
merge with its nearest fluid neighbour within an analysis distance dx, within 45 degrees of the
vertical, with which its merged volume stays below ``split_above dx^2`` (ties by the smaller id).
A proposal to another candidate holds when it is mutual; one to a particle that is no candidate
holds when the proposer is the nearest of that particle's proposers. The pair merges into::

    V = V_i + V_j,   x = (V_i x_i + V_j x_j) / V,   v = (V_i v_i + V_j v_j) / V,
    p = (V_i p_i + V_j p_j) / V,   V_hat = alpha(x) V

so that mass and momentum are kept to round-off (the fluid's density is uniform). Between the
bounds nothing happens: a split makes children of ``V_hat > split_above / 2 > merge_below`` (the
case refuses ``merge_below >= split_above / 2``), which no merge takes back at once, and a merge
makes a particle below ``split_above``, which no split takes back at once. The next
step's shifting (OPS) and DS restore the order around a new particle.

Ids: a merged particle keeps the smaller of the two ids (the other is retired); a split's lower
child keeps the parent's id, the upper one gets ``next_id + k``, where k is the parent's place
among all of this pass's splitting parents sorted by id over every rank: the ids, like the
decisions (each a function of the particles' own state and their neighbours'), do not depend on
the rank count.
"""

import numpy as np
from numba import njit

from sph2mpi.core.neighbours import build_neighbors
from sph2mpi.core.particles import FLUID, Particles

#: the merge partner's largest analysis distance, in dx
MERGE_RADIUS = 1.0


def split_rows(vol_hat, kind, dx, above):
    """Rows of the fluid particles to split: ``V_hat > above dx^2``."""
    return np.flatnonzero((kind == FLUID) & (vol_hat > above * dx * dx))


def merge_candidates(vol_hat, kind, dx, below):
    """Rows of the fluid particles that may merge: ``V_hat < below dx^2``."""
    return np.flatnonzero((kind == FLUID) & (vol_hat < below * dx * dx))


@njit(cache=True)
def _proposals(pos, gid, vol, candidate, cap, indptr, indices):
    """Each candidate row's proposal: its nearest other fluid row j within the list, with
    ``|dz_hat| >= |dx_hat|`` and ``V_hat_i + V_hat_j < cap`` (ties: the smaller id), or -1."""
    n = len(indptr) - 1
    out = np.full(n, -1, np.int64)
    for i in range(n):
        if not candidate[i]:
            continue
        best = np.inf
        bj = -1
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            ddx = pos[j, 0] - pos[i, 0]
            ddz = pos[j, 1] - pos[i, 1]
            if j == i or abs(ddz) < abs(ddx) or vol[i] + vol[j] >= cap:
                continue
            d2 = ddx * ddx + ddz * ddz
            if d2 < best or (d2 == best and gid[j] < gid[bj]):
                best = d2
                bj = j
        out[i] = bj
    return out


@njit(cache=True)
def _accepted(pos, gid, candidate, proposal):
    """The partner of every row after the proposals are answered, or -1: a candidate's proposal
    to a candidate holds when it is mutual; one to a non-candidate when it is that row's nearest
    proposer (ties: the smaller id)."""
    n = len(proposal)
    best = np.full(n, -1, np.int64)
    for i in range(n):
        j = proposal[i]
        if j < 0 or candidate[j]:
            continue
        b = best[j]
        if b < 0:
            best[j] = i
            continue
        di = (pos[i, 0] - pos[j, 0]) ** 2 + (pos[i, 1] - pos[j, 1]) ** 2
        db = (pos[b, 0] - pos[j, 0]) ** 2 + (pos[b, 1] - pos[j, 1]) ** 2
        if di < db or (di == db and gid[i] < gid[b]):
            best[j] = i
    partner = np.full(n, -1, np.int64)
    for i in range(n):
        j = proposal[i]
        if j >= 0 and ((candidate[j] and proposal[j] == i) or (not candidate[j] and best[j] == i)):
            partner[i] = j
            partner[j] = i
    return partner


def merge_pairs(pos_hat, gid, vol_hat, candidate, cap, radius):
    """``(i, j)`` rows (i < j) of the pairs that merge among the fluid rows ``pos_hat`` (analysis
    positions, owned and ghost rows alike), given which are ``candidate``s, the merged volume's
    bound ``cap`` and the proposals' ``radius`` (module docstring)."""
    if len(pos_hat) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pos = np.ascontiguousarray(pos_hat, dtype=float)
    nl = build_neighbors(pos, radius)
    proposal = _proposals(pos, gid, vol_hat, candidate, cap, nl.indptr, nl.indices)
    partner = _accepted(pos, gid, candidate, proposal)
    i = np.flatnonzero(partner > np.arange(len(partner)))
    return i, partner[i]


#: the split directions tried, from the vertical [rad]
ANGLES = np.array([0.0, np.pi / 6, -np.pi / 6, np.pi / 3, -np.pi / 3])
#: a split waits for room (module docstring) until V_hat exceeds this times ``split_above``
FORCE = 1.25


def offsets(vol_hat, dx, angles=ANGLES):
    """``(n, k, 2)`` analysis-space offsets of the upper child from the parent, one per angle:
    ``V_hat / (4 dx)`` along the direction at that angle from the vertical."""
    a = vol_hat[:, None] / (4.0 * dx)
    return np.stack((a * np.sin(angles)[None, :], a * np.cos(angles)[None, :]), axis=2)


@njit(cache=True)
def _room(pos, d_min, parent, offs, lift, indptr, indices):
    """For every split parent (row ``parent[r]`` of the points, neighbour list row r) and every
    direction k: the least ``|c - x_j| - (d_c + d_j) / 2`` over both children c (at the parent
    +- ``offs[r, k]``, lifted by ``lift[r, k]``) and the other points j; ``d_min`` the points' DS
    distances, the children's ``d_min[parent] / sqrt(2)``."""
    n, m = offs.shape[0], offs.shape[1]
    out = np.full((n, m), np.inf)
    for r in range(n):
        i = parent[r]
        dc = d_min[i] / np.sqrt(2.0)
        for k in range(m):
            for sign in (-1.0, 1.0):
                cx = pos[i, 0] + sign * offs[r, k, 0]
                cz = pos[i, 1] + sign * offs[r, k, 1] + lift[r, k]
                for q in range(indptr[r], indptr[r + 1]):
                    j = indices[q]
                    if j == i:
                        continue
                    gap = np.sqrt((pos[j, 0] - cx) ** 2 + (pos[j, 1] - cz) ** 2) \
                        - 0.5 * (dc + d_min[j])
                    if gap < out[r, k]:
                        out[r, k] = gap
    return out


def split_directions(pos_hat, d_min, parents, vol_hat, dx):
    """``(offset (n, 2), lift (n,), room (n,))`` of each split parent: the direction of
    :data:`ANGLES` that leaves its children the most room from the other points (analysis
    positions ``pos_hat``, owned then ghost rows, walls included; ``d_min`` their DS minimum
    distances), the lift that keeps the lower child its own half height over the bed, and that
    room (negative: a child nearer a neighbour than their DS distance)."""
    if len(parents) == 0:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    offs = offsets(vol_hat[parents], dx)
    half = vol_hat[parents, None] / (4.0 * dx) * np.ones(len(ANGLES))[None, :]
    lift = np.maximum(half - (pos_hat[parents, 1][:, None] - offs[:, :, 1]), 0.0)
    order = np.concatenate((parents, np.setdiff1d(np.arange(len(pos_hat)), parents)))
    nl = build_neighbors(np.ascontiguousarray(pos_hat[order]), 2.0 * dx, n_owned=len(parents))
    room = _room(np.ascontiguousarray(pos_hat[order]), d_min[order],
                 np.arange(len(parents)), offs, lift, nl.indptr, nl.indices)
    best = np.argmax(room, axis=1)              # the first (most vertical) of equals
    r = np.arange(len(parents))
    return offs[r, best], lift[r, best], room[r, best]


def children(P, rows, transform, dx, offset=None, lift=None):
    """``(lower, upper)`` :class:`Particles` of the split ``rows`` of ``P``: each child half the
    parent's volume, its velocity and pressure, at the parent's analysis position -+ ``offset``
    (default: vertical, ``V_hat / (4 dx)``) plus ``lift`` (default: what keeps the lower child its
    own half height over the bed). The upper children's ids are left to the caller."""
    T = transform
    x, z = P.x[rows, 0], P.x[rows, 1]
    vol = P.vol[rows]
    zh = T.to_analysis(x, z)
    if offset is None:
        offset = offsets(vol, dx, np.zeros(1))[:, 0]
    if lift is None:
        lift = np.maximum(vol / (4.0 * dx) - (zh - offset[:, 1]), 0.0)
    out = []
    for sign in (-1.0, 1.0):
        xc = x + sign * offset[:, 0]
        pos = np.column_stack((xc, T.to_real(xc, zh + lift + sign * offset[:, 1])))
        out.append(Particles(pos, P.v[rows].copy(), P.p[rows].copy(), P.kind[rows].copy(),
                             P.gid[rows].copy(),
                             np.where(xc == x, 0.5 * vol, T.alpha(xc) * 0.5 * T.volume_real(x, vol)),
                             p_rate=P.p_rate[rows].copy()))
    return out


def merged(P, i, j, transform):
    """The :class:`Particles` made of rows ``i`` and ``j`` of ``P`` (module docstring), with the
    smaller id of each pair."""
    T = transform
    Vi = T.volume_real(P.x[i, 0], P.vol[i])
    Vj = T.volume_real(P.x[j, 0], P.vol[j])
    V = Vi + Vj
    wi, wj = (Vi / V)[:, None], (Vj / V)[:, None]
    x = wi * P.x[i] + wj * P.x[j]
    v = wi * P.v[i] + wj * P.v[j]
    p = wi[:, 0] * P.p[i] + wj[:, 0] * P.p[j]
    rate = wi[:, 0] * P.p_rate[i] + wj[:, 0] * P.p_rate[j]
    return Particles(x, v, p, P.kind[i].copy(), np.minimum(P.gid[i], P.gid[j]),
                     V * T.alpha(x[:, 0]), p_rate=rate)


def refine(G, transform, dx, above, below, d_ds, new_ids):
    """One pass over ``G`` (owned rows, then ghosts: positions and volumes current on both);
    ``d_ds`` DS's minimum distance [m] for a particle of size dx.

    Returns the owned particles after the pass, or ``None`` when nothing changes here.
    ``new_ids(parent_ids)`` gives the upper children's ids; it is collective (the caller's
    :meth:`~sph2mpi.parallel.slabs.SlabDecomposition.all_sorted`), so every rank calls it, with
    its parents sorted by id.
    """
    from sph2mpi.isph.stabilisation import ds_distances
    T, n = transform, G.n_owned
    owned = G.subset(np.arange(n)) if n < G.n else G
    pos = np.column_stack((G.x[:, 0], T.to_analysis(G.x[:, 0], G.x[:, 1])))
    s = split_rows(owned.vol, owned.kind, dx, above)
    offset, lift, room = split_directions(pos, ds_distances(G.vol, d_ds, dx), s, G.vol, dx)
    go = (room >= 0.0) | (owned.vol[s] > FORCE * above * dx * dx)    # else: wait for room
    s, offset, lift = s[go], offset[go], lift[go]
    order = np.argsort(owned.gid[s], kind="stable")
    s, offset, lift = s[order], offset[order], lift[order]
    ids = new_ids(owned.gid[s])
    f = np.flatnonzero(G.kind == FLUID)
    a, b = merge_pairs(pos[f], G.gid[f], G.vol[f], G.vol[f] < below * dx * dx, above * dx * dx,
                       MERGE_RADIUS * dx)
    a, b = f[a], f[b]                                   # rows of G
    mine = (a < n) | (b < n)
    a, b = a[mine], b[mine]
    if len(s) == 0 and len(a) == 0:
        return None
    keep_a = G.gid[a] < G.gid[b]                        # the smaller id's owner keeps the pair
    i, j = np.where(keep_a, a, b), np.where(keep_a, b, a)
    make = i < n                                        # this rank owns the survivor
    gone = np.zeros(n, bool)
    gone[s] = True
    gone[a[a < n]] = True
    gone[b[b < n]] = True
    lower, upper = children(owned, s, T, dx, offset, lift)
    upper.gid[:] = ids
    parts = [owned.subset(np.flatnonzero(~gone)), lower, upper, merged(G, i[make], j[make], T)]
    return Particles.concatenate(parts)
