"""Bed friction (sph2mpi.isph.bed_friction, physics.bed_friction): the log law of the wall, the
implicit update, and a film sliding over a rough bed decelerating as the wall shear says."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from sph2mpi.core.bottoms import PiecewiseLinear
from sph2mpi.core.particles import FLUID
from sph2mpi.core.transforms import make_transform
from sph2mpi.isph.bed_friction import KAPPA, apply, friction_velocity
from sph2mpi.simulation import load_case

CASES = Path(__file__).resolve().parents[1] / "cases"


def test_friction_velocity_solves_the_log_law():
    """Smooth and rough beds: ``u / u* = ln(y / (nu / (9 u*) + k_s / 30)) / kappa`` to 1e-12
    where y+ >= 11.06, ``u* = sqrt(nu u / y)`` in the viscous sublayer, 0 at rest."""
    nu = 1e-6
    u = np.array([2.0, 1.0, 0.3, 0.1, 1e-3, 1e-5, 0.0])
    y = np.full(len(u), 0.005)
    for ks in (0.0, 1e-4, 1e-3):
        us = friction_velocity(u, y, nu, ks)
        yplus = us * y / nu
        log = yplus >= 11.06
        assert log[:3].all() and not log[-2:].any() and us[-1] == 0.0
        y0 = nu / (9.0 * us[log]) + ks / 30.0
        np.testing.assert_allclose(u[log] / us[log], np.log(y[log] / y0) / KAPPA, rtol=1e-12)
        np.testing.assert_allclose(us[~log][:-1], np.sqrt(nu * u[~log][:-1] / y[~log][:-1]),
                                   rtol=1e-12)
    # rougher beds drag more, and u* grows with u
    assert friction_velocity(1.0, 0.005, nu, 1e-3) > friction_velocity(1.0, 0.005, nu, 0.0)
    assert np.all(np.diff(friction_velocity(u[::-1], y, nu, 0.0)) >= 0)


def test_the_shear_acts_along_a_sloping_bed_and_cannot_reverse_the_flow():
    """On a 1:10 bed the change is along the bed (the normal velocity is kept), equals the implicit
    ``u_t / (1 + dt u*^2 / (delta |u_t|)) - u_t`` and never changes the sign of u_t, however long
    the step; rows above their cell height are left alone."""
    T = make_transform("bottom_fitted", bottom=PiecewiseLinear([[0.0, 0.0], [1.0, 0.1]], 0.01))
    dx = 0.01
    x = np.array([[0.5, 0.05 + 0.004], [0.5, 0.05 + 0.015], [0.3, 0.03 + 0.005]])
    v = np.array([[1.0, 0.3], [1.0, 0.1], [-0.5, 0.2]])
    vol = np.full(3, dx * dx)
    fluid = np.ones(3, dtype=bool)
    for dt in (1e-3, 10.0):
        out = apply(v, x, vol, T, fluid, 1e-6, 1e-3, dx, dt)
        np.testing.assert_array_equal(out[1], v[1])               # z_hat = 1.5 dx: not bottom row
        t = np.array([1.0, 0.1]) / math.hypot(1.0, 0.1)
        n = np.array([-0.1, 1.0]) / math.hypot(1.0, 0.1)
        for k in (0, 2):
            assert (out[k] - v[k]) @ n == pytest.approx(0.0, abs=1e-15)
            u_t = v[k] @ t
            cos = t[0]
            y = (x[k, 1] - 0.1 * x[k, 0]) * cos
            us = friction_velocity(u_t, y, 1e-6, 1e-3)
            expect = u_t / (1.0 + dt * us ** 2 / (dx * cos * abs(u_t)))
            assert out[k] @ t == pytest.approx(expect, rel=1e-12)
            assert np.sign(out[k] @ t) == np.sign(u_t) and abs(out[k] @ t) < abs(u_t)


@pytest.mark.parametrize("alpha, nu, ks", [(1.0, 0.0, 1e-3), (4.0, 1e-6, 0.0)])
def test_a_film_decelerates_as_the_wall_shear_says(tmp_path, alpha, nu, ks):
    """One row sliding at 1 m/s over a flat bed (dx = 1 cm): cells dx high (alpha = 1) over a rough
    bed (k_s = 1 mm, nu = 0), and cells dx / 4 high (ellipsoidal alpha = 4) over a smooth one. Its
    mean speed after 0.3 s against the ODE du/dt = -u*(u)^2 / delta, delta = dx / alpha, at
    y = delta / 2, within 1 % of the loss (measured 0.03 % and 0.12 %). The viscous term sees slip
    walls: with the no-slip mirror the alpha = 4 film gained 0.33 m/s^2 without the model."""
    data = yaml.safe_load((CASES / "thin_film.yaml").read_text())
    data.pop("quick")
    data["domain"].update(x_max=2.0, z_top=0.15)
    data["transform"] = {"kind": "bottom_fitted_ellipsoidal", "alpha": alpha,
                         "bottom": {"kind": "flat"}}
    data["fluid"] = [{"x": [0.2, 0.5], "level": 0.01 / alpha, "velocity": [1.0, 0.0]}]
    data["time"] = {"end": 0.3, "dt_max": 1e-3}
    data["output"] = {"directory": str(tmp_path), "interval": 100.0}
    data["physics"] = {"nu": nu, "bed_friction": {"kind": "log_law", "roughness": ks}}
    sim = load_case(data)
    while sim.t < 0.3 - 1e-12:
        sim.step(until=0.3)
    f = sim.particles.kind == FLUID
    assert f.sum() == 30
    delta = 0.01 / alpha
    ode = solve_ivp(lambda t, u: -friction_velocity(u, delta / 2, nu, ks) ** 2 / delta, (0.0, 0.3),
                    [1.0], rtol=1e-10, atol=1e-12).y[0, -1]
    got = sim.particles.v[f, 0].mean()
    assert 1.0 - ode > 0.1                                     # the shear matters here
    assert abs((1.0 - got) - (1.0 - ode)) <= 0.01 * (1.0 - ode), (got, ode)
