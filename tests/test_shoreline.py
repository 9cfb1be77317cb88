"""Still water with a shoreline and thin films stay at rest (issue 18, part 1), at reduced size:
the shipped cases cases/still_beach.yaml, still_island.yaml and thin_film.yaml scaled to 4 cm of
water at dx = 1 cm (4 rows in the basin, 1-3 rows at the shore), run to t = 20 sqrt(d/g).

Goals (issue 18): max |v| <= 1e-3 sqrt(g d) at every step, relative L2 pressure error against
rho g (eta0 - z) <= 1e-3 at the end (free_surface.pressure: half_particle), the shoreline (most
landward wet bed particle, sph2mpi.io.diagnostics.shoreline) moves less than dx; a film's bed row
within 5 % of hydrostatic. The full-size runs: bench/shoreline.py."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from sph2mpi.core.operators import indicators
from sph2mpi.core.particles import FLUID, Particles
from sph2mpi.io.diagnostics import shoreline
from sph2mpi.simulation import load_case

CASES = Path(__file__).resolve().parents[1] / "cases"
D = 0.04                  # still depth of the reduced scenes [m]
G = 9.81
MAPS = {
    "uniform": {"kind": "bottom_fitted"},
    "ellipsoidal_2": {"kind": "bottom_fitted_ellipsoidal", "alpha": 2.0},
    "sigma": {"kind": "sigma", "eta0": D, "H_hat": D, "D_min": 0.01},
}


def scene(name, tmp_path, transform=None, bottom=None, level=D, width=1.2, **over):
    """A shipped still case scaled down; the shoreline gauge on (land towards +x)."""
    data = yaml.safe_load((CASES / f"{name}.yaml").read_text())
    data.pop("quick")
    data["domain"].update(x_max=width, z_top=0.15)
    data["fluid"] = [{"x": [0.0, width], "level": level}]
    if transform is not None:
        data["transform"] = {**transform, "bottom": data["transform"]["bottom"]}
    if bottom is not None:
        data["transform"]["bottom"] = bottom
    data["time"].update(end=20.0 * math.sqrt(level / G), dt_max=2.5e-3)
    data["output"] = {"directory": str(tmp_path), "interval": 100.0,
                      "shoreline": {"landward": "+x"}}
    data.update(over)
    return load_case(data)


BEACH = {"kind": "piecewise_linear", "points": [[0.2, 0.0], [1.2, 1.0 / 19.85]],
         "smooth_width": 0.03}          # shoreline at x = 0.2 + 19.85 D = 0.994 m
ISLAND = {"kind": "gaussian", "A": 0.06, "x0": 0.6, "w": 0.25}   # shorelines at 0.6 -+ 0.159 m


def wet_edges(sim, island):
    """The shorelines: the beach's (land towards +x), or the island's two (the most landward wet
    bed particle on each side of its top)."""
    P = sim.particles
    rc = sim.kernel.support_radius(sim.h)
    if not island:
        return [shoreline(P, sim.transform, sim.dx, rc, +1)[0]]
    side = [P.subset(np.flatnonzero(keep | (P.kind != FLUID)))
            for keep in (P.x[:, 0] < ISLAND["x0"], P.x[:, 0] >= ISLAND["x0"])]
    return [shoreline(side[0], sim.transform, sim.dx, rc, +1)[0],
            shoreline(side[1], sim.transform, sim.dx, rc, -1)[0]]


def run_still(sim, island=False):
    """Step to the end; the largest fluid speed of any step, the shorelines before and after."""
    before = wet_edges(sim, island)
    v_max = 0.0
    while sim.t < sim.case.time.end - 1e-12:
        v_max = max(v_max, sim.step(until=sim.case.time.end).max_speed)
    return v_max, before, wet_edges(sim, island)


def pressure_error(sim, level):
    P = sim.particles
    f = P.kind == FLUID
    exact = 1000.0 * G * (level - P.x[f, 1])
    return float(np.linalg.norm(P.p[f] - exact) / np.linalg.norm(exact))


@pytest.mark.parametrize("bed", ["beach", "island"])
@pytest.mark.parametrize("mapping", list(MAPS))
def test_still_water_with_shorelines_stays_still(tmp_path, bed, mapping):
    sim = scene("still_beach" if bed == "beach" else "still_island", tmp_path, MAPS[mapping],
                BEACH if bed == "beach" else ISLAND)
    v_max, before, after = run_still(sim, island=bed == "island")
    assert v_max <= 1e-3 * math.sqrt(G * D), f"max |v| {v_max:.3e} m/s"
    assert pressure_error(sim, D) <= 1e-3
    np.testing.assert_allclose(after, before, atol=0.99 * sim.dx, rtol=0)
    # the gauge finds the shore: the layout keeps columns at least dx/2 deep (analysis space), so
    # the bed under the last wet particle is within dx/2 (real, alpha >= 1) of the still level,
    # and the water surface over it is the still level
    bed_z = sim.transform.bottom.h(np.array(before))
    assert np.all((bed_z < D) & (bed_z > D - 0.6 * sim.dx)), bed_z
    if bed == "beach":                                  # the case's gauge: land towards +x
        assert sim.gauge_values()[-1] == pytest.approx(D, abs=1e-9)


@pytest.mark.parametrize("rows", [1, 2, 3, 4])
def test_thin_films_stay_still_and_hydrostatic(tmp_path, rows):
    level = 0.01 * rows
    sim = scene("thin_film", tmp_path, level=level, width=0.3)
    v_max, _, _ = run_still(sim)
    assert v_max <= 1e-3 * math.sqrt(G * level), f"max |v| {v_max:.3e} m/s"
    P = sim.particles
    bed_row = (P.kind == FLUID) & (P.x[:, 1] < 0.01)
    exact = 1000.0 * G * (level - P.x[bed_row, 1])
    assert bed_row.sum() == 30 and np.max(np.abs(P.p[bed_row] / exact - 1.0)) <= 0.05


def test_a_film_thinning_over_a_slope_stays_still(tmp_path):
    """4.5 rows at the left wall to 1.5 at the right one over a 1:19.85 bed (side walls hold it)."""
    bed = {"kind": "piecewise_linear", "points": [[0.0, 0.0], [0.6, 0.6 / 19.85]],
           "smooth_width": 0.03}
    sim = scene("thin_film", tmp_path, bottom=bed, level=0.045, width=0.6)
    v_max, _, _ = run_still(sim)
    assert v_max <= 1e-3 * math.sqrt(G * 0.015), f"max |v| {v_max:.3e} m/s"   # the thin end's
    assert pressure_error(sim, 0.045) <= 1e-3


def test_the_shoreline_gauge_ignores_drops_and_follows_the_tip():
    """Synthetic: a one-row film on the bed ending at x = 0.3, a lone drop further up the beach,
    a jet above the bed; the shoreline is the film's tip, not the drop, not the jet."""
    from sph2mpi.core.transforms import make_transform
    T = make_transform("identity")
    dx = 0.01
    film = np.column_stack((0.005 + dx * np.arange(30), np.full(30, 0.005)))
    drop = [[0.5, 0.005]]
    jet = np.column_stack((0.3 + dx * np.arange(15), np.full(15, 0.05)))
    x = np.vstack((film, drop, jet))
    n = len(x)
    P = Particles(x, np.zeros((n, 2)), np.zeros(n), np.zeros(n, np.int8), np.arange(n),
                  np.full(n, dx * dx))
    xs, zs = shoreline(P, T, dx, 0.026, +1)
    assert xs == pytest.approx(0.295) and zs == pytest.approx(dx, rel=1e-12)   # the film's top
    assert shoreline(P, T, dx, 0.026, -1)[0] == pytest.approx(0.005)
    assert np.isnan(shoreline(P, T, dx, 0.026, +1, min_neighbors=100)[0])


