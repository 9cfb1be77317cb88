"""sigma-coordinate particles (METHOD.md §8, issue 7): the lake at rest stays at rest, the
particle mass choices conserve what they claim, the solitary wave's initial state, and a case the
map cannot hold is refused with a message naming the key."""

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from sph2mpi.core.bottoms import Flat, PiecewiseLinear
from sph2mpi.case import CaseError, parse_case
from sph2mpi.io.diagnostics import fluid_volume
from sph2mpi.simulation import load_case
from sph2mpi.scene.waves import SolitaryWave
from sph2mpi.core.transforms import make_transform

CASES = Path(__file__).resolve().parents[1] / "cases"


def raw(name):
    data = yaml.safe_load((CASES / f"{name}.yaml").read_text())
    data.pop("quick", None)
    return data


def lake(tmp_path, **free_surface):
    """The shipped lake at rest at dx = 5 cm (5 rows per column), in-process."""
    data = raw("sigma_lake_at_rest")
    data["resolution"]["dx"] = 0.05
    data["transform"]["H_hat"] = 0.25
    data["free_surface"] = dict(data.get("free_surface", {}), **free_surface)
    data["output"] = {"directory": str(tmp_path), "interval": 10.0}
    return load_case(data)


def hydrostatic_errors(sim):
    P = sim.particles
    f = P.kind[:P.n_owned] == 0
    z, p = P.x[:P.n_owned][f, 1], P.p[:P.n_owned][f]
    exact = 1000.0 * 9.81 * (0.5 - z)
    return float(np.linalg.norm(p - exact) / np.linalg.norm(exact))


def test_lake_at_rest_stays_at_rest_with_the_half_cell_surface_pressure(tmp_path):
    # issue 7 bounds: |v| < 1e-3 sqrt(g D_max) = 2.2 mm/s and pressure error < 1 % (here at
    # 0.3 s and dx = 5 cm; the shipped case at 10 s is in bench/sigma_savings.py's notes)
    sim = lake(tmp_path, pressure="half_cell")
    rows = np.bincount(np.rint(sim.particles.x[sim.particles.kind == 0, 0] / 0.05 - 0.5).astype(int))
    assert rows.min() == rows.max() == 5            # the same row count at 0.5 m and 0.1 m depth
    summary = sim.run(end=0.3, quiet=True)
    bound = 1e-3 * np.sqrt(9.81 * 0.5)
    assert summary.max_speed < 1e-3 * bound
    assert hydrostatic_errors(sim) < 1e-3


def test_lake_at_rest_with_p_zero_on_the_surface_drifts(tmp_path):
    # the seed's p = 0 puts the pressure surface dx / (2 alpha(x)) below the water: it tilts and
    # drives a current that the half-cell value removes
    sim = lake(tmp_path, pressure="zero")
    summary = sim.run(end=0.3, quiet=True)
    assert summary.max_speed > 1e-3 * np.sqrt(9.81 * 0.5)


@pytest.mark.parametrize("mass, conserved", [("constant", True), ("analysis_volume", False)])
def test_particle_mass_choice_and_fluid_volume(tmp_path, mass, conserved):
    data = parse_case(CASES / "sigma_solitary_wave.yaml", quick=True).to_dict()
    data["particle_mass"] = mass
    data["output"]["directory"] = str(tmp_path)
    sim = load_case(data)
    v0 = fluid_volume(sim.particles, sim.transform)
    sim.run(max_steps=40, write=False, quiet=True)
    drift = abs(fluid_volume(sim.particles, sim.transform) / v0 - 1.0)
    if conserved:          # V_hat follows alpha(x): the real volume V_hat / alpha is unchanged
        assert drift < 1e-12
    else:                  # V_hat fixed: the wave moves particles onto the slope, volume is lost
        assert drift > 1e-7


def test_restart_of_a_sigma_run_with_moving_analysis_volumes(tmp_path):
    data = parse_case(CASES / "sigma_solitary_wave.yaml", quick=True).to_dict()
    data["output"].update(directory=str(tmp_path), interval=0.01)
    sim = load_case(data)
    sim.run(max_steps=15, quiet=True)
    moved = sim.particles.vol.copy()
    again = load_case(data).restart(tmp_path)
    assert again.step_no == 15                # the analysis volumes changed, the real ones match
    assert not np.allclose(moved, load_case(data).particles.vol, rtol=1e-12, atol=0)


