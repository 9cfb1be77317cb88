"""Adaptive particle resolution (sph2mpi.isph.refinement, issue 19): splits and merges keep mass
and momentum to round-off, the compiled pairing equals a numpy reference, ids stay unique, a
restart after splits is bit for bit, frames with changing counts stay readable, bad bounds are
refused. (Rank-count invariance of a run that splits and merges: tests/test_mpi_invariance.py.)"""

import re

import numpy as np
import pytest

from sph2mpi.case import CaseError
from sph2mpi.core.particles import FLUID, WALL, Particles
from sph2mpi.core.transforms import make_transform
from sph2mpi.core.bottoms import PiecewiseLinear
from sph2mpi.io.diagnostics import fluid_volume
from sph2mpi.io.frames import frame_files, read_frames
from sph2mpi.isph import refinement
from sph2mpi.simulation import load_case

import scenes

DX = 0.02


def sigma():
    bed = PiecewiseLinear([(0.3, 0.0), (0.6, 0.13), (0.9, 0.0)], smooth_width=0.05)
    return make_transform("sigma", eta0=0.2, H_hat=0.2, D_min=0.05, bottom=bed)


def particles(x, z, vol, v=None, kind=None):
    n = len(x)
    v = np.random.default_rng(3).normal(size=(n, 2)) if v is None else v
    kind = np.full(n, FLUID) if kind is None else kind
    return Particles(np.column_stack((x, z)), v, np.linspace(1.0, 2.0, n), kind, np.arange(n),
                     np.asarray(vol, float), p_rate=np.linspace(-3.0, 5.0, n))


def real_mass_and_momentum(P, T):
    V = T.volume_real(P.x[:, 0], P.vol)
    return V.sum(), (V[:, None] * P.v).sum(axis=0)


def test_split_children_share_the_parent_and_sit_a_quarter_cell_above_and_below():
    T = sigma()
    x = np.array([0.1, 0.55, 0.7])
    zh = np.array([0.1, 0.15, 0.012])                 # the last one sits low: lifted
    P = particles(x, T.to_real(x, zh), [1.6 * DX ** 2, 1.8 * DX ** 2, 1.6 * DX ** 2])
    lo, up = refinement.children(P, np.arange(3), T, DX)
    np.testing.assert_array_equal(lo.vol + up.vol, P.vol)
    np.testing.assert_array_equal(lo.v, P.v)
    np.testing.assert_array_equal(up.v, P.v)
    for child in (lo, up):                           # the PPE's guess: the parent's rate
        np.testing.assert_array_equal(child.p_rate, P.p_rate)
    q = P.vol / (4 * DX)
    zl, zu = T.to_analysis(x, lo.x[:, 1]), T.to_analysis(x, up.x[:, 1])
    np.testing.assert_allclose(zu - zl, 2 * q, rtol=1e-12)
    np.testing.assert_allclose(zl[:2], zh[:2] - q[:2], rtol=1e-12)
    assert zl[2] == pytest.approx(q[2], rel=1e-12)             # lifted to its own half height


def reference_room(pos, d_min, parent, vol, dx):
    """Every direction's room (refinement.split_directions), by brute force."""
    out = []
    for t in refinement.ANGLES:
        a = vol[parent] / (4 * dx)
        o = a * np.array([np.sin(t), np.cos(t)])
        lift = max(a - (pos[parent, 1] - o[1]), 0.0)
        gaps = [np.hypot(*(pos[j] - (pos[parent] + sg * o + [0, lift])))
                - 0.5 * (d_min[parent] / np.sqrt(2) + d_min[j])
                for sg in (-1, 1) for j in range(len(pos))
                if j != parent and np.hypot(*(pos[j] - pos[parent])) < 2 * dx]
        out.append(min(gaps))
    return np.array(out)


