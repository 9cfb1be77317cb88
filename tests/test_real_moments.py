"""Real-space Taylor moments (case key ``moments: real``, :mod:`sph2mpi.isph.schemes`).

The seed's operators are exact for polynomials of the analysis coordinates; with real moments
eq. 10 and SPH(2) are exact for polynomials of the *real* coordinates on any transform and any
(jittered) particle set: the hydrostatic pressure over a curved bed is then reproduced to
round-off. For constant alpha and beta = 0 (ellipsoidal particles) the two are the same operator.
"""

import numpy as np
import pytest

from sph2mpi.core import operators as op
from sph2mpi.isph import schemes
from sph2mpi.core.transforms import make_transform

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


def test_numba_rows_match_numpy_reference_with_real_moments():
    """Real-moment eq. 10 / SPH(2) rows and the surface scan against tests/reference.py."""
    import reference as ref
    transform, stretch = CURVED["bottom_fitted_ellipsoidal"]
    st, x, z, _ = particles(transform, stretch, n=16, jitter=0.2)
    args = (st.nl, st.pos, st.vol, st.kernel, st.h)
    mom = (st.moment_pos, st.moment_map)
    g1 = op.gradient1(st)
    gx, gz, bad = ref.gradient1(*args, moments=mom)
    h2 = op.sph2(st, g1)
    rxx, rzz, rxz, bad2, _ = ref.sph2(*args, moments=mom)
    for mine, theirs in ((g1.x, gx), (g1.z, gz), (h2.xx, rxx), (h2.zz, rzz), (h2.xz, rxz)):
        assert np.abs(mine.toarray() - theirs).max() <= 1e-11 * np.abs(theirs).max()
    np.testing.assert_array_equal(g1.fallback, bad)
    np.testing.assert_array_equal(h2.fallback, bad2)
    rng = np.random.default_rng(0)
    cand = rng.random(len(x)) < 0.5
    fluid = rng.random(len(x)) < 0.8
    s, a = st.moment_map[:, 0], st.moment_map[:, 1]
    mine = op.surface_scan(st, cand, fluid, st.moment_pos, s, a)
    theirs = ref.surface_scan(*args, cand, fluid, st.moment_pos, s, a)
    np.testing.assert_array_equal(mine, theirs)
    assert 0 < mine.sum() < cand.sum()


@pytest.mark.parametrize("R", [0.0, 0.05, 0.08])
def test_surface_scan_keeps_exactly_the_top_row_over_a_cosine_bed(R):
    """Still water over h = R cos(2 pi x / 0.5 m), bottom-fitted particles as the scene builds
    them: div r_hat < 1.7 also flags second-row particles where the analysis surface is steep
    (1.58 at R = 8 cm), and the corner particle beside each side wall sits at 1.50-1.54 (the
    reason for 1.7, not Lee et al.'s 1.5). After the scan exactly the top row is left."""
    from sph2mpi.core.neighbours import build_neighbors
    from sph2mpi.core.particles import FLUID
    from sph2mpi.scene.layout import Region, build_scene
    from sph2mpi.core.kernels import get_kernel
    transform = make_transform("bottom_fitted", bottom={"kind": "cosine", "R": R, "Lx": 0.5}) \
        if R else make_transform("identity")
    dx = 0.01
    P = build_scene(transform, 0.0, 0.5, 0.4, dx, 3, [Region(0.0, 0.5, 0.25, (0.0, 0.0))])
    k = get_kernel("wendland_c2")
    h = k.smoothing_length(dx)
    x, z = P.x[:, 0], P.x[:, 1]
    pos = np.column_stack((x, transform.to_analysis(x, z)))
    st = op.Stencil(build_neighbors(pos, k.support_radius(h)), pos, P.vol, k, h)
    d, _ = op.indicators(st)
    fluid = P.kind == FLUID
    top = fluid & (z > 0.25 - dx)
    assert top.sum() == 50
    cand = fluid & (d < 1.7)
    scan = op.surface_scan(st, cand, fluid, P.x, transform.s(x, z), transform.alpha(x))
    np.testing.assert_array_equal(scan, top)
    corner = top & ((x < dx) | (x > 0.5 - dx))
    assert np.all(d[corner] > 1.45)              # 1.5 would miss (some of) them
    if R == 0.08:
        assert (cand & ~top).sum() > 10          # the misflagged second-row particles
