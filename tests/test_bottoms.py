"""Bed profiles h(x): derivatives, the smoothed sill of METHOD.md §9.3, splines, factory and validation."""

import math

import numpy as np
import pytest

from sph2mpi.core.bottoms import (BOTTOMS, Bottom, Cosine, Flat, Gaussian, PiecewiseLinear, Tabulated,
                             make_bottom)

SILL_POINTS = [(4.0, 0.0), (4.45, 0.065), (4.9, 0.0)]
SILL_L = 0.03
TAB_X = np.linspace(0.0, 1.0, 12)
TAB_H = 0.1 * np.exp(-((TAB_X - 0.5) / 0.15) ** 2)


def sill():
    return PiecewiseLinear(SILL_POINTS, smooth_width=SILL_L)


# name -> (bottom, sample interval, x values near which derivatives of h' jump)
CASES = {
    "flat": (Flat(0.1), (-1.0, 1.0), []),
    "cosine": (Cosine(R=0.05, Lx=0.5), (0.0, 0.5), []),
    "gaussian": (Gaussian(A=0.15, x0=1.0, w=0.3, z0=0.01), (0.0, 2.0), []),
    "sill": (sill(), (3.8, 5.1), [x + d for x, _ in SILL_POINTS for d in (-SILL_L, SILL_L)]),
    "ramp": (PiecewiseLinear([(0.0, 0.2), (0.3, 0.2), (0.5, -0.1), (1.0, 0.4)], smooth_width=0.05),
             (-0.2, 1.2), [0.3 - 0.05, 0.3 + 0.05, 0.5 - 0.05, 0.5 + 0.05, 1.0 - 0.05, 1.0 + 0.05]),
    "tabulated": (Tabulated(TAB_X, TAB_H), (0.0, 1.0), list(TAB_X)),
}


def fd(f, x, e):
    """4th-order central difference of f at x with step e."""
    return (f(x - 2 * e) - 8 * f(x - e) + 8 * f(x + e) - f(x + 2 * e)) / (12 * e)


def samples(interval, breaks, e, n=801):
    """Grid points on interval whose FD stencils (+-2e) stay clear of the break points."""
    x = np.linspace(*interval, n)
    if breaks:
        x = x[np.min(np.abs(x[:, None] - np.asarray(breaks)[None, :]), axis=1) > 3 * e]
    return x


def assert_close_scaled(approx, exact, rel, atol=0.0):
    """max |approx - exact| <= rel * max |exact| + atol (atol: the FD rounding floor)."""
    scale = float(np.max(np.abs(exact)))
    err = float(np.max(np.abs(approx - exact)))
    assert err <= rel * scale + atol, f"max error {err:.3e} vs scale {scale:.3e}"


def rounding_floor(f, x, e):
    """Rounding error of the 4th-order stencil: ~ 18 eps max|f| / (12 e)."""
    return 10 * np.finfo(float).eps * float(np.max(np.abs(f(x)))) / e


@pytest.mark.parametrize("name", CASES)
def test_first_derivative_matches_finite_differences(name):
    bottom, interval, breaks = CASES[name]
    e = 1e-5
    x = samples(interval, breaks, e)
    assert_close_scaled(fd(bottom.h, x, e), bottom.dh(x), 1e-6, rounding_floor(bottom.h, x, e))


@pytest.mark.parametrize("name", CASES)
def test_second_derivative_matches_finite_differences(name):
    bottom, interval, breaks = CASES[name]
    e = 1e-4
    x = samples(interval, breaks, e)
    assert_close_scaled(fd(bottom.dh, x, e), bottom.d2h(x), 1e-6, rounding_floor(bottom.dh, x, e))


@pytest.mark.parametrize("name", CASES)
def test_vectorised_shapes_and_dtype(name):
    bottom = CASES[name][0]
    lo, hi = CASES[name][1]
    x = np.linspace(lo, hi, 12).reshape(3, 4)
    for f in (bottom.h, bottom.dh, bottom.d2h):
        out = f(x)
        assert out.shape == (3, 4) and out.dtype == np.float64
        np.testing.assert_array_equal(out.ravel(), f(x.ravel()))
        assert np.shape(f(float(x[1, 2]))) == ()
        assert float(f(float(x[1, 2]))) == out[1, 2]


