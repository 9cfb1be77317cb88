"""Operators: numba rows equal the numpy references; exactness on polynomials; convergence;
fallback at free edges (METHOD.md §2, §4.3)."""

import numpy as np
import pytest

from sph2mpi.core import operators as op

import reference as ref
from lattice import interior, jittered_lattice, stencil

DX = 0.01


def quadratic(pos, c):
    """phi = c0 + c1 x + c2 z + c3 x^2 + c4 z^2 + c5 x z and its exact derivatives."""
    x, z = pos.T
    phi = c[0] + c[1] * x + c[2] * z + c[3] * x * x + c[4] * z * z + c[5] * x * z
    grad = np.column_stack((c[1] + 2 * c[3] * x + c[5] * z, c[2] + 2 * c[4] * z + c[5] * x))
    hess = np.array([2 * c[3], 2 * c[4], c[5]])
    return phi, grad, hess


@pytest.fixture(scope="module")
def with_ghosts():
    """A 14 x 12 jittered block whose last two columns are ghosts (columns only, no rows);
    its edges are free, and a far-away 3-particle cluster has too few neighbours, so some rows
    fall back."""
    pos, vol = jittered_lattice(14, 12, DX, jitter=0.25, seed=11)
    pos = np.vstack((pos, [[0.05, 0.5], [0.06, 0.5], [0.05, 0.512]]))
    vol = np.append(vol, [DX * DX] * 3)
    order = np.argsort(pos[:, 0] > 12 * DX, kind="stable")      # owned (x < 12 dx) first
    pos, vol = pos[order], vol[order] * np.random.default_rng(2).uniform(0.9, 1.1, len(vol))
    n_owned = int(np.count_nonzero(pos[:, 0] <= 12 * DX))
    return stencil(pos, vol, DX, n_owned=n_owned)


def _args(st):
    return st.nl, st.pos, st.vol, st.kernel, st.h


def test_numba_rows_match_numpy_reference(with_ghosts):
    st = with_ghosts
    assert st.nl.n_owned < st.nl.n_total
    pairs = [
        (op.interpolation(st), ref.interpolation(*_args(st))),
        (op.laplacian0(st), ref.laplacian0(*_args(st))),
    ]
    for mine, theirs in ((op.gradient0(st), ref.gradient0(*_args(st))),
                         (op.sum_gradient(st), ref.sum_gradient(*_args(st)))):
        pairs += [(mine.x, theirs[0]), (mine.z, theirs[1])]
    g1 = op.gradient1(st)
    gx, gz, g1_bad = ref.gradient1(*_args(st))
    pairs += [(g1.x, gx), (g1.z, gz)]
    er = op.espanol_revenga(st)
    pairs += list(zip((er.xx, er.zz, er.xz), ref.espanol_revenga(*_args(st))))
    h2 = op.sph2(st, g1)
    rxx, rzz, rxz, h2_bad, cond = ref.sph2(*_args(st))
    pairs += list(zip((h2.xx, h2.zz, h2.xz), (rxx, rzz, rxz)))
    for mine, theirs in pairs:
        dense = mine.toarray()
        assert dense.shape == theirs.shape
        assert np.abs(dense - theirs).max() <= 1e-12 * np.abs(theirs).max()
    np.testing.assert_array_equal(g1.fallback, g1_bad)
    np.testing.assert_array_equal(h2.fallback, h2_bad)
    usable = cond < 1e6                          # beyond that cond_1 is round-off dominated
    assert usable.sum() > st.nl.n_owned - 5
    np.testing.assert_allclose(h2.cond[usable], cond[usable], rtol=1e-8)
    assert g1.fallback[-3:].all() and h2.fallback[-3:].all()     # the cluster falls back
    assert h2.n_fallback < 10 and g1.n_fallback < 10            # free edges/corners mostly do not


