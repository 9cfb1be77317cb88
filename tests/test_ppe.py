"""The pressure solve on PETSc (METHOD.md §5.2): a manufactured Poisson problem converges at second
order with the proposed (SPH(2)) Laplacian; options and failures behave as documented."""

import itertools

import numpy as np
import pytest

from sph2mpi.core import operators as op
from sph2mpi.core.particles import Particles
from sph2mpi.isph import pressure
from sph2mpi.parallel import slabs
from sph2mpi.parallel.pressure_solver import PPEError, PressureSolver
from sph2mpi.simulation import load_case

import scenes

from lattice import interior, jittered_lattice, stencil

_PREFIX = (f"t{k}_" for k in itertools.count())


def solver(**opts):
    base = {"ksp_type": "gmres", "ksp_rtol": "1e-12", "ksp_max_it": "200", "pc_type": "hypre",
            "pc_hypre_type": "boomeramg"}
    base.update(opts)
    return PressureSolver(base, prefix=next(_PREFIX))


def exact(pos):
    x, z = pos.T
    p = np.sin(2 * x) * np.cosh(3 * z) + x * x * z
    return p, 5.0 * np.sin(2 * x) * np.cosh(3 * z) + 2 * z


def poisson_error(n, jitter=0.25):
    """Solve lap p = f on [0,1]^2 with p = exact on particles within one support of the edge."""
    dx = 1.0 / n
    pos, vol = jittered_lattice(n, n, dx, jitter=jitter, seed=8)
    st = stencil(pos, vol, dx)
    lap = op.sph2(st, op.gradient1(st)).laplacian().tocsr()
    p_ex, f = exact(pos)
    inner = interior(pos, 0.0, 1.0, st.kernel.support_radius(st.h))
    data = lap.data.copy()
    row = np.repeat(np.arange(len(pos)), np.diff(lap.indptr))
    data[~inner[row]] = 0.0
    data[st.nl.diag[~inner]] = 1.0
    rhs = np.where(inner, f, p_ex)
    s = solver()
    p = s.solve(lap.indptr, lap.indices, data, rhs, np.zeros(len(pos)))
    assert s.iterations < 40
    err = p - p_ex
    return np.sqrt(np.mean(err[inner] ** 2) / np.mean(p_ex[inner] ** 2))


def test_manufactured_poisson_converges_second_order():
    errs = np.array([poisson_error(n) for n in (40, 80, 160, 320)])
    orders = np.log2(errs[:-1] / errs[1:])
    assert errs[-1] < 2e-6
    assert np.all(orders >= 1.8), (errs, orders)


def test_direct_solve_with_preonly_lu():
    """``-ppe_ksp_type preonly -ppe_pc_type lu`` is a direct solve: it starts from a zero guess
    (PETSc refuses preonly with a non-zero one) and returns the exact solution of a small system."""
    rng = np.random.default_rng(3)
    n = 6
    A = np.diag(np.full(n, 4.0)) + np.diag(np.full(n - 1, -1.0), 1) + np.diag(np.full(n - 1, -1.0), -1)
    indptr = np.array([0, 2, 5, 8, 11, 14, 16], dtype=np.int32)
    cols = np.concatenate([np.flatnonzero(A[i]) for i in range(n)]).astype(np.int32)
    data = np.concatenate([A[i][A[i] != 0] for i in range(n)])
    b = rng.normal(size=n)
    s = solver(ksp_type="preonly", pc_type="lu", pc_rebuild_every="10")
    p = s.solve(indptr, cols, data, b, rng.normal(size=n))
    assert s.ksp_type == "preonly" and s.pc_type == "lu"
    np.testing.assert_allclose(p, np.linalg.solve(A, b), rtol=1e-12)
    # a direct solve keeps no factorization: the next matrix is solved exactly, not with the old one
    p = s.solve(indptr, cols, data * np.linspace(1, 2, len(data)), b, np.zeros(n))
    A2 = np.zeros((n, n))
    A2[np.repeat(np.arange(n), np.diff(indptr)), cols] = data * np.linspace(1, 2, len(data))
    np.testing.assert_allclose(p, np.linalg.solve(A2, b), rtol=1e-12)
    assert s.rebuilds == 2


