"""OPS's velocity correction (METHOD.md §7.1, last line): ``v += (dr . grad) v`` carries the
velocity to the shifted position exactly for linear fields; it leaves still water still (to
1e-10 m/s) and changes a flowing one. The concentration and normals OPS computes row by row
equal the matrix operators', and the shift a numpy reference of METHOD.md §7.1."""

import numpy as np
import pytest
import yaml

from sph2mpi.case.schema import OPS
from sph2mpi.core import operators as op
from sph2mpi.isph.shifting import Shifting, ops_shift, outward, taylor_velocity
from sph2mpi.simulation import load_case

from lattice import jittered_lattice, stencil


def test_taylor_velocity_exact_for_linear_fields():
    dx = 0.01
    pos, vol = jittered_lattice(24, 18, dx, jitter=0.25, seed=4)
    st = stencil(pos, vol, dx)
    g1 = op.gradient1(st)
    a, B = np.array([0.3, -0.2]), np.array([[1.5, -0.7], [2.0, 0.4]])
    v = a + pos @ B.T
    rng = np.random.default_rng(5)
    shift = rng.uniform(-0.1, 0.1, pos.shape) * dx
    out = taylor_velocity(g1, v, shift)
    ok = ~g1.fallback                       # the corrected gradient is exact for linear fields
    assert ok.sum() > 0.9 * len(pos)
    np.testing.assert_allclose(out[ok], (a + (pos + shift) @ B.T)[ok], rtol=0, atol=1e-12)
    # without it the shifted particle keeps its old velocity: an O(|dr| |B|) error
    assert np.max(np.abs(v - (a + (pos + shift) @ B.T))) > 1e-3
    np.testing.assert_array_equal(taylor_velocity(g1, v, np.zeros_like(shift)), v)


def _run(tmp_path, case_file, correction, steps, quick):
    with open(case_file) as f:
        case = yaml.safe_load(f)
    case["output"]["directory"] = str(tmp_path / f"vc{int(correction)}")
    case.setdefault("stabilisation", {}).setdefault("ops", {})["enabled"] = True
    case["stabilisation"]["ops"]["velocity_correction"] = correction
    sim = load_case(case, quick=quick)
    assert sim.case.stabilisation.ops.velocity_correction is correction
    sim.run(max_steps=steps, write=False, quiet=True)
    return sim.particles


def test_velocity_correction_leaves_still_water_and_changes_a_flow(tmp_path):
    a, b = (_run(tmp_path, "cases/hydrostatic_cosine_bottom.yaml", c, 5, False) for c in (False, True))
    # in still water the correction is a second-order small quantity (|dr| ~ |v| dt, grad v ~ |v|)
    assert np.max(np.abs(a.v - b.v)) < 1e-10 and np.max(np.abs(a.x - b.x)) < 1e-12
    a, b = (_run(tmp_path, "cases/dambreak_lobovsky.yaml", c, 5, True) for c in (False, True))
    dv = np.max(np.abs(a.v - b.v))
    assert 1e-9 < dv < 1e-2 * np.max(np.abs(a.v)), dv


def test_concentration_and_normals_without_matrices():
    """OPS's row-by-row concentration and corrected gradient of it equal the matrix operators
    (interpolation, self excluded, of 1; gradient1 applied to C) to round-off, including the
    rows that fall back to L = I (a thin, sparse strip) and with ghost columns."""
    pos, vol = jittered_lattice(30, 12, 0.01, jitter=0.3, seed=4)
    pos = np.vstack(([[0.5, 0.5], [0.5 + 0.012, 0.5]], pos))          # a pair far from the rest
    vol = np.append([1e-4, 1e-4], vol)
    st = stencil(pos, vol, 0.01, n_owned=330)                          # the last 32 are ghosts
    ops = Shifting(st, np.zeros(len(pos), dtype=bool), 0.01, OPS())
    C = ops.interp @ np.ones(len(pos))
    np.testing.assert_allclose(ops.concentration()[:330], C, rtol=1e-13, atol=0)
    conc = np.concatenate((C, 1.0 + 0.1 * np.sin(40 * pos[330:, 0])))  # any ghost values
    g1 = op.gradient1(st)
    assert g1.n_fallback > 0
    ref = g1.apply(conc)
    got = op.corrected_gradient(st, conc)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-11 * np.abs(ref).max())
    np.testing.assert_allclose(ops.normals(conc)[:330], outward(g1.apply(conc)), rtol=0,
                               atol=1e-10)


