# Solitary-wave run-up on a 1:19.85 plane beach, non-breaking (Synolakis 1987; NTHMP benchmark
# problem 4, the lab case of BP1), H/d = 0.0185 on d = 0.30 m. Data and coordinates:
# ../shared/data/synolakis1987_runup_1in19.85/ and ../shared/data/synolakis1987_bp1_analytic/
# (x_lab from the initial shoreline, positive offshore). Here x = (50 - x_lab / d) d: the offshore
# wall at x = 0 (x_lab = 50 d), the beach toe at x = 9.045 m (x_lab = X0 = 19.85 d), the initial
# shoreline at x = 15 m, the dry beach up to x = 16.2 m (x_lab = -4 d, 6 cm above the still
# level). The solitary wave's crest starts at x_lab = X0 + L = 38.34 d (x = 3.498 m), L =
# arccosh(sqrt(20)) / gamma, gamma = sqrt(3 H / (4 d)), moving shoreward (+x).
# Compared (bench/runup.py): free-surface profiles at t/T = 30 ... 70 (T = sqrt(d/g) = 0.17487 s;
# t = 0 is this initial state) against the lab and the analytic profiles, and the largest
# run-up R/d (lab 0.074-0.078 at H/d = 0.018-0.019) from the shoreline gauge.
name: runup_synolakis_nonbreaking

domain:
  x_min: 0.0
  x_max: 16.2              # real x [m] of the side walls (offshore wall at 0, top of the beach at 16.2)
  z_top: 0.45              # real height [m] of the side-wall dummy columns
  wall_source: impermeable # the dummies mirror the wall-normal flow in the PPE source

resolution:
  dx: 0.02                 # analysis (= horizontal) spacing [m]

# Sigma particles: H_hat / dx = 12 rows in every column deeper than 1.5 D_min: vertical spacing
# 2.5 cm offshore (alpha = 0.8), 3.1 mm (alpha = 8) where the beach is shallower than D_min.
# Measured (bench/runup_savings.py): R/d 0.079, profile RMSE 0.0025 d against the analytic
# solution; with D_min = 6 cm (alpha <= 4) 0.069 and 0.0028 d.
transform:
  kind: sigma
  eta0: 0.3                # still level [m] the map is fitted to
  H_hat: 0.24              # analysis height of the still water column [m]
  D_min: 0.03              # the map's smallest depth [m] (alpha <= H_hat / D_min = 8, the bound)
  bottom:                  # bed z [m]: 0 offshore, rising 1 in 19.85 from the toe
    kind: piecewise_linear
    points: [[9.045, 0.0], [16.2, 0.36045]]
    smooth_width: 0.1      # the toe's kink smoothed over +-10 cm (METHOD.md §9.3)

fluid:
  - x: [0.0, 16.2]
    level: 0.3             # still level d [m]; the beach above it is dry
    wave: {kind: solitary, height: 0.00555, x0: 3.498, direction: 1}   # H = 0.0185 d [m]

scheme: proposed

physics:
  # The lab ramp's wall shear on the bottom-row particles (sph2mpi.isph.bed_friction): the log law
  # of a smooth bed (k_s = 0 [m]); without it the tongue slides up the beach with nothing but
  # gravity to stop it (docs/validation.md#bed-friction-numerical-and-physical).
  bed_friction: {kind: log_law, roughness: 0.0}

# thin water at the shore (cases/still_beach.yaml): the cone scan, half_particle
free_surface: {pressure: half_particle, scan: true}

stabilisation:
  gamma: 0.0               # as cases/still_beach.yaml
  ops: {enabled: true}
  ds: {enabled: true, walls: plane}   # DS keeps particles off the bed line: no DS bed friction
  # XSPH on the stored velocity (target: velocity): with target: advection a projection mode at
  # the shore grows by 1.9 % per step from round-off (still water, dx = 4 cm, measured); walls:
  # none, because mirror damps waves (issue 22).
  xsph: {enabled: true}

time:
  end: 13.115              # 75 T [s]
  dt_max: 2.5e-3           # [s]

output:
  interval: 0.874372       # 5 T [s]: frames at t/T = 0, 5, ..., 75
  gauge_interval: 0.01     # [s]
  fields: [position, velocity, pressure, kind, id, volume, free_surface]
  shoreline: {landward: +x}   # the run-up gauge: columns shoreline_x, shoreline_z
  gauges:
    - {name: x_lab_0.25, x: 14.925}   # the analytic time series' gauges: x_lab = 0.25 d
    - {name: x_lab_9.95, x: 12.015}   # and 9.95 d

quick:
  resolution: {dx: 0.05}
  transform: {H_hat: 0.2, D_min: 0.05}
  time: {end: 0.05}
