"""Wave accuracy (issue 22): linear sloshing, period and numerical damping.

    ./run bench waves                          # every variant, one process each
    ./run bench waves --only tank_dx1 waves_dx1 --jobs 2
    ./run bench waves --report                 # CSV and plots from the runs already made

Sloshing: cases/sloshing.yaml (first mode of a 0.5 m tank, released at rest with
``eta = a cos(pi x / L)``) with overrides: dx, scheme, depth (kd), amplitude, stabilisation
settings. Each variant runs four linear periods ``T = 2 pi / sqrt(g k tanh(k d))`` in its own
process and samples every step the fluid's centre of mass, which sees the first mode only (and
1/9 of the third): ``eta_1 = -(x_cm - L/2) pi^2 d / (2 L)``. A damped cosine
``c + A exp(-lambda t) cos(omega t + phi)`` fitted to ``eta_1(t)`` gives the period error
``2 pi / omega / T - 1`` and the amplitude lost per period ``1 - exp(-lambda 2 pi / omega)``.
The largest fluid speed over the run is compared with linear theory's ``a omega / tanh(k d)``
(the surface velocity at the walls' nodes): a ratio above 1 is noise.

Physical damping: the laminar Stokes layers of a no-slip bed and walls take
``lambda = sqrt(nu omega / 2) (int_bed U^2 + 2 int_wall W^2) / (g a^2 L)`` (energy
``rho g a^2 L / 4``, dissipation ``rho sqrt(nu omega/2) U^2 / 2`` per unit wall area): 0.32 % per
period for the 0.5 m tank 0.25 m deep (nu = 1e-6 m^2/s); the variants' runs cannot resolve the 0.5 mm layer,
so that is the floor, not a target.

Solitary wave: cases/solitary_wave.yaml (H/d = 0.1 and 0.3 on d = 0.1 m, 10 and 20 particles per
depth) travelling 30 depths; the crest (the depth the ``volume`` gauge reads, see
:func:`solitary`) every 5 steps gives the crest height against the distance travelled and the
celerity against sqrt(g (d + H)) (the first-order initial wave adjusts over the first depths; the
change after 3 depths is the numerical part).

Writes bench/results/waves_sloshing.csv, waves_sloshing.png (the eta_1 series),
waves_sloshing_convergence.png (period error and loss against dx), waves_ablations.png (the
one-at-a-time changes at dx = 1 cm), waves_solitary.csv and
waves_solitary.png; each variant's JSON stays in --runs (default runs/bench_waves) for --report.
"""

import csv
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
sys.path.insert(0, HERE)
import variants  # noqa: E402  (bench/variants.py: one process per variant)
import waves_plots  # noqa: E402  (bench/waves_plots.py: the report's figures)

L = 0.5
G = 9.81
#: the hydrostatic tank's settings (cases/hydrostatic_tank.yaml; OPS + DS + XSPH on the velocity
#: with the mirror, gamma 0.01, copy walls): the "tank_" variants and the base of the ablations
TANK = {"stabilisation.xsph.walls": "mirror", "stabilisation.xsph.correction": "none",
        "domain.wall_source": "copy", "free_surface.pressure": "zero",
        "stabilisation.ds.d_ds": 0.8}