@pytest.mark.parametrize("floor, tip_is_surface", [(1.5, True), (0.0, False)])
def test_a_drop_above_a_tongue_does_not_hide_its_tip(floor, tip_is_surface):
    """A two-row tongue on a flat bed with a drop 1.3 dx from its tip (up and ahead): the cone scan sees the drop
    and would keep the tip interior (its PPE row then has a one-sided neighbourhood: the breaking
    run-up's blow-up); below ``scan_min_div`` a candidate stays a free-surface particle."""
    from sph2mpi.case.schema import FreeSurface
    from sph2mpi.core.kernels import get_kernel
    from sph2mpi.core.transforms import make_transform
    from sph2mpi.isph import free_surface, schemes
    T = make_transform("identity")
    dx = 0.01
    k = get_kernel("wendland_c2")
    h = k.smoothing_length(dx)
    cols = 0.005 + dx * np.arange(20)
    fluid_x = np.column_stack((np.repeat(cols, 2), np.tile([0.005, 0.015], 20)))
    drop = [[cols[-1] + 0.8 * dx, 0.015 + 1.0 * dx]]
    bed = np.column_stack((np.repeat(0.005 + dx * np.arange(-3, 30), 3),
                           np.tile([-0.005, -0.015, -0.025], 33)))
    x = np.vstack((fluid_x, drop, bed))
    n = len(x)
    kind = np.r_[np.zeros(41, np.int8), np.ones(len(bed), np.int8)]
    P = Particles(x, np.zeros((n, 2)), np.zeros(n), kind, np.arange(n), np.full(n, dx * dx))
    st = schemes.stencil(P, T, k, h, "real")
    cfg = FreeSurface(scan=True, scan_min_div=floor)
    fs = free_surface.detect(st, kind == FLUID, cfg, P.x, T)
    tip = 39                                    # the tongue's top row, last column
    assert indicators(st)[0][tip] < 1.5
    assert bool(fs.surface[tip]) is tip_is_surface


