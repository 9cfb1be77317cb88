"""Bed friction (our choice, issues 18 and 20): the shear of the bed's unresolved boundary layer on
the bottom-row fluid particles, from the log law of the wall; off unless a case asks for it.

The scheme resolves no boundary layer at dx = 1 cm (the laminar wall term ``nu lap v`` with
nu = 1e-6 m^2/s decelerates a 1 m/s film by about 0.01 m/s^2). ``physics.bed_friction.kind:
log_law`` adds the turbulent wall shear ``tau = rho u*^2`` against the particle's velocity along
the bed, ``u_t``, with the friction velocity ``u*`` of the smooth-to-rough log law (Schlichting;
``k_s`` the equivalent sand roughness, ``kappa = 0.41``)::

    u_t / u* = ln(y / y0) / kappa,   y0 = nu / (9 u*) + k_s / 30      (y+ = u* y / nu >= 11.06)
    u* = sqrt(nu u_t / y)                                              (the viscous sublayer)

the larger of the two ``u*`` (they meet at y+ = 11.06 on a smooth bed). ``y`` is the particle's
distance from the bed normal to it, ``(z - h(x)) cos(theta)``, ``tan(theta) = h'(x)``. The shear acts
on the particle's bed face, ``dx / cos(theta)`` long, so its deceleration is ``u*^2 / delta`` with
``delta = V_hat cos(theta) / (alpha dx)`` (real area over face length). It is applied implicitly
to the predictor velocity, which no time step can reverse::

    u_t <- u_t / (1 + dt u*^2 / (delta |u_t|))

A bottom-row particle is one whose analysis height is below its cell's, ``z_hat < V_hat / dx``.

With the model on, the viscous term sees slip walls (the dummies carry the fluid's Shepard copy,
:meth:`~sph2mpi.isph.boundaries.Dummies.extended`, not the no-slip mirror): the model is the wall
shear, and the no-slip mirror under a one-row film, whose stencil has no neighbour above it, gives
a Laplacian of the wrong sign, ``+2 u / delta^2`` (measured: a one-row film at 1 m/s gains
0.02 m/s^2 at dx = 1 cm, 0.33 m/s^2 in alpha = 4 cells 2.5 mm thick).
"""

import numpy as np

#: ``physics.bed_friction.kind``: no wall shear, or :func:`friction_velocity`'s log law
BED_FRICTION = ("none", "log_law")
KAPPA = 0.41          # von Karman constant
Y_PLUS_SUBLAYER = 11.06


def friction_velocity(u, y, nu, ks, iterations=40):
    """``u*`` (module docstring) for speeds ``u >= 0`` at bed distances ``y > 0``; ``ks`` the
    roughness [m]; fixed-point iterations of the log law (converged to round-off in well under 40
    for y+ in 11 ... 1e6)."""
    u = np.abs(np.asarray(u, dtype=float))
    y = np.asarray(y, dtype=float)
    laminar = np.sqrt(nu * u / y)
    us = np.maximum(laminar, 1e-300)
    for _ in range(iterations):
        y0 = nu / (9.0 * us) + ks / 30.0
        us = np.maximum(KAPPA * u / np.log(np.maximum(y / y0, np.e)), 1e-300)
    return np.where(u > 0.0, np.maximum(laminar, us), 0.0)


def bottom_row(z_hat, vol_hat, dx, fluid):
    """The fluid rows whose analysis height is below their cell's height ``V_hat / dx``."""
    return fluid & (z_hat >= 0.0) & (z_hat < vol_hat / dx)


def apply(v, x, vol_hat, transform, fluid, nu, ks, dx, dt):
    """``v`` (n, 2, real) with the implicit wall shear on the bottom-row ``fluid`` rows (module
    docstring); ``x`` real positions, ``vol_hat`` analysis volumes of the same rows."""
    T = transform
    bottom = getattr(T, "bottom", None)
    h = bottom.h(x[:, 0]) if bottom is not None else np.zeros(len(x))
    dh = bottom.dh(x[:, 0]) if bottom is not None else np.zeros(len(x))
    rows = bottom_row(T.to_analysis(x[:, 0], x[:, 1]), vol_hat, dx, fluid)
    if not rows.any():
        return v
    k = np.flatnonzero(rows)
    cos = 1.0 / np.sqrt(1.0 + dh[k] ** 2)
    tx, tz = cos, dh[k] * cos                              # unit tangent along the bed
    u_t = v[k, 0] * tx + v[k, 1] * tz
    alpha = T.alpha(x[k, 0])
    y = np.maximum(x[k, 1] - h[k], 0.05 * vol_hat[k] / (dx * alpha)) * cos
    delta = vol_hat[k] * cos / (alpha * dx)
    us = friction_velocity(u_t, y, nu, ks)
    speed = np.abs(u_t)
    rate = np.divide(dt * us ** 2, delta * speed, out=np.zeros_like(speed), where=speed > 0.0)
    du = u_t / (1.0 + rate) - u_t
    out = v.copy()
    out[k, 0] += du * tx
    out[k, 1] += du * tz
    return out