@pytest.mark.parametrize("jitter", [0.0, 0.1, 0.25])
def test_gradient1_exact_for_linear_fields(jitter):
    pos, vol = jittered_lattice(20, 20, DX, jitter=jitter, seed=1)
    st = stencil(pos, vol, DX)
    g = op.gradient1(st)
    ok = ~g.fallback
    assert g.n_fallback <= 4                 # at most the four quarter-support corners
    rng = np.random.default_rng(7)
    for _ in range(3):
        c = rng.normal(size=3) * [1.0, 10.0, 10.0]
        phi = c[0] + c[1] * pos[:, 0] + c[2] * pos[:, 1]
        err = np.abs(g.apply(phi)[ok] - c[1:]).max()
        assert err <= 1e-10 * np.abs(c[1:]).max()


@pytest.mark.parametrize("jitter", [0.0, 0.1, 0.25])
def test_sph2_exact_for_quadratics_and_conventional_is_not(jitter):
    pos, vol = jittered_lattice(24, 24, DX, jitter=jitter, seed=2)
    st = stencil(pos, vol, DX)
    inner = interior(pos, 0.0, 24 * DX, st.kernel.support_radius(st.h))
    g1 = op.gradient1(st)
    h2 = op.sph2(st, g1)
    er = op.espanol_revenga(st)
    lap0 = op.laplacian0(st)
    assert not h2.fallback[inner].any()
    rng = np.random.default_rng(3)
    for _ in range(3):
        c = rng.normal(size=6) * [1, 50, 50, 500, 500, 500]   # strong linear part, O(1e3) curvature
        phi, grad, hess = quadratic(pos, c)
        e2 = np.abs(h2.apply(phi)[inner] - hess).max() / np.abs(hess).max()
        assert e2 <= 1e-9
        e_er = np.abs(er.apply(phi)[inner] - hess).max() / np.abs(hess).max()
        lap = hess[0] + hess[1]
        e_l0 = np.abs(lap0 @ phi - lap)[inner].max() / abs(lap)
        if jitter == 0.0:
            # on a perfect lattice the classical operators are second order too, but still O(1)
            # wrong in the mixed/individual derivatives' kernel moments: only compare the errors
            assert e_er > 100 * max(e2, 1e-13) and e_l0 > 100 * max(e2, 1e-13)
        else:
            assert e_er > 1e-2 and e_l0 > 1e-2           # O(1)-ish: the paper's point
            assert e_er > 100 * e2 and e_l0 > 100 * e2


def _sin_cosh(pos):
    x, z = pos.T
    phi = np.sin(2 * x) * np.cosh(3 * z)
    return phi, 5.0 * phi


def _laplacian_errors(n, jitter):
    """RMS pointwise and weak (against a smooth bump) relative error of the SPH(2) Laplacian."""
    dx = 1.0 / n
    pos, vol = jittered_lattice(n, n, dx, jitter=jitter, seed=4)
    st = stencil(pos, vol, dx)
    h2 = op.sph2(st, op.gradient1(st))
    phi, lap = _sin_cosh(pos)
    err = h2.laplacian() @ phi - lap
    inner = interior(pos, 0.0, 1.0, st.kernel.support_radius(st.h))
    rms = np.sqrt(np.mean(err[inner] ** 2) / np.mean(lap[inner] ** 2))
    x, z = pos.T
    psi = np.where(inner, np.sin(np.pi * x) ** 2 * np.sin(np.pi * z) ** 2, 0.0)
    weak = abs(np.sum(vol * psi * err)) / np.sum(vol * psi * np.abs(lap))
    return rms, weak


def _order(errors):
    return np.log2(errors[:-1] / errors[1:])


def test_sph2_laplacian_converges():
    """Halving dx three times (1/40 -> 1/320).

    On a perfect lattice the pointwise error is second order (odd Taylor terms cancel). On a
    jittered lattice SPH(2) is exact for quadratics, so its pointwise truncation error is
    O(dx |grad^3 phi|): first order, with a zero-mean random sign. Its weak error (what a PPE
    solution feels) is second order. All three orders are asserted.
    """
    ns = [40, 80, 160, 320]
    lattice = np.array([_laplacian_errors(n, 0.0)[0] for n in ns])
    jit = np.array([_laplacian_errors(n, 0.25) for n in ns])
    assert lattice[-1] < 1e-5 and np.all(_order(lattice) >= 1.8)
    assert np.all(_order(jit[:, 1]) >= 1.8)          # weak error
    assert np.all(_order(jit[:, 0]) >= 0.9)          # pointwise error (jittered): first order
    assert jit[-1, 0] < 3e-3


