# A solitary wave (H/d = 0.2) runs from deep water up a 1:20 slope onto a shelf, on sigma-coordinate
# particles (METHOD.md §8). Still water at eta0 = 0.2 m: 0.2 m deep for 0 <= x <= 3 m, a 1:20 slope
# to 0.1 m depth at x = 5 m, then a flat shelf to the wall at x = 7 m. The wave (first-order
# Boussinesq/Rayleigh profile, sph2mpi.waves) has its crest at x0 = 1.6 m at t = 0 and moves towards
# the shelf (c = 1.53 m/s); it shoals on the slope (to about 0.05 m on the 0.1 m shelf, H/d = 0.5,
# unbroken) and reaches the wall near t = 4 s. The sigma map keeps H_hat / dx = 12 particle rows in
# every column: real vertical spacing 1.7 cm in the deep part, 0.8 cm on the shelf. Gauges along
# the way; bench/sigma_savings.py compares with uniform particles.
name: sigma_solitary_wave

domain:
  x_min: 0.0
  x_max: 7.0
  z_top: 0.35
  # The divergence sees the bed and the walls (docs/case_defaults.md): with the default copy the
  # wave loses height over the slope, crest 0.0376 m at G4 against 0.0436 m with impermeable
  # (uniform particles, dx = 2 cm; sigma N = 12: G3 0.0385 -> 0.0422 m; docs/validation.md, "Walls the divergence sees")
  wall_source: impermeable

resolution:
  dx: 0.02                 # horizontal (and analysis) spacing

transform:
  kind: sigma
  eta0: 0.2
  H_hat: 0.24              # 12 rows of dx
  D_min: 0.05
  bottom:
    kind: piecewise_linear
    points: [[3.0, 0.0], [5.0, 0.1]]
    smooth_width: 0.1

fluid:
  - x: [0.0, 7.0]
    level: 0.2
    wave: {kind: solitary, height: 0.04, x0: 1.6}

scheme: proposed

# p = rho g dx / (2 alpha) on the surface particles: the still level stays flat although the half
# cell below it changes along x (cases/sigma_lake_at_rest.yaml)
free_surface: {pressure: half_cell}

stabilisation:
  gamma: 0.01
  ops: {enabled: true}
  # DS's pair distance in the metric of each column's stretch (D + eta) / D: the crest closes its
  # columns up to 0.77 dx, and the plain 0.8 dx held them apart (crest at G4 0.0354 m against the
  # 7 mm reference's 0.0478 m; with column 0.0452 m, gauge error 0.0541 -> 0.0344 H at N = 12,
  # dx = 2 cm; docs/validation.md, "The column stretch")
  ds: {enabled: true, stretch: column}
  # XSPH on the advection velocity only: smoothing the stored velocity (target: velocity) damps the
  # wave, crest 0.0370 m at G3 (x = 4 m) against 0.0390 m with target: advection and 0.0391 m
  # without XSPH (dx = 2 cm, measured)
  xsph: {enabled: true, target: advection}

time:
  end: 4.0
  dt_max: 1.0e-3

output:
  interval: 0.1
  gauge_interval: 0.01
  fields: [position, velocity, pressure, kind, id, free_surface]
  gauges:
    - {name: G1, x: 1.0}
    - {name: G2, x: 3.0}
    - {name: G3, x: 4.0}
    - {name: G4, x: 5.0}
    - {name: G5, x: 6.0}

quick:
  resolution: {dx: 0.05}
  transform: {H_hat: 0.25}
  time: {end: 0.05}