def test_a_split_turns_away_from_a_neighbour_where_its_upper_child_would_sit():
    # a neighbour 0.875 dx above the parent: the vertical upper child would lie 0.5 dx from it,
    # under their DS distance (0.68 dx); a ring of particles 1.6 dx away
    ring = 1.6 * DX * np.column_stack((np.cos(np.arange(12) * np.pi / 6),
                                        np.sin(np.arange(12) * np.pi / 6)))
    pos = np.vstack(([[0.5, 0.1], [0.5, 0.1 + 0.875 * DX]], [0.5, 0.1] + ring))
    vol = np.full(len(pos), DX ** 2)
    vol[0] = 1.5 * DX ** 2
    d_min = np.full(len(pos), 0.8 * DX)
    offset, lift, room = refinement.split_directions(pos, d_min, np.array([0]), vol, DX)
    ref = reference_room(pos, d_min, 0, vol, DX)
    assert room[0] == pytest.approx(ref.max(), rel=1e-12)
    assert ref[0] < 0 < ref.max()                  # vertical: on the neighbour; tilted: room
    assert offset[0, 0] != 0.0 and lift[0] == 0.0
    a = 0.375 * DX
    assert np.hypot(*offset[0]) == pytest.approx(a, rel=1e-12)


def test_merges_keep_mass_and_momentum_to_round_off():
    T = sigma()
    rng = np.random.default_rng(7)
    n = 40
    x = rng.uniform(0.2, 1.0, n)
    P = particles(x, T.to_real(x, rng.uniform(0.02, 0.18, n)), rng.uniform(0.3, 0.6, n) * DX ** 2)
    i, j = np.arange(0, n, 2), np.arange(1, n, 2)
    M = refinement.merged(P, i, j, T)
    m0, p0 = real_mass_and_momentum(P, T)
    m1, p1 = real_mass_and_momentum(M, T)
    assert abs(m1 / m0 - 1) < 1e-14
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-14 * np.abs(p0).max())
    np.testing.assert_array_equal(M.gid, np.minimum(i, j))
    Vi, Vj = T.volume_real(P.x[i, 0], P.vol[i]), T.volume_real(P.x[j, 0], P.vol[j])
    np.testing.assert_allclose(M.p_rate, (Vi * P.p_rate[i] + Vj * P.p_rate[j]) / (Vi + Vj),
                               rtol=1e-14)