def test_free_edge_rows_fall_back_finite_and_reported():
    """A 2-row film (neighbours on two lines: M_i exactly singular, METHOD.md §4.3), an isolated
    particle and a thin sliver all get finite operators and are reported."""
    film, vf = jittered_lattice(20, 2, DX, jitter=0.0)
    lone = np.array([[1.0, 1.0]])
    pos = np.vstack((film, lone))
    vol = np.append(vf, DX * DX)
    st = stencil(pos, vol, DX)
    g1 = op.gradient1(st)
    h2 = op.sph2(st, g1)
    assert g1.fallback[-1] and h2.fallback[-1]                    # isolated particle
    assert h2.fallback[:-1].all()                                 # singular M on the film
    many = st.nl.counts >= op.SPH2_MIN_NEIGHBORS
    assert many.sum() > 20 and np.all(h2.cond[many] > op.SPH2_COND_MAX)   # singular, not just few
    for m in (g1.x, g1.z, h2.xx, h2.zz, h2.xz):
        assert np.all(np.isfinite(m.data))
    assert h2.n_fallback == len(pos) and list(h2.fallback_rows) == list(range(len(pos)))
    scale = np.abs(h2.xx.data).max()
    assert np.abs(h2.apply(np.ones(len(pos)))).max() < 1e-12 * scale  # constants still annihilated
    # forcing a row (e.g. a splash particle) to fall back
    pos, vol = jittered_lattice(12, 12, DX, jitter=0.1)
    st = stencil(pos, vol, DX)
    force = np.zeros(len(pos), dtype=bool)
    force[[5, 70]] = True
    h2 = op.sph2(st, op.gradient1(st), force_fallback=force)
    assert h2.fallback[[5, 70]].all()
    er = op.espanol_revenga(st)
    np.testing.assert_allclose(h2.xx[70].toarray(), er.xx[70].toarray(), rtol=1e-14)


@pytest.mark.parametrize("moments", ["analysis", "real"])
def test_proposed_set_is_the_three_builders_bit_for_bit(moments):
    """proposed_set (eq. 10, SPH(2) and the interpolation in four passes) gives exactly what
    gradient1, sph2 and interpolation give, with forced and automatic fallback rows (a sparse
    edge), ghost columns, and analysis or real Taylor moments."""
    pos, vol = jittered_lattice(16, 10, DX, jitter=0.3, seed=21)
    pos = np.vstack(([[5.0, 5.0], [5.0 + 0.9 * DX, 5.0]], pos))
    vol = np.append([DX * DX, DX * DX], vol)
    n_owned = 140
    st = stencil(pos, vol, DX, n_owned=n_owned)
    if moments == "real":
        factors = np.column_stack((0.2 * np.sin(pos[:n_owned, 0] * 30), 1.0 + pos[:n_owned, 0]))
        st = op.Stencil(st.nl, st.pos, st.vol, st.kernel, st.h,
                        moment_pos=pos * [1.0, 0.8], moment_map=factors)
    force = np.zeros(n_owned, dtype=bool)
    force[[7, 40]] = True
    g1 = op.gradient1(st, force_fallback=force)
    h2 = op.sph2(st, g1, force_fallback=force)
    w = op.interpolation(st, include_self=False)
    g, h, iw = op.proposed_set(st, force_fallback=force)
    assert g1.fallback[:2].all() and h2.n_fallback > 2
    for a, b in ((g1.x, g.x), (g1.z, g.z), (h2.xx, h.xx), (h2.zz, h.zz), (h2.xz, h.xz), (w, iw)):
        assert np.array_equal(a.data, b.data) and np.array_equal(a.indices, b.indices)
    assert np.array_equal(g1.L, g.L) and np.array_equal(g1.fallback, g.fallback)
    assert np.array_equal(h2.fallback, h.fallback)
    assert np.array_equal(h2.cond, h.cond, equal_nan=True)
