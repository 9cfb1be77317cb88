# Solitary-wave run-up on a 1:19.85 plane beach, breaking (Synolakis 1987; NTHMP benchmark problem
# 4), H/d = 0.30 on d = 0.156 m. Data: ../shared/data/synolakis1987_runup_1in19.85/ (x_lab from
# the initial shoreline, positive offshore; the lab's largest run-ups R/d = 0.51-0.55 at H/d =
# 0.27-0.32; this case's lab profiles are not in the data). Here x = (40 - x_lab / d) d: the
# offshore wall at x = 0 (x_lab = 40 d), the beach toe at x = 3.1434 m (x_lab = X0 = 19.85 d), the
# initial shoreline at x = 6.24 m, the dry beach up to x = 8.44 m (x_lab = -14.1 d, 0.11 m above
# the still level). The crest starts at x_lab = X0 + L = 24.44 d (x = 2.4266 m), L =
# arccosh(sqrt(20)) / gamma, gamma = sqrt(3 H / (4 d)); the wave breaks on the slope (H/d > 0.045).
# Compared (bench/runup.py): the largest run-up R/d from the shoreline gauge; profiles at
# t/T = 15, 20, 25, 30 (T = sqrt(d/g) = 0.12611 s) and the shoreline x(t) as plots.
name: runup_synolakis_breaking

domain:
  x_min: 0.0
  x_max: 8.44              # real x [m] of the side walls
  z_top: 0.45              # real height [m] of the side-wall dummy columns
  wall_source: impermeable # the dummies mirror the wall-normal flow in the PPE source

resolution:
  dx: 0.01                 # analysis spacing [m]: 15.6 rows offshore with uniform particles

# Sigma particles: H_hat / dx = 16 rows in every column deeper than 1.5 D_min: vertical spacing
# 9.75 mm offshore (alpha = 1.03), 2.5 mm (alpha = 4) where the beach is shallower than D_min.
transform:
  kind: sigma
  eta0: 0.156              # still level [m] the map is fitted to
  H_hat: 0.16              # analysis height of the still water column [m]
  D_min: 0.04              # the map's smallest depth [m] (alpha <= H_hat / D_min = 4)
  bottom:                  # bed z [m]: 0 offshore, rising 1 in 19.85 from the toe
    kind: piecewise_linear
    points: [[3.1434, 0.0], [8.44, 0.26683]]
    smooth_width: 0.05     # the toe's kink smoothed over +-5 cm (METHOD.md §9.3)

fluid:
  - x: [0.0, 8.44]
    level: 0.156           # still level d [m]; the beach above it is dry
    wave: {kind: solitary, height: 0.0468, x0: 2.4266, direction: 1}   # H = 0.30 d [m]

scheme: proposed

physics:
  # The lab ramp's wall shear on the bottom-row particles (sph2mpi.isph.bed_friction): the log law
  # of a smooth bed (k_s = 0 [m]); without it the tongue slides up the beach with nothing but
  # gravity to stop it (docs/validation.md#bed-friction-numerical-and-physical).
  bed_friction: {kind: log_law, roughness: 0.0}
free_surface: {pressure: half_particle, scan: true}   # as cases/still_beach.yaml

stabilisation:
  gamma: 0.0               # as cases/still_beach.yaml
  ops: {enabled: true}
  ds: {enabled: true, walls: plane}   # DS keeps particles off the bed line: no DS bed friction
  xsph: {enabled: true}    # on the stored velocity, walls: none (cases/runup_synolakis_nonbreaking.yaml)

time:
  end: 8.828               # 70 T [s]
  dt_max: 1.0e-3           # [s]; the CFL bound sets dt in the breaker

output:
  interval: 0.315275       # 2.5 T [s]: frames at t/T = 0, 2.5, ..., 70
  gauge_interval: 0.005    # [s]
  fields: [position, velocity, pressure, kind, id, volume, free_surface]
  shoreline: {landward: +x}   # the run-up gauge: columns shoreline_x, shoreline_z

quick:
  resolution: {dx: 0.04}
  transform: {H_hat: 0.16, D_min: 0.04}
  time: {end: 0.02}