def test_the_shoreline_gauge_writes_its_columns(tmp_path):
    """output.shoreline adds shoreline_x, shoreline_z to the gauge CSV; still water reads the
    still level; the column names are reserved."""
    from sph2mpi.case import CaseError
    from sph2mpi.io.frames import read_gauges
    over = {"output": {"directory": str(tmp_path), "gauge_interval": 0.05,
                       "shoreline": {"landward": "+x"}}}
    sim = load_case(CASES / "still_beach.yaml", quick=True, overrides=over)
    sim.run(end=0.1, quiet=True)
    g = read_gauges(tmp_path)
    assert list(g) == ["time", "shoreline_x", "shoreline_z"] and len(g["time"]) == 3
    np.testing.assert_allclose(g["shoreline_z"], 0.1, atol=1e-9)
    assert np.all(np.abs(g["shoreline_x"] - 2.27) < 1e-9)    # the last column at least dx/2 deep
    with pytest.raises(CaseError, match="reserved for the shoreline gauge"):
        load_case(CASES / "still_beach.yaml", quick=True,
                  overrides={"output": {"gauges": [{"name": "shoreline_x", "x": 1.0}]}})


@pytest.mark.parametrize("rows", [2, 4])
def test_a_film_slides_over_a_flat_bed_without_bed_friction(tmp_path, rows):
    """A film of 2 or 4 rows, 30 cm long, moving at 1 m/s over a flat bed (cases/thin_film.yaml,
    DS ``walls: plane``) keeps its momentum within 2 % over 0.4 s (the physical loss at nu = 1e-6
    is below 1e-4; DS ``walls: pair`` loses 14 % with two rows, 10 % with four), and no particle
    leaves the film's height by more than one spacing (no splashes kicked off the bed)."""
    level = 0.01 * rows
    sim = scene("thin_film", tmp_path, level=level, width=2.0, time={"end": 0.4, "dt_max": 1e-3},
                fluid=[{"x": [0.2, 0.5], "level": level, "velocity": [1.0, 0.0]}])
    while sim.t < sim.case.time.end - 1e-12:
        sim.step(until=sim.case.time.end)
    P = sim.particles
    f = P.kind == FLUID
    assert f.sum() == 30 * rows
    assert np.mean(P.v[f, 0]) >= 0.98, np.mean(P.v[f, 0])
    assert P.x[f, 1].max() <= level + 0.01


@pytest.mark.parametrize("mapping", ["uniform", "sigma"])
def test_the_dynamic_surface_pressure_keeps_a_still_beach_still(tmp_path, mapping):
    """``free_surface.pressure: dynamic`` (the wave cases') is half_particle's value in still
    water: the beach stays as still as with it (measured 1e-10 ... 2e-9 sqrt(g d))."""
    sim = scene("still_beach", tmp_path, MAPS[mapping], BEACH,
                free_surface={"pressure": "dynamic", "scan": True})
    v_max, before, after = run_still(sim)
    assert v_max <= 1e-6 * math.sqrt(G * D), f"max |v| {v_max:.3e} m/s"
    assert pressure_error(sim, D) <= 1e-6
    np.testing.assert_allclose(after, before, atol=1e-6, rtol=0)


def test_the_dynamic_surface_pressure_keeps_a_one_row_film_still(tmp_path):
    sim = scene("thin_film", tmp_path, level=0.01, width=0.3,
                free_surface={"pressure": "dynamic", "scan": True})
    v_max, _, _ = run_still(sim)
    assert v_max <= 1e-6 * math.sqrt(G * 0.01), f"max |v| {v_max:.3e} m/s"