def test_solitary_wave_initial_state():
    bed = PiecewiseLinear([(3.0, 0.0), (5.0, 0.1)], smooth_width=0.1)
    w = SolitaryWave(H=0.04, d=0.2, x0=1.6, bottom=bed)
    x = np.linspace(0.0, 7.0, 7001)
    eta = w.eta(x)
    assert eta.max() == pytest.approx(0.04, rel=1e-6) and x[np.argmax(eta)] == pytest.approx(1.6)
    assert w.celerity == pytest.approx(np.sqrt(9.81 * 0.24))
    u, _ = w.velocity(x, 0.1 * np.ones_like(x))
    np.testing.assert_allclose(u * (0.2 + eta), w.celerity * eta, rtol=1e-12)   # flux c eta
    # continuity u_x + w_z = 0, and no flow through the bed (w = u h' at z = h)
    xs, z = np.array([1.2, 2.0, 3.5, 4.4]), 0.13
    dz, dxs = 1e-6, 1e-6
    u1, _ = w.velocity(xs + dxs, z)
    u0, _ = w.velocity(xs - dxs, z)
    _, w1 = w.velocity(xs, z + dz)
    _, w0 = w.velocity(xs, z - dz)
    np.testing.assert_allclose((u1 - u0) / (2 * dxs) + (w1 - w0) / (2 * dz), 0.0, atol=1e-7)
    ub, wb = w.velocity(xs, bed.h(xs))
    np.testing.assert_allclose(wb, ub * bed.dh(xs), atol=1e-15)
    back = SolitaryWave(H=0.04, d=0.2, x0=1.6, bottom=Flat(), direction=-1)
    assert back.velocity(np.array([1.6]), 0.1)[0][0] == pytest.approx(-w.celerity * 0.04 / 0.24)
    with pytest.raises(ValueError, match="height > 0"):
        SolitaryWave(H=0.0, d=0.2, x0=1.6, bottom=Flat())


def test_solitary_wave_scene_carries_the_wave(tmp_path):
    data = parse_case(CASES / "sigma_solitary_wave.yaml", quick=True).to_dict()
    data["output"]["directory"] = str(tmp_path)
    sim = load_case(data)
    P = sim.particles
    f = P.kind == 0
    u = P.v[f, 0]
    crest = np.abs(P.x[f, 0] - 1.6) < 0.05
    assert u[crest].min() == pytest.approx(np.sqrt(9.81 * 0.24) * 0.04 / 0.24, rel=0.01)
    assert np.all(np.abs(u[np.abs(P.x[f, 0] - 1.6) > 2.5]) < 1e-3)
    # the default layout (displaced): the still row count everywhere, the columns closer under
    # the crest (D / (D + H) = 0.2 / 0.24 of the spacing at rest)
    cols, counts = np.unique(np.round(P.x[f, 0], 10), return_counts=True)
    assert set(counts) == {counts[-1]}
    gaps = np.diff(cols)
    near = np.abs(0.5 * (cols[1:] + cols[:-1]) - 1.6) < 0.03
    assert gaps[near] == pytest.approx(gaps[-1] * 0.2 / 0.24, rel=0.01)


@pytest.mark.parametrize("change, key, words", [
    (lambda d: (d["transform"]["bottom"].update(points=[[1.0, 0.0], [9.0, 0.55]]),
                d["transform"].update(D_min=0.0125)), "transform.H_hat",
     ["reaches 20", "its cap D_min", "raise transform.D_min"]),
    (lambda d: d["transform"].update(H_hat=1.7), "transform.H_hat", ["reaches 17", "alpha = 8"]),
    (lambda d: d["transform"]["bottom"].update(points=[[1.0, 0.0], [1.5, 0.4]], smooth_width=0.05),
     "transform.bottom", ["s = alpha' z + beta'", "|s| = 1"]),
    (lambda d: d["fluid"][0].update(wave={"kind": "solitary", "height": 0.05}),
     "fluid[0].wave.x0", ["required"]),
    (lambda d: d["fluid"][0].update(wave={"kind": "solitary", "height": 0.2, "x0": 0.5}),
     "fluid[0].wave.height", ["z_top"]),
    (lambda d: d.update(particle_mass="lagrangian"), "particle_mass", ["constant", "analysis_volume"]),
    (lambda d: (d["transform"].update(D_min=0.0625),                  # a dry right end, and a wave
                d["transform"]["bottom"].update(points=[[1.0, 0.0], [9.0, 0.55]]),   # towards -x
                d["fluid"][0].update(wave={"kind": "solitary", "height": 0.02, "x0": 3.0,
                                           "direction": -1})),
     "fluid[0].wave.rows", ["trailing end (x = 10 m)", "'fill' or 'still'"]),
])
def test_a_sigma_case_the_map_cannot_hold_is_refused(change, key, words):
    data = copy.deepcopy(raw("sigma_lake_at_rest"))
    change(data)
    with pytest.raises(CaseError) as err:
        parse_case(data)
    msg = str(err.value)
    assert msg.startswith(key + ":") and "\n" not in msg
    for w in words:
        assert w in msg, msg


