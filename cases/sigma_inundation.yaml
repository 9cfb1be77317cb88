# Long-wave inundation of a dry coastal plain on sigma-coordinate particles (METHOD.md §8), on 2 ranks:
#   mpirun -n 2 python -m sph2mpi cases/sigma_inundation.yaml
# Still water at eta0 = 0.38 m: 0.38 m deep for 0 <= x <= 9 m, then a 1:30 slope (12 m) up to a dry
# plain 0.4 m high (21 <= x <= 29 m, closed by a wall); the still shoreline is at x = 20.4 m. A
# solitary wave (H = 0.05 m, H/d = 0.13, first-order Boussinesq profile, crest at x0 = 5.5 m,
# c = 2.05 m/s) shoals on the slope, breaks, runs up and floods the plain. The map keeps
# H_hat / dx = 10 rows in every column deeper than 1.5 D_min: real vertical spacing 3.8 cm
# offshore (alpha = 0.66), 6.25 mm (alpha = 4) where the water is shallower than D_min and on the
# plain; uniform particles at dx = 2.5 cm would need 15 rows offshore and have 1-2 in the flood.
# The shoreline settings are those of cases/still_beach.yaml (docs/settings.md); the bed is
# frictionless (add physics.bed_friction for a rough plain). Measured (2 ranks, 14524 steps,
# 1743 s): the still shore holds until the wave arrives, the water crosses the plain's edge at
# t = 9.0 s and reaches the far wall at 13.1 s as a film 1-2 cm deep; the fluid volume is kept to
# 12 digits; docs/validation.md#floods-over-dry-land.
name: sigma_inundation

domain:
  x_min: 0.0
  x_max: 29.0
  z_top: 0.9               # real height [m] of the side-wall dummy columns
  wall_source: impermeable # as the run-up cases: the dummies mirror the wall-normal flow

resolution:
  dx: 0.025                # analysis spacing [m]

transform:
  kind: sigma
  eta0: 0.38               # still level [m] the map is fitted to
  H_hat: 0.25              # analysis height of the still water column [m]: 10 rows of dx
  D_min: 0.0625            # the map's smallest depth [m]: alpha <= H_hat / D_min = 4 (the plain)
  bottom:                  # bed z [m]: 0 offshore, 1:30 from x = 9 m to the plain at 0.4 m
    kind: piecewise_linear
    points: [[9.0, 0.0], [21.0, 0.4]]
    smooth_width: 0.2      # both kinks smoothed over +-0.2 m (METHOD.md §9.3)

fluid:
  - x: [0.0, 29.0]
    level: 0.38            # still level [m]; the plain above it is dry
    # rows: still (the still columns' rows, stretched to the wave's surface), as the wet-plain
    # version of this case was measured with
    wave: {kind: solitary, height: 0.05, x0: 5.5, rows: still}

scheme: proposed

free_surface: {pressure: half_particle, scan: true}   # as cases/still_beach.yaml

stabilisation:
  gamma: 0.0               # as cases/still_beach.yaml
  ops: {enabled: true}
  ds: {enabled: true, walls: plane}   # DS keeps particles off the bed line: no DS bed friction
  xsph: {enabled: true}    # on the stored velocity, walls: none (as the run-up cases)

time:
  end: 14.0                # [s]
  dt_max: 1.0e-3           # [s]

output:
  interval: 0.25           # [s]
  gauge_interval: 0.02     # [s]
  shoreline: {landward: +x}   # the run-up gauge: columns shoreline_x, shoreline_z
  fields: [position, velocity, pressure, kind, id, volume, free_surface]
  gauges:
    - {name: G1, x: 3.0}       # offshore, 0.38 m deep
    - {name: G2, x: 12.0}      # on the slope, 0.28 m
    - {name: G3, x: 18.0}      # 0.08 m
    - {name: G4, x: 21.5}      # the plain's edge, dry
    - {name: G5, x: 24.0}      # on the plain, dry
    - {name: G6, x: 28.0}      # 1 m before the wall, dry

quick:
  resolution: {dx: 0.05}
  time: {end: 0.05}
