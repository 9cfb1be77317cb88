"""Neighbour lists: identical to brute force, owned rows only, ghosts as columns, sorted rows."""

import numpy as np
import pytest

from sph2mpi.neighbors import build_neighbors


def brute_force(pos, radius, n_owned):
    d = np.linalg.norm(pos[:n_owned, None, :] - pos[None, :, :], axis=2)
    return d < radius


@pytest.mark.parametrize("n_owned", [300, 217])
def test_matches_brute_force_with_ghosts(n_owned):
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, 1, (300, 2))
    radius = 0.11
    nl = build_neighbors(pos, radius, n_owned=n_owned)
    assert nl.indptr.shape == (n_owned + 1,) and nl.n_total == 300
    dense = np.zeros((n_owned, 300), dtype=bool)
    rows = np.repeat(np.arange(n_owned), np.diff(nl.indptr))
    dense[rows, nl.indices] = True
    np.testing.assert_array_equal(dense, brute_force(pos, radius, n_owned))
    for i in range(n_owned):
        row = nl.indices[nl.indptr[i]:nl.indptr[i + 1]]
        assert np.all(np.diff(row) > 0)
        assert row[nl.diag[i] - nl.indptr[i]] == i
    i, j = nl.pairs()
    assert np.all(i != j) and len(i) == nl.nnz - n_owned
    assert np.array_equal(nl.counts, brute_force(pos, radius, n_owned).sum(1) - 1)


def test_bad_input_messages():
    pos = np.zeros((4, 2))
    with pytest.raises(ValueError, match="radius must be > 0"):
        build_neighbors(pos, 0.0)
    with pytest.raises(ValueError, match=r"n_owned must be in \[0, 4\]"):
        build_neighbors(pos, 1.0, n_owned=5)
    pos[2, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite position at particle 2"):
        build_neighbors(pos, 1.0)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        build_neighbors(np.zeros((3, 3)), 1.0)
