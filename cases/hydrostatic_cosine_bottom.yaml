# Hydrostatic tank with a cosine bed, bottom-boundary-fitted particles: METHOD.md §9.2 (seed ch. 5(2)).
# z_hat = z + h(x) with h(x) = R cos(2 pi x / Lx) (seed eq. 28), Lx = 50 cm = the tank width, and
# R = 5 cm, the top of the seed's range [1, 5] cm (beyond it even the proposed method fails). The bed
# maps to z_hat = 0. Still water stands at 25 cm above the reference line (20-30 cm deep). The
# particles start at rest in column-fitted filling (METHOD.md §6.3) and the run goes to t = 10 s with
# a fixed time step. Check: p = rho0 g (eta0 - z), error metric seed eq. 27.
# Sweep R over {0.01, ..., 0.05} and both schemes to reproduce seed Fig. 8.
name: hydrostatic_cosine_bottom

domain:
  x_min: 0.0
  x_max: 0.5
  z_top: 0.40              # side-wall dummies reach 15 cm above the still surface

resolution:
  dx: 0.01

transform:
  kind: bottom_fitted
  bottom: {kind: cosine, R: 0.05, Lx: 0.5}

fluid:
  - x: [0.0, 0.5]
    level: 0.25            # still-water level eta0 [m]

scheme: proposed           # compare with scheme: conventional (seed Table 1)

# Over the curved bed the analysis-space surface is tilted: confirm free-surface candidates by the
# real-space scan (else the second row is flagged too) and take the operators' Taylor moments from
# real displacements (the default), so that the hydrostatic pressure is exact for them (README,
# "The paper's hydrostatic studies").
free_surface: {scan: true}

stabilisation:
  gamma: 0.01              # METHOD.md §5.1 default; applied only away from the free surface (§5 note B)
  # OPS + DS + XSPH as in every case of the seed (ch. 5). XSPH smooths the stored velocity
  # (target: velocity): without it a projection mode just below the free surface grows by 0.24 %
  # per step from round-off and the still tank blows up near t = 5 s (measured).
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true, walls: mirror}   # as measured for the tables (README)

time:
  end: 10.0                # seed: t = 10 s
  fixed_dt: true           # keep dt fixed in the hydrostatic tests (METHOD.md §5.1)
  dt_max: 5.0e-4

output:
  interval: 0.5
  gauges:
    - {name: centre, x: 0.25}
