"""Real-space Taylor moments (case key ``moments: real``, :mod:`sph2mpi.schemes`).

The seed's operators are exact for polynomials of the analysis coordinates; with real moments
eq. 10 and SPH(2) are exact for polynomials of the *real* coordinates on any transform and any
(jittered) particle set: the hydrostatic pressure over a curved bed is then reproduced to
round-off. For constant alpha and beta = 0 (ellipsoidal particles) the two are the same operator.
"""

import numpy as np
import pytest

from sph2mpi import operators as op
from sph2mpi import schemes
from sph2mpi.transforms import make_transform

from lattice import interior, jittered_lattice, stencil

COSINE = {"kind": "cosine", "R": 0.08, "Lx": 0.5}
CURVED = {
    "bottom_fitted": (make_transform("bottom_fitted", bottom=COSINE), 1.0),
    "bottom_fitted_ellipsoidal": (make_transform("bottom_fitted_ellipsoidal", alpha=2.0,
                                                 bottom=COSINE), 2.0),
    "sigma": (make_transform("sigma", bottom=COSINE, eta0=0.25, H_hat=0.25, D_min=0.02), 1.0),
}


def particles(transform, stretch, n=50, jitter=0.25, real=True):
    dx = 0.5 / n
    nz = int(round(0.25 * stretch / dx))
    pos, vol = jittered_lattice(n, nz, dx, jitter=jitter, seed=3)
    X, Zh = pos.T
    z = transform.to_real(X, Zh)
    st = stencil(pos, vol, dx)
    if real:
        mmap = np.column_stack((np.broadcast_to(transform.s(X, z), X.shape),
                                np.broadcast_to(transform.alpha(X), X.shape)))
        st = op.Stencil(st.nl, pos, vol, st.kernel, st.h, moment_pos=np.column_stack((X, z)),
                        moment_map=mmap)
    inner = interior(pos, 0.0, np.array([0.5, nz * dx]), st.kernel.support_radius(st.h))
    return st, X, z, inner


@pytest.mark.parametrize("name", sorted(CURVED))
def test_real_moments_exact_for_real_quadratics(name):
    transform, stretch = CURVED[name]
    st, x, z, inner = particles(transform, stretch)
    ops = schemes.build("proposed", st, transform, x, z)
    assert not ops.hessian.fallback[inner].any() and not ops.grad1.fallback[inner].any()
    lin = 3.0 + 2.0 * x - 5.0 * z                      # eq. 10: exact for real-linear fields
    assert np.max(np.abs((ops.dx @ lin - 2.0)[inner])) < 1e-10
    assert np.max(np.abs((ops.dz @ lin + 5.0)[inner])) < 1e-10
    phi = lin + 7.0 * x * x - 4.0 * x * z + 11.0 * z * z   # SPH(2): exact for real quadratics
    assert np.max(np.abs((ops.lap @ phi - 36.0)[inner])) < 1e-7 * 36.0


@pytest.mark.parametrize("name", sorted(CURVED))
def test_hydrostatic_pressure_gradient_exact_at_the_free_surface(name):
    """p = rho g (eta - z) is linear in real z: with real moments its gradient is exact even in
    the one-sided top rows (every row with a corrected gradient); the seed's analysis moments
    leave an O(dx h'') error there (measured > 1e-3 rho g for R = 8 cm)."""
    transform, stretch = CURVED[name]
    errs = {}
    for real in (True, False):
        st, x, z, inner = particles(transform, stretch, jitter=0.0, real=real)
        ops = schemes.build("proposed", st, transform, x, z)
        p = 1000.0 * 9.81 * (0.3 - z)
        ok = ~ops.grad1.fallback
        e = np.hypot(ops.gx @ p, ops.gz @ p + 9810.0)[ok]
        errs[real] = e.max() / 9810.0
    assert errs[True] < 1e-10, errs
    assert errs[False] > 1e-3, errs


def test_real_moments_equal_analysis_moments_for_ellipsoidal_particles():
    transform = make_transform("ellipsoidal", alpha=2.5)
    st, x, z, _ = particles(transform, 2.5, real=False)
    a = schemes.build("proposed", st, transform, x, z)
    st, x, z, _ = particles(transform, 2.5, real=True)
    b = schemes.build("proposed", st, transform, x, z)
    for name in ("lap", "gx", "gz", "dx", "dz"):
        A, B = getattr(a, name), getattr(b, name)
        assert abs(A - B).max() <= 1e-12 * abs(A).max(), name


def test_moment_arguments_checked():
    transform, stretch = CURVED["bottom_fitted"]
    st, x, z, _ = particles(transform, stretch, real=False)
    with pytest.raises(ValueError, match="moment_pos and moment_map go together"):
        op.Stencil(st.nl, st.pos, st.vol, st.kernel, st.h, moment_pos=st.pos)
    with pytest.raises(ValueError, match="moment_map"):
        op.Stencil(st.nl, st.pos, st.vol, st.kernel, st.h, moment_pos=st.pos,
                   moment_map=np.ones((3, 2)))
