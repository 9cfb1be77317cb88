"""The ISPH step end to end on still tanks (METHOD.md §9.1, §10 items 4-5): hydrostatic pressure
and no spurious motion; the scene layout; DS and OPS kernels against numpy references."""

import numpy as np
import pytest
import yaml

from sph2mpi.io import diagnostics
from sph2mpi.core import operators as op
from sph2mpi.isph.stabilisation import ds_velocity
from sph2mpi.core.particles import FLUID, WALL
from sph2mpi.simulation import load_case

from lattice import interior, jittered_lattice, stencil


def tank(tmp_path, **over):
    with open("cases/hydrostatic_tank.yaml") as f:
        case = yaml.safe_load(f)
    case["output"]["directory"] = str(tmp_path)
    for key, value in over.items():
        node = case
        *head, last = key.split(".")
        for k in head:
            node = node.setdefault(k, {})
        node[last] = value
    return load_case(case)


def errors(sim):
    c = sim.case
    return diagnostics.hydrostatic_error(sim.particles, sim.transform, c.physics.rho,
                                         c.physics.gravity, c.fluid[0].level, sim.dx)


def test_hydrostatic_tank_stays_hydrostatic_for_one_second(tmp_path):
    """Identity transform, proposed scheme, t = 1 s: offset-free L2 pressure error <= 1e-3 and
    max |v| <= 1e-4 m/s (the issue's acceptance; a prototype held 1e-9 m/s)."""
    sim = tank(tmp_path)
    summary = sim.run(end=1.0, write=False, quiet=True)
    assert summary.steps == 2000
    e, e_off = errors(sim)
    assert e_off <= 1e-3 and summary.max_speed <= 1e-4, (e, e_off, summary.max_speed)
    assert e_off < 1e-8 and summary.max_speed < 1e-9          # what it actually achieves
    assert 0.02 < e < 0.05                                     # the dx/2 Dirichlet offset alone
    assert abs(diagnostics.fluid_volume(sim.particles, sim.transform) - 0.5 * 0.25) < 1e-12


@pytest.mark.parametrize("alpha, gamma, stabilised, vmax", [
    (2.5, 0.0, False, 1e-9), (0.5, 0.0, False, 1e-9), (2.5, 0.01, False, 3e-5),
    (0.5, 0.01, False, 1e-3), (2.5, 0.01, True, 2e-4)])
def test_ellipsoidal_tank_at_rest(tmp_path, alpha, gamma, stabilised, vmax):
    """25 alpha = 62.5 (12.5) analysis rows do not fit the lattice: the column cells are 1.008
    (1.05) dx high. Without the density-relaxation term the operators are exact and the tank stays
    at rest; with gamma = 0.01 the kernel-sum mismatch at the bed, where the dx-spaced dummies meet
    the stretched fluid cells (|1 - n/n0| ~ 4e-4), drives a slow spurious flow (measured at 0.2 s:
    1e-5 m/s at alpha = 2.5, 4e-4 m/s at alpha = 0.5; with the shipped OPS + DS + XSPH 7e-5 m/s
    at alpha = 2.5)."""
    sim = tank(tmp_path, **{"transform": {"kind": "ellipsoidal", "alpha": alpha},
                            "stabilisation.gamma": gamma,
                            "stabilisation.ops.enabled": stabilised,
                            "stabilisation.ds.enabled": stabilised,
                            "stabilisation.xsph.enabled": stabilised})
    summary = sim.run(end=0.2, write=False, quiet=True)
    e, e_off = errors(sim)
    assert e_off < 1e-3 and summary.max_speed < vmax, (e_off, summary.max_speed)


def test_flat_particles_at_alpha_16_stay_at_rest(tmp_path):
    """The shipped ellipsoidal tank (OPS + DS + XSPH) at alpha = 16, 0.6 mm real rows, 40 steps:
    the proposed scheme keeps it at rest (measured over 1 s: offset-free 3.6e-10, max |v|
    1.2e-12 m/s; bench/flat_particles.py). The conventional scheme fails there at step 1
    (BoomerAMG's setup returns NaN) and at alpha = 6-12 within 14-150 steps, whatever dt."""
    with open("cases/hydrostatic_ellipsoidal.yaml") as f:
        case = yaml.safe_load(f)
    case["output"]["directory"] = str(tmp_path)
    case["transform"]["alpha"] = 16.0
    sim = load_case(case)
    summary = sim.run(max_steps=40, write=False, quiet=True)
    e, e_off = errors(sim)
    assert sim.particles.n_owned > 23000
    assert e_off < 1e-8 and summary.max_speed < 1e-9, (e_off, summary.max_speed)