def test_options_reach_the_ksp_and_failures_are_reported():
    s = solver(ksp_type="bcgs", pc_type="jacobi")
    assert s.ksp_type == "bcgs" and s.pc_type == "jacobi"
    # a singular system (all-zero row) with a non-zero rhs cannot converge: the error names
    # step, time, reason and residual
    n = 5
    indptr = np.arange(n + 1, dtype=np.int32)
    cols = np.arange(n, dtype=np.int32)
    data = np.ones(n)
    data[2] = 0.0
    s = solver(ksp_type="gmres", pc_type="none", ksp_max_it="5")
    with pytest.raises(PPEError, match=r"step 7, t = 0\.25 s: KSP gmres/none reason DIVERGED_\w+ "
                                       r"after \d+ iterations, residual norm"):
        s.solve(indptr, cols, data, np.ones(n), np.zeros(n), step=7, time=0.25)


def test_defaults_of_one_run_do_not_leak_into_the_next():
    """Case defaults are replaced by the next case's (same prefix); command-line options stay."""
    from petsc4py import PETSc
    a = PressureSolver({"ksp_type": "bcgs", "pc_type": "jacobi"}, prefix="leak_")
    assert a.ksp_type == "bcgs"
    b = PressureSolver({"ksp_type": "gmres"}, prefix="leak_")
    assert b.ksp_type == "gmres" and b.pc_type != "jacobi"
    PETSc.Options().setValue("cl_ksp_type", "cg")            # as if given on the command line
    for _ in range(2):
        c = PressureSolver({"ksp_type": "gmres"}, prefix="cl_")
        assert c.ksp_type == "cg"
    PETSc.Options().delValue("cl_ksp_type")


def test_split_rows_rebuild_the_matrix():
    """split_rows' two blocks (owned columns local, ghost columns global and sorted) hold exactly
    the local rows with every column numbered globally: a dense comparison, with ghost rows
    whose global ids are not in local order."""
    from sph2mpi.parallel.pressure_solver import split_rows
    pos, vol = jittered_lattice(12, 8, 0.01, jitter=0.3, seed=2)
    n_owned, n_total = 60, len(pos)
    st = stencil(pos, vol, 0.01, n_owned=n_owned)
    data = np.random.default_rng(1).normal(size=st.nl.nnz)
    offset = 500
    rows = np.empty(n_total, dtype=np.int64)
    rows[:n_owned] = offset + np.arange(n_owned)
    rows[n_owned:] = np.random.default_rng(3).permutation(n_total - n_owned) * 7 + 1000
    (di, dj, da), (oi, oj, oa) = split_rows(st.nl.indptr, st.nl.indices, data, n_owned, rows)
    full = np.zeros((n_owned, rows.max() + 1))
    r = np.repeat(np.arange(n_owned), np.diff(st.nl.indptr))
    full[r, rows[st.nl.indices]] = data
    got = np.zeros_like(full)
    got[np.repeat(np.arange(n_owned), np.diff(di)), offset + dj] = da
    got[np.repeat(np.arange(n_owned), np.diff(oi)), oj] += oa
    assert oi[-1] > 0 and np.array_equal(got, full)
    assert all(np.all(np.diff(oj[oi[i]:oi[i + 1]]) > 0) and np.all(np.diff(dj[di[i]:di[i + 1]]) > 0)
               for i in range(n_owned))
    assert np.all(dj < n_owned) and np.all(oj >= 1000)


def test_preconditioner_reuse_and_its_options():
    """-ppe_pc_rebuild_every k keeps the preconditioner for k solves (fewer setups, the same
    solution to the tolerance), invalidate() forces a new one, and a bad value is one line."""
    from sph2mpi.parallel.pressure_solver import SolverOptionsError
    n = 24
    pos, vol = jittered_lattice(n, n, 1.0 / n, jitter=0.25, seed=3)
    st = stencil(pos, vol, 1.0 / n)
    lap = op.sph2(st, op.gradient1(st)).laplacian().tocsr()
    inner = interior(pos, 0.0, 1.0, st.kernel.support_radius(st.h))
    row = np.repeat(np.arange(len(pos)), np.diff(lap.indptr))
    p_ex, f = exact(pos)
    results = {}
    for every in (1, 3):
        ksp = solver(ksp_rtol="1e-10", pc_rebuild_every=str(every))
        out = []
        for k in range(6):                  # a slowly changing matrix: the edge rows' scale
            data = np.where(inner[row], lap.data, 0.0)
            data[st.nl.diag[~inner]] = 1.0 + 0.01 * k
            rhs = np.where(inner, f, (1.0 + 0.01 * k) * p_ex)
            if k == 1 and every == 3:
                ksp.invalidate()
            out.append(ksp.solve(lap.indptr, lap.indices, data, rhs, np.zeros(len(pos))))
        results[every] = (out, ksp.rebuilds)
        ksp.destroy()
    assert results[1][1] == 6 and results[3][1] == 3       # built at solves 0, 1 (asked) and 4
    for a, b in zip(results[1][0], results[3][0]):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-7 * np.abs(a).max())
    with pytest.raises(SolverOptionsError, match=r"-t\d+_pc_rebuild_every must be an integer >= 1 "
                                                 r"\(got 'often'\)"):
        solver(pc_rebuild_every="often")


