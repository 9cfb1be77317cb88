"""Particle sets for the tests: a cell-centred lattice of spacing dx, jittered by a seeded uniform
random shift of +-jitter*dx in each coordinate."""

import numpy as np

from sph2mpi.core.kernels import get_kernel
from sph2mpi.core.neighbours import build_neighbors
from sph2mpi.core.operators import Stencil


def jittered_lattice(nx, nz, dx, jitter=0.25, seed=0, origin=(0.0, 0.0)):
    """(nx*nz, 2) positions and (nx*nz,) volumes dx^2."""
    rng = np.random.default_rng(seed)
    X, Z = np.meshgrid(origin[0] + (np.arange(nx) + 0.5) * dx,
                       origin[1] + (np.arange(nz) + 0.5) * dx, indexing="ij")
    pos = np.column_stack((X.ravel(), Z.ravel()))
    pos += rng.uniform(-jitter, jitter, pos.shape) * dx
    return pos, np.full(len(pos), dx * dx)


def interior(pos, lo, hi, margin):
    """Particles at least ``margin`` inside the box [lo, hi]^2 (per axis)."""
    lo, hi = np.broadcast_to(lo, 2), np.broadcast_to(hi, 2)
    return np.all((pos > lo + margin) & (pos < hi - margin), axis=1)


def stencil(pos, vol, dx, kernel="wendland_c2", n_owned=None):
    k = get_kernel(kernel)
    h = k.smoothing_length(dx)
    nl = build_neighbors(pos, k.support_radius(h), n_owned)
    return Stencil(nl, pos, vol, k, h)
