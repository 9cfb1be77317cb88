"""Real-space gradient and Laplacian through the vertical transforms (METHOD.md eqs. 16-21).

Particles live on an analysis-space lattice; the analysis operators (eq. 10, SPH(2)) act on a
smooth real-space field sampled at the mapped real positions, and ``real_gradient`` /
``real_laplacian`` (J and c_trans) turn the analysis derivatives into real ones. For each of the
five transforms the result converges to the exact real-space derivatives.

Rates, measured and asserted (dx_hat = 1 cm -> 1.25 mm, three halvings):

* unjittered analysis lattice (real particles non-uniform for every transform but identity /
  ellipsoidal): pointwise RMS error, second order at every halving;
* analysis lattice jittered by +-0.25 dx: both operators are exact to their design order
  (linear / quadratic), so the pointwise error is first order by construction (O(dx) times a
  zero-mean random factor); the weak error against a smooth bump, which is what an elliptic
  solve feels, is second order over the three halvings.
"""

import numpy as np
import pytest

from sph2mpi.core import operators as op
from sph2mpi.core.transforms import make_transform

from lattice import interior, jittered_lattice, stencil

COSINE = {"kind": "cosine", "R": 0.05, "Lx": 0.5}
TRANSFORMS = {                           # name: (transform, analysis height / real depth)
    "identity": (make_transform("identity"), 1.0),
    "ellipsoidal": (make_transform("ellipsoidal", alpha=2.5), 2.5),
    "bottom_fitted": (make_transform("bottom_fitted", bottom=COSINE), 1.0),
    "bottom_fitted_ellipsoidal": (make_transform("bottom_fitted_ellipsoidal", alpha=2.0,
                                                 bottom=COSINE), 2.0),
    "sigma": (make_transform("sigma", bottom=COSINE, eta0=0.25, H_hat=0.25, D_min=0.02), 1.0),
}
NS = (50, 100, 200, 400)                 # columns over Lx = 0.5 m: dx_hat = 1 cm ... 1.25 mm


def field(x, z):
    """f = sin 4x cosh 3z + x^2 z, its real gradient and Laplacian."""
    f = np.sin(4 * x) * np.cosh(3 * z) + x * x * z
    grad = np.column_stack((4 * np.cos(4 * x) * np.cosh(3 * z) + 2 * x * z,
                            3 * np.sin(4 * x) * np.sinh(3 * z) + x * x))
    lap = -7.0 * np.sin(4 * x) * np.cosh(3 * z) + 2 * z
    return f, grad, lap


def errors(transform, stretch, n, jitter):
    """Pointwise RMS and weak relative errors of the real gradient and Laplacian."""
    dx = 0.5 / n
    nz = int(round(0.25 * stretch / dx))
    pos, vol = jittered_lattice(n, nz, dx, jitter=jitter, seed=5)
    X, Zh = pos.T
    z = transform.to_real(X, Zh)
    st = stencil(pos, vol, dx)
    g1 = op.gradient1(st)
    h2 = op.sph2(st, g1)
    phi, grad, lap = field(X, z)
    gX, gZ = g1.x @ phi, g1.z @ phi
    gx, gz = transform.real_gradient(X, z, gX, gZ)
    L = transform.real_laplacian(X, z, gZ, h2.xx @ phi, h2.zz @ phi, h2.xz @ phi)
    inner = interior(pos, 0.0, np.array([0.5, nz * dx]), st.kernel.support_radius(st.h))
    assert not h2.fallback[inner].any()
    eg = np.column_stack((gx, gz)) - grad
    rms_g = np.sqrt(np.sum(eg[inner] ** 2) / np.sum(grad[inner] ** 2))
    rms_l = np.sqrt(np.sum((L - lap)[inner] ** 2) / np.sum(lap[inner] ** 2))
    psi = np.where(inner, np.sin(np.pi * X / 0.5) ** 2 * np.sin(np.pi * Zh / (nz * dx)) ** 2, 0.0)
    w = psi * transform.volume_real(X, vol)
    weak_g = abs(np.sum(w * eg[:, 0])) + abs(np.sum(w * eg[:, 1]))
    weak_g /= np.sum(w * np.abs(grad).sum(axis=1))
    weak_l = abs(np.sum(w * (L - lap))) / np.sum(w * np.abs(lap))
    return rms_g, rms_l, weak_g, weak_l


@pytest.mark.parametrize("name", sorted(TRANSFORMS))
def test_transformed_operators_converge(name):
    transform, stretch = TRANSFORMS[name]
    lattice = np.array([errors(transform, stretch, n, 0.0) for n in NS])
    jittered = np.array([errors(transform, stretch, n, 0.25) for n in NS])
    # unjittered: pointwise second order at every halving
    for col in (0, 1):
        orders = np.log2(lattice[:-1, col] / lattice[1:, col])
        assert np.all(orders >= 1.8), (name, col, lattice[:, col], orders)
    assert lattice[-1, 0] < 2e-4 and lattice[-1, 1] < 2e-4
    # jittered: weak error second order over the three halvings, pointwise first order
    for col in (2, 3):
        order = np.log2(jittered[0, col] / jittered[-1, col]) / 3
        assert order >= 1.8, (name, col, jittered[:, col])
    for col in (0, 1):
        order = np.log2(jittered[0, col] / jittered[-1, col]) / 3
        assert 0.85 <= order <= 1.3, (name, col, jittered[:, col])
    assert jittered[-1, 1] < 1e-2                 # 1.25 mm, +-25 % jitter


