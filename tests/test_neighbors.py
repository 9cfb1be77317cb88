"""Neighbour lists: identical to brute force, owned rows only, ghosts as columns, sorted rows."""

import numpy as np
import pytest

from sph2mpi.core.neighbours import METHODS, build_neighbors


def brute_force(pos, radius, n_owned):
    d = np.linalg.norm(pos[:n_owned, None, :] - pos[None, :, :], axis=2)
    return d < radius


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n_owned", [300, 217, 0])
def test_matches_brute_force_with_ghosts(n_owned, method):
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, 1, (300, 2))
    radius = 0.11
    nl = build_neighbors(pos, radius, n_owned=n_owned, method=method)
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


def test_far_flung_particle_and_lattice_ties():
    """A splash particle 1 km away (the cell grid would be huge: the k-d tree takes over) and a
    perfect lattice, where pairs at exactly the support radius are excluded (strict <)."""
    g = np.arange(10) * 0.01
    X, Z = np.meshgrid(g, g)
    pos = np.column_stack((X.ravel(), Z.ravel()))
    far = np.vstack((pos, [[1000.0, 0.0]]))
    a = build_neighbors(far, 0.0301, method="cells")
    b = build_neighbors(far, 0.0301, method="kdtree")
    assert np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
    assert a.counts[-1] == 0
    c = build_neighbors(pos, 0.03)
    np.testing.assert_array_equal(c.counts, brute_force(pos, 0.03, len(pos)).sum(1) - 1)


def test_bad_input_messages():
    pos = np.zeros((4, 2))
    with pytest.raises(ValueError, match="radius must be > 0"):
        build_neighbors(pos, 0.0)
    with pytest.raises(ValueError, match=r"n_owned must be in \[0, 4\]"):
        build_neighbors(pos, 1.0, n_owned=5)
    pos[2, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite position at particle 2"):
        build_neighbors(pos, 1.0)
    with pytest.raises(ValueError, match="unknown neighbour search method 'octree'; known: cells, kdtree"):
        build_neighbors(np.zeros((4, 2)), 1.0, method="octree")
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        build_neighbors(np.zeros((3, 3)), 1.0)


def _same(a, b):
    return (a.n_owned == b.n_owned and a.n_total == b.n_total and a.radius == b.radius
            and np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
            and np.array_equal(a.diag, b.diag))


def test_verlet_search_equals_a_new_search():
    """VerletSearch gives exactly build_neighbors' list: while every particle moved less than
    half the skin it filters its candidates (reuse), beyond that, with other ids or another
    row count it searches again; a jittered lattice with ghosts, moved in small steps, with
    pairs brought right up to the radius."""
    from sph2mpi.core.neighbours import VerletSearch
    rng = np.random.default_rng(11)
    dx, radius, skin = 0.01, 0.03, 0.005
    g = np.arange(30) * dx
    X, Z = np.meshgrid(g, g)
    pos = np.column_stack((X.ravel(), Z.ravel())) + rng.uniform(-0.2, 0.2, (900, 2)) * dx
    ids = np.arange(900)
    n_owned = 700
    search = VerletSearch(radius, skin)
    moved = pos.copy()
    kinds = []
    for step in range(12):
        nl = search.find(moved, ids, n_owned)
        assert _same(nl, build_neighbors(moved, radius, n_owned))
        kinds.append((search.searches, search.reuses))
        moved = moved + rng.uniform(-1, 1, moved.shape) * 0.1 * skin     # <= 0.14 skin per call
    assert search.reuses >= 6 and search.searches >= 2     # both paths ran
    # a pair exactly at the radius, and one just inside: the strict test of the search
    tie = moved.copy()
    tie[1] = tie[0] + [radius, 0.0]
    tie[2] = tie[0] + [0.0, radius * (1 - 1e-12)]
    search = VerletSearch(radius, skin)
    search.find(tie + [[0.3 * skin, 0.0]], ids, n_owned)
    before = search.searches
    nl = search.find(tie, ids, n_owned)
    assert search.searches == before and _same(nl, build_neighbors(tie, radius, n_owned))
    # other ids (migration), another owned count, a jump beyond half the skin: a new search
    for other_ids, owned, shift in ((ids[::-1].copy(), n_owned, 0.0), (ids, 650, 0.0),
                                    (ids, n_owned, 0.51 * skin)):
        s0 = search.searches
        p = tie.copy()
        p[5, 0] += shift
        nl = search.find(p, other_ids, owned)
        assert search.searches == s0 + 1 and _same(nl, build_neighbors(p, radius, owned))


def test_verlet_search_reports_non_finite_positions():
    from sph2mpi.core.neighbours import VerletSearch
    pos = np.random.default_rng(2).uniform(0, 0.1, (50, 2))
    search = VerletSearch(0.03, 0.005)
    search.find(pos, np.arange(50))
    pos[7, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite position at particle 7"):
        search.find(pos, np.arange(50))
