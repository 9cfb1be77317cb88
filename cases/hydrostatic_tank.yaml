# Hydrostatic tank, identity transform: the reference case of METHOD.md §9.1 at alpha = 1
# (seed ch. 5(1)). Still water, 25 cm deep, rests on a flat bed in a 50 cm wide tank. The particles
# start on a perfect lattice at rest with p = 0, and the first PPE solve builds the hydrostatic field.
# Run to t = 10 s with a fixed time step. Check: p = rho0 g (eta0 - z), error metric seed eq. 27.
# Keys not set here take the default case's values (python -m sph2mpi --print-default-case:
# rho0 = 1000, nu = 1e-6, g = 9.81, Wendland C2 with h = 1.5 dx, 3 dummy layers).
name: hydrostatic_tank

domain:
  x_min: 0.0
  x_max: 0.5
  z_top: 0.35              # side-wall dummies reach 10 cm above the still surface

resolution:
  dx: 0.01                 # 50 x 25 fluid particles

transform:
  kind: identity

fluid:
  - x: [0.0, 0.5]          # the whole tank
    level: 0.25            # still-water level eta0 [m]

scheme: proposed           # compare with scheme: conventional (seed Table 1)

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