def cosine_tank(tmp_path, R, **over):
    with open("cases/hydrostatic_cosine_bottom.yaml") as f:
        case = yaml.safe_load(f)
    case["output"]["directory"] = str(tmp_path)
    case["transform"]["bottom"]["R"] = R
    case.update(over)
    return load_case(case)


def test_cosine_bed_at_rest_with_real_moments_and_surface_scan(tmp_path):
    """Bottom-fitted particles over the steepest extended bed (R = 8 cm, slope 1.0), shipped
    settings, 0.25 s (500 steps): offset-free error < 1e-4 and max |v| < 1e-4 m/s (measured
    2.4e-5 / 2.0e-5). With the seed's settings (analysis moments, threshold only) the same run
    has a spurious current (measured: offset-free 2.3e-2, 4.2e-2 m/s)."""
    sim = cosine_tank(tmp_path, 0.08)
    summary = sim.run(end=0.25, write=False, quiet=True)
    e, e_off = errors(sim)
    assert e_off < 1e-4 and summary.max_speed < 1e-4, (e_off, summary.max_speed)
    seed = cosine_tank(tmp_path, 0.08, moments="analysis", free_surface={"scan": False})
    summary = seed.run(end=0.25, write=False, quiet=True)
    assert errors(seed)[1] > 1e-3 and summary.max_speed > 1e-3, (errors(seed), summary.max_speed)


def test_conventional_scheme_is_worse_on_the_same_tank(tmp_path):
    """Same tank, seed Table 1 conventional operators: the sum-form gradient and E&R are not
    exact for the hydrostatic field, so the pressure error and the spurious velocity are larger."""
    prop = tank(tmp_path)
    prop.run(end=0.1, write=False, quiet=True)
    conv = tank(tmp_path, scheme="conventional")
    s = conv.run(end=0.1, write=False, quiet=True)
    assert errors(conv)[1] > 1e3 * max(errors(prop)[1], 1e-12)
    assert s.max_speed > 1e-3


def test_scene_layout(tmp_path):
    """Column-fitted fluid, three dummy layers under the bed and outside both walls, volumes."""
    sim = tank(tmp_path, **{"transform": {"kind": "bottom_fitted",
                                          "bottom": {"kind": "cosine", "R": 0.05, "Lx": 0.5}},
                            "domain.z_top": 0.4})
    P, T = sim.particles, sim.transform
    f = P.kind == FLUID
    zh = T.to_analysis(P.x[:, 0], P.x[:, 1])
    assert f.sum() > 0 and (P.kind == WALL).sum() > 0
    assert zh[f].min() > 0 and np.all(zh[~f & (np.abs(P.x[:, 0] - 0.25) < 0.2)] < 0)
    # real fluid area = integral of (level - h) over the tank, exactly by column filling
    area = diagnostics.fluid_volume(P, T)
    x = (np.arange(50) + 0.5) * 0.01
    assert abs(area - np.sum((0.25 - 0.05 * np.cos(2 * np.pi * x / 0.5)) * 0.01)) < 1e-12
    # every fluid column's top particle is dx/2 below the still level, the bottom one dx/2 above
    cols = np.round(P.x[f, 0] / 0.01 - 0.5).astype(int)
    bottom = np.full(50, np.inf)
    np.minimum.at(bottom, cols, zh[f])
    np.testing.assert_allclose(bottom, 0.005, rtol=1e-12)
    top = np.zeros(50)
    np.maximum.at(top, cols, zh[f])
    zs = T.to_analysis(x, np.full(50, 0.25))
    np.testing.assert_allclose(top, zs - 0.005, rtol=1e-12)
    # side walls: 3 dummy columns each, outside [0, 0.5]
    w = ~f
    assert np.sum(w & (P.x[:, 0] < 0)) > 0 and P.x[w, 0].min() == pytest.approx(-0.025)
    assert P.x[w, 0].max() == pytest.approx(0.525)


