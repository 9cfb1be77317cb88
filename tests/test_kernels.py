"""Kernels: normalisation, derivative consistency, antisymmetric gradients (METHOD.md §4.1)."""

import numpy as np
import pytest

from sph2mpi.core.kernels import KERNELS, get_kernel, w_dwdr, w_f
from sph2mpi.core.operators import gradient0

from lattice import jittered_lattice, stencil


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_kernel_integrates_to_one(name):
    k = KERNELS[name]
    h = 0.7
    d = h / 40.0                                 # fine lattice quadrature of the 2D integral
    rc = k.support_radius(h)
    g = np.arange(-rc - d, rc + 2 * d, d)
    X, Z = np.meshgrid(g, g, indexing="ij")
    total = np.sum(k.w(np.hypot(X, Z), h)) * d * d
    assert abs(total - 1.0) < 1e-6


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_derivative_matches_finite_difference_and_numba(name):
    k = KERNELS[name]
    h = 0.013
    r = np.linspace(0.01, 0.999, 211) * k.support_radius(h)
    eps = 1e-7 * h
    fd = (k.w(r + eps, h) - k.w(r - eps, h)) / (2 * eps)
    scale = np.abs(k.dwdr(r, h)).max()
    assert np.abs(fd - k.dwdr(r, h)).max() < 1e-6 * scale
    nb = np.array([w_dwdr(k.kid, ri, h) for ri in r])       # numba scalar vs numpy vectorised
    np.testing.assert_allclose(nb[:, 0], k.w(r, h), rtol=1e-13, atol=1e-13 * k.w(0.0, h))
    np.testing.assert_allclose(nb[:, 1], k.dwdr(r, h), rtol=1e-13, atol=1e-13 * scale)
    assert k.w(k.support_radius(h), h) == 0.0 and k.w(2 * k.support_radius(h), h) == 0.0
    assert np.all(k.w(r, h) > 0) and np.all(k.dwdr(r, h) < 0)
    # w_f: the value and F = -W'(r) / r of the pair loops, to round-off; zero beyond the support
    wf = np.array([w_f(k.kid, ri, h) for ri in r])
    np.testing.assert_allclose(wf[:, 0], k.w(r, h), rtol=1e-13, atol=1e-13 * k.w(0.0, h))
    np.testing.assert_allclose(wf[:, 1], -k.dwdr(r, h) / r, rtol=1e-12)
    assert w_f(k.kid, 1.0001 * k.support_radius(h), h) == (0.0, 0.0)


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_operator_gradient_weights_are_antisymmetric(name):
    dx = 0.01
    pos, vol = jittered_lattice(12, 10, dx, jitter=0.25, seed=3)
    G = gradient0(stencil(pos, vol, dx, kernel=name))
    for comp in (G.x, G.z):
        off = comp - np.diag(comp.diagonal())
        off = off.toarray() if hasattr(off, "toarray") else off
        assert np.abs(off).max() > 1.0                       # non-trivial weights
        assert np.abs(off + off.T).max() < 1e-12 * np.abs(off).max()


def test_lattice_number_density_and_unknown_kernel():
    k = get_kernel("wendland_c2")
    dx = 1.0
    h = k.smoothing_length(dx)
    g = np.arange(-4, 5) * dx
    X, Z = np.meshgrid(g, g)
    n0 = np.sum(k.w(np.hypot(X, Z), h)) * dx * dx
    assert abs(n0 - 1.005) < 5e-3                            # METHOD.md §4.1: n0 ~ 1.005
    with pytest.raises(ValueError, match="unknown kernel 'cubic'.*quintic_spline.*wendland_c2"):
        get_kernel("cubic")
