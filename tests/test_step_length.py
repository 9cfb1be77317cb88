"""The pressure is a property of the flow, not of the step length (issue 22).

A step shortened to land on an end time corrects the divergence and density errors the earlier
steps left over the step the flow sets (:mod:`sph2mpi.isph.pressure`); before, it divided them by
the shortened dt (dt^2) and inflated that step's pressure (a dam break at 5 mm ending at 0.205 s:
median fluid pressure 0.24 rho g H against 0.12-0.13 in the frames around it)."""

import numpy as np
import pytest

from sph2mpi.core.particles import FLUID
from sph2mpi.simulation import load_case

import scenes


def _sim(tmp_path):
    return load_case(scenes.dam_over_bump(tmp_path, time={"end": 1.0}))


@pytest.mark.parametrize("rest, fraction", [(0.3, 0.3), (0.05, 0.05), (1.5, 0.75)])
def test_a_shortened_step_makes_the_pressure_of_a_regular_one(tmp_path, rest, fraction):
    """From the same state (40 steps into the dam break), a step that lands on a time ``rest``
    flow steps away (one step of that length, or half of it when it is less than two steps away:
    ``Simulation.step``) gives the pressure of the regular step within the solver tolerance
    (rtol 1e-8): 1e-5 of the largest pressure."""
    regular, short = _sim(tmp_path / "a"), _sim(tmp_path / "b")
    for sim in (regular, short):
        for _ in range(40):
            sim.step()
    assert np.array_equal(regular.particles.x, short.particles.x)
    dt = regular.step().dt
    short.step(until=short.t + rest * dt)
    assert short.last_info.dt == pytest.approx(fraction * dt, rel=1e-12)
    f = regular.particles.kind == FLUID
    p_reg, p_short = regular.particles.p[f], short.particles.p[f]
    rho_g_H = 1000.0 * 9.81 * 0.2
    assert np.median(p_reg) > 0.1 * rho_g_H          # a pressure field worth comparing
    assert np.abs(p_short - p_reg).max() <= 1e-5 * np.abs(p_reg).max()