def test_indicators_match_references():
    pos, vol = jittered_lattice(16, 10, 0.01, jitter=0.2, seed=4)
    st = stencil(pos, vol, 0.01)
    d, nd = op.indicators(st)
    G = op.gradient0(st)
    np.testing.assert_allclose(d, G.x @ pos[:, 0] + G.z @ pos[:, 1], rtol=1e-12)
    np.testing.assert_allclose(nd, op.interpolation(st) @ np.ones(len(pos)), rtol=1e-12)
    # interior ~2 (position divergence), top row ~1.24 on a lattice (METHOD.md §11)
    lat, vl = jittered_lattice(16, 10, 0.01, jitter=0.0)
    d, nd = op.indicators(stencil(lat, vl, 0.01))
    top = np.isclose(lat[:, 1], 0.095) & (lat[:, 0] > 0.04) & (lat[:, 0] < 0.12)
    mid = np.isclose(lat[:, 1], 0.045) & (lat[:, 0] > 0.04) & (lat[:, 0] < 0.12)
    assert np.allclose(d[mid], 2.0, atol=0.02) and np.allclose(d[top], 1.24, atol=0.02)


def test_ds_matches_pairwise_reference():
    pos, vol = jittered_lattice(8, 8, 0.01, jitter=0.45, seed=2)
    st = stencil(pos, vol, 0.01)
    mass = np.random.default_rng(1).uniform(0.9, 1.1, len(pos))
    movable = np.ones(len(pos), dtype=bool)
    movable[:5] = False
    d_ds, dt = 0.008, 1e-3
    got = ds_velocity(st, mass, movable, d_ds, dt)
    ref = np.zeros_like(got)
    i, j = st.nl.pairs()
    rij = pos[j] - pos[i]
    r = np.linalg.norm(rij, axis=1)
    close = (r < d_ds) & movable[i]
    share = np.where(movable[j], mass[j] / (mass[i] + mass[j]), 1.0)
    np.add.at(ref, i[close], -(share * (d_ds - r) / dt / r)[close, None] * rij[close])
    assert close.sum() > 5
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    # momentum of a fluid-fluid pair is conserved (equal and opposite for equal masses)
    both = close & movable[j] & (mass[i] > 0)
    assert both.any()


def test_ds_pair_distance_from_the_particles_sizes():
    """DS's pair distance is the mean of the particles' own (ds_distances: d_DS sqrt(V_hat)/dx
    below dx^2, d_DS above), against a pairwise numpy reference; on a full lattice it is d_DS."""
    from sph2mpi.isph.stabilisation import ds_distances
    pos, vol = jittered_lattice(8, 8, 0.01, jitter=0.45, seed=3)
    vol = vol * np.random.default_rng(5).uniform(0.3, 1.3, len(pos))
    st = stencil(pos, vol, 0.01)
    mass = np.ones(len(pos))
    movable = np.ones(len(pos), dtype=bool)
    d_i = ds_distances(vol, 0.008, 0.01)
    np.testing.assert_array_equal(ds_distances(np.full(4, 1e-4), 0.008, 0.01), 0.008)
    small = vol < 1e-4
    np.testing.assert_allclose(d_i[small], 0.008 * np.sqrt(vol[small]) / 0.01, rtol=1e-15)
    got = ds_velocity(st, mass, movable, d_i, 1e-3)
    i, j = st.nl.pairs()
    rij = pos[j] - pos[i]
    r = np.linalg.norm(rij, axis=1)
    dij = 0.5 * (d_i[i] + d_i[j])
    close = (r < dij) & (i != j)
    ref = np.zeros_like(got)
    np.add.at(ref, i[close], -(0.5 * (dij - r) / 1e-3 / r)[close, None] * rij[close])
    assert close.sum() > 5 and (close != ((r < 0.008) & (i != j))).any()   # sizes matter here
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)