#: one-at-a-time changes from the hydrostatic tank's settings (TANK; ablations, dx = 1 cm)
ABLATIONS = {
    "xsph_walls_none": {"stabilisation.xsph.walls": "none"},
    "xsph_advection": {"stabilisation.xsph.target": "advection"},
    "xsph_eps0.01": {"stabilisation.xsph.epsilon": 0.01},
    "xsph_off": {"stabilisation.xsph.enabled": False},
    "ops_off": {"stabilisation.ops.enabled": False},
    "ds_off": {"stabilisation.ds.enabled": False},
    "ds_plane": {"stabilisation.ds.walls": "plane"},
    "gamma0": {"stabilisation.gamma": 0.0},
    "fs_half_cell": {"free_surface.pressure": "half_cell"},
    "dt_half": {"time.dt_max": 2.5e-4},
    "nu0": {"physics.nu": 0.0},
    "bare": {"stabilisation.xsph.enabled": False, "stabilisation.ops.enabled": False,
             "stabilisation.ds.enabled": False, "stabilisation.gamma": 0.0},
    "xsph_linear": {"stabilisation.xsph.correction": "linear"},
    "xsph_linear_walls_none": {"stabilisation.xsph.correction": "linear",
                               "stabilisation.xsph.walls": "none"},
    "xsph_linear_walls_none_half_cell": {"stabilisation.xsph.correction": "linear",
                                         "stabilisation.xsph.walls": "none",
                                         "free_surface.pressure": "half_cell"},
    "xsph_walls_none_half_cell": {"stabilisation.xsph.walls": "none",
                                  "free_surface.pressure": "half_cell"},
    "xsph_walls_none_eps0.01": {"stabilisation.xsph.walls": "none", "stabilisation.xsph.epsilon": 0.01},
    "xsph_linear_walls_none_eps0.02": {"stabilisation.xsph.correction": "linear",
                                       "stabilisation.xsph.walls": "none",
                                       "stabilisation.xsph.epsilon": 0.02},
    "xsph_off_impermeable": {"stabilisation.xsph.enabled": False, "domain.wall_source": "impermeable"},
    "xsph_off_scan": {"stabilisation.xsph.enabled": False, "free_surface.scan": True},
    "xsph_off_ds_plane": {"stabilisation.xsph.enabled": False, "stabilisation.ds.walls": "plane"},
}
for _eps in (0.005, 0.02, 0.05):   # the wave settings: XSPH without its first-moment term, impermeable walls
    ABLATIONS[f"waves_eps{_eps:g}"] = {"stabilisation.xsph.correction": "linear",
                                       "stabilisation.xsph.walls": "none",
                                       "stabilisation.xsph.epsilon": _eps,
                                       "domain.wall_source": "impermeable"}


#: the wave settings (issue 22): XSPH without its first-moment term and without the mirror,
#: impermeable walls in the PPE source (cases/sloshing.yaml, cases/solitary_wave.yaml)
WAVES = {"stabilisation.xsph.correction": "linear", "stabilisation.xsph.walls": "none",
         "domain.wall_source": "impermeable", "free_surface.pressure": "zero",
         "stabilisation.ds.d_ds": 0.8}


#: the wave settings with the surface condition on the water surface (``dynamic``,
#: sph2mpi.isph.free_surface): what cases/sloshing.yaml and cases/solitary_wave.yaml ship
DYNAMIC = {**WAVES, "free_surface.pressure": "dynamic"}


#: one-at-a-time changes from the wave settings (what is left of the phase error)
WAVE_ABLATIONS = {
    "half_cell": {"free_surface.pressure": "half_cell"},
    "dt_half": {"time.dt_max": 2.5e-4},
    "rows_still": {"fluid[0].wave.rows": "still"},
    "ops_vc": {"stabilisation.ops.velocity_correction": True},
    "gamma0": {"stabilisation.gamma": 0.0},
    "ds_plane": {"stabilisation.ds.walls": "plane"},
    "quintic": {"resolution.kernel": "quintic_spline"},
    "cfl_adaptive": {"time.fixed_dt": False, "time.dt_max": 2.0e-3},
}