def test_sort_rows_sorts_each_row_and_carries_the_values():
    from sph2mpi.parallel.pressure_solver import sort_rows
    rng = np.random.default_rng(5)
    indptr = np.array([0, 5, 5, 12, 13])
    cols = np.concatenate([rng.permutation(50)[:5], rng.permutation(50)[:7], [3]])
    data = cols * 10.0 + 0.5
    ip, c, d = sort_rows(indptr, cols, data)
    for i in range(4):
        row = slice(indptr[i], indptr[i + 1])
        assert np.array_equal(c[row], np.sort(cols[row])) and np.array_equal(d[row], c[row] * 10 + 0.5)


def test_a_failed_solve_with_a_kept_preconditioner_is_solved_again_with_a_new_one():
    """The hierarchy of a matrix whose Dirichlet rows then change by half a domain needs 76
    iterations where a new one needs 5: with -ppe_ksp_max_it 20 the kept one fails, and the
    solver solves again with a new one instead of stopping the run (one retry, two builds)."""
    n = 40
    pos, vol = jittered_lattice(n, n, 1.0 / n, jitter=0.25, seed=3)
    st = stencil(pos, vol, 1.0 / n)
    lap = op.sph2(st, op.gradient1(st)).laplacian().tocsr()
    row = np.repeat(np.arange(len(pos)), np.diff(lap.indptr))
    p_ex, f = exact(pos)
    inner = interior(pos, 0.0, 1.0, st.kernel.support_radius(st.h))
    ksp = solver(ksp_rtol="1e-8", ksp_max_it="20", pc_rebuild_every="100")
    for mask in (inner, inner & (pos[:, 0] < 0.5)):
        data = np.where(mask[row], lap.data, 0.0)
        data[st.nl.diag[~mask]] = 1.0
        p = ksp.solve(lap.indptr, lap.indices, data, np.where(mask, f, p_ex), np.zeros(len(pos)))
    assert (ksp.retries, ksp.rebuilds) == (1, 2) and ksp.iterations <= 10
    assert np.abs(p[~mask] - p_ex[~mask]).max() < 1e-8
    ksp.destroy()