@pytest.mark.mpi(nprocs=(2, 3))
@pytest.mark.parametrize("name", ["sigma_inundation", "sigma_solitary_wave"])
def test_sigma_quick_variants_run_under_mpi(comm, tmp_path_factory, name):
    tmp = comm.bcast(str(tmp_path_factory.mktemp("s")) if comm.rank == 0 else None)
    data = parse_case(CASES / f"{name}.yaml", quick=True).to_dict()
    data["output"]["directory"] = tmp
    sim = load_case(data, comm=comm)
    v0 = comm.allreduce(fluid_volume(sim.particles, sim.transform))
    sim.run(quiet=True)
    assert comm.allreduce(sim.particles.n_owned) == sim.n_particles
    v1 = comm.allreduce(fluid_volume(sim.particles, sim.transform))
    assert abs(v1 / v0 - 1.0) < 1e-12           # constant particle mass: the real volume stays


def test_half_cell_pressure_is_the_zero_solution_plus_the_half_cell_for_constant_alpha(tmp_path):
    # the PPE is linear and a constant lies in the null space of every row but the Dirichlet ones
    # (Laplacian rows sum to zero, the wall rows' Shepard weights to one): for constant alpha the
    # half-cell condition adds exactly rho g dx / (2 alpha) to the seed's p = 0 solution
    out = {}
    for mode in ("zero", "half_cell"):
        data = yaml.safe_load((CASES / "hydrostatic_ellipsoidal.yaml").read_text())
        data["resolution"]["dx"] = 0.025
        data["free_surface"] = {"pressure": mode}
        data["output"] = {"directory": str(tmp_path / mode), "interval": 10.0}
        sim = load_case(data)
        sim.run(max_steps=1, write=False, quiet=True)
        out[mode] = sim.particles.p[sim.particles.kind == 0].copy()
    shift = 1000.0 * 9.81 * 0.025 / (2 * 2.5)
    np.testing.assert_allclose(out["half_cell"] - out["zero"], shift, rtol=1e-7)


@pytest.mark.parametrize("transform", [
    make_transform("bottom_fitted", bottom={"kind": "piecewise_linear", "points": [[0.1, 0.0], [0.9, 0.2]], "smooth_width": 0.05}),
    make_transform("sigma", bottom={"kind": "piecewise_linear", "points": [[0.1, 0.0], [0.9, 0.2]], "smooth_width": 0.05},
                   eta0=0.2, H_hat=0.1, D_min=0.04),
])
def test_half_cell_pressure_is_the_hydrostatic_pressure_of_every_column_top(transform):
    """half_particle: rho g V / (2 dx), V = V_hat / alpha, the top particle's hydrostatic pressure in
    full columns (= half_cell's rho g dx / (2 alpha)) and in the one- and two-row columns of a
    shore (where half_cell's is not)."""
    from sph2mpi.isph.free_surface import surface_pressure
    from sph2mpi.scene.layout import Region, build_scene
    dx, level = 0.02, 0.2
    P = build_scene(transform, 0.0, 1.0, 0.4, dx, 3, [Region(0.0, 1.0, level, (0.0, 0.0))])
    f = P.kind == 0
    x, z = P.x[f, 0], P.x[f, 1]
    cols = np.rint(x / dx - 0.5).astype(int)
    top = np.zeros(len(x), bool)
    for c in np.unique(cols):                       # the highest particle of each column
        idx = np.where(cols == c)[0]
        top[idx[np.argmax(z[idx])]] = True
    rows = np.bincount(cols)[cols[top]]
    assert {1, 2}.issubset(set(rows)) and rows.max() >= 5   # thin shore columns and full ones
    p = surface_pressure(transform, 1000.0, 9.81, dx, x[top], P.vol[f][top], "half_particle")
    np.testing.assert_allclose(p, 1000.0 * 9.81 * (level - z[top]), rtol=1e-12, atol=1e-9)
    full = rows > 2
    half_cell = surface_pressure(transform, 1000.0, 9.81, dx, x[top], P.vol[f][top], "half_cell")
    np.testing.assert_allclose(p[full], half_cell[full], rtol=1e-12)
    thin = rows <= 2
    assert np.all(np.abs(half_cell[thin] - p[thin]) > 1e-3 * p[thin])