def _variants():
    out = {}
    for dx in (0.02, 0.01, 0.005):
        for scheme in ("proposed", "conventional"):
            tag = "" if scheme == "proposed" else "_conv"
            out[f"tank_dx{dx * 100:g}{tag}"] = dict(dx=dx, scheme=scheme, kd=np.pi / 2, a=0.005,
                                                     over=TANK)
            out[f"waves_dx{dx * 100:g}{tag}"] = dict(dx=dx, scheme=scheme, kd=np.pi / 2, a=0.005,
                                                   over=WAVES)
    for ratio in (0.1, 0.3):
        for dx in (0.01, 0.005):
            out[f"solitary_tank_H{ratio:g}_dx{dx * 100:g}"] = dict(kind="solitary", dx=dx, ratio=ratio,
                                                             over=TANK)
            out[f"solitary_waves_H{ratio:g}_dx{dx * 100:g}"] = dict(kind="solitary", dx=dx,
                                                                   ratio=ratio, over=WAVES)
        for dx in (0.01, 0.005):
            out[f"solitary_dynamic_H{ratio:g}_dx{dx * 100:g}"] = dict(
                kind="solitary", dx=dx, ratio=ratio, over=DYNAMIC)
        out[f"solitary_third_H{ratio:g}_dx1"] = dict(   # the third-order initial wave
            kind="solitary", dx=0.01, ratio=ratio,
            over={**DYNAMIC, "fluid[0].wave.theory": "third_order"})
        for ds in (0.6, 0.7):                       # DS closer than the crest's columns
            out[f"solitary_third_ds{ds:g}_H{ratio:g}_dx1"] = dict(
                kind="solitary", dx=0.01, ratio=ratio,
                over={**DYNAMIC, "fluid[0].wave.theory": "third_order",
                      "stabilisation.ds.d_ds": ds})
        for rows in ("fill", "still"):              # rows of dx up to the surface / stretched
            for dx in (0.01, 0.005):
                out[f"solitary_third_{rows}_H{ratio:g}_dx{dx * 100:g}"] = dict(
                    kind="solitary", dx=dx, ratio=ratio,
                    over={**DYNAMIC, "fluid[0].wave.theory": "third_order",
                          "fluid[0].wave.rows": rows})
    for name, over in WAVE_ABLATIONS.items():
        out[f"waves_{name}_dx1"] = dict(dx=0.01, scheme="proposed", kd=np.pi / 2, a=0.005,
                                        over={**WAVES, **over})
    for name, over in ABLATIONS.items():
        out[f"{name}_dx1"] = dict(dx=0.01, scheme="proposed", kd=np.pi / 2, a=0.005,
                                  over={**TANK, **over})
    dynamic = DYNAMIC
    for dx in (0.02, 0.01, 0.005):
        out[f"dynamic_dx{dx * 100:g}"] = dict(dx=dx, scheme="proposed", kd=np.pi / 2, a=0.005,
                                              over=dynamic)
    out["dynamic_ops_off_dx2"] = dict(dx=0.02, scheme="proposed", kd=np.pi / 2, a=0.005,
                                      over={**dynamic, "stabilisation.ops.enabled": False})
    out["waves_ops_off_dx2"] = dict(dx=0.02, scheme="proposed", kd=np.pi / 2, a=0.005,
                                    over={**WAVES, "stabilisation.ops.enabled": False})
    for dx in (0.02, 0.01):
        out[f"dynamic_eps0.02_dx{dx * 100:g}"] = dict(
            dx=dx, scheme="proposed", kd=np.pi / 2, a=0.005,
            over={**dynamic, "stabilisation.xsph.epsilon": 0.02})
    for name, change in (("ds_off", {"stabilisation.ds.enabled": False}),
                         ("xsph_off", {"stabilisation.xsph.enabled": False}),
                         ("gamma0", {"stabilisation.gamma": 0.0})):
        out[f"dynamic_{name}_dx2"] = dict(dx=0.02, scheme="proposed", kd=np.pi / 2, a=0.005,
                                          over={**dynamic, **change})
    out["dynamic_ds0.6_dx1"] = dict(dx=0.01, scheme="proposed", kd=np.pi / 2, a=0.005,
                                    over={**DYNAMIC, "stabilisation.ds.d_ds": 0.6})
    out["waves_xsph_off_dx2"] = dict(dx=0.02, scheme="proposed", kd=np.pi / 2, a=0.005,
                                     over={**WAVES, "stabilisation.xsph.enabled": False})
    out["dynamic_dt_half_dx1"] = dict(dx=0.01, scheme="proposed", kd=np.pi / 2, a=0.005,
                                      over={**dynamic, "time.dt_max": 2.5e-4})
    for kd in (0.5, 3.0):
        out[f"dynamic_kd{kd:g}_dx1"] = dict(dx=0.01, scheme="proposed", kd=kd,
                                            a=0.02 * kd * L / np.pi, over=dynamic)
    for kd in (0.5, np.pi / 2):   # the particles fill d + dx/2; theory for d (the depth deficit)
        out[f"waves_kd{kd:.2g}_plus_half_dx_dx1"] = dict(dx=0.01, scheme="proposed", kd=kd,
                                                        a=0.02 * kd * L / np.pi, over=WAVES,
                                                        extra_depth=0.005)
    for family, over in (("tank", TANK), ("waves", WAVES)):
        for kd in (0.5, 3.0):                                       # a/d = 0.02 as shipped
            out[f"{family}_kd{kd:g}_dx1"] = dict(dx=0.01, scheme="proposed", kd=kd,
                                                 a=0.02 * kd * L / np.pi, over=over)
        for a in (0.0025, 0.01):
            out[f"{family}_a{a * 1000:g}mm_dx1"] = dict(dx=0.01, scheme="proposed", kd=np.pi / 2,
                                                        a=a, over=over)
    return out


VARIANTS = _variants()


