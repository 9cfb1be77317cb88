"""MPI slabs (issue 4): results do not depend on the rank count, every particle is owned exactly
once after every step, and particles migrate. Runs under ``mpirun -n 2`` and ``-n 3``
(./run test); the 1-rank reference runs on rank 0 with ``COMM_SELF`` in the same job."""

import numpy as np
import pytest
import yaml

from sph2mpi.simulation import load_case

import scenes

RTOL = 1e-8
FIELDS_RTOL = 1e-6      # velocities and pressures of current_over_sigma_bump (its docstring)


def cosine_tank(tmp):
    with open("cases/hydrostatic_cosine_bottom.yaml") as f:
        case = yaml.safe_load(f)
    case["output"]["directory"] = str(tmp)
    case["solver"] = {"ksp_rtol": 1e-13, "ksp_atol": 1e-12}
    return case


def dam_over_bump(tmp):
    return scenes.dam_over_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12})


def dam_over_bump_ops_velocity(tmp):
    """The same flow with OPS's velocity correction (ghost and dummy velocities in the shift)."""
    return scenes.dam_over_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12},
                                stabilisation={"gamma": 0.01, "ds": {"enabled": True},
                                               "xsph": {"enabled": True},
                                               "ops": {"enabled": True, "velocity_correction": True}})


def dam_over_bump_impermeable(tmp):
    """The same flow with ``domain.wall_source: impermeable`` (the dummies' mirrored normal flow)."""
    return scenes.dam_over_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12},
                                domain={"x_min": 0.0, "x_max": 0.8, "z_top": 0.4,
                                        "wall_source": "impermeable"})


def dam_over_bump_dynamic(tmp):
    """The same flow with ``free_surface.pressure: dynamic`` (the surface particles' spacing and
    the pressure gradient across slab edges)."""
    return scenes.dam_over_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12},
                                free_surface={"pressure": "dynamic"})


def current_over_sigma_bump(tmp):
    """Particles split and merge (refinement): the decisions and the new ids as well. Bounds
    nearer 1 than the defaults, so that merges begin before the current's splash at the far wall
    has grown the runs' round-off differences: here the decisions (ids) and positions are held to
    RTOL, velocities and pressures to FIELDS_RTOL. The current starts impulsively against the
    walls, and its velocities and pressures drift apart by round-off faster than the positions,
    with or without refinement (measured at 2 ranks, step 100: 57 splits, 8 merges, positions
    within 4.7e-11 m, velocities within 1.2e-8 of the largest; pressures 1.4e-8 at step 80)."""
    return scenes.current_over_sigma_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12},
                                          refinement={"enabled": True, "split_above": 1.2,
                                                      "merge_below": 0.59})


def current_over_sigma_bump_stretch(tmp):
    """The current without refinement, DS in the column stretch's metric (``ds.stretch:
    column``): each particle's stretch reads its column's top across slab edges."""
    return scenes.current_over_sigma_bump(tmp, solver={"ksp_rtol": 1e-13, "ksp_atol": 1e-12},
                                          refinement={"enabled": False},
                                          stabilisation={"gamma": 0.0, "ops": {"enabled": True},
                                                         "ds": {"enabled": True,
                                                                "stretch": "column"},
                                                         "xsph": {"enabled": True}})


#: the cases whose velocities and pressures are held to FIELDS_RTOL (the impulsive current)
CURRENTS = (current_over_sigma_bump, current_over_sigma_bump_stretch)


def run(case, comm, steps, check_ownership=False):
    sim = load_case(case, comm=comm)
    n0 = sim.n_particles
    for _ in range(steps):
        sim.step()
        if check_ownership:
            g = comm.allgather(sim.particles.gid)
            allg = np.concatenate(g)
            assert len(allg) == n0 and np.array_equal(np.sort(allg), np.arange(n0))
    P = sim.particles
    return sim, sim.dec.gather({"x": P.x, "v": P.v, "p": P.p, "id": P.gid}, P.gid)


def compare(par, ser, fields_rtol=RTOL):
    assert np.array_equal(par["id"], ser["id"])
    for key, scale in (("x", 1.0), ("v", None), ("p", None)):
        rtol = RTOL if key == "x" else fields_rtol
        a, b = par[key], ser[key]
        s = scale or max(np.abs(b).max(), 1e-30)
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= rtol * s, (key, np.abs(a - b).max() / s)


@pytest.mark.mpi(nprocs=(2, 3))
@pytest.mark.parametrize("make, steps", [(cosine_tank, 40), (dam_over_bump, 300),
                                         (dam_over_bump_ops_velocity, 150),
                                         (dam_over_bump_impermeable, 150),
                                         (dam_over_bump_dynamic, 150),
                                         (current_over_sigma_bump, 100),
                                         (current_over_sigma_bump_stretch, 60)])
def test_rank_count_invariance(comm, tmp_path_factory, make, steps):
    from mpi4py import MPI
    tmp = comm.bcast(str(tmp_path_factory.mktemp("inv")) if comm.rank == 0 else None)
    sim, par = run(make(tmp), comm, steps, check_ownership=(make is dam_over_bump))
    if make is dam_over_bump:
        moved = comm.allreduce(int(np.count_nonzero(sim.particles.x[:, 0] > 0.2 + 0.01)))
        assert moved > 50                               # the front crossed slab edges
    if comm.rank == 0:
        serial, ser = run(make(tmp), MPI.COMM_SELF, steps)
        assert serial.n_particles == sim.n_particles
        assert (serial.splits, serial.merges) == (sim.splits, sim.merges)
        if make is current_over_sigma_bump:
            assert sim.splits > 40 and sim.merges > 4     # measured: 57 and 8
        compare(par, ser, FIELDS_RTOL if make in CURRENTS else RTOL)
    comm.Barrier()


@pytest.mark.mpi(nprocs=(2, 3))
def test_slabs_narrower_than_two_ghost_widths_are_refused(comm, tmp_path_factory):
    """0.2 m wide, dx = 2 cm: the ghost width is 6 cm, so slabs need 12 cm: only -n 1 fits."""
    from sph2mpi.case import CaseError
    case = dam_over_bump("/tmp/unused")
    case["domain"]["x_max"] = 0.2
    case["transform"] = {"kind": "identity"}
    case["fluid"] = [{"x": [0.0, 0.1], "level": 0.1}]
    with pytest.raises(CaseError, match=rf"{comm.size} ranks give slabs .* narrower than two ghost "
                                        r"widths .*this case supports at most mpirun -n 1"):
        load_case(case, comm=comm)
