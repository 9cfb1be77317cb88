"""Vertical coordinate transforms (METHOD.md §3, §8): derivatives, mapping, c_trans, volumes, validation."""

import math

import numpy as np
import pytest

from sph2mpi.core.bottoms import Cosine, Flat, PiecewiseLinear
from sph2mpi.core.transforms import (TRANSFORMS, BottomFitted, BottomFittedEllipsoidal, Ellipsoidal,
                                Identity, Sigma, Transform, make_transform)

COS = Cosine(R=0.05, Lx=0.5)
SILL = PiecewiseLinear([(4.0, 0.0), (4.45, 0.065), (4.9, 0.0)], smooth_width=0.03)
SILL_BREAKS = [x + d for x in (4.0, 4.45, 4.9) for d in (-0.03, 0.03)]

# name -> (transform, x interval, x values where high derivatives of h jump, z_top)
CASES = {
    "identity": (Identity(), (0.0, 0.5), [], 0.3),
    "ellipsoidal": (Ellipsoidal(alpha=2.5), (0.0, 0.5), [], 0.3),
    "bottom_fitted": (BottomFitted(COS), (0.0, 0.5), [], 0.3),
    "bottom_fitted_ellipsoidal": (BottomFittedEllipsoidal(alpha=2.0, bottom=COS), (0.0, 0.5), [], 0.3),
    "sigma": (Sigma(COS, eta0=0.25, H_hat=0.25, D_min=0.02), (0.0, 0.5), [], 0.3),
    "bfe_sill": (BottomFittedEllipsoidal(alpha=2.0, bottom=SILL), (3.8, 5.1), SILL_BREAKS, 0.15),
    "sigma_sill": (Sigma(SILL, eta0=0.111, H_hat=0.111, D_min=0.02), (3.8, 5.1), SILL_BREAKS, 0.15),
}
NAMES = list(CASES)


def fd(f, x, e):
    """4th-order central first difference."""
    return (f(x - 2 * e) - 8 * f(x - e) + 8 * f(x + e) - f(x + 2 * e)) / (12 * e)


def fd2(f, x, e):
    """4th-order central second difference."""
    return (-f(x - 2 * e) + 16 * f(x - e) - 30 * f(x) + 16 * f(x + e) - f(x + 2 * e)) / (12 * e * e)


def clear_of(x, breaks, dist):
    if not breaks:
        return np.ones(np.shape(x), dtype=bool)
    return np.min(np.abs(np.asarray(x)[..., None] - np.asarray(breaks)), axis=-1) > dist


def xgrid(name, e, n=801):
    t, (lo, hi), breaks, _ = CASES[name]
    x = np.linspace(lo, hi, n)
    return x[clear_of(x, breaks, 3 * e)]


def particles(name, n=400, seed=1, e=0.0):
    """Random real positions (x, z) between the bed and z_top, away from the smoothing edges."""
    t, (lo, hi), breaks, ztop = CASES[name]
    rng = np.random.default_rng(seed)
    x = rng.uniform(lo, hi, 4 * n)
    x = x[clear_of(x, breaks, 3 * e + 1e-4)][:n]
    bed = t.bottom.h(x) if getattr(t, "bottom", None) is not None else np.zeros_like(x)
    z = bed + rng.uniform(0.0, 1.0, x.size) * (ztop - bed)
    return x, z


def assert_close_scaled(approx, exact, rel, atol=0.0):
    scale = float(np.max(np.abs(exact)))
    err = float(np.max(np.abs(np.asarray(approx) - exact)))
    assert err <= rel * scale + atol, f"max error {err:.3e} vs scale {scale:.3e}"


def rounding_floor(f, x, e):
    return 10 * np.finfo(float).eps * float(np.max(np.abs(f(x)))) / e


# --- derivatives of alpha and beta ----------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("fun", ["alpha", "beta"])
def test_first_derivatives_match_finite_differences(name, fun):
    t = CASES[name][0]
    e = 1e-5
    x = xgrid(name, e)
    f, df = getattr(t, fun), getattr(t, "d" + fun)
    assert_close_scaled(fd(f, x, e), df(x), 1e-6, rounding_floor(f, x, e))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("fun", ["alpha", "beta"])
