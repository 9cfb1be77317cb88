"""The solitary wave's initial condition (sph2mpi.scene.waves): the third-order form carries the
volume flux of a wave of permanent form, satisfies continuity and the kinematic conditions of the
bed and the surface, and tends to the first-order form as H/d -> 0."""

import numpy as np
import pytest

from sph2mpi.core.bottoms import make_bottom
from sph2mpi.scene.waves import SolitaryWave

D = 0.1


def wave(eps, theory="third_order", direction=1):
    return SolitaryWave(H=eps * D, d=D, x0=1.5, bottom=make_bottom("flat"), direction=direction,
                        theory=theory)


@pytest.mark.parametrize("eps", [0.1, 0.3])
@pytest.mark.parametrize("direction", [1, -1])
def test_the_third_order_wave_is_a_wave_of_permanent_form(eps, direction):
    w = wave(eps, direction=direction)
    c = direction * w.celerity
    for x in (1.3, 1.5, 1.62, 1.9):
        eta = float(w.eta(np.array([x]))[0])
        z = np.linspace(0.0, D + eta, 4001)
        u, wz = w.velocity(np.full_like(z, x), z)
        flux = np.sum(0.5 * (u[1:] + u[:-1]) * np.diff(z))
        assert flux == pytest.approx(c * eta, rel=1e-6)       # trapezoid error on a quartic
        assert wz[0] == pytest.approx(0.0, abs=1e-12)           # the bed
        step = 1e-6
        slope = float((w.eta(np.array([x + step])) - w.eta(np.array([x - step])))[0] / (2 * step))
        assert wz[-1] == pytest.approx((u[-1] - c) * slope, rel=1e-6, abs=1e-9)   # the surface
        for zi in (0.2 * D, 0.7 * D):                           # continuity du/dx + dw/dz = 0
            h = 1e-5
            du = (w.velocity(np.array([x + h]), np.array([zi]))[0]
                  - w.velocity(np.array([x - h]), np.array([zi]))[0]) / (2 * h)
            dw = (w.velocity(np.array([x]), np.array([zi + h]))[1]
                  - w.velocity(np.array([x]), np.array([zi - h]))[1]) / (2 * h)
            assert abs(du + dw) <= 1e-5 * max(abs(du[0]), 1e-3), (x, zi, du, dw)


def test_the_third_order_crest_is_the_height_and_the_wave_wider():
    """H/d = 0.3: the crest is H, the wave 1/0.862 wider than the first-order one, slower by
    0.22 % (Fenton 1972's celerity against sqrt(g (d + H)))."""
    w3, w1 = wave(0.3), wave(0.3, "first_order")
    assert float(w3.eta(np.array([1.5]))[0]) == pytest.approx(0.3 * D, rel=1e-14)
    assert w3.k / w1.k == pytest.approx(1 - 5 / 8 * 0.3 + 71 / 128 * 0.09, rel=1e-14)
    assert w3.celerity / w1.celerity == pytest.approx(0.99782, abs=1e-5)


@pytest.mark.parametrize("eps", [0.01, 0.02])
def test_the_third_order_wave_tends_to_the_first_order_one(eps):
    """The difference in eta and u is O(eps^2) against the wave's O(eps): it halves with eps."""
    x = np.linspace(1.0, 2.0, 201)
    z = np.full_like(x, 0.5 * D)
    w3, w1 = wave(eps), wave(eps, "first_order")
    d_eta = np.max(np.abs(w3.eta(x) - w1.eta(x))) / (eps * D)
    d_u = np.max(np.abs(w3.velocity(x, z)[0] - w1.velocity(x, z)[0])) / w1.celerity / eps
    assert d_eta < 0.25 * eps and d_u < 0.25 * eps, (d_eta, d_u)


def test_the_third_order_series_misses_the_flux_at_fourth_order():
    """Before the column scaling the series' own volume flux misses ``c eta`` by O(eps^4) (third
    order relative to the wave's eps): a wrong coefficient in ``eta``, ``a``, ``c`` or ``u``
    leaves an O(eps^2) or O(eps^3) miss, whose ratio between eps = 0.1 and 0.05 is 4 or 8, not 16."""
    def miss(eps):
        w = wave(eps)
        x = np.linspace(1.0, 2.0, 41)
        eta = w.eta(x)
        u0, u2, u4 = w._u_series(x)
        top = 1.0 + eta / D
        flux = np.sqrt(9.81 * D) * D * top * (u0 + top ** 2 * (u2 / 3 + top ** 2 * u4 / 5))
        return np.max(np.abs(flux - w.celerity * eta)) / (np.sqrt(9.81 * D) * D)
    ratio = miss(0.1) / miss(0.05)
    assert 13.0 < ratio < 19.0, ratio
