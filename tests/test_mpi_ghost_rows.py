"""MPI: operator rows built on one rank's slab (owned + ghosts received from the neighbour ranks)
equal the rows of the serial build on all particles — the owned/ghost contract the slab
decomposition (issue 4) relies on. Runs under ``mpirun -n 2`` and ``-n 3`` (./run test)."""

import numpy as np
import pytest

from sph2mpi.core import operators as op

from lattice import jittered_lattice, stencil

DX = 0.01
NX, NZ = 30, 12


def _slab_with_ghosts(comm, pos, gid, rc):
    """Each rank owns x in [lo, hi); ghosts within rc of the slab come from the neighbour ranks
    by point-to-point messages (the serial set is only used to pick what each rank owns)."""
    rank, size = comm.Get_rank(), comm.Get_size()
    edges = np.linspace(0.0, NX * DX, size + 1)
    lo, hi = edges[rank], edges[rank + 1]
    mine = (pos[:, 0] >= lo) & (pos[:, 0] < hi)
    own_pos, own_gid = pos[mine], gid[mine]
    ghosts_pos, ghosts_gid = [], []
    for nb in (rank - 1, rank + 1):
        if not 0 <= nb < size:
            continue
        near = (own_pos[:, 0] < lo + rc) if nb < rank else (own_pos[:, 0] >= hi - rc)
        got = comm.sendrecv((own_pos[near], own_gid[near]), dest=nb, source=nb)
        ghosts_pos.append(got[0])
        ghosts_gid.append(got[1])
    allpos = np.vstack([own_pos] + ghosts_pos)
    allgid = np.concatenate([own_gid] + ghosts_gid)
    return allpos, allgid, len(own_gid)


@pytest.mark.mpi(nprocs=(2, 3))
def test_slab_rows_equal_serial_rows(comm):
    pos, vol = jittered_lattice(NX, NZ, DX, jitter=0.25, seed=9)    # same on every rank
    gid = np.arange(len(pos))
    serial = stencil(pos, vol, DX)
    rc = serial.kernel.support_radius(serial.h)
    lpos, lgid, n_owned = _slab_with_ghosts(comm, pos, gid, rc)
    assert n_owned > 0 and len(lgid) > n_owned                      # every rank has ghosts
    local = stencil(lpos, vol[lgid], DX, n_owned=n_owned)
    for build in (lambda s: op.gradient1(s).x, lambda s: op.sph2(s, op.gradient1(s)).zz,
                  lambda s: op.espanol_revenga(s).xz):
        A_local = build(local).tocoo()
        # local columns -> global ids, rows -> global ids of owned particles
        rows = comm.allgather((lgid[A_local.row], lgid[A_local.col], A_local.data))
        r = np.concatenate([x[0] for x in rows])
        c = np.concatenate([x[1] for x in rows])
        v = np.concatenate([x[2] for x in rows])
        assert np.array_equal(np.sort(r[c == r]), gid)              # each row owned exactly once
        A = np.zeros((len(gid), len(gid)))
        A[r, c] = v
        ref = build(serial).toarray()
        assert np.abs(A - ref).max() <= 1e-12 * np.abs(ref).max()