def reference_pairs(pos, gid, vol, cand, cap, radius):
    """The pairing rule of the module docstring, by brute force."""
    n = len(pos)
    d2 = ((pos[:, None, :] - pos[None, :, :]) ** 2).sum(axis=2)
    ok = ((d2 < radius ** 2) & (np.abs(pos[None, :, 1] - pos[:, None, 1])
                                >= np.abs(pos[None, :, 0] - pos[:, None, 0]))
          & (vol[:, None] + vol[None, :] < cap) & ~np.eye(n, dtype=bool))
    prop = np.full(n, -1)
    for i in np.flatnonzero(cand):
        js = np.flatnonzero(ok[i])
        if len(js):
            prop[i] = js[np.lexsort((gid[js], d2[i, js]))[0]]
    pairs = set()
    for j in range(n):
        if cand[j]:
            continue
        who = np.flatnonzero(prop == j)
        if len(who):
            pairs.add((min(j, who[np.lexsort((gid[who], d2[j, who]))[0]]),
                       max(j, who[np.lexsort((gid[who], d2[j, who]))[0]])))
    for i in np.flatnonzero(cand):
        j = prop[i]
        if j >= 0 and cand[j] and prop[j] == i:
            pairs.add((min(i, j), max(i, j)))
    return sorted(pairs)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_merge_pairs_equal_the_numpy_reference(seed):
    rng = np.random.default_rng(seed)
    n = 400
    pos = rng.uniform(0, 0.3, (n, 2))
    pos[: n // 4] = np.round(pos[: n // 4] / 0.01) * 0.01      # ties in distance
    gid = rng.permutation(10 * n)[:n]
    vol = rng.uniform(0.3, 1.4, n) * DX ** 2
    cand = vol < 0.6 * DX ** 2
    i, j = refinement.merge_pairs(pos, gid, vol, cand, 1.5 * DX ** 2, DX)
    assert len(i) > 20
    assert sorted(zip(i.tolist(), j.tolist())) == reference_pairs(pos, gid, vol, cand,
                                                                  1.5 * DX ** 2, DX)
    both = np.concatenate((i, j))
    assert len(np.unique(both)) == len(both)                    # each particle in one pair
    assert np.all(cand[i] | cand[j])


def test_a_current_over_a_sigma_bump_splits_and_merges_keeping_mass_and_ids(tmp_path):
    sim = load_case(scenes.current_over_sigma_bump(tmp_path))
    n0, v0 = sim.n_particles, fluid_volume(sim.particles, sim.transform)
    sim.run(quiet=True)
    P = sim.particles
    assert sim.splits > 40 and sim.merges > 30                  # measured: 73 and 43 to 0.3 s
    assert sim.n_particles == n0 + sim.splits - sim.merges == P.n
    assert abs(fluid_volume(P, sim.transform) / v0 - 1) < 1e-13
    assert len(np.unique(P.gid)) == P.n and P.gid.max() < sim.next_id == n0 + sim.splits
    vh = P.vol[P.kind == FLUID] / DX ** 2
    assert vh.max() < 1.55 and vh.min() > 0.4                  # one step past the bounds at most
    frames = read_frames(tmp_path)
    assert [len(f["id"]) for f in frames][0] == n0 and len(frames[-1]["id"]) == P.n
    assert frames[-1]["attrs"]["next_id"] == sim.next_id
    xdmf = (tmp_path / "current_over_sigma_bump.xdmf").read_text()       # what ParaView opens
    counts = [int(c) for c in re.findall(r'NumberOfElements="(\d+)"', xdmf)]
    assert counts == [len(f["id"]) for f in frames] and counts[0] != counts[-1]


def test_one_pass_keeps_momentum(tmp_path):
    sim = load_case(scenes.current_over_sigma_bump(tmp_path))
    sim.run(end=0.2, write=False, quiet=True)
    P, T = sim.particles, sim.transform
    m0, p0 = real_mass_and_momentum(P, T)
    fl = np.flatnonzero(P.kind == FLUID)
    P.vol[fl[::7]] *= 1.6                                     # a few particles to split
    m0, p0 = real_mass_and_momentum(P, T)
    Q = sim._refine(P)
    assert Q is not P and Q.n > P.n
    m1, p1 = real_mass_and_momentum(Q, T)
    assert abs(m1 / m0 - 1) < 1e-14
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-13 * np.abs(p0).max())
    np.testing.assert_array_equal(np.sort(Q.gid[Q.kind == WALL]), np.sort(P.gid[P.kind == WALL]))


def test_restart_after_splits_is_bit_for_bit(tmp_path):
    """From the frame at 0.2 s of a run to 0.3 s (its particles split and merged before it):
    the rest of the run is redone exactly."""
    case = scenes.current_over_sigma_bump(tmp_path / "r", name="r")
    first = load_case(case)
    first.run(quiet=True)
    files = frame_files(tmp_path / "r")
    before = read_frames(tmp_path / "r")
    assert before[2]["time"] == pytest.approx(0.2, abs=2e-3)
    again = load_case(case).restart(files[2])
    assert again.n_particles == len(before[2]["id"]) != len(before[0]["id"])
    assert again.next_id == before[2]["attrs"]["next_id"]
    again.run(quiet=True)
    a, b = read_frames(tmp_path / "r", last=True)[0], before[-1]
    assert again.splits > 0 and again.n_particles == first.n_particles
    for k in ("id", "position", "velocity", "pressure", "volume"):
        np.testing.assert_array_equal(a[k], b[k])


@pytest.mark.parametrize("over, message", [
    ({"particle_mass": "analysis_volume"}, "refinement.enabled: splitting and merging keep"),
    ({"refinement": {"enabled": True, "split_above": 1.5, "merge_below": 0.8}},
     "refinement.merge_below: must be below split_above / 2 = 0.75")])
def test_bad_refinement_settings_are_refused(tmp_path, over, message):
    with pytest.raises(CaseError, match=message):
        load_case(scenes.current_over_sigma_bump(tmp_path, **over))