def linear_period(d):
    k = np.pi / L
    return 2.0 * np.pi / np.sqrt(G * k * np.tanh(k * d))


def stokes_layer_loss(d, nu=1e-6):
    """Amplitude lost per period by the laminar Stokes layers (module docstring)."""
    k = np.pi / L
    om = 2.0 * np.pi / linear_period(d)
    s = np.sinh(k * d)
    bed = (om / s) ** 2 * L / 2.0
    wall = (om / s) ** 2 * (np.sinh(2.0 * k * d) / (4.0 * k) - d / 2.0)
    lam = np.sqrt(nu * om / 2.0) * 0.5 * (bed + 2.0 * wall) / (2.0 * G * L / 4.0)
    return 1.0 - np.exp(-lam * linear_period(d))


def one(name, runs_dir):
    """Run one variant in this process; print its JSON line and keep it in ``runs_dir``."""
    import petsc4py
    petsc4py.init([sys.argv[0]])
    v = VARIANTS[name]
    row = (solitary if v.get("kind") == "solitary" else sloshing)(name, v, runs_dir)
    with open(os.path.join(runs_dir, f"{name}.json"), "w") as fh:
        json.dump(row, fh)
    print(json.dumps({k: row[k] for k in row if not isinstance(row[k], list)}))


def _load(case, name, over, runs_dir):
    from sph2mpi.case.loading import dotted_overrides
    from sph2mpi.simulation import load_case
    pairs = [f"{k}={json.dumps(val)}" for k, val in over.items()]
    pairs += [f"name={name}", f"output.directory={runs_dir}/{name}", "output.interval=100"]
    return load_case(os.path.join(ROOT, "cases", case), overrides=dotted_overrides(pairs))


def _run(sim, end, sample):
    """Step to ``end`` calling ``sample()`` after each step; the failure message or ''."""
    from sph2mpi.isph.step import UnstableRun
    try:
        while sim.t < end - 1e-12:
            sim.step(until=end)
            sample()
    except UnstableRun as exc:
        return str(exc)
    return ""


def solitary(name, v, runs_dir):
    """A solitary wave of H/d = ``ratio`` on d = 0.1 m travelling 30 depths (cases/solitary_wave.yaml),
    every 5 steps: the crest from the water depth of the ``volume`` gauge estimator (the fluid
    volume over a vertical line, sph2mpi.io.diagnostics) at five lines dx apart around the highest
    column (fluid binned in columns of dx), a parabola through the deepest three; and the highest
    particle + dx/2 (which reads a crest stretched by the initial layout low by dx/(2 d))."""
    import time
    from sph2mpi.core.particles import FLUID
    from sph2mpi.io import diagnostics
    d, dx = 0.1, v["dx"]
    H = v["ratio"] * d
    c = np.sqrt(G * (d + H))
    end = 30.0 * d / c
    sim = _load("solitary_wave.yaml", name, {"resolution.dx": dx, "fluid[0].wave.height": H,
                                             "domain.z_top": d + H + 0.07, "time.end": end,
                                             "fluid[0].wave.theory": "first_order",
                                             **v["over"]}, runs_dir)
    n_fluid = int(np.count_nonzero(sim.particles.kind == FLUID))
    t_s, crest_h, crest_x, tops = [], [], [], []
    rc = sim.kernel.support_radius(sim.h)

    def sample():
        if sim.step_no % 5:
            return
        P = sim.particles
        f = P.kind == FLUID
        x, z = P.x[f, 0], P.x[f, 1]
        col = np.floor(x / dx).astype(int)
        top = np.full(col.max() + 1, -np.inf)
        np.maximum.at(top, col, z)
        k = int(np.clip(np.argmax(top), 1, top.size - 2))
        xc = (k + 0.5) * dx
        near = np.flatnonzero(f & (np.abs(P.x[:, 0] - xc) < 4.0 * dx + rc))
        xs = xc + dx * np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
        level = diagnostics.water_levels(P.subset(near), sim.transform, xs, dx, rc,
                                         estimator="volume", kernel=sim.kernel, h=sim.h)
        j = int(np.clip(np.nanargmax(level), 1, 3))
        y0, y1, y2 = level[j - 1:j + 2]
        den = y0 - 2.0 * y1 + y2
        off = float(np.clip(0.5 * (y0 - y2) / den, -1.0, 1.0)) if den < 0 else 0.0
        t_s.append(sim.t)
        crest_h.append(float(y1 - 0.25 * (y0 - y2) * off) - d)
        crest_x.append(float(xs[j] + off * dx))
        tops.append(float(top[k]) + 0.5 * dx - d)

    sample()
    wall = time.perf_counter()
    failure = _run(sim, end, sample)
    return {"variant": name, "kind": "solitary", "dx": dx, "ratio": v["ratio"], "depth": d,
            "height": H, "celerity_theory": c, "n_fluid": n_fluid, "steps": sim.step_no,
            "t_end": sim.t, "wall_s": time.perf_counter() - wall, "failure": failure,
            "overrides": v["over"], "t": t_s, "crest_height": crest_h, "crest_x": crest_x,
            "crest_top_particle": tops}