def test_flat_values():
    b = Flat(0.1)
    np.testing.assert_array_equal(b.h([0.0, 3.0]), [0.1, 0.1])
    np.testing.assert_array_equal(b.dh([0.0, 3.0]), [0.0, 0.0])
    np.testing.assert_array_equal(b.d2h([0.0, 3.0]), [0.0, 0.0])
    assert Flat().h(1.0) == 0.0


def test_gaussian_values():
    b = Gaussian(A=0.15, x0=1.0, w=0.3, z0=0.01)
    assert b.h(1.0) == pytest.approx(0.16, rel=1e-15) and b.dh(1.0) == 0.0
    assert b.h(1.3) == pytest.approx(0.01 + 0.15 / np.e, rel=1e-14)
    q = 1 / np.sqrt(2)                       # steepest point
    assert -b.dh(1.0 + 0.3 * q) == pytest.approx(np.sqrt(2 / np.e) * 0.15 / 0.3, rel=1e-14)
    assert b.d2h(1.0 + 0.3 * q) == pytest.approx(0.0, abs=1e-14)


def test_cosine_values_match_method_9_2():
    b = Cosine(R=0.05, Lx=0.5)
    k = 2 * math.pi / 0.5
    np.testing.assert_allclose(b.h([0.0, 0.125, 0.25]), [0.05, 0.0, -0.05], atol=1e-16)
    np.testing.assert_allclose(b.dh(0.125), -0.05 * k, rtol=1e-14)
    np.testing.assert_allclose(b.d2h(0.0), -0.05 * k * k, rtol=1e-14)
    x = np.linspace(0, 0.5, 2001)
    # METHOD.md §8 item 5: max|h'| ~ 0.63, max|h''| ~ 7.9 1/m for R = 5 cm, L = 50 cm
    assert abs(np.max(np.abs(b.dh(x))) - 0.628) < 1e-3
    assert abs(np.max(np.abs(b.d2h(x))) - 7.896) < 1e-3


# --- the smoothed sill (METHOD.md §9.3) -----------------------------------------------------------

def test_sill_kinks_and_slope_jumps():
    xk, ds = sill().kinks
    s = 0.065 / 0.45
    np.testing.assert_allclose(xk, [4.0, 4.45, 4.9])
    np.testing.assert_allclose(ds, [s, -2 * s, s], rtol=1e-13)


def test_sill_is_exactly_linear_away_from_kinks():
    b = sill()
    x = np.linspace(3.0, 6.0, 3001)
    away = np.min(np.abs(x[:, None] - np.array([4.0, 4.45, 4.9])), axis=1) >= SILL_L
    xs, hs = zip(*SILL_POINTS)
    lin = np.interp(x[away], xs, hs)
    np.testing.assert_allclose(b.h(x[away]), lin, rtol=0, atol=2e-15)
    exact_slope = np.where((x[away] > 4.0) & (x[away] < 4.45), 0.065 / 0.45,
                           np.where((x[away] > 4.45) & (x[away] < 4.9), -0.065 / 0.45, 0.0))
    np.testing.assert_allclose(b.dh(x[away]), exact_slope, rtol=0, atol=1e-14)
    np.testing.assert_allclose(b.d2h(x[away]), 0.0, atol=1e-12)


def test_sill_curvature_bound_and_crest_height():
    b = sill()
    ds = -2 * 0.065 / 0.45
    two_l = 2 * SILL_L
    # max |h''| = 1.875 |ds| / (2l), reached at the kink itself
    np.testing.assert_allclose(b.d2h(4.45), 1.875 * ds / two_l, rtol=1e-12)
    x = np.linspace(3.9, 5.0, 20001)
    assert np.max(np.abs(b.d2h(x))) <= 1.875 * abs(ds) / two_l * (1 + 1e-12)
    # the smoothing lowers the crest by |ds| 2l P(1/2) = 0.078125 |ds| 2l
    np.testing.assert_allclose(b.h(4.45), 0.065 - 0.078125 * abs(ds) * two_l, rtol=1e-13)
    assert b.dh(4.45) == pytest.approx(0.0, abs=1e-15)