def test_second_derivatives_match_finite_differences(name, fun):
    t = CASES[name][0]
    e = 1e-4
    x = xgrid(name, e)
    df, d2f = getattr(t, "d" + fun), getattr(t, "d2" + fun)
    assert_close_scaled(fd(df, x, e), d2f(x), 1e-6, rounding_floor(df, x, e))
    # and directly from the function values, independent of the first-derivative code
    f, e2 = getattr(t, fun), 5e-4
    x = xgrid(name, e2)
    assert_close_scaled(fd2(f, x, e2), d2f(x), 1e-6, rounding_floor(f, x, e2 * e2))


def test_the_cases_cover_nonconstant_alpha():
    for name in ("sigma", "sigma_sill"):
        t = CASES[name][0]
        x = xgrid(name, 1e-4)
        assert np.max(np.abs(t.dalpha(x))) > 1.0
        assert np.max(np.abs(t.d2alpha(x))) > 10.0


# --- mapping and round trips ----------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_position_and_velocity_round_trips(name):
    t = CASES[name][0]
    x, z = particles(name)
    zhat = t.to_analysis(x, z)
    np.testing.assert_allclose(t.to_real(x, zhat), z, rtol=0, atol=1e-12)
    rng = np.random.default_rng(7)
    u, w = rng.normal(size=(2, x.size))
    uh, wh = t.velocity_to_analysis(x, z, u, w)
    u2, w2 = t.velocity_to_real(x, z, uh, wh)
    np.testing.assert_allclose(u2, u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w2, w, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_analysis_velocity_is_time_derivative_of_analysis_position(name):
    """v_hat = d r_hat / dt along r(t) = r + v t (METHOD.md §3.3), checked without s."""
    t = CASES[name][0]
    x, z = particles(name, e=1e-6)
    rng = np.random.default_rng(3)
    u, w = rng.normal(size=(2, x.size))
    uh, wh = t.velocity_to_analysis(x, z, u, w)
    np.testing.assert_array_equal(uh, u)
    wh_fd = fd(lambda dt: t.to_analysis(x + u * dt, z + w * dt), 0.0, 1e-6)
    assert_close_scaled(wh, wh_fd, 1e-8)


def test_known_maps():
    x = np.array([0.0, 0.125, 0.3])
    z = np.array([0.1, 0.2, 0.05])
    np.testing.assert_allclose(Ellipsoidal(2.5).to_analysis(x, z), 2.5 * z, rtol=1e-15)
    np.testing.assert_allclose(BottomFitted(COS).to_analysis(x, z), z - COS.h(x), atol=1e-16)
    np.testing.assert_allclose(BottomFittedEllipsoidal(2.0, COS).to_analysis(x, z), 2 * (z - COS.h(x)),
                               atol=1e-16)
    sig = CASES["sigma"][0]
    # sigma: bed -> 0, still-water level -> H_hat (METHOD.md §8)
    np.testing.assert_allclose(sig.to_analysis(x, COS.h(x)), 0.0, atol=1e-15)
    np.testing.assert_allclose(sig.to_analysis(x, np.full(3, 0.25)), 0.25, atol=1e-15)
    np.testing.assert_allclose(sig.alpha(x), 0.25 / (0.25 - COS.h(x)), rtol=1e-14)
    np.testing.assert_array_equal(Identity().to_analysis(x, z), z)


def test_sigma_s_and_c0_agree_with_analysis_variable_forms():
    """METHOD.md §8: s = -h'(H_hat - z_hat)/D and c0 = -(H_hat - z_hat)(D h'' + 2h'^2)/D^2."""
    for name in ("sigma", "sigma_sill"):
        t = CASES[name][0]
        x, z = particles(name)
        zh = t.to_analysis(x, z)
        D = t.eta0 - t.bottom.h(x)
        hp, hpp = t.bottom.dh(x), t.bottom.d2h(x)
        assert_close_scaled(t.s(x, z), -hp * (t.H_hat - zh) / D, 1e-12)
        assert_close_scaled(t.c0(x, z), -(t.H_hat - zh) * (D * hpp + 2 * hp ** 2) / D ** 2, 1e-12)
        # the METHOD.md §3.2 analysis-variable forms of s and c0 for a general transform
        a, b = t.alpha(x), t.beta(x)
        assert_close_scaled(t.s(x, z), ((zh - b) * t.dalpha(x) + a * t.dbeta(x)) / a, 1e-12)
        assert_close_scaled(t.c0(x, z), ((zh - b) * t.d2alpha(x) + a * t.d2beta(x)) / a, 1e-12)


def test_c_trans_matches_method_table_3_5():
    x = np.linspace(0.0, 0.5, 11)
    z = np.linspace(0.0, 0.3, 11)
    hp, hpp = COS.dh(x), COS.d2h(x)
    a = 2.0
    expected = {
        Ellipsoidal(a): np.stack([0 * x, 1 + 0 * x, a * a + 0 * x, 0 * x], -1),
        BottomFitted(COS): np.stack([-hpp, 1 + 0 * x, 1 + hp ** 2, -2 * hp], -1),
        BottomFittedEllipsoidal(a, COS): np.stack([-a * hpp, 1 + 0 * x, a * a * (1 + hp ** 2), -2 * a * hp],
                                                  -1),
        Identity(): np.stack([0 * x, 1 + 0 * x, 1 + 0 * x, 0 * x], -1),
    }
    for t, c in expected.items():
        np.testing.assert_allclose(t.c_trans(x, z), c, rtol=1e-14, atol=1e-14)


# --- Jacobian, gradient and Laplacian -------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_jacobian_gradient_and_c_trans_consistency(name):
    t = CASES[name][0]
    x, z = particles(name, n=50)
    J = t.jacobian(x, z)
    assert J.shape == (x.size, 2, 2)
    np.testing.assert_array_equal(J[:, 0, 0], 1.0)
    np.testing.assert_array_equal(J[:, 1, 0], 0.0)
    np.testing.assert_allclose(J[:, 0, 1], t.dalpha(x) * z + t.dbeta(x), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(J), t.alpha(x), rtol=1e-14)
    rng = np.random.default_rng(5)
    g = rng.normal(size=(x.size, 2))
    gx, gz = t.real_gradient(x, z, g[:, 0], g[:, 1])
    np.testing.assert_allclose(np.stack([gx, gz], -1), np.einsum("nij,nj->ni", J, g), rtol=1e-14, atol=1e-14)
    v = rng.normal(size=(x.size, 2))
    vh = np.stack(t.velocity_to_analysis(x, z, v[:, 0], v[:, 1]), -1)
    np.testing.assert_allclose(vh, np.einsum("nji,nj->ni", J, v), rtol=1e-14, atol=1e-14)  # J^T v
    d = rng.normal(size=(x.size, 4))
    C = t.c_trans(x, z)
    assert C.shape == (x.size, 4)
    np.testing.assert_allclose(np.sum(C * d, -1), t.real_laplacian(x, z, *d.T), rtol=1e-13, atol=1e-13)


def f_real(x, z):
    return np.sin(2 * x) * np.cosh(3 * z) + x * x * z


def grad_real(x, z):
    return (2 * np.cos(2 * x) * np.cosh(3 * z) + 2 * x * z, 3 * np.sin(2 * x) * np.sinh(3 * z) + x * x)


def lap_real(x, z):
    return -4 * np.sin(2 * x) * np.cosh(3 * z) + 2 * z + 9 * np.sin(2 * x) * np.cosh(3 * z)


def analysis_derivatives_fd(t, X, Zh, e=2.5e-4):
    """F_X, F_Z, F_XX, F_ZZ, F_XZ of F(X, Z) = f(X, (Z - beta(X))/alpha(X)) by 4th-order central
    differences. Uses only the values alpha(X) and beta(X), not their derivatives or the class's maps."""
    def F(X, Z):
        return f_real(X, (Z - t.beta(X)) / t.alpha(X))

    FX = fd(lambda a: F(a, Zh), X, e)
    FZ = fd(lambda b: F(X, b), Zh, e)
    FXX = fd2(lambda a: F(a, Zh), X, e)
    FZZ = fd2(lambda b: F(X, b), Zh, e)
    FXZ = fd(lambda a: fd(lambda b: F(a, b), Zh, e), X, e)
    return FX, FZ, FXX, FZZ, FXZ


def analysis_derivatives_chain(t, X, Zh):
    """The same derivatives by the chain rule through the inverse map zeta(X, Z) = (Z - beta)/alpha."""
    a, a1, a2 = t.alpha(X), t.dalpha(X), t.d2alpha(X)
    b1, b2 = t.dbeta(X), t.d2beta(X)
    zeta = (Zh - t.beta(X)) / a
    zX = -(b1 + zeta * a1) / a
    zZ = 1.0 / a
    zXX = -(b2 + zeta * a2 + 2 * zX * a1) / a
    zXZ = -a1 / a ** 2
    x, z = X, zeta
    s2x, c2x, ch, sh = np.sin(2 * x), np.cos(2 * x), np.cosh(3 * z), np.sinh(3 * z)
    fx, fz = 2 * c2x * ch + 2 * x * z, 3 * s2x * sh + x * x
    fxx, fzz, fxz = -4 * s2x * ch + 2 * z, 9 * s2x * ch, 6 * c2x * sh + 2 * x
    FX = fx + fz * zX
    FZ = fz * zZ
    FXX = fxx + 2 * fxz * zX + fzz * zX ** 2 + fz * zXX
    FZZ = fzz * zZ ** 2
    FXZ = fxz * zZ + fzz * zX * zZ + fz * zXZ
    return FX, FZ, FXX, FZZ, FXZ


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("method", ["fd", "chain"])
def test_real_gradient_and_laplacian_are_exact(name, method):
    """Manufactured field of METHOD.md §10 item 3, f = sin 2x cosh 3z + x^2 z, through eqs. 18-21."""
    t = CASES[name][0]
    e = 2.5e-4
    x, z = particles(name, n=300, e=e)
    Zh = t.to_analysis(x, z)
    if method == "fd":
        FX, FZ, FXX, FZZ, FXZ = analysis_derivatives_fd(t, x, Zh, e)
    else:
        FX, FZ, FXX, FZZ, FXZ = analysis_derivatives_chain(t, x, Zh)
    gx, gz = t.real_gradient(x, z, FX, FZ)
    ex_gx, ex_gz = grad_real(x, z)
    assert_close_scaled(gx, ex_gx, 1e-6)
    assert_close_scaled(gz, ex_gz, 1e-6)
    lap = t.real_laplacian(x, z, FZ, FXX, FZZ, FXZ)
    assert_close_scaled(lap, lap_real(x, z), 1e-6)


def _wrong_c0(t, x, z):
    """The garbled seed reading of c_trans[0] (METHOD.md §3.2):
    ((alpha')^2 + alpha'') z + alpha' beta' + beta''."""
    a1 = t.dalpha(x)
    return (a1 ** 2 + t.d2alpha(x)) * z + a1 * t.dbeta(x) + t.d2beta(x)


def test_garbled_seed_c_trans_fails_for_sigma_but_not_for_constant_alpha():
    # sigma: alpha' != 0, the wrong first entry leaves the residual alpha' s phi_Z (METHOD.md §3.2, §11)
    t = CASES["sigma"][0]
    x, z = particles("sigma", n=300)
    Zh = t.to_analysis(x, z)
    FX, FZ, FXX, FZZ, FXZ = analysis_derivatives_fd(t, x, Zh)
    exact = lap_real(x, z)
    good = t.real_laplacian(x, z, FZ, FXX, FZZ, FXZ)
    wrong = good + (_wrong_c0(t, x, z) - t.c0(x, z)) * FZ
    scale = np.max(np.abs(exact))
    assert np.max(np.abs(good - exact)) <= 1e-6 * scale
    assert np.max(np.abs(wrong - exact)) > 1e-2 * scale
    assert_close_scaled(wrong - exact, t.dalpha(x) * t.s(x, z) * FZ, 1e-5)
    # the seed's printed Jacobian entry beta' instead of s likewise breaks the gradient when alpha' != 0
    gx_wrong = FX + t.dbeta(x) * FZ
    assert np.max(np.abs(gx_wrong - grad_real(x, z)[0])) > 1e-2 * np.max(np.abs(grad_real(x, z)[0]))
    # with constant alpha (every seed case) both readings coincide
    t = CASES["bottom_fitted_ellipsoidal"][0]
    x, z = particles("bottom_fitted_ellipsoidal", n=100)
    np.testing.assert_allclose(_wrong_c0(t, x, z), t.c0(x, z), rtol=1e-14, atol=1e-14)


# --- volumes --------------------------------------------------------------------------------------

@pytest.mark.parametrize("bottom, x0, x1", [(COS, 0.0, 0.4), (SILL, 3.9, 5.0)])
def test_sigma_volumes_sum_to_real_area(bottom, x0, x1):
    """sum V_hat/alpha over an analysis lattice of [x0, x1] x [0, H_hat] = real area under eta0 (§3.4)."""
    eta0, H_hat = 0.25, 0.25
    t = Sigma(bottom, eta0=eta0, H_hat=H_hat, D_min=0.02)
    dx = 0.005
    X, Zh = np.meshgrid(np.arange(x0 + dx / 2, x1, dx), np.arange(dx / 2, H_hat, dx), indexing="ij")
    vol_hat = np.full(X.shape, dx * dx)
    area = t.volume_real(X, vol_hat).sum()
    xs = np.linspace(x0, x1, 200001)
    d = eta0 - bottom.h(xs)
    exact = float(np.sum(0.5 * (d[1:] + d[:-1]) * np.diff(xs)))  # trapezoid rule
    assert abs(area - exact) <= 1e-3 * exact
    # the lattice spans the real fluid column exactly: bed -> 0, eta0 -> H_hat
    np.testing.assert_allclose(t.to_real(X[:, 0], 0.0), bottom.h(X[:, 0]), atol=1e-15)
    np.testing.assert_allclose(t.to_real(X[:, 0], H_hat), eta0, atol=1e-15)


def test_volume_real_constant_alpha():
    t = Ellipsoidal(2.0)
    np.testing.assert_allclose(t.volume_real([0.1, 0.2], [1e-4, 2e-4]), [5e-5, 1e-4], rtol=1e-15)


# --- sigma shoreline cap --------------------------------------------------------------------------

def test_sigma_shoreline_blend_is_c2_and_exact_off_the_shore():
    """METHOD.md §8 item 4: D_e = F(eta0 - h) = exact sigma for D >= 1.5 D_min, D_min for D <= D_min/2
    (dry land included), a C2 smooth maximum between; the bed maps to z_hat = 0 everywhere."""
    bottom = Cosine(R=0.24, Lx=0.5)  # h = 0.24 cos(k x): depth eta0 - h from -0.02 (dry) to 0.46 m
    eta0, H_hat, D_min = 0.22, 0.25, 0.02
    t = Sigma(bottom, eta0=eta0, H_hat=H_hat, D_min=D_min)
    x = np.linspace(0.0, 0.25, 5001)
    h = bottom.h(x)
    D = eta0 - h
    assert D.min() < 0 and D.max() > 0.4            # the bed crosses eta0: a shore and dry land
    Dm = t.depth(x)
    # a smooth maximum: never below either argument, D_min reached over the dry part
    assert np.all(Dm >= np.maximum(D, D_min) * (1 - 1e-15))
    dry = D <= 0.5 * D_min
    wet = D >= 1.5 * D_min
    assert dry.sum() > 100 and wet.sum() > 100 and (~dry & ~wet).sum() > 20
    np.testing.assert_array_equal(Dm[dry], D_min)
    np.testing.assert_array_equal(t.alpha(x[dry]), H_hat / D_min)
    np.testing.assert_array_equal(t.dalpha(x[dry]), 0.0)
    np.testing.assert_array_equal(t.d2alpha(x[dry]), 0.0)
    # off the shore the formulas are the sigma map's, to the bit
    np.testing.assert_array_equal(t.alpha(x[wet]), H_hat / D[wet])
    np.testing.assert_array_equal(t.beta(x[wet]), H_hat - eta0 * (H_hat / D[wet]))
    np.testing.assert_array_equal(t.dalpha(x[wet]), H_hat * bottom.dh(x[wet]) / (D[wet] * D[wet]))
    np.testing.assert_allclose(t.to_analysis(x[wet], eta0), H_hat, atol=1e-14)
    # bed-fitted everywhere, blended and dry parts included
    np.testing.assert_allclose(t.to_analysis(x, h), 0.0, atol=1e-14)
    # C2: the analytic derivatives match finite differences across the blend band too
    for f, df in ((t.alpha, t.dalpha), (t.dalpha, t.d2alpha), (t.beta, t.dbeta), (t.dbeta, t.d2beta)):
        assert_close_scaled(fd(f, x, 1e-6), df(x), 1e-5, rounding_floor(f, x, 1e-6))
    # and alpha'' has no jump at the band's edges (the old cap's kink made it a delta)
    edges = [x[np.argmax(~dry)], x[np.argmax(wet)]]
    for xe in edges:
        jump = abs(t.d2alpha(xe + 1e-5) - t.d2alpha(xe - 1e-5))
        assert jump < 1e-2 * np.max(np.abs(t.d2alpha(x)))


# --- broadcasting ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_broadcasting_and_scalars(name):
    t = CASES[name][0]
    lo, hi = CASES[name][1]
    x = np.linspace(lo, hi, 5)[:, None]
    z = np.linspace(0.05, 0.1, 3)[None, :]
    assert t.to_analysis(x, z).shape == (5, 3)
    assert t.c_trans(x, z).shape == (5, 3, 4)
    assert t.jacobian(x, z).shape == (5, 3, 2, 2)
    for f in ("alpha", "dalpha", "d2alpha", "beta", "dbeta", "d2beta"):
        out = getattr(t, f)(x[:, 0])
        assert out.shape == (5,) and out.dtype == np.float64
        assert np.shape(getattr(t, f)(float(x[2, 0]))) == ()
        assert float(getattr(t, f)(float(x[2, 0]))) == pytest.approx(out[2], rel=1e-14, abs=1e-12)
    c = t.c_trans(float(x[1, 0]), 0.07)
    assert c.shape == (4,) and c[1] == 1.0
    np.testing.assert_allclose(c, t.c_trans(x[1:2, 0], np.array([0.07]))[0], rtol=1e-15)


def test_identity_alpha_is_ones_like():
    out = Identity().alpha(np.arange(3))
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(Identity().alpha([[0.1, 0.2]]), [[1.0, 1.0]])


# --- factory and validation -----------------------------------------------------------------------

def test_registry_and_factory():
    assert set(TRANSFORMS) == {"identity", "ellipsoidal", "bottom_fitted", "bottom_fitted_ellipsoidal",
                               "sigma"}
    assert all(issubclass(c, Transform) for c in TRANSFORMS.values())
    assert make_transform("identity") == Identity()
    assert make_transform("ellipsoidal", alpha=2.5) == Ellipsoidal(2.5)
    assert make_transform("ellipsoidal", H_hat=0.5, H=0.25).alpha0 == 2.0
    assert Ellipsoidal.from_heights(H_hat=0.625, H=0.25).alpha(0.0) == pytest.approx(2.5)
    assert make_transform("bottom_fitted", bottom=COS) == BottomFitted(COS)
    t = make_transform("bottom_fitted_ellipsoidal", bottom={"kind": "cosine", "R": 0.05, "Lx": 0.5}, alpha=2)
    assert t == BottomFittedEllipsoidal(2.0, COS)
    assert make_transform("bottom_fitted_ellipsoidal", bottom=COS, H_hat=0.5, H=0.25) == t
    s = make_transform("sigma", bottom=COS, eta0=0.25, H_hat=0.25, D_min=0.02)
    assert s == CASES["sigma"][0]
    # a bottom given to a transform that has none is refused, not silently ignored
    with pytest.raises(ValueError, match="transform 'ellipsoidal' takes no bottom.*bottom_fitted"):
        make_transform("ellipsoidal", bottom=COS, alpha=2.0)
    assert repr(Ellipsoidal(2.5)) == "Ellipsoidal(alpha=2.5)"


@pytest.mark.parametrize("build, match", [
    (lambda: Ellipsoidal(alpha=0.0), r"alpha must be > 0, got 0\.0"),
    (lambda: Ellipsoidal(alpha=-1.5), r"alpha must be > 0, got -1\.5"),
    (lambda: Ellipsoidal(alpha=float("nan")), r"alpha must be finite"),
    (lambda: Ellipsoidal(alpha="two"), r"alpha must be a real number"),
    (lambda: Ellipsoidal.from_heights(H_hat=0.0, H=0.25), r"H_hat must be > 0"),
    (lambda: Ellipsoidal.from_heights(H_hat=0.5, H=-0.25), r"H must be > 0"),
    (lambda: BottomFittedEllipsoidal(alpha=0.0, bottom=COS), r"alpha must be > 0"),
    (lambda: BottomFittedEllipsoidal(alpha=-2.0, bottom=COS), r"alpha must be > 0"),
    (lambda: BottomFittedEllipsoidal(alpha=2.0, bottom=None), r"bottom must be a .*Bottom"),
    (lambda: BottomFitted(bottom=0.05), r"bottom must be a .*Bottom"),
    (lambda: Sigma(COS, eta0=0.25, H_hat=0.0, D_min=0.02), r"H_hat must be > 0"),
    (lambda: Sigma(COS, eta0=0.25, H_hat=-0.25, D_min=0.02), r"H_hat must be > 0"),
    (lambda: Sigma(COS, eta0=0.25, H_hat=0.25, D_min=0.0), r"D_min must be > 0"),
    (lambda: Sigma(COS, eta0=0.25, H_hat=0.25, D_min=-0.01), r"D_min must be > 0"),
    (lambda: Sigma(COS, eta0=float("inf"), H_hat=0.25, D_min=0.02), r"eta0 must be finite"),
    (lambda: make_transform("stretched", alpha=2.0),
     r"unknown transform kind 'stretched'.*'identity'.*'ellipsoidal'.*'bottom_fitted'.*'sigma'"),
    (lambda: make_transform("bottom_fitted"), r"'bottom_fitted' needs a bottom"),
    (lambda: make_transform("sigma", eta0=0.25, H_hat=0.25, D_min=0.02), r"'sigma' needs a bottom"),
    (lambda: make_transform("bottom_fitted_ellipsoidal", alpha=2.0), r"needs a bottom"),
    (lambda: make_transform("ellipsoidal"), r"missing.*'alpha'"),
    (lambda: make_transform("ellipsoidal", alpha=0), r"alpha must be > 0"),
    (lambda: make_transform("ellipsoidal", alhpa=2.0), r"unknown parameter.*'alhpa'"),
    (lambda: make_transform("ellipsoidal", alpha=2.0, H_hat=1.0, H=0.5), r"either alpha or \(H_hat, H\)"),
    (lambda: make_transform("ellipsoidal", H_hat=1.0), r"missing.*'H'"),
    (lambda: make_transform("sigma", bottom=COS, eta0=0.25, H_hat=0.25), r"missing.*'D_min'"),
    (lambda: make_transform("identity", alpha=2.0), r"unknown parameter.*'alpha'"),
    (lambda: make_transform("bottom_fitted", bottom={"R": 0.05}), r"needs a 'kind'"),
    (lambda: make_transform("bottom_fitted", bottom={"kind": "cosine", "R": 0.05}), r"missing.*'Lx'"),
])
def test_bad_parameters_raise(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_flat_bottom_fitted_is_a_shift():
    t = BottomFitted(Flat(0.1))
    np.testing.assert_allclose(t.to_analysis([0.0, 1.0], [0.1, 0.3]), [0.0, 0.2], atol=1e-16)
    np.testing.assert_array_equal(t.c_trans([0.0], [0.2]), [[0.0, 1.0, 1.0, 0.0]])