def _kept_preconditioner_error(scaled, n=48):
    """``||p - p*|| / ||p*||`` of the second of two solves with one hierarchy (rtol 1e-6): between
    them a band of Dirichlet rows along the edges turns interior, as surface particles do in a
    breaking flow; the interior right-hand side is noise of size 1/dx^2 (a noisy divergence).
    ``scaled``: the Dirichlet rows times :func:`pressure.dirichlet_scale`, as the step's."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla
    dx = 1.0 / n
    pos, vol = jittered_lattice(n, n, dx, jitter=0.25, seed=3)
    st = stencil(pos, vol, dx)
    lap = op.sph2(st, op.gradient1(st)).laplacian().tocsr()
    row = np.repeat(np.arange(len(pos)), np.diff(lap.indptr))
    rng = np.random.default_rng(4)
    r = st.kernel.support_radius(st.h)
    c = pressure.dirichlet_scale(1.0, dx, len(pos)) if scaled else np.ones(len(pos))
    ksp = solver(ksp_rtol="1e-6", pc_rebuild_every="100")
    p = np.zeros(len(pos))
    for mask in (interior(pos, 0.0, 1.0, r), interior(pos, 0.0, 1.0, 0.4 * r)):
        data = np.where(mask[row], lap.data, 0.0)
        data[st.nl.diag[~mask]] = 1.0
        data *= np.where(mask, 1.0, c)[row]
        rhs = np.where(mask, rng.normal(size=len(pos)) / dx ** 2, c * rng.normal(size=len(pos)))
        p = ksp.solve(lap.indptr, lap.indices, data, rhs, p)
    assert ksp.rebuilds == 1
    ksp.destroy()
    exact_p = sla.spsolve(sp.csr_matrix((data, lap.indices, lap.indptr), shape=(len(pos),) * 2)
                          .tocsc(), rhs)
    return np.linalg.norm(p - exact_p) / np.linalg.norm(exact_p)


def test_a_kept_preconditioner_meets_the_tolerance_when_rows_change_kind():
    """With the PPE's Dirichlet rows scaled to the size of an interior row's diagonal
    (pressure.dirichlet_scale), a solve with a preconditioner kept from before rows turned
    from Dirichlet to interior is within the tolerance of the exact solution (1.7e-6 for rtol
    1e-6). With rows of size 1 (before), the kept hierarchy was ten thousand times wrong on
    those rows, ||B b|| grew, the solve stopped early and the error was 2.6e-4."""
    assert _kept_preconditioner_error(scaled=True) < 3e-6
    assert _kept_preconditioner_error(scaled=False) > 1e-4


def test_initial_guesses_and_the_rate_they_extrapolate_with():
    p, rate = np.array([1.0, 2.0, -4.0]), np.array([10.0, 0.0, -2.0])
    np.testing.assert_array_equal(pressure.initial_guess(p, rate, 0.1, "previous"), p)
    np.testing.assert_allclose(pressure.initial_guess(p, rate, 0.1, "extrapolated"),
                               [2.0, 2.0, -4.2], rtol=1e-15)
    new = np.array([3.0, 2.0, -5.0])
    np.testing.assert_allclose(pressure.pressure_rate(new, p, 0.5, True), [4.0, 0.0, -2.0])
    np.testing.assert_array_equal(pressure.pressure_rate(new, p, 0.5, False), 0.0)
    np.testing.assert_allclose(pressure.pressure_rate(new, p, 0.5, True, resolved=1.0),
                               [4.0, 0.0, 0.0])      # a change within the tolerance: no rate


def test_the_pressure_rate_moves_with_its_particles():
    """Reorders, ghost layers and migration carry ``p_rate`` with the particle (the MPI pack)."""
    n = 7
    P = Particles(np.random.default_rng(1).normal(size=(n, 2)), np.zeros((n, 2)), np.ones(n),
                  np.zeros(n, np.int8), np.arange(n) + 10, np.ones(n), p_rate=np.arange(n) * 1.5)
    rows = np.array([4, 0, 6])
    np.testing.assert_array_equal(P.subset(rows).p_rate, P.p_rate[rows])
    np.testing.assert_array_equal(Particles.concatenate([P, P.subset(rows)]).p_rate,
                                  np.concatenate((P.p_rate, P.p_rate[rows])))
    Q = slabs._unpack(slabs._pack(P, np.arange(P.n)))
    for name in ("x", "v", "p", "kind", "gid", "vol", "p_rate"):
        np.testing.assert_array_equal(getattr(Q, name), getattr(P, name))
    assert np.array_equal(Particles(P.x, P.v, P.p, P.kind, P.gid, P.vol).p_rate, np.zeros(n))


def _pressures(tmp_path, guess, steps):
    sim = load_case(scenes.dam_over_bump(tmp_path / guess, solver={"initial_guess": guess}))
    its, rate_error = [], 0.0
    for k in range(steps):
        before = sim.particles
        p_old = dict(zip(before.gid[:before.n_owned], before.p[:before.n_owned]))
        info = sim.step()
        its.append(info.ksp_iterations)
        P = sim.particles
        old = np.array([p_old[g] for g in P.gid])
        measured = guess == "extrapolated" and k > 0 and info.ksp_iterations > 0   # previous: 0
        resolved = float(sim.case.solver["ksp_rtol"]) * np.max(np.abs(P.p))
        expect = np.where(measured & (np.abs(P.p - old) > resolved), (P.p - old) / info.dt, 0.0)
        rate_error = max(rate_error, float(np.max(np.abs(P.p_rate - expect))))
    order = np.argsort(sim.particles.gid)
    return sim.particles.p[order], np.array(its), rate_error


def test_an_extrapolated_guess_takes_fewer_iterations_to_the_same_pressure(tmp_path):
    """``solver.initial_guess``: the dam over a bump for 40 steps (the impact on the bump),
    solved to the case's rtol 1e-8 from p^n and from p^n + dt dp/dt: the same pressures within
    the solve's tolerance, fewer iterations from the extrapolated guess, and the rate each
    particle carries is its last step's."""
    p_prev, its_prev, err_prev = _pressures(tmp_path, "previous", 40)
    p_ext, its_ext, err_ext = _pressures(tmp_path, "extrapolated", 40)
    assert err_prev < 1e-9 and err_ext < 1e-9
    assert np.max(np.abs(p_ext - p_prev)) < 1e-5 * np.max(np.abs(p_prev))
    assert its_ext[1:].sum() < 0.9 * its_prev[1:].sum()
