"""Waves that travel (issue 22): linear sloshing keeps its period and its amplitude.

cases/sloshing.yaml (first mode of a 0.5 m tank 0.25 m deep, a = 5 mm, linear period 0.8357 s) at
dx = 2 cm for two periods: the first mode from the fluid's centre of mass, ``eta_1 = -(x_cm - L/2)
pi^2 d / (2 L)``, fitted by a damped cosine (bench/waves.py measures the same at 2 / 1 / 0.5 cm over
four periods: +1.32 % and 4.1 % lost per period at 2 cm, +0.64 % and 0.7 % at 1 cm). With the
hydrostatic tank's settings (XSPH with the wall mirror, copy walls) the same run loses 76 % per
period, which the bound below refuses."""

import os

import numpy as np
import pytest
from scipy.optimize import curve_fit

from sph2mpi.core.particles import FLUID
from sph2mpi.simulation import load_case

CASE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "cases",
                    "sloshing.yaml")
L, D, A = 0.5, 0.25, 0.005
T_LINEAR = 2.0 * np.pi / np.sqrt(9.81 * np.pi / L * np.tanh(np.pi / L * D))


def sloshing(tmp_path, periods, **over):
    sim = load_case(CASE, overrides={
        "resolution": {"dx": 0.02}, "time": {"end": periods * T_LINEAR, "dt_max": 1e-3},
        "output": {"directory": str(tmp_path)}, **over})
    t, eta = [], []
    while True:
        f = sim.particles.kind == FLUID
        x_cm = np.sum(sim.particles.vol[f] * sim.particles.x[f, 0]) / np.sum(sim.particles.vol[f])
        t.append(sim.t)
        eta.append(-(x_cm - L / 2) * np.pi ** 2 * D / (2 * L))
        if sim.t >= periods * T_LINEAR - 1e-12:
            return np.array(t), np.array(eta)
        sim.step(until=periods * T_LINEAR)


def period_and_loss(t, eta):
    model = lambda t, c, a, lam, om, ph: c + a * np.exp(-lam * t) * np.cos(om * t + ph)  # noqa: E731
    (c, a, lam, om, ph), _ = curve_fit(model, t, eta, p0=(0.0, A, 0.1, 2 * np.pi / T_LINEAR, 0.0))
    period = 2 * np.pi / om
    return period / T_LINEAR - 1.0, 1.0 - np.exp(-lam * period)


def test_the_mode_starts_at_its_amplitude():
    """The standing-wave layout puts the centre of mass where the surface a cos(pi x / L) puts it."""
    sim = load_case(CASE, overrides={"resolution": {"dx": 0.02}})
    f = sim.particles.kind == FLUID
    x_cm = np.sum(sim.particles.vol[f] * sim.particles.x[f, 0]) / np.sum(sim.particles.vol[f])
    assert -(x_cm - L / 2) * np.pi ** 2 * D / (2 * L) == pytest.approx(A, rel=2e-3)


def test_sloshing_keeps_its_period_and_amplitude(tmp_path):
    err, loss = period_and_loss(*sloshing(tmp_path, 2))
    assert abs(err) < 0.02, err
    assert -0.02 < loss < 0.05, loss