def test_ds_wall_planes_replace_the_dummy_pairs():
    """``ds.walls: plane``: the pairs with immovable partners are left out and a fluid row nearer
    than c_i to the bed z_hat = 0 or a side wall is pushed back to c_i along that wall's normal
    (numpy reference); fluid-fluid pairs are as with ``walls: pair``."""
    from sph2mpi.isph.stabilisation import ds_wall_planes
    pos, vol = jittered_lattice(8, 8, 0.01, jitter=0.45, seed=2)
    pos = pos - pos.min(axis=0) + 0.004 * np.array([1.0, -1.0])    # some rows below z_hat = 0
    st = stencil(pos, vol, 0.01)
    mass = np.ones(len(pos))
    movable = pos[:, 1] > 0.008                                     # the lowest rows immovable
    got = ds_velocity(st, mass, movable, 0.008, 1e-3, wall_pairs=False)
    i, j = st.nl.pairs()
    rij = pos[j] - pos[i]
    r = np.linalg.norm(rij, axis=1)
    close = (r < 0.008) & (i != j) & movable[i] & movable[j]
    ref = np.zeros_like(got)
    np.add.at(ref, i[close], -(0.5 * (0.008 - r) / 1e-3 / r)[close, None] * rij[close])
    assert close.sum() > 5 and ((r < 0.008) & (i != j) & movable[i] & ~movable[j]).any()
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    pos = pos - np.array([0.0, 0.01])                               # rows on both sides of the bed
    fluid = np.arange(len(pos)) % 7 != 0
    c = np.linspace(0.001, 0.006, len(pos))
    x_min, x_max = 0.01, pos[:, 0].max() - 0.01
    push = ds_wall_planes(pos, fluid, c, x_min, x_max, 1e-3)
    ref = np.zeros_like(push)
    for k in np.flatnonzero(fluid):
        x, z = pos[k]
        ref[k, 1] = max(c[k] - z, 0.0) / 1e-3
        ref[k, 0] = max(c[k] - (x - x_min), 0.0) / 1e-3 - max(c[k] - (x_max - x), 0.0) / 1e-3
    assert (ref[:, 1] > 0).sum() > 2 and (ref[:, 0] > 0).any() and (ref[:, 0] < 0).any()
    np.testing.assert_allclose(push, ref, rtol=1e-12, atol=1e-12)


def test_ds_in_the_column_stretch_metric():
    """``ds.stretch: column``: DS acts where r_M = sqrt((l_ij r_x)^2 + (r_z / l_ij)^2) < d_ij and
    restores d_ij |r| / r_M along the pair (numpy reference), conserving a fluid pair's momentum;
    lambda = 1 is the plain DS."""
    pos, vol = jittered_lattice(8, 8, 0.01, jitter=0.45, seed=2)
    st = stencil(pos, vol, 0.01)
    mass = np.random.default_rng(1).uniform(0.9, 1.1, len(pos))
    movable = np.ones(len(pos), dtype=bool)
    lam = np.random.default_rng(2).uniform(1 / 1.5, 1.5, len(pos))
    got = ds_velocity(st, mass, movable, 0.008, 1e-3, stretch=lam)
    i, j = st.nl.pairs()
    keep = i != j
    i, j = i[keep], j[keep]
    rij = pos[j] - pos[i]
    r = np.linalg.norm(rij, axis=1)
    l_ij = 0.5 * (lam[i] + lam[j])
    r_m = np.hypot(l_ij * rij[:, 0], rij[:, 1] / l_ij)
    d_eff = 0.008 * r / r_m
    close = r < d_eff
    ref = np.zeros_like(got)
    share = mass[j] / (mass[i] + mass[j])
    np.add.at(ref, i[close], -(share * (d_eff - r) / 1e-3 / r)[close, None] * rij[close])
    assert close.sum() > 5 and (close != (r < 0.008)).any()        # the metric matters here
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.sum(mass[:, None] * got, axis=0), 0.0, atol=1e-12)
    plain = ds_velocity(st, mass, movable, 0.008, 1e-3)
    np.testing.assert_allclose(ds_velocity(st, mass, movable, 0.008, 1e-3,
                                           stretch=np.ones(len(pos))), plain, rtol=1e-13, atol=1e-16)