def test_wave_rows_still_keeps_the_row_count_and_the_wave_volume(tmp_path):
    """wave.rows: still lays the still water's row count under the wave (stretched to its surface),
    fill adds rows under the crest; both hold the wave's water (sum of V_hat / alpha over the
    columns x < 15 m, offshore of the still shore at 20.4 m)."""
    data = parse_case(CASES / "sigma_inundation.yaml").to_dict()
    data["time"]["end"] = 0.0
    vols, counts = {}, {}
    for rows in ("fill", "still"):
        data["fluid"][0]["wave"]["rows"] = rows
        data["output"]["directory"] = str(tmp_path / rows)
        sim = load_case(data)
        P = sim.particles
        f = P.kind == 0
        cols = np.rint(P.x[f, 0] / sim.dx - 0.5).astype(int)
        counts[rows] = np.bincount(cols)[80:320]               # x = 2 ... 8 m, the wave's columns
        wet = np.flatnonzero((P.kind != 0) | (P.x[:, 0] < 15.0))
        vols[rows] = fluid_volume(P.subset(wet), sim.transform)
    assert set(counts["still"]) == {10} and set(counts["fill"]) == {10, 11}
    bed = sim.transform.bottom
    level = data["fluid"][0]["level"]
    x = np.linspace(0.0, 15.0, 150001)
    depth = level + SolitaryWave(0.05, level, 5.5, bed).eta(x) - bed.h(x)
    exact = float(np.trapz(depth, x))
    for rows in ("fill", "still"):
        assert abs(vols[rows] - vols["still"]) < 1e-9 * vols["still"]
    assert abs(vols["still"] / exact - 1.0) < 1e-6


@pytest.mark.parametrize("direction", [1, -1])
def test_wave_rows_displaced_moves_the_still_lattice_and_keeps_its_volumes(tmp_path, direction):
    """wave.rows: displaced: the still water's columns moved by the wave's displacement. The wave's
    water is held to quadrature accuracy; every column keeps the still row count; ahead of the
    wave and behind it (direction -1: the mirror image) the columns stand on a lattice of one
    width dx_s within 1e-3 of dx, ends dx/2 from the walls (0.5 % of dx); under the wave the columns close up to
    dx_s D/(D + eta) and each column's real area sum V is its width times D + eta (2e-3) -- no
    particle's real volume differs from the still lattice's."""
    data = parse_case(CASES / "sigma_solitary_wave.yaml").to_dict()
    data["time"]["end"] = 0.0
    data["resolution"]["dx"] = 0.01
    data["transform"]["H_hat"] = 0.08
    wave = data["fluid"][0]["wave"]
    wave.update(rows="displaced", direction=direction, x0=1.6 if direction > 0 else 2.0)
    data["output"]["directory"] = str(tmp_path)
    sim = load_case(data)
    P, T = sim.particles, sim.transform
    f = P.kind == 0
    x, z, v_real = P.x[f, 0], P.x[f, 1], T.volume_real(P.x[f, 0], P.vol[f])
    cols, inv, counts = np.unique(np.round(x, 10), return_inverse=True, return_counts=True)
    assert set(counts) == {8}
    bed = T.bottom
    wave_ = SolitaryWave(0.04, 0.2, wave["x0"], bed, direction=direction)
    s = np.linspace(0.0, 7.0, 700001)
    exact = float(np.trapz(0.2 + wave_.eta(s) - bed.h(s), s))
    assert abs(fluid_volume(P, T) / exact - 1.0) < 1e-9
    assert abs(cols[0] - 0.005) < 5e-5 and abs(cols[-1] - 6.995) < 5e-5   # the tail: eta/D 2e-3
    gaps = np.diff(cols)
    still = wave_.eta(0.5 * (cols[1:] + cols[:-1])) < 1e-6          # ahead of and behind the wave
    width = float(np.median(gaps[still]))
    assert abs(width / 0.01 - 1.0) < 1e-3
    np.testing.assert_allclose(gaps[still], width, rtol=1e-4)
    mid = 0.5 * (cols[1:] + cols[:-1])
    depth = 0.2 + wave_.eta(mid) - bed.h(mid)
    flat = mid < 2.6                       # the wave on the flat bed, its still columns too
    np.testing.assert_allclose(gaps[flat], width * 0.2 / depth[flat], rtol=2e-3)
    area = np.bincount(inv, weights=v_real)
    inner = np.arange(1, cols.size - 1)
    width_col = 0.5 * (cols[inner + 1] - cols[inner - 1])
    d_col = 0.2 + wave_.eta(cols[inner]) - bed.h(cols[inner])
    np.testing.assert_allclose(area[inner], width_col * d_col, rtol=2e-3)
    # the particles' real volumes are the still lattice's: on sigma with H_hat = 8 dx every still
    # cell is dx high in analysis space, so V = dx_s D / 8 over the flat bed, under the wave too
    deep = cols[inv] < 2.6
    np.testing.assert_allclose(v_real[deep], width * 0.2 / 8, rtol=1e-6)   # width from the gaps