def _shift_reference(st, normal, surface, splash, movable, speed, dt, dx, cfg):
    """METHOD.md §7.1's shift from the pair list, in numpy (no compiled loop)."""
    nl, k, h = st.nl, st.kernel, st.h
    n = nl.n_owned
    i = np.repeat(np.arange(n), np.diff(nl.indptr))
    j = nl.indices
    rij = st.pos[j] - st.pos[i]
    r = np.hypot(rij[:, 0], rij[:, 1])
    keep = (j != i) & (r > 0)
    i, j, rij, r = i[keep], j[keep], rij[keep], r[keep]
    w = k.w(r, h)
    tensile = 1.0 + cfg.R * (w / k.w(dx, h)) ** cfg.n
    g = np.zeros((n, 2))
    np.add.at(g, i, (st.vol[j] * tensile)[:, None] * k.grad(rij, h))
    vicinity = np.zeros(n, dtype=bool)
    vicinity[i[surface[j] & (r < k.support_radius(h) - 0.5 * dx)]] = True
    both = surface[i] & surface[j]
    corner = np.zeros(n, dtype=bool)
    corner[i[both & (np.sum(normal[i] * normal[j], axis=1) < np.cos(np.pi / 6))]] = True
    s = -(cfg.A * h * dt * speed)[:, None] * g
    tangential = surface[:n] | vicinity
    nrm = normal[:n]
    s[tangential] -= np.sum(s * nrm, axis=1)[tangential, None] * nrm[tangential]
    mag = np.hypot(s[:, 0], s[:, 1])
    big = mag > cfg.max_shift * dx
    s[big] *= (cfg.max_shift * dx / mag[big])[:, None]
    s[~movable[:n] | splash[:n] | (surface[:n] & corner)] = 0.0
    return s


def test_shift_against_a_numpy_reference():
    """The compiled shift (tensile gradient and vicinity in the concentration's pass, the corner
    test over surface rows only) equals the numpy reference: inner, vicinity, surface, corner,
    splash and fixed rows, the limiter active, ghost columns."""
    dx = 0.01
    pos, vol = jittered_lattice(30, 12, dx, jitter=0.3, seed=7)
    n_total, n = len(pos), 330
    st = stencil(pos, vol, dx, n_owned=n)
    rng = np.random.default_rng(8)
    surface = pos[:, 1] > 0.095                                        # the top two rows
    angle = np.pi / 2 + rng.normal(0.0, 0.15, n_total)                # a few > 30 deg apart
    normal = np.column_stack((np.cos(angle), np.sin(angle))) * surface[:, None]
    splash = np.zeros(n_total, dtype=bool)
    splash[[5, 100]] = True
    movable = np.ones(n_total, dtype=bool)
    movable[:12] = False
    speed = rng.uniform(0.0, 2.0, n)
    cfg = OPS(A=2.0, R=0.2, n=4, max_shift=0.05)
    got = ops_shift(st, normal, surface, splash, movable, speed, 5e-3, dx, cfg)
    ref = _shift_reference(st, normal, surface, splash, movable, speed, 5e-3, dx, cfg)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * dx)
    mag = np.hypot(got[:, 0], got[:, 1])
    assert np.sum(np.isclose(mag, 0.05 * dx, rtol=1e-12)) > 10          # limited rows
    assert 10 < np.sum((mag > 0) & (mag < 0.05 * dx * (1 - 1e-9)))        # unlimited rows
    top = surface[:n] & movable[:n] & ~splash[:n]
    assert 0 < np.sum(top & (mag == 0)) < np.sum(top)                  # corners, and the rest
    inner = ~surface[:n] & (pos[:n, 1] < 0.06) & movable[:n] & ~splash[:n]
    assert np.all(mag[inner] > 0)
    assert np.all(mag[~movable[:n] | splash[:n]] == 0)
    with pytest.raises(RuntimeError, match="concentration first"):
        Shifting(st, surface, dx, cfg).shift(normal, splash, movable, speed, 5e-3)


def test_tensile_power_by_squaring():
    """The tensile term's integer power (two squarings for n = 4, repeated squaring otherwise)
    equals x ** n to round-off for the exponents a case may set."""
    from sph2mpi.isph.shifting import _ipow
    for x in (0.0, 0.37, 0.999, 1.0, 1.7):
        for n in range(1, 9):
            assert abs(_ipow(x, n) - x ** n) <= 4e-16 * max(1.0, x ** n)