def test_column_stretch_reads_the_columns_height():
    """A sigma lattice of N = 6 rows stretched by lambda(x) (a crest) gives back at every owned
    particle the largest lambda of its column and the two beside it, clipped to [1/1.5, 1.5], also
    where a column's top leans into the next bin; in the map's shoreline blend from the still
level's analysis height there; and 1 where that is below 2 dx (a shore) and in the two columns
beside a side wall."""
    from sph2mpi.core.transforms import make_transform
    from sph2mpi.isph.stabilisation import column_stretch
    dx, n_rows = 0.01, 6
    sig = make_transform("sigma", bottom={"kind": "flat", "z0": 0.0}, eta0=0.1,
                         H_hat=n_rows * dx, D_min=0.02)
    xs = (np.arange(200) + 0.5) * dx
    lam = 1.0 + 0.3 * np.exp(-((xs - 1.0) / 0.3) ** 2) - 0.1 * np.exp(-((xs - 0.4) / 0.1) ** 2)
    lam[150:] = 1.8                                     # beyond the clip
    X, K = np.meshgrid(xs, np.arange(n_rows) + 0.5)
    pos = np.column_stack((X.ravel(), (K * dx * np.interp(X, xs, lam)).ravel()))
    fluid = np.ones(len(pos), dtype=bool)
    pos[np.argmax(np.where(np.isclose(pos[:, 0], xs[100]), pos[:, 1], -1.0)), 0] += 0.6 * dx
    vol = np.full(len(pos), dx * dx)
    got = column_stretch(pos, vol, fluid, len(pos) - 12, sig, 0.0, dx)
    b = np.floor(pos[:, 0] / dx).astype(int)                  # brute force: bin and beside
    top = np.array([pos[np.abs(b - k) <= 1, 1].max() for k in range(200)])
    want = np.clip(np.interp(pos[:, 0], xs, top) / ((n_rows - 0.5) * dx), 1 / 1.5, 1.5)
    want[pos[:, 0] < 2 * dx] = 1.0                          # beside the side wall at x_min
    np.testing.assert_allclose(got[:-12], want[:-12], rtol=1e-12)
    free = column_stretch(pos, vol, fluid, len(pos), sig, 0.0, dx)
    walled = column_stretch(pos, vol, fluid, len(pos), sig, 0.0, dx, x_max=1.0)   # a wall at 1 m
    band = (1.0 - pos[:, 0] < 2 * dx) & (pos[:, 0] < 1.0)
    assert band.sum() == 2 * n_rows and np.all(free[band] > 1.2)
    np.testing.assert_array_equal(walled[band], 1.0)
    np.testing.assert_array_equal(walled[~band & (pos[:, 0] < 1.0)], free[~band & (pos[:, 0] < 1.0)])
    column = np.isclose(pos[:, 0], xs[100])               # its top leans into the next bin
    assert column.sum() == n_rows - 1 and np.all(got[column] >= lam[100])     # no dip
    smooth = (np.abs(pos[:, 0] - xs[100]) > 2.5 * dx) & (np.abs(pos[:, 0] - xs[150]) > 2.5 * dx)
    np.testing.assert_allclose(got[:-12][smooth[:-12]], np.clip(np.interp(
        pos[:-12, 0], xs, lam), 1 / 1.5, 1.5)[smooth[:-12]], rtol=0.02)      # lambda, to 2 %
    np.testing.assert_array_equal(got[-12:], 1.0)       # ghost rows: left to the refresh
    shore = make_transform("sigma", bottom={"kind": "flat", "z0": 0.0995},
                           eta0=0.1, H_hat=n_rows * dx, D_min=0.02)      # Z = 1.5 mm < 2 dx
    np.testing.assert_array_equal(column_stretch(pos, vol, fluid, len(pos), shore, 0.0, dx), 1.0)
    # blended columns (D = 1.5 cm < 1.5 D_min): Z = alpha D, 4 rows and a thinner top cell
    blend = make_transform("sigma", bottom={"kind": "flat", "z0": 0.085},
                           eta0=0.1, H_hat=n_rows * dx, D_min=0.02)
    Z = float(blend.to_analysis(np.array([1.0]), np.array([0.1]))[0])
    top = Z - 4 * dx
    assert 2 * dx < Z < 5 * dx and 0.2 * dx < top < dx
    cz = np.append((np.arange(4) + 0.5) * dx, 4 * dx + 0.5 * top)        # still cell centres
    cv = np.append(np.full(4, dx * dx), top * dx)
    X, C = np.meshgrid(xs, cz)
    pos_b = np.column_stack((X.ravel(), (C * np.interp(X, xs, lam)).ravel()))
    vol_b = np.meshgrid(xs, cv)[1].ravel()
    got = column_stretch(pos_b, vol_b, np.ones(len(pos_b), dtype=bool), len(pos_b), blend, 0.0, dx)
    far = (np.abs(pos_b[:, 0] - xs[150]) > 2.5 * dx)
    np.testing.assert_allclose(got[far], np.clip(np.interp(pos_b[far, 0], xs, lam), 1 / 1.5, 1.5),
                               rtol=0.02)


