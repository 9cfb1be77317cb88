"""Stability checks at the end of a step (METHOD.md §5 step 16; DEVELOPERS.md "a run that goes
unstable stops with where and when").

A step stops the run (on every rank) when the state is not finite, a fluid particle left the
scene through a side wall (beyond the dummy layers), a fluid speed exceeds ``20 sqrt(g H)`` (H =
wall top - lowest particle: 20 times the fastest gravity wave) or ``|p| > 100 rho g H``.
"""

import numpy as np


class UnstableRun(RuntimeError):
    """The run went unstable; the message says where (particle, position) and when (step, time)."""


def problem(P, fluid, t, step_no, z_low, domain, dx, escape, physics):
    """One line naming the first problem of the owned rows, or None (``fluid``: owned rows;
    ``escape``: how far beyond a side wall a fluid particle has left the scene)."""
    n = P.n_owned
    X, V, Pp = P.x[:n], P.v[:n], P.p[:n]
    bad = ~np.all(np.isfinite(X), axis=1) | ~np.all(np.isfinite(V), axis=1) | ~np.isfinite(Pp)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        return (f"non-finite state at step {step_no}, t = {t:.6g} s: particle "
                f"{P.gid[i]}, x = {_fmt(X[i])}, v = {_fmt(V[i])}, p = {Pp[i]:.4g} "
                f"({int(bad.sum())} particles affected)")
    out = fluid & ((X[:, 0] < domain.x_min - escape) | (X[:, 0] > domain.x_max + escape))
    if out.any():
        i = int(np.flatnonzero(out)[0])
        return (f"particle {P.gid[i]} escaped through a side wall at step {step_no}, "
                f"t = {t:.6g} s: x = {_fmt(X[i])}, v = {_fmt(V[i])}")
    depth = max(domain.z_top - z_low, dx)
    g = max(physics.gravity, 1.0)
    v_limit = 20.0 * np.sqrt(g * depth)
    speed = np.sqrt(np.sum(V * V, axis=1))
    fast = fluid & (speed > v_limit)
    if fast.any():
        i = int(np.flatnonzero(fast)[np.argmax(speed[fast])])
        return (f"velocity above the bound at step {step_no}, t = {t:.6g} s: |v| = "
                f"{speed[i]:.4g} m/s > {v_limit:.3g} m/s (20 sqrt(g H)) at particle {P.gid[i]}, "
                f"x = {_fmt(X[i])}")
    p_scale = physics.rho * g * depth
    big = np.abs(Pp) > 100.0 * p_scale
    if big.any():
        i = int(np.argmax(np.abs(Pp)))
        return (f"pressure blow-up at step {step_no}, t = {t:.6g} s: p = {Pp[i]:.4g} Pa "
                f"at particle {P.gid[i]}, x = {_fmt(X[i])} (limit {100 * p_scale:.3g} Pa)")
    return None


def _fmt(a):
    return "(" + ", ".join(f"{float(x):.4g}" for x in a) + ")"