def test_sill_derivatives_continuous_at_smoothing_edges():
    b = sill()
    d = 1e-7
    for edge in (3.97, 4.03, 4.42, 4.48, 4.87, 4.93):
        # no jump in h or h' (the change across the edge is the first-order Taylor term), none in h''
        assert abs(b.h(edge + d) - b.h(edge - d) - 2 * d * b.dh(edge)) < 1e-14
        assert abs(b.dh(edge + d) - b.dh(edge - d) - 2 * d * b.d2h(edge)) < 1e-13
        assert abs(b.d2h(edge + d) - b.d2h(edge - d)) < 1e-9


def test_piecewise_linear_collinear_points_are_not_kinks():
    b = PiecewiseLinear([(0.0, 0.0), (1.0, 1.0), (1.01, 1.01), (2.0, 2.0)], smooth_width=0.1)
    xk, _ = b.kinks
    np.testing.assert_allclose(xk, [0.0, 2.0])
    np.testing.assert_allclose(b.h([0.5, 1.005, 1.5]), [0.5, 1.005, 1.5], atol=1e-14)


def test_piecewise_linear_accepts_lists_from_config():
    b = make_bottom("piecewise_linear", points=[[4.0, 0], [4.45, 0.065], [4.9, 0]], smooth_width=0.03)
    assert b == sill()
    assert hash(b) == hash(sill())


# --- tabulated ------------------------------------------------------------------------------------

def test_tabulated_interpolates_and_extrapolates_constant():
    b = Tabulated(TAB_X, TAB_H)
    np.testing.assert_allclose(b.h(TAB_X), TAB_H, atol=1e-15)
    # natural BCs: h'' = 0 at the table ends even where the data are curved there
    xt = np.linspace(0.5, 2.5, 8)
    bt = Tabulated(xt, np.sin(xt))
    np.testing.assert_allclose(bt.d2h([0.5, 2.5]), 0.0, atol=1e-12)
    assert abs(bt.d2h(1.5) + np.sin(1.5)) < 0.05
    out = np.array([-1.0, -1e-9, 1.0 + 1e-9, 3.0])
    np.testing.assert_allclose(b.h(out), [TAB_H[0], TAB_H[0], TAB_H[-1], TAB_H[-1]], atol=1e-15)
    np.testing.assert_array_equal(b.dh(out), 0.0)
    np.testing.assert_array_equal(b.d2h(out), 0.0)
    # the documented kink: the spline's end slope is not 0 for this (non-flat) table
    assert abs(b.dh(1.0) - 0.0) > 1e-6


def test_tabulated_reproduces_linear_data_and_converges():
    x = np.linspace(0.0, 2.0, 7)
    b = Tabulated(x, 2 * x + 1)
    xs = np.linspace(0.0, 2.0, 101)
    np.testing.assert_allclose(b.h(xs), 2 * xs + 1, atol=1e-13)
    np.testing.assert_allclose(b.dh(xs), 2.0, atol=1e-12)
    np.testing.assert_allclose(b.d2h(xs), 0.0, atol=1e-10)
    x = np.linspace(0.0, np.pi, 60)
    b = Tabulated(x, np.sin(x))
    xs = np.linspace(0.5, np.pi - 0.5, 101)
    assert np.max(np.abs(b.dh(xs) - np.cos(xs))) < 1e-4
    assert np.max(np.abs(b.d2h(xs) + np.sin(xs))) < 1e-2


# --- factory and validation -----------------------------------------------------------------------

def test_registry_and_factory():
    assert set(BOTTOMS) == {"flat", "cosine", "gaussian", "piecewise_linear", "tabulated"}
    assert all(issubclass(c, Bottom) for c in BOTTOMS.values())
    assert make_bottom("flat") == Flat(0.0)
    c = make_bottom("cosine", R=0.05, Lx=0.5)
    assert c == Cosine(0.05, 0.5)
    assert c.h(0.0) == pytest.approx(0.05)
    t = make_bottom("tabulated", x=TAB_X, h=TAB_H)
    np.testing.assert_allclose(t.h(0.37), Tabulated(TAB_X, TAB_H).h(0.37), rtol=1e-15)


