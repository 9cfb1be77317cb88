"""OPS's velocity correction (METHOD.md §7.1, last line): ``v += (dr . grad) v`` carries the
velocity to the shifted position exactly for linear fields; it leaves still water still (to
1e-10 m/s) and changes a flowing one. The concentration and normals OPS computes row by row
equal the matrix operators'."""

import numpy as np
import yaml

from sph2mpi.core import operators as op
from sph2mpi.isph.shifting import taylor_velocity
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
    from sph2mpi.core import operators as op
    from sph2mpi.isph.shifting import Shifting, outward
    pos, vol = jittered_lattice(30, 12, 0.01, jitter=0.3, seed=4)
    pos = np.vstack(([[0.5, 0.5], [0.5 + 0.012, 0.5]], pos))          # a pair far from the rest
    vol = np.append([1e-4, 1e-4], vol)
    st = stencil(pos, vol, 0.01, n_owned=330)                          # the last 32 are ghosts
    ops = Shifting(st)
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
