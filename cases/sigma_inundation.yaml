# Long-wave inundation of a low coastal plain on sigma-coordinate particles (METHOD.md §8), on 2 ranks:
#   mpirun -n 2 python -m sph2mpi cases/sigma_inundation.yaml
# Still water at eta0 = 0.5 m: 0.5 m deep for 0 <= x <= 9 m, a 1:30 slope (12 m) up to a plain
# under 0.1 m of standing water (21 <= x <= 29 m, closed by a wall). A solitary wave (H/d = 0.1,
# first-order Boussinesq profile, crest at x0 = 5.5 m, c = 2.3 m/s) shoals on the slope, breaks as
# it meets the plain (H/d there ~ 0.5) and floods it as a bore. The map keeps H_hat / dx = 10
# rows in every column whatever the depth: real vertical spacing 5 cm offshore (alpha = 0.5),
# 1 cm on the plain (alpha = 2.5); uniform particles at dx = 2.5 cm would need 20 rows offshore
# and have 4 on the plain. The plain is wet, not dry land: when this case was made a still
# shoreline was not stable (0.4-0.8 m/s within 0.3 s); issue 18 fixed that with the settings of
# cases/still_beach.yaml, and a dry plain for this case is not done yet.
# The bore reaches x = 28.1 m by t = 12.5 s, where the case ends: later (run to 14 s, 2 ranks) the
# flow at the plain's edge (x = 21.1-21.5 m) grows from 0.45 m/s at 12.5 s to 1.1 m/s at 12.75 s
# and 6 m/s at 13.75 s, throwing particles 1 m up (open, README).
name: sigma_inundation

domain:
  x_min: 0.0
  x_max: 29.0
  z_top: 0.9

resolution:
  dx: 0.025

transform:
  kind: sigma
  eta0: 0.5
  H_hat: 0.25              # 10 rows of dx
  D_min: 0.05              # the map's depth blends into D_min below 0.075 m (not reached here)
  bottom:
    kind: piecewise_linear
    points: [[9.0, 0.0], [21.0, 0.4]]
    smooth_width: 0.2

fluid:
  - x: [0.0, 29.0]
    level: 0.5
    # rows: still, not the default displaced: with displaced (2 ranks, measured) the plain's edge
    # grows earlier (1.16 m/s at 12.5 s against 0.45) and the water at the left wall (x < 0.2 m,
    # alpha = 0.5) moves at 0.6-1.1 m/s from t = 10 s
    wave: {kind: solitary, height: 0.05, x0: 5.5, rows: still}

scheme: proposed

free_surface: {pressure: half_particle}   # the run below was made with it

stabilisation:
  gamma: 0.01
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true, target: advection}

time:
  end: 12.5
  dt_max: 1.0e-3

output:
  interval: 0.25
  gauge_interval: 0.02
  fields: [position, velocity, pressure, kind, id, free_surface]
  gauges:
    - {name: G1, x: 3.0}       # offshore, 0.5 m
    - {name: G2, x: 12.0}      # on the slope, 0.4 m
    - {name: G3, x: 18.0}      # 0.2 m
    - {name: G4, x: 21.5}      # the plain's edge, 0.1 m
    - {name: G5, x: 24.0}      # on the plain
    - {name: G6, x: 28.0}      # 1 m before the wall

quick:
  resolution: {dx: 0.05}
  time: {end: 0.05}