def test_conventional_laplacian_does_not_converge_through_a_transform():
    """E&R (eq. 22) in place of SPH(2) on the bottom-fitted ellipsoidal transform with 10 %
    jitter: O(1) error that does not fall with dx (METHOD.md §11: 5.4 and 9.5)."""
    transform, stretch = TRANSFORMS["bottom_fitted_ellipsoidal"]
    out = []
    for n in (25, 50):
        dx = 0.5 / n
        nz = int(round(0.25 * stretch / dx))
        pos, vol = jittered_lattice(n, nz, dx, jitter=0.1, seed=5)
        X, Zh = pos.T
        z = transform.to_real(X, Zh)
        st = stencil(pos, vol, dx)
        g1 = op.gradient1(st)
        er = op.espanol_revenga(st)
        phi, grad, lap = field(X, z)
        L = transform.real_laplacian(X, z, g1.z @ phi, er.xx @ phi, er.zz @ phi, er.xz @ phi)
        inner = interior(pos, 0.0, np.array([0.5, nz * dx]), st.kernel.support_radius(st.h))
        out.append(np.sqrt(np.sum((L - lap)[inner] ** 2) / np.sum(lap[inner] ** 2)))
    assert out[0] > 0.5 and out[1] > out[0]


def test_chain_rule_loop_matches_numpy():
    """schemes.chain_rule (the compiled eqs. 18-21 weights) equals the numpy expressions of the
    row-wise chain rule to round-off, on a jittered lattice under the sigma transform."""
    from sph2mpi.isph.schemes import chain_rule
    T = TRANSFORMS["sigma"][0]
    pos, vol = jittered_lattice(40, 20, 0.0125, jitter=0.25, seed=3)
    st = stencil(pos, vol, 0.0125)
    g1 = op.gradient1(st)
    h2 = op.sph2(st, g1)
    x, z = pos[:, 0], T.to_real(pos[:, 0], pos[:, 1])
    alpha, s, c0 = (np.broadcast_to(a, x.shape).astype(float)
                    for a in (T.alpha(x), T.s(x, z), T.c0(x, z)))
    out = [np.empty(st.nl.nnz) for _ in range(3)]
    chain_rule(st.nl.indptr, h2.xx.data, h2.zz.data, h2.xz.data, g1.x.data, g1.z.data, alpha, s,
               c0, *out)
    row = np.repeat(np.arange(st.nl.n_owned), np.diff(st.nl.indptr))
    lap = (h2.xx.data + (alpha ** 2 + s ** 2)[row] * h2.zz.data + 2 * s[row] * h2.xz.data
           + c0[row] * g1.z.data)
    scale = np.abs(lap).max()
    assert np.abs(s).max() > 0.01 and np.abs(c0).max() > 0       # the transform's terms act
    np.testing.assert_allclose(out[0], lap, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(out[1], g1.x.data + s[row] * g1.z.data, rtol=0,
                               atol=1e-13 * np.abs(g1.x.data).max())
    np.testing.assert_allclose(out[2], alpha[row] * g1.z.data, rtol=0,
                               atol=1e-13 * np.abs(g1.z.data).max())
    assert np.array_equal(st.nl.rows, row)


@pytest.mark.parametrize("moments", ["analysis", "real"])
def test_proposed_real_equals_proposed_set_and_chain_rule(moments):
    """operators.proposed_real (the chain rule applied in SPH(2)'s row builder) gives the weights
    of proposed_set followed by schemes.chain_rule bit for bit, under the sigma transform, with
    analysis and real moments, with fallback rows (forced, and a sparse pair) and ghost columns."""
    from sph2mpi.core.operators import Stencil
    from sph2mpi.isph.schemes import chain_rule
    T = TRANSFORMS["sigma"][0]
    pos, vol = jittered_lattice(40, 20, 0.0125, jitter=0.25, seed=3)
    pos = np.vstack(([[2.0, 0.1], [2.012, 0.1]], pos))              # two with few neighbours
    vol = np.append([1.5e-4, 1.5e-4], vol)
    n = 700
    base = stencil(pos, vol, 0.0125, n_owned=n)
    x, z = pos[:, 0], T.to_real(pos[:, 0], pos[:, 1])
    if moments == "real":
        factors = np.column_stack((np.broadcast_to(T.s(x[:n], z[:n]), (n,)), T.alpha(x[:n])))
        st = Stencil(base.nl, base.pos, base.vol, base.kernel, base.h, moment_pos=np.column_stack(
            (x, z)), moment_map=factors)
    else:
        st = base
    force = np.zeros(n, dtype=bool)
    force[::37] = True
    alpha, s, c0 = (np.broadcast_to(a, (n,)).astype(float)
                    for a in (T.alpha(x[:n]), T.s(x[:n], z[:n]), T.c0(x[:n], z[:n])))
    g1, h2, w = op.proposed_set(st, force_fallback=force)
    assert h2.n_fallback > force.sum() and np.abs(c0).max() > 0
    c0_used = np.where(h2.fallback, c0, 0.0) if moments == "real" else c0
    ref = [np.empty(st.nl.nnz) for _ in range(3)]
    chain_rule(st.nl.indptr, h2.xx.data, h2.zz.data, h2.xz.data, g1.x.data, g1.z.data, alpha, s,
               c0_used, *ref)
    got = op.proposed_real(st, alpha, s, c0, force_fallback=force)
    for a, b in zip((got.lap, got.dx, got.dz), ref):
        assert np.array_equal(a.data, b)
    assert np.array_equal(got.interp.data, w.data)
    assert np.array_equal(got.grad1.fallback, g1.fallback)
    assert np.array_equal(got.hessian.fallback, h2.fallback)