def sloshing(name, v, runs_dir):
    """Linear sloshing for four periods (module docstring)."""
    import time
    from sph2mpi.core.particles import FLUID
    d = v["kd"] * L / np.pi
    T = linear_period(d)
    sim = _load("sloshing.yaml", name, {"resolution.dx": v["dx"], "scheme": v["scheme"],
                                        "fluid[0].level": d + v.get("extra_depth", 0.0),
                                        "fluid[0].wave.height": v["a"],
                                        "domain.z_top": d + 0.1, "time.end": 4.0 * T, **v["over"]},
                runs_dir)
    fluid = sim.particles.kind == FLUID
    t_s, eta, vmax = [], [], [0.0, 0.0, 0.0, 0.0]       # |v|max, its t, x, z

    def sample():
        P = sim.particles
        f = P.kind == FLUID
        xcm = float(np.sum(P.vol[f] * P.x[f, 0]) / np.sum(P.vol[f]))
        t_s.append(sim.t)
        eta.append(-(xcm - L / 2.0) * np.pi ** 2 * d / (2.0 * L))
        speed = np.sqrt(np.sum(P.v[f] ** 2, axis=1))
        k = int(np.argmax(speed))
        if speed[k] > vmax[0]:
            vmax[:] = [float(speed[k]), sim.t, float(P.x[f][k, 0]), float(P.x[f][k, 1])]

    sample()
    wall = time.perf_counter()
    failure = _run(sim, 4.0 * T, sample)
    return {"variant": name, "kind": "sloshing", "dx": v["dx"], "scheme": v["scheme"],
            "kd": v["kd"], "depth": d, "amplitude": v["a"], "T_linear": T,
            "n_fluid": int(fluid.sum()), "steps": sim.step_no, "t_end": sim.t,
            "wall_s": time.perf_counter() - wall, "vmax": vmax[0], "vmax_at": vmax[1:],
            "v_linear": v["a"] * (2 * np.pi / T) / np.tanh(np.pi / L * d), "failure": failure,
            "overrides": v["over"], "t": t_s, "eta1": eta}


def fit(row):
    """Period error, loss per period and initial amplitude of the damped cosine fitted to eta_1."""
    from scipy.optimize import curve_fit
    t, y = np.asarray(row["t"]), np.asarray(row["eta1"])
    T = row["T_linear"]
    if t[-1] < 2.0 * T:
        return {"period_error": np.nan, "loss_per_period": np.nan, "a_fit": np.nan,
                "zero_crossing_period_error": np.nan}
    model = lambda t, c, A, lam, om, ph: c + A * np.exp(-lam * t) * np.cos(om * t + ph)  # noqa: E731
    p0 = (0.0, y[0], 0.1, 2 * np.pi / T, 0.0)
    (c, A, lam, om, ph), _ = curve_fit(model, t, y, p0=p0, maxfev=20000)
    Tn = 2 * np.pi / om
    # downward zero crossings of eta_1 - c, linearly interpolated
    z = y - c
    k = np.flatnonzero((z[:-1] > 0) & (z[1:] <= 0))
    tc = t[k] - z[k] * (t[k + 1] - t[k]) / (z[k + 1] - z[k])
    zc = float(np.mean(np.diff(tc)) / T - 1.0) if tc.size > 1 else np.nan
    return {"period_error": Tn / T - 1.0, "loss_per_period": 1.0 - np.exp(-lam * Tn),
            "a_fit": abs(A), "zero_crossing_period_error": zc}