@pytest.mark.parametrize("kind, params, match", [
    ("sand", {}, r"unknown bottom kind 'sand'.*'flat'.*'cosine'.*'piecewise_linear'.*'tabulated'"),
    ("cosine", {"R": 0.05}, r"missing.*'Lx'"),
    ("cosine", {"R": 0.05, "Lx": 0.5, "L": 1}, r"unknown parameter.*'L'"),
    ("flat", {"z": 1.0}, r"unknown parameter.*'z'"),
    ("piecewise_linear", {"points": SILL_POINTS}, r"missing.*'smooth_width'"),
])
def test_make_bottom_errors(kind, params, match):
    with pytest.raises(ValueError, match=match):
        make_bottom(kind, **params)


@pytest.mark.parametrize("build, match", [
    (lambda: Cosine(R=0.05, Lx=0.0), r"Lx must be > 0"),
    (lambda: Cosine(R=0.05, Lx=-1.0), r"Lx must be > 0"),
    (lambda: Cosine(R=float("nan"), Lx=1.0), r"R must be finite"),
    (lambda: Flat("high"), r"z0 must be a real number"),
    (lambda: PiecewiseLinear(SILL_POINTS, smooth_width=0.0), r"smooth_width must be > 0"),
    (lambda: PiecewiseLinear(SILL_POINTS, smooth_width=-0.01), r"smooth_width must be > 0"),
    (lambda: PiecewiseLinear([(4.0, 0), (4.0, 1), (5.0, 0)], 0.01), r"points must have strictly increasing"),
    (lambda: PiecewiseLinear([(4.45, 0.065), (4.0, 0)], 0.01), r"points must have strictly increasing"),
    (lambda: PiecewiseLinear([(4.0, 0)], 0.01), r"points needs at least 2"),
    (lambda: PiecewiseLinear([(4.0, 0, 1), (5.0, 0, 1)], 0.01), r"points must be a sequence"),
    # kinks 0.05 apart with 2*l = 0.06
    (lambda: PiecewiseLinear([(0.0, 0.0), (0.05, 0.1), (1.0, 0.0)], 0.03), r"x=0\.0 and x=0\.05"),
    # the sill is fine at l = 3 cm but its kinks overlap at l = 0.25 m
    (lambda: PiecewiseLinear(SILL_POINTS, 0.25), r"x=4\.0 and x=4\.45"),
    (lambda: Tabulated([0.0, 1.0, 0.5, 2.0], [0.0, 0.0, 0.0, 0.0]), r"x must be strictly increasing"),
    (lambda: Tabulated([0.0, 1.0, 1.0, 2.0], [0.0, 0.0, 0.0, 0.0]), r"x must be strictly increasing"),
    (lambda: Tabulated([0.0, 1.0, 2.0], [0.0, 0.0, 0.0]), r"at least 4"),
    (lambda: Tabulated([0.0, 1.0, 2.0, 3.0], [0.0, 0.0, 0.0]), r"h must have the same length as x"),
    (lambda: Tabulated([0.0, 1.0, 2.0, np.inf], [0.0] * 4), r"x must be finite"),
])
def test_bad_parameters_raise(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_kinks_exactly_two_widths_apart_are_allowed():
    b = PiecewiseLinear([(0.0, 0.0), (0.06, 0.06), (1.0, 0.06)], smooth_width=0.03)
    np.testing.assert_allclose(b.dh(0.03), 1.0, rtol=1e-12)
    np.testing.assert_allclose(b.h(0.5), 0.06, rtol=1e-12)


@pytest.mark.parametrize("name", ["sill", "ramp"])
def test_piecewise_linear_numba_rows_match_numpy_reference(name):
    """The compiled kink sums equal METHOD.md §9.3's formulas written with the module's numpy
    smoothstep functions, on both sides of and inside every smoothing window."""
    from sph2mpi.core import piecewise_bed as B
    b, (lo, hi), _ = CASES[name]
    x = np.concatenate((np.random.default_rng(2).uniform(lo, hi, 4000), b.kinks[0],
                        b.kinks[0] - b.smooth_width, b.kinks[0] + b.smooth_width))
    t = (x[:, None] - b.kinks[0] + b.smooth_width) / (2.0 * b.smooth_width)
    ds = b.kinks[1]
    h0 = b.points[0][1]
    np.testing.assert_allclose(b.h(x), h0 + 2.0 * b.smooth_width * (B._smoothstep_int(t) @ ds),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.dh(x), B._smoothstep(t) @ ds, rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.d2h(x), (B._smoothstep_d(t) @ ds) / (2.0 * b.smooth_width),
                               rtol=0, atol=1e-12)