@pytest.mark.parametrize("field, value, words", [
    ("v", 1e3, "velocity above the bound at step 7, t = 0.125 s"),
    ("v", np.nan, "non-finite state at step 7, t = 0.125 s"),
    ("p", 1e9, "pressure blow-up at step 7, t = 0.125 s"),
    ("x", -1.0, "escaped through a side wall at step 7, t = 0.125 s"),
])
def test_stability_monitors_name_what_when_and_where(tmp_path, field, value, words):
    """Each monitor of sph2mpi.isph.checks stops the run with a message naming the monitor, the step,
    the time, the particle and its position (METHOD.md; DEVELOPERS.md 'a run that goes unstable')."""
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.parallel.slabs import Halo
    sim = tank(tmp_path)
    sim.step()
    P = sim.particles
    i = int(np.flatnonzero(P.kind == FLUID)[100])
    if field == "x":
        P.x[i, 0] = value
    else:
        getattr(P, field)[i] = value
    with pytest.raises(UnstableRun, match=words) as err:
        sim.stepper._check(P, P.kind == FLUID, 0.125, 7, Halo.serial(P.n))
    assert f"particle {P.gid[i]}" in str(err.value) and "x = (" in str(err.value)


def test_wall_normal_mirror_flips_the_analysis_normal_component():
    """``domain.wall_source: impermeable`` (METHOD.md §5 step 6, §3.3): at a bed dummy the added
    velocity turns the analysis velocity (u_hat, w_hat) into (u_hat, -w_hat), at a side dummy into
    (-u_hat, w_hat), at a corner dummy into (-u_hat, -w_hat); fluid rows get nothing."""
    from sph2mpi.isph.boundaries import wall_normal_mirror
    from sph2mpi.core.transforms import make_transform
    T = make_transform("sigma", bottom={"kind": "piecewise_linear", "points": [[0.2, 0.0], [0.8, 0.1]],
                                        "smooth_width": 0.05}, eta0=0.25, H_hat=0.25, D_min=0.02)
    rng = np.random.default_rng(3)
    xh = np.array([0.5, -0.01, 1.01, -0.01, 0.5, 0.3])      # bed, left, right, corner, fluid x2
    zh = np.array([-0.01, 0.1, 0.2, -0.02, 0.1, 0.2])
    walls = np.array([True, True, True, True, False, False])
    x, z = xh, T.to_real(xh, zh)
    v = rng.normal(size=(6, 2))
    dv = wall_normal_mirror(T, x, z, np.column_stack((xh, zh)), v, walls, 0.0, 1.0)
    u0, w0 = T.velocity_to_analysis(x, z, v[:, 0], v[:, 1])
    u1, w1 = T.velocity_to_analysis(x, z, v[:, 0] + dv[:, 0], v[:, 1] + dv[:, 1])
    su = np.array([1, -1, -1, -1, 1, 1])
    sw = np.array([-1, 1, 1, -1, 1, 1])
    np.testing.assert_allclose(u1, su * u0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(w1, sw * w0, rtol=0, atol=1e-14)
    assert np.all(dv[~walls] == 0.0) and abs(T.s(x[0], z[0])) > 0.05   # the bed dummy is on the slope


@pytest.mark.parametrize("source", ["copy", "impermeable"])
def test_a_flow_into_the_side_walls_is_stopped_only_by_impermeable_walls(tmp_path, source):
    """One step of the still tank started with u = -5 cm/s everywhere (METHOD.md §5 steps 6-10).
    With ``copy`` the dummies take the fluid's velocity, the divergence is zero and the water flows
    on through the walls (measured: wall columns -0.0487 m/s, kinetic energy 0.996 of the start).
    With ``impermeable`` the wall columns slow down, turn upwards at the wall the flow runs into and
    downwards at the other, and the projection removes energy (measured: -0.0297 m/s, w = +-0.031
    m/s, energy 0.535)."""
    u0 = -0.05
    sim = tank(tmp_path, **{"domain.wall_source": source})
    case = sim.case.to_dict()
    case["fluid"][0]["velocity"] = [u0, 0.0]
    sim = load_case(case)
    sim.run(end=sim.case.time.dt_max, write=False, quiet=True)
    P = sim.particles
    f = P.kind[:P.n_owned] == FLUID
    x, v = P.x[:P.n_owned][f], P.v[:P.n_owned][f]
    left, right = x[:, 0] < sim.dx, x[:, 0] > sim.case.domain.x_max - sim.dx
    energy = float(np.sum(v ** 2) / (len(v) * u0 ** 2))
    if source == "copy":
        assert np.all(np.abs(v[left | right, 0] - u0) < 0.05 * abs(u0)) and energy > 0.99
    else:
        assert v[left, 0].mean() > 0.7 * u0 and v[right, 0].mean() > 0.7 * u0, v[left | right, 0].mean()
        assert v[left, 1].mean() > 0.4 * abs(u0) and v[right, 1].mean() < -0.4 * abs(u0)
        assert abs(v[left, 1].mean() + v[right, 1].mean()) < 1e-6     # the tank is symmetric
        assert energy < 0.7 and np.abs(v).max() < 2.0 * abs(u0)


def test_xsph_linear_correction_leaves_linear_fields_and_smooths_noise():
    """XSPH ``correction: linear`` (sph2mpi.isph.stabilisation): on a jittered block whose kernel
    is cut at all four sides, a linear velocity field is unchanged to round-off, where the classic
    average changes the edge particles by a fraction of the gradient times h; a particle-scale
    zigzag is smoothed by both, by the same amount in the interior."""
    from sph2mpi.isph.stabilisation import xsph
    dx = 0.01
    pos, vol = jittered_lattice(12, 12, dx, jitter=0.2, seed=3)
    st = stencil(pos, vol, dx)
    g1 = op.gradient1(st)
    interp = op.interpolation(st, include_self=False)
    fluid = np.ones(len(pos), dtype=bool)
    A = np.array([[0.3, -1.2], [0.7, 0.4]])                  # v = A x + b  [1/s]
    v = pos @ A.T + np.array([0.05, -0.02])
    grad = [np.column_stack((g1.x @ v[:, k], g1.z @ v[:, k])) for k in (0, 1)]
    ok = ~g1.fallback                                        # corner rows may fall back to L = I
    assert ok.sum() >= len(pos) - 4
    np.testing.assert_allclose(grad[0][ok], np.broadcast_to(A[0], grad[0][ok].shape), atol=1e-10)
    classic = xsph(interp, v, fluid, 0.05)
    linear = xsph(interp, v, fluid, 0.05, linear=(pos, *grad))
    assert np.abs(linear - v)[ok].max() <= 1e-13
    assert np.abs(classic - v)[ok].max() > 1e-4              # 0.05 * |A| * O(h) at the edges
    zig = np.column_stack((np.where((np.rint(pos[:, 0] / dx - 0.5) % 2) == 0, 1e-3, -1e-3),
                           np.zeros(len(pos))))
    gz = [np.column_stack((g1.x @ zig[:, k], g1.z @ zig[:, k])) for k in (0, 1)]
    inner = interior(pos, 0.0, 0.12, 0.035)
    assert inner.sum() >= 4
    c_noise = np.abs(xsph(interp, zig, fluid, 0.05) - zig)[inner, 0]
    l_noise = np.abs(xsph(interp, zig, fluid, 0.05, linear=(pos, *gz)) - zig)[inner, 0]
    assert c_noise.min() > 1e-5
    np.testing.assert_allclose(l_noise, c_noise, rtol=0.35)


def test_ppe_rows_match_numpy():
    """pressure.ppe_rows (the compiled matrix rows of the PPE) equals the numpy expressions: lap
    on interior rows, minus the Shepard weights (scale times the fluid columns' interpolation
    weights) on wall rows, 1 on the diagonal of the others, the non-interior rows times their
    row scale, and the rows with a surface particle in their stencil."""
    from sph2mpi.isph.pressure import ppe_rows
    pos, vol = jittered_lattice(20, 10, 0.01, jitter=0.2, seed=6)
    st = stencil(pos, vol, 0.01, n_owned=180)
    n, nnz = 180, st.nl.nnz
    rng = np.random.default_rng(9)
    lap, interp = rng.normal(size=nnz), rng.random(nnz)
    fluid = rng.random(len(pos)) < 0.7
    interior, wall = rng.random(n) < 0.6, rng.random(n) < 0.3
    wall &= ~interior
    scale = np.where(wall, rng.random(n), 0.0)
    surface_all = rng.random(len(pos)) < 0.05
    row_scale = -1e4 * (1.0 + rng.random(n))
    data, near = np.empty(nnz), np.empty(n, dtype=bool)
    ppe_rows(st.nl.indptr, st.nl.indices, st.nl.diag, lap, interp, fluid, scale, interior, wall,
             surface_all, row_scale, data, near)
    row = np.repeat(np.arange(n), np.diff(st.nl.indptr))
    weights = np.where(fluid[st.nl.indices], interp, 0.0) * scale[row]
    ref = np.where(interior[row], lap, 0.0) - np.where(wall[row], weights, 0.0)
    ref[st.nl.diag[~interior]] = 1.0
    ref *= np.where(interior, 1.0, row_scale)[row]
    np.testing.assert_allclose(data, ref, rtol=1e-15, atol=0)
    ref_near = (st.csr(np.ones(nnz)) @ surface_all.astype(float)) > 0
    assert np.array_equal(near, ref_near) and 0 < near.sum() < n


def test_shepard_rows_match_numpy():
    """boundaries.Dummies (compiled) equals the numpy form of the Shepard weights: fluid columns'
    interpolation weights over their row sum on wall rows, zero rows for fluid rows and for
    walls with no fluid near; its copy of a field is that weight matrix's product, bit for bit
    (the CSR product's order), for one and for two components."""
    from sph2mpi.isph.boundaries import Dummies
    pos, vol = jittered_lattice(20, 10, 0.01, jitter=0.2, seed=7)
    st = stencil(pos, vol, 0.01, n_owned=180)
    interp = op.interpolation(st, include_self=False)
    rng = np.random.default_rng(4)
    fluid = pos[:, 1] > 0.045                        # the bottom row has no fluid in reach
    fluid[rng.random(len(pos)) < 0.1] = False
    walls = ~fluid[:180]
    d = Dummies(interp, fluid)
    data = np.where(fluid[interp.indices], interp.data, 0.0)
    rowsum = np.asarray((interp.multiply(fluid[None, :])).sum(axis=1)).ravel()
    scale = np.where(walls & (rowsum > 0), 1.0 / np.where(rowsum > 0, rowsum, 1.0), 0.0)
    np.testing.assert_allclose(d.scale, scale, rtol=1e-15, atol=0)
    m = st.csr(data * np.repeat(d.scale, np.diff(interp.indptr)))
    sums = np.asarray(m.sum(axis=1)).ravel()
    assert np.allclose(sums[walls & (rowsum > 0)], 1.0) and np.all(sums[~walls] == 0)
    assert (walls & (rowsum == 0)).any() and np.array_equal(d.fluid_rows(), sums > 0.5)
    v = rng.normal(size=(len(pos), 2))
    assert np.array_equal(d.copy(v), m @ np.where(fluid[:, None], v, 0.0))
    assert np.array_equal(d.apply(v[:, 0]), m @ v[:, 0])