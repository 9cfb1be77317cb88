"""The numba row builders of :mod:`sph2mpi.core.operators`: one pass (three for SPH(2)) over each
owned particle's CSR neighbour row, writing the operator weights straight into ``data`` (METHOD.md
§2, eqs. 5-15 and 22; the formulas are documented at the public builders).

Each is checked against a numpy reference in tests/test_operators.py and tests/test_real_moments.py.
"""

import numpy as np
from numba import njit

from sph2mpi.core.kernels import w_dwdr, w_f

_R_EPS = 1.0e-12  # coincident-particle guard, in units of h


@njit(cache=True, inline="always")
def pair(kid, h, pos, i, j):
    """``r_ij = r_j - r_i``, ``|r_ij|``, ``w_ij`` and ``F_ij = -W'(r)/r`` (so grad w_ij = F r_ij)."""
    rx = pos[j, 0] - pos[i, 0]
    rz = pos[j, 1] - pos[i, 1]
    r = np.sqrt(rx * rx + rz * rz)
    w, f = w_f(kid, r, h)
    return rx, rz, r, w, (f if r > _R_EPS * h else 0.0)


@njit(cache=True)
def interp_rows(kid, h, indptr, indices, diag, pos, vol, include_self, out):
    w0, unused = w_dwdr(kid, 0.0, h)
    for i in range(indptr.shape[0] - 1):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                out[p] = vol[i] * w0 if include_self else 0.0
            else:
                rx, rz, r, w, f = pair(kid, h, pos, i, j)
                out[p] = vol[j] * w


@njit(cache=True)
def pair_rows(kid, h, indptr, indices, diag, pos, vol, mode, out_a, out_b):
    """mode 0: gradient (6); 1: sum-form gradient (8); 2: Laplacian (7) into out_a."""
    sign = 1.0 if mode == 1 else -1.0
    for i in range(indptr.shape[0] - 1):
        sa = 0.0
        sb = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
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
def scan_rows(kid, h, indptr, indices, diag, pos, vol, fluid, rpos, s, alpha, cand, cmin, rnear,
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
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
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
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
            if r >= rnear:
                continue
            ex = rpos[j, 0] - rpos[i, 0]
            ez = rpos[j, 1] - rpos[i, 1]
            er = np.sqrt(ex * ex + ez * ez)
            if er > 0.0 and ex * nx + ez * nz > cmin * er:
                covered = True
                break
        out[i] = not covered


@njit(cache=True, inline="always")
def _moment_row(kid, h, indptr, indices, pos, vol, mpos, mmap, i, out_w, interp, sn):
    """Row i's ``B_i`` (with the moment displacement ``d_ij``, = ``r_hat_ij`` for analysis
    moments), ``div_hat r_hat`` and the number density from ``sn`` (the self term); with
    ``interp`` the interpolation weights ``V_j w_ij`` into ``out_w``: one pass."""
    b00 = 0.0
    b01 = 0.0
    b10 = 0.0
    b11 = 0.0
    sd = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        if j == i:
            continue
        rx, rz, r, w, f = pair(kid, h, pos, i, j)
        if interp:
            out_w[p] = vol[j] * w
        gx = vol[j] * f * rx
        gz = vol[j] * f * rz
        mx = mpos[j, 0] - mpos[i, 0]
        mz = mmap[i, 0] * mx + mmap[i, 1] * (mpos[j, 1] - mpos[i, 1])
        b00 += gx * mx
        b01 += gx * mz
        b10 += gz * mx
        b11 += gz * mz
        sd += vol[j] * f * r * r
        sn += vol[j] * w
    return b00, b01, b10, b11, sd, sn


@njit(cache=True, inline="always")
def _correction(b00, b01, b10, b11, nnb, forced, det_min, min_nb, L, fb, i):
    """``L_i = B_i^-1`` into ``L[i]``, or ``I`` for a fallback row (flag into ``fb[i]``)."""
    det = b00 * b11 - b01 * b10
    if forced or nnb < min_nb or not det >= det_min:
        fb[i] = True
        l00, l01, l10, l11 = 1.0, 0.0, 0.0, 1.0
    else:
        fb[i] = False
        l00, l01, l10, l11 = b11 / det, -b01 / det, -b10 / det, b00 / det
    L[i, 0, 0] = l00
    L[i, 0, 1] = l01
    L[i, 1, 0] = l10
    L[i, 1, 1] = l11
    return l00, l01, l10, l11


@njit(cache=True)
def moment_rows(kid, h, indptr, indices, diag, pos, vol, mpos, mmap, B, d, nd, out_w):
    """One pass for the free surface and the corrected operators: ``B_i`` into ``B`` (n, 4),
    ``div_hat r_hat`` and the number density (self included) of the free surface, and the
    interpolation weights (self excluded) of :func:`interp_rows`; the same numbers, bit for bit."""
    w0, unused = w_dwdr(kid, 0.0, h)
    for i in range(indptr.shape[0] - 1):
        b00, b01, b10, b11, sd, sn = _moment_row(kid, h, indptr, indices, pos, vol, mpos, mmap,
                                                 i, out_w, True, vol[i] * w0)
        B[i, 0] = b00
        B[i, 1] = b01
        B[i, 2] = b10
        B[i, 3] = b11
        d[i] = sd
        nd[i] = sn
        out_w[diag[i]] = 0.0


@njit(cache=True)
def correction_rows(indptr, B, force, det_min, min_nb, L, fb):
    """``L_i`` and the fallback flags of :func:`grad1_rows` from :func:`moment_rows`' ``B``."""
    for i in range(indptr.shape[0] - 1):
        _correction(B[i, 0], B[i, 1], B[i, 2], B[i, 3], indptr[i + 1] - indptr[i] - 1, force[i],
                    det_min, min_nb, L, fb, i)


@njit(cache=True)
def grad1_rows(kid, h, indptr, indices, diag, pos, vol, mpos, mmap, det_min, min_nb, force,
                out_x, out_z, L, fb):
    """``L_i`` and the weights of eq. 10 (two passes)."""
    for i in range(indptr.shape[0] - 1):
        b00, b01, b10, b11, sd, sn = _moment_row(kid, h, indptr, indices, pos, vol, mpos, mmap,
                                                 i, out_x, False, 0.0)
        l00, l01, l10, l11 = _correction(b00, b01, b10, b11, indptr[i + 1] - indptr[i] - 1,
                                         force[i], det_min, min_nb, L, fb, i)
        sx = 0.0
        sz = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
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


@njit(cache=True)
def grad1_apply_rows(kid, h, indptr, indices, diag, pos, vol, phi, det_min, min_nb, out):
    """``L_i sum_j V_j (phi_j - phi_i) grad w_ij`` per row, without the matrix (eq. 10 with
    analysis moments and :func:`grad1_rows`' fallback ``L_i = I``): one pass sums both ``B_i``
    and the uncorrected gradient, ``L_i`` applies to the sum."""
    for i in range(indptr.shape[0] - 1):
        b00 = 0.0
        b01 = 0.0
        b10 = 0.0
        b11 = 0.0
        sx = 0.0
        sz = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i:
                continue
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
            gx = vol[j] * f * rx
            gz = vol[j] * f * rz
            b00 += gx * rx
            b01 += gx * rz
            b10 += gz * rx
            b11 += gz * rz
            d = phi[j] - phi[i]
            sx += gx * d
            sz += gz * d
        det = b00 * b11 - b01 * b10
        nnb = indptr[i + 1] - indptr[i] - 1
        if nnb < min_nb or not det >= det_min:
            out[i, 0] = sx
            out[i, 1] = sz
        else:
            out[i, 0] = (b11 * sx - b01 * sz) / det
            out[i, 1] = (-b10 * sx + b00 * sz) / det


@njit(cache=True)
def er_row(kid, h, indptr, indices, diag, pos, vol, i, out_xx, out_zz, out_xz, off=0):
    """Row i of :func:`er_rows`, entry ``p`` written at ``p - off`` (``off``: the row's start
    when the outputs are a row's scratch)."""
    sxx = 0.0
    szz = 0.0
    sxz = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        if j == i:
            continue
        rx, rz, r, w, f = pair(kid, h, pos, i, j)
        if f == 0.0:
            out_xx[p - off] = 0.0
            out_zz[p - off] = 0.0
            out_xz[p - off] = 0.0
            continue
        ex = rx / r
        ez = rz / r
        vf = vol[j] * f
        a = vf * (4.0 * ex * ex - 1.0)
        b = vf * (4.0 * ez * ez - 1.0)
        c = vf * 4.0 * ex * ez
        out_xx[p - off] = a
        out_zz[p - off] = b
        out_xz[p - off] = c
        sxx += a
        szz += b
        sxz += c
    out_xx[diag[i] - off] = -sxx
    out_zz[diag[i] - off] = -szz
    out_xz[diag[i] - off] = -sxz


@njit(cache=True)
def er_rows(kid, h, indptr, indices, diag, pos, vol, out_xx, out_zz, out_xz):
    for i in range(indptr.shape[0] - 1):
        er_row(kid, h, indptr, indices, diag, pos, vol, i, out_xx, out_zz, out_xz)


@njit(cache=True)
def sph2_rows(kid, h, indptr, indices, diag, pos, vol, mpos, mmap, L, force, cond_max, min_nb,
               out_xx, out_zz, out_xz, cond, fb, out_gx, out_gz, alpha, s, c0, c0_fallback_only):
    """SPH(2) weights; with ``out_gx`` not empty also the weights of eq. 10 with the given
    ``L`` (:func:`grad1_rows`' second pass, the same arithmetic), in the first pass.

    With ``alpha`` not empty (and ``out_gx``) the chain rule (:func:`chain_weights`, per-row
    ``alpha``, ``s``, ``c0``; ``c0`` only on fallback rows if ``c0_fallback_only``) is applied to
    each row as it is made: ``out_xx`` receives the real Laplacian, ``out_gx`` and ``out_gz`` the
    real first derivatives, and the second derivatives stay in a row's scratch (``out_zz`` and
    ``out_xz`` are not used)."""
    grad = out_gx.shape[0] > 0
    chain = alpha.shape[0] > 0
    M = np.empty((3, 3))
    Mi = np.empty((3, 3))
    nmax = 0
    for i in range(indptr.shape[0] - 1):
        nmax = max(nmax, indptr[i + 1] - indptr[i])
    if chain:                  # a row's second derivatives, before the chain rule
        XX = np.empty(nmax)
        ZZ = np.empty(nmax)
        XZ = np.empty(nmax)
    else:
        XX = out_xx
        ZZ = out_zz
        XZ = out_xz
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
        off = a0 if chain else 0
        # moments  m_ab = sum_k V_k a_ik b_ik Lgrad w_ik   (eq. 14), ab in {xx, zz, xz}
        mxx0 = mxx1 = mzz0 = mzz1 = mxz0 = mxz1 = 0.0
        sgx = sgz = 0.0
        for p in range(a0, indptr[i + 1]):
            j = indices[p]
            k = p - a0
            if j == i:
                KA[k] = 0.0
                continue
            rx, rz, r, w, f = pair(kid, h, pos, i, j)
            if grad:
                vgx = vol[j] * f * rx
                vgz = vol[j] * f * rz
                ax = l00 * vgx + l01 * vgz
                az = l10 * vgx + l11 * vgz
                out_gx[p] = ax
                out_gz[p] = az
                sgx += ax
                sgz += az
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
        if grad:
            out_gx[diag[i]] = -sgx
            out_gz[diag[i]] = -sgz
        # M_i = sum_j V_j kappa q p^T (eq. 12),  Q_i = sum_j V_j kappa q r^T, summed in scalars
        # (in registers: the arrays' loads and stores cost a third of the row builder)
        m00 = m01 = m02 = m10 = m11 = m12 = m20 = m21 = m22 = 0.0
        q00 = q01 = q10 = q11 = q20 = q21 = 0.0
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
            m00 += vk * q0 * p0
            m01 += vk * q0 * p1
            m02 += vk * q0 * p2
            m10 += vk * q1 * p0
            m11 += vk * q1 * p1
            m12 += vk * q1 * p2
            m20 += vk * q2 * p0
            m21 += vk * q2 * p1
            m22 += vk * q2 * p2
            q00 += vk * q0 * rx
            q01 += vk * q0 * rz
            q10 += vk * q1 * rx
            q11 += vk * q1 * rz
            q20 += vk * q2 * rx
            q21 += vk * q2 * rz
        M[0, 0], M[0, 1], M[0, 2] = m00, m01, m02
        M[1, 0], M[1, 1], M[1, 2] = m10, m11, m12
        M[2, 0], M[2, 1], M[2, 2] = m20, m21, m22
        c = inv3_cond(M, Mi)
        cond[i] = c
        nnb = indptr[i + 1] - a0 - 1
        if force[i] or nnb < min_nb or not c <= cond_max:
            fb[i] = True
            er_row(kid, h, indptr, indices, diag, pos, vol, i, XX, ZZ, XZ, off)
            if chain:
                _chain_row(a0, indptr[i + 1], XX, ZZ, XZ, out_gx, out_gz, alpha[i], s[i], c0[i],
                           out_xx)
            continue
        fb[i] = False
        n00, n01, n02 = Mi[0, 0], Mi[0, 1], Mi[0, 2]
        n10, n11, n12 = Mi[1, 0], Mi[1, 1], Mi[1, 2]
        n20, n21, n22 = Mi[2, 0], Mi[2, 1], Mi[2, 2]
        # c_ij = 2 M^-1 V_j (kappa q - Q Lgrad w)   (linear form of eq. 11); b = [xx, zz, 2xz]
        sxx = 0.0
        szz = 0.0
        sxz = 0.0
        for p in range(a0, indptr[i + 1]):
            k = p - a0
            if KA[k] == 0.0:
                XX[p - off] = 0.0
                ZZ[p - off] = 0.0
                XZ[p - off] = 0.0
                continue
            rx = RX[k]
            rz = RZ[k]
            tx = TX[k]
            tz = TZ[k]
            kap = KA[k]
            y0 = kap * rx * rx - (q00 * tx + q01 * tz)
            y1 = kap * rz * rz - (q10 * tx + q11 * tz)
            y2 = kap * rx * rz - (q20 * tx + q21 * tz)
            v2 = 2.0 * vol[indices[p]]
            a = v2 * (n00 * y0 + n01 * y1 + n02 * y2)
            b = v2 * (n10 * y0 + n11 * y1 + n12 * y2)
            d = 0.5 * v2 * (n20 * y0 + n21 * y1 + n22 * y2)
            XX[p - off] = a
            ZZ[p - off] = b
            XZ[p - off] = d
            sxx += a
            szz += b
            sxz += d
        XX[diag[i] - off] = -sxx
        ZZ[diag[i] - off] = -szz
        XZ[diag[i] - off] = -sxz
        if chain:
            _chain_row(a0, indptr[i + 1], XX, ZZ, XZ, out_gx, out_gz, alpha[i], s[i],
                       0.0 if c0_fallback_only else c0[i], out_xx)


@njit(cache=True)
def chain_weights(hxx, hzz, hxz, g1x, g1z, a, t, si, ci):
    """One entry's real-space weights from the analysis ones (METHOD.md eqs. 18-21):
    ``lap = xx + t zz + 2 s xz + c0 g1z`` (``t = alpha^2 + s^2``), ``dx = g1x + s g1z``,
    ``dz = alpha g1z``."""
    return hxx + t * hzz + 2.0 * si * hxz + ci * g1z, g1x + si * g1z, a * g1z


@njit(cache=True)
def _chain_row(a0, a1, XX, ZZ, XZ, gx, gz, a, si, ci, lap):
    """:func:`chain_weights` over one row: second derivatives from the row's scratch, the
    first-order weights in place."""
    t = a * a + si * si
    for p in range(a0, a1):
        k = p - a0
        lap[p], gx[p], gz[p] = chain_weights(XX[k], ZZ[k], XZ[k], gx[p], gz[p], a, t, si, ci)


@njit(cache=True)
def inv3_cond(M, Mi):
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
