"""Plain numpy reference implementations of the operator row builders (test oracles only).

Written independently of the numba kernels, straight from METHOD.md §2 in pair-array form
(``np.add.at`` and batched ``np.linalg`` over all particles), as METHOD.md §2.4 describes. Each
returns dense ``(n_owned, n_total)`` matrices, so they are for small particle sets only.
"""

import numpy as np


def pair_geometry(nl, pos, kernel, h):
    i, j = nl.pairs()
    rij = pos[j] - pos[i]
    r = np.linalg.norm(rij, axis=1)
    gradw = kernel.grad(rij, h)                # grad_i W = -W'(r) r_ij / r
    return i, j, rij, r, gradw


def _difference_matrix(n, m, i, j, weights):
    """Dense matrix of ``sum_j weights_ij (phi_j - phi_i)``."""
    out = np.zeros((n, m))
    np.add.at(out, (i, j), weights)
    np.add.at(out, (i, i), -weights)
    return out


def interpolation(nl, pos, vol, kernel, h):
    n, m = nl.n_owned, nl.n_total
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    out = np.zeros((n, m))
    np.add.at(out, (i, j), vol[j] * kernel.w(r, h))
    out[np.arange(n), np.arange(n)] += vol[:n] * kernel.w(0.0, h)
    return out


def gradient0(nl, pos, vol, kernel, h):
    n, m = nl.n_owned, nl.n_total
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    wv = vol[j, None] * gradw
    return _difference_matrix(n, m, i, j, wv[:, 0]), _difference_matrix(n, m, i, j, wv[:, 1])


def sum_gradient(nl, pos, vol, kernel, h):
    n, m = nl.n_owned, nl.n_total
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    wv = vol[j, None] * gradw
    out = []
    for c in range(2):
        a = np.zeros((n, m))
        np.add.at(a, (i, j), wv[:, c])
        np.add.at(a, (i, i), wv[:, c])
        out.append(a)
    return tuple(out)


def laplacian0(nl, pos, vol, kernel, h):
    n, m = nl.n_owned, nl.n_total
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    wts = 2.0 * vol[j] * np.sum(rij * gradw, axis=1) / r ** 2
    return _difference_matrix(n, m, i, j, wts)


def moment_displacements(nl, pos, moments):
    """``d_ij``: ``r_hat_ij``, or with ``moments = (mpos, mmap)`` the mapped real displacement
    ``(x_ij, s_i x_ij + a_i z_ij)`` (``Stencil.moment_pos`` / ``moment_map``)."""
    i, j = nl.pairs()
    if moments is None:
        return pos[j] - pos[i]
    mpos, mmap = moments
    e = mpos[j] - mpos[i]
    return np.column_stack((e[:, 0], mmap[i, 0] * e[:, 0] + mmap[i, 1] * e[:, 1]))


def correction_matrices(nl, pos, vol, kernel, h, det_min=0.1, min_neighbors=6, moments=None):
    """``L_i = B_i^-1`` with ``B_i = sum_j V_j grad w_ij d_ij^T`` (eq. 10), batched; fallback L = I."""
    n = nl.n_owned
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    d = moment_displacements(nl, pos, moments)
    B = np.zeros((n, 2, 2))
    np.add.at(B, i, vol[j, None, None] * gradw[:, :, None] * d[:, None, :])
    det = np.linalg.det(B)
    bad = (nl.counts < min_neighbors) | ~(det >= det_min)
    B[bad] = np.eye(2)
    return np.linalg.inv(B), bad


def gradient1(nl, pos, vol, kernel, h, moments=None):
    n, m = nl.n_owned, nl.n_total
    L, bad = correction_matrices(nl, pos, vol, kernel, h, moments=moments)
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    tg = np.einsum("pab,pb->pa", L[i], gradw) * vol[j, None]
    return _difference_matrix(n, m, i, j, tg[:, 0]), _difference_matrix(n, m, i, j, tg[:, 1]), bad


