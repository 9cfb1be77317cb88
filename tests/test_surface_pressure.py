"""The ``dynamic`` free-surface pressure (sph2mpi.isph.free_surface): the spacing of the surface
particles along the surface against a numpy reference, and the value on a strained lattice."""

import numpy as np
import pytest

from sph2mpi.core.transforms import make_transform
from sph2mpi.isph.free_surface import surface_pressure, surface_spacing
from tests.lattice import jittered_lattice, stencil

DX = 0.01


def reference_spacing(pos, nl, rows, on_surface, tangent, dx):
    out = []
    for i, t in zip(rows, tangent):
        j = nl.indices[nl.indptr[i]:nl.indptr[i + 1]]
        j = j[(j != i) & on_surface[j]]
        r = pos[j] - pos[i]
        dist, a = np.hypot(r[:, 0], r[:, 1]), r @ t
        keep = np.abs(a) >= 0.5 * dist
        sides = [a[keep & (a > 0)][np.argsort(dist[keep & (a > 0)])[:1]],
                 a[keep & (a < 0)][np.argsort(dist[keep & (a < 0)])[:1]]]
        found = [abs(s[0]) for s in sides if len(s)]
        out.append(np.mean(found) if found else dx)
    return np.clip(out, 0.5 * dx, 2.0 * dx)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_spacing_matches_its_numpy_reference(seed):
    pos, vol = jittered_lattice(20, 6, DX, jitter=0.2, seed=seed)
    st = stencil(pos, vol, DX)
    top = pos[:, 1] > 4.5 * DX                       # the top row and a few of the second
    top |= (pos[:, 1] > 4.0 * DX) & (np.arange(len(pos)) % 7 == 0)
    rows = np.flatnonzero(top)
    angle = np.random.default_rng(seed).uniform(-0.5, 0.5, len(rows))
    tangent = np.column_stack((np.cos(angle), np.sin(angle)))
    got = surface_spacing(st.nl, rows, pos, top, tangent, DX)
    np.testing.assert_allclose(got, reference_spacing(pos, st.nl, rows, top, tangent, DX),
                               rtol=0, atol=1e-15)
    assert np.ptp(got) > 0.1 * DX                    # the jitter is seen


@pytest.mark.parametrize("stretch", [0.9, 1.0, 1.2])
def test_the_value_is_the_depth_of_the_particle_below_the_surface(stretch):
    """On a lattice strained to spacing s = stretch dx along the surface and dx / stretch across it
    (the strain of a wave's crest or trough), the top particle is V / (2 s) below the surface;
    under a gradient rho g it carries rho g V / (2 s): half_particle's value at stretch 1."""
    nx, nz = 12, 5
    X, Z = np.meshgrid((np.arange(nx) + 0.5) * DX * stretch,
                       (np.arange(nz) + 0.5) * DX / stretch, indexing="ij")
    pos = np.column_stack((X.ravel(), Z.ravel()))
    st = stencil(pos, np.full(len(pos), DX * DX), DX)
    top = np.isclose(pos[:, 1], (nz - 0.5) * DX / stretch)
    rows = np.flatnonzero(top)
    s = surface_spacing(st.nl, rows, pos, top, np.tile([1.0, 0.0], (len(rows), 1)), DX)
    np.testing.assert_allclose(s, stretch * DX, rtol=1e-12)
    grad = np.tile([0.0, -1000.0 * 9.81], (len(rows), 1))
    p = surface_pressure(make_transform("identity"), 1000.0, 9.81, DX, pos[rows, 0], np.full(len(rows), DX * DX),
                         "dynamic", (np.hypot(grad[:, 0], grad[:, 1]), s))
    np.testing.assert_allclose(p, 1000.0 * 9.81 * DX / (2.0 * stretch), rtol=1e-12)
    half = surface_pressure(make_transform("identity"), 1000.0, 9.81, DX, pos[rows, 0], np.full(len(rows), DX * DX),
                            "half_particle")
    assert np.allclose(p, half, rtol=1e-12) == (stretch == 1.0)


@pytest.mark.parametrize("scheme", ["proposed", "conventional"])
def test_the_step_reads_the_gradient_of_the_previous_pressure(tmp_path, scheme):
    """In a still tank whose pressure is a prescribed linear field with a gradient that is not
    rho g (tilted, 0.58 of it), every surface particle gets |grad p| exactly (the first-order
    real gradient is exact for it under either scheme) and the lattice spacing along the isobar;
    the first step of a run takes rho g, vertical."""
    from sph2mpi.core.particles import FLUID
    from sph2mpi.isph import free_surface as fsm, schemes
    from sph2mpi.parallel.slabs import Halo
    from sph2mpi.simulation import load_case
    sim = load_case("cases/hydrostatic_tank.yaml", overrides={
        "scheme": scheme, "resolution": {"dx": 0.02}, "free_surface": {"pressure": "dynamic"},
        "output": {"directory": str(tmp_path)}})
    isph, P, T, c = sim._ensure_stepper(), sim.particles, sim.transform, sim.case
    grad = np.array([0.3, -0.5]) * 1000.0 * 9.81
    P.p[:] = 2000.0 + P.x @ grad
    st = schemes.stencil(P, T, isph.kernel, isph.h, c.moments)
    fluid = P.kind == FLUID
    fs = fsm.detect(st, fluid, c.free_surface, P.x, T)
    flags = fs.flags(P.n).astype(bool)
    ops = schemes.build(c.scheme, st, T, P.x[:P.n_owned, 0], P.x[:P.n_owned, 1], fs.splash)
    top = fs.surface & ~fs.splash
    assert top.sum() >= 10
    # the spacing is along the isobar: the row's dx projected on the tangent normal to grad p
    tilted = 0.02 * abs(grad[1]) / np.hypot(*grad)
    for first, expect, spacing in ((False, np.hypot(*grad), tilted), (True, 1000.0 * 9.81, 0.02)):
        g, s = isph._dynamic_surface(P, st, ops, fs, flags, Halo.serial(P.n_owned), first)
        np.testing.assert_allclose(g[top], expect, rtol=1e-9)
        np.testing.assert_allclose(s[top], spacing, rtol=1e-9)