def solitary_summary(row):
    """The crest the gauge reads at t = 0 relative to H (the estimator's own error on the exact
    initial surface); relative to that reading, the crest after the first 3 depths (the
    first-order wave adjusting to the full equations) and at the end, and the change per 10
    depths over the rest; the crest celerity (a line through x_c(t) over the rest) relative to
    sqrt(g (d + H))."""
    t, h, x = (np.asarray(row[k]) for k in ("t", "crest_height", "crest_x"))
    d, H = row["depth"], row["height"]
    travelled = (x - x[0]) / d
    rest = travelled >= 3.0
    nan = {"h0_over_H": float(h[0] / H), "h3_over_h0": np.nan, "h_end_over_h0": np.nan,
           "change_per_10d": np.nan, "celerity_error": np.nan,
           "depths_travelled": float(travelled[-1])}
    if rest.sum() < 5:
        return nan
    slope = np.polyfit(travelled[rest], h[rest], 1)[0]
    c = np.polyfit(t[rest], x[rest], 1)[0]
    return {**nan, "h3_over_h0": float(h[rest][0] / h[0]), "h_end_over_h0": float(h[-1] / h[0]),
            "change_per_10d": float(10.0 * slope / h[rest][0]),
            "celerity_error": float(c / row["celerity_theory"] - 1.0)}


def _write(path, keys, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({**r, "overrides": json.dumps(r["overrides"])})


def report(runs_dir):
    rows = []
    for name in VARIANTS:
        path = os.path.join(runs_dir, f"{name}.json")
        if os.path.exists(path):
            with open(path) as fh:
                r = json.load(fh)
            r.update(solitary_summary(r) if r.get("kind") == "solitary" else fit(r))
            rows.append(r)
    if not rows:
        print(f"no runs in {runs_dir}", file=sys.stderr)
        return 1
    os.makedirs(OUT, exist_ok=True)
    slosh = [r for r in rows if r.get("kind", "sloshing") == "sloshing"]
    sol = [r for r in rows if r.get("kind") == "solitary"]
    if slosh:
        _write(os.path.join(OUT, "waves_sloshing.csv"),
               ["variant", "dx", "scheme", "kd", "depth", "amplitude", "T_linear", "period_error",
                "zero_crossing_period_error", "loss_per_period", "a_fit", "vmax", "vmax_at",
                "v_linear", "n_fluid", "steps", "t_end", "wall_s", "failure", "overrides"], slosh)
        for r in slosh:
            print(f"{r['variant']:26s} period {100 * r['period_error']:+6.2f} %  loss/period "
                  f"{100 * r['loss_per_period']:5.1f} %  vmax/v_lin {r['vmax'] / r['v_linear']:.2f}  "
                  f"(t, x, z = {', '.join(f'{q:.3f}' for q in r.get('vmax_at', []))})  "
                  f"{r['steps']} steps {r['wall_s']:.0f} s {r['failure'][:80]}")
        waves_plots.plot(slosh, OUT, stokes_layer_loss(0.25))
    if sol:
        _write(os.path.join(OUT, "waves_solitary.csv"),
               ["variant", "dx", "ratio", "depth", "height", "celerity_theory", "celerity_error",
                "h0_over_H", "h3_over_h0", "h_end_over_h0", "change_per_10d", "depths_travelled",
                "n_fluid",
                "steps", "t_end", "wall_s", "failure", "overrides"], sol)
        for r in sol:
            print(f"{r['variant']:26s} read at t = 0 {r['h0_over_H']:.3f} H; after 3 d {r['h3_over_h0']:.3f}, "
                  f"end {r['h_end_over_h0']:.3f} of that "
                  f"({r['depths_travelled']:.1f} d), {100 * r['change_per_10d']:+.2f} %/10 d, celerity "
                  f"{100 * r['celerity_error']:+.2f} %  {r['wall_s']:.0f} s {r['failure'][:80]}")
        waves_plots.plot_solitary(sol, OUT)
    return 0


def main():
    sys.argv, report_only = [a for a in sys.argv if a != "--report"], "--report" in sys.argv
    args = variants.arguments(__doc__, VARIANTS, os.path.join(ROOT, "runs", "bench_waves"))
    if args.one:
        return one(*args.one)
    os.makedirs(args.runs, exist_ok=True)
    if not report_only:
        variants.run_each(__file__, args.only or VARIANTS, args.runs, lambda r: (
            f"{r['variant']:26s} {r['steps']} steps {r['wall_s']:.0f} s {r['failure'][:90]}"),
            jobs=args.jobs)
    return report(args.runs)


if __name__ == "__main__":
    sys.exit(main())
