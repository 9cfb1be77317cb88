"""Waves that travel (issue 22): linear sloshing keeps its period and its amplitude.

cases/sloshing.yaml (first mode of a 0.5 m tank 0.25 m deep, a = 5 mm, linear period 0.8357 s) at
dx = 2 cm for two periods: the first mode from the fluid's centre of mass, ``eta_1 = -(x_cm - L/2)
pi^2 d / (2 L)``, fitted by a damped cosine (bench/waves.py measures the same over four periods at
2 / 1 / 0.5 cm, docs/waves.md). With the hydrostatic tank's settings (XSPH with the wall mirror,
copy walls) the same run loses 76 % per period, which the bound below refuses. In a shallow tank
(kd = 0.5, 8 rows) the seed's surface condition ``p = 0`` at the surface particles makes the
water dx/2 shallower than it is and the period 2.5 % long; the ``dynamic`` surface pressure puts
``p = 0`` on the water surface (sph2mpi.isph.free_surface)."""

import os

import numpy as np
import pytest
from scipy.optimize import curve_fit

from sph2mpi.core.particles import FLUID
from sph2mpi.simulation import load_case

CASE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "cases",
                    "sloshing.yaml")
L, D, A = 0.5, 0.25, 0.005


def linear_period(depth):
    return 2.0 * np.pi / np.sqrt(9.81 * np.pi / L * np.tanh(np.pi / L * depth))


def sloshing(tmp_path, periods, depth=D, dx=0.02, **over):
    """``(period error, amplitude lost per period)`` of the first mode over ``periods`` periods
    in a tank ``depth`` deep, released with ``eta = (a/d = 0.02) d cos(pi x / L)``."""
    end = periods * linear_period(depth)
    wave = {"kind": "standing", "height": 0.02 * depth, "wavelength": 2 * L, "x0": 0.0}
    sim = load_case(CASE, overrides={
        "resolution": {"dx": dx}, "time": {"end": end, "dt_max": 1e-3},
        "fluid": [{"x": [0.0, L], "level": depth, "wave": wave}],
        "output": {"directory": str(tmp_path)}, **over})
    t, eta = [], []
    while True:
        f = sim.particles.kind == FLUID
        x_cm = np.sum(sim.particles.vol[f] * sim.particles.x[f, 0]) / np.sum(sim.particles.vol[f])
        t.append(sim.t)
        eta.append(-(x_cm - L / 2) * np.pi ** 2 * depth / (2 * L))
        if sim.t >= end - 1e-12:
            break
        sim.step(until=end)
    T = linear_period(depth)
    model = lambda t, c, a, lam, om, ph: c + a * np.exp(-lam * t) * np.cos(om * t + ph)  # noqa: E731
    (c, a, lam, om, ph), _ = curve_fit(model, np.array(t), np.array(eta),
                                       p0=(0.0, 0.02 * depth, 0.1, 2 * np.pi / T, 0.0))
    period = 2 * np.pi / om
    return period / T - 1.0, 1.0 - np.exp(-lam * period)


def test_the_mode_starts_at_its_amplitude():
    """The standing-wave layout puts the centre of mass where the surface a cos(pi x / L) puts it."""
    sim = load_case(CASE, overrides={"resolution": {"dx": 0.02}})
    f = sim.particles.kind == FLUID
    x_cm = np.sum(sim.particles.vol[f] * sim.particles.x[f, 0]) / np.sum(sim.particles.vol[f])
    assert -(x_cm - L / 2) * np.pi ** 2 * D / (2 * L) == pytest.approx(A, rel=2e-3)


def test_sloshing_keeps_its_period_and_amplitude(tmp_path):
    """The case's settings (``dynamic``): +0.95 % and 4.9 % lost per period (measured)."""
    err, loss = sloshing(tmp_path, 2)
    assert abs(err) < 0.02, err
    assert -0.02 < loss < 0.06, loss


def test_the_surface_condition_sets_the_depth_of_a_shallow_tank(tmp_path):
    """kd = 0.5 at dx = 1 cm (8 rows), two periods: ``dynamic`` -0.18 % and 1.3 % lost per period;
    ``zero`` gives +2.50 % (measured), which the bound refuses."""
    err, loss = sloshing(tmp_path, 2, depth=0.5 * L / np.pi, dx=0.01,
                         free_surface={"pressure": "dynamic"})
    assert abs(err) < 0.005, err
    assert -0.02 < loss < 0.03, loss