def espanol_revenga(nl, pos, vol, kernel, h):
    n, m = nl.n_owned, nl.n_total
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    F = np.sum(rij * gradw, axis=1) / r ** 2
    e = rij / r[:, None]
    vf = vol[j] * F
    return (_difference_matrix(n, m, i, j, vf * (4 * e[:, 0] ** 2 - 1)),
            _difference_matrix(n, m, i, j, vf * (4 * e[:, 1] ** 2 - 1)),
            _difference_matrix(n, m, i, j, vf * 4 * e[:, 0] * e[:, 1]))


def sph2(nl, pos, vol, kernel, h, cond_max=1e3, min_neighbors=8, moments=None):
    """SPH(2) (eqs. 11-15) via its linear form; fallback rows take the E&R weights (eq. 22).
    With ``moments`` the Taylor moments use ``d_ij`` (kappa keeps the analysis distance)."""
    n, m = nl.n_owned, nl.n_total
    L, _ = correction_matrices(nl, pos, vol, kernel, h, moments=moments)
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    tg = np.einsum("pab,pb->pa", L[i], gradw)                      # corrected kernel gradient
    rij = moment_displacements(nl, pos, moments)
    q = np.column_stack((rij[:, 0] ** 2, rij[:, 1] ** 2, rij[:, 0] * rij[:, 1]))
    mom = np.zeros((n, 3, 2))                                       # sum_k V_k a_ik b_ik Lgrad w_ik
    np.add.at(mom, i, vol[j, None, None] * q[:, :, None] * tg[:, None, :])
    p = q - np.einsum("pb,pab->pa", rij, mom[i])                    # eqs. 13-14
    kappa = np.sum(rij * tg, axis=1) / r ** 4
    M = np.zeros((n, 3, 3))
    np.add.at(M, i, (vol[j] * kappa)[:, None, None] * q[:, :, None] * p[:, None, :])
    Q = np.zeros((n, 3, 2))
    np.add.at(Q, i, (vol[j] * kappa)[:, None, None] * q[:, :, None] * rij[:, None, :])
    cond = np.linalg.cond(M, p=1)
    bad = (nl.counts < min_neighbors) | ~(cond <= cond_max)
    M[bad] = np.eye(3)
    Minv = np.linalg.inv(M)
    y = kappa[:, None] * q - np.einsum("pab,pb->pa", Q[i], tg)
    c = 2.0 * vol[j, None] * np.einsum("pab,pb->pa", Minv[i], y)
    out = [_difference_matrix(n, m, i, j, c[:, 0]), _difference_matrix(n, m, i, j, c[:, 1]),
           _difference_matrix(n, m, i, j, 0.5 * c[:, 2])]
    er = espanol_revenga(nl, pos, vol, kernel, h)
    for a, b in zip(out, er):
        a[bad] = b[bad]
    return out[0], out[1], out[2], bad, cond


def surface_scan(nl, pos, vol, kernel, h, candidates, fluid, real_pos, s, alpha, cone=np.pi / 4):
    """Umbrella scan of free-surface candidates in real space (``operators.surface_scan``)."""
    n = nl.n_owned
    i, j, rij, r, gradw = pair_geometry(nl, pos, kernel, h)
    gC = np.zeros((n, 2))
    np.add.at(gC, i, vol[j, None] * gradw)
    nrm = -np.column_stack((gC[:, 0] + s * gC[:, 1], alpha * gC[:, 1]))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    e = real_pos[j] - real_pos[i]
    e /= np.linalg.norm(e, axis=1)[:, None]
    hit = fluid[j] & (r < np.sqrt(2.0) * h) & (np.sum(e * nrm[i], axis=1) > np.cos(cone))
    covered = np.zeros(n, dtype=bool)
    covered[i[hit]] = True
    return np.asarray(candidates, dtype=bool) & ~covered
