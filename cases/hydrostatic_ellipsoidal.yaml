# Hydrostatic tank with ellipsoidal particles: METHOD.md §9.1 (seed ch. 5(1)). The map is
# z_hat = alpha z with alpha = 2.5, the top of the seed's range [0.5, 2.5] and its hardest case: there
# the seed's conventional method shows pressure disturbances near the bottom. The tank is that of
# hydrostatic_tank.yaml: still water, 25 cm deep, on a flat bed in a 50 cm wide tank. The particles
# start at rest on a perfect analysis lattice (analysis depth alpha x 25 cm = 62.5 cm, so the real
# vertical spacing is dx/alpha = 4 mm). Run to t = 10 s with a fixed time step.
# Check: p = rho0 g (eta0 - z), error metric seed eq. 27.
# Sweep alpha over {0.5, 1.0, 1.5, 2.0, 2.5} with both schemes to reproduce seed Fig. 4.
name: hydrostatic_ellipsoidal

domain:
  x_min: 0.0
  x_max: 0.5
  z_top: 0.35              # side-wall dummies reach 10 cm above the still surface

resolution:
  dx: 0.01                 # analysis spacing; the real vertical spacing is dx / alpha

transform:
  kind: ellipsoidal
  alpha: 2.5

fluid:
  - x: [0.0, 0.5]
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
