# A dam-break flood over dry land (issue 18, part 3): a reservoir 4 m long and 0.5 m deep (x < 4 m,
# held by nothing at t = 0) released over a flat dry bed that rises at 1:50 from x = 5 m to the wall
# at x = 25 m (0.4 m high). The flood front runs up the dry slope, stops, and falls back; the
# water wets land that was dry at t = 0 everywhere it goes. Uniform particles (bottom_fitted,
# alpha = 1); the sigma variant (the first version of cases/sigma_inundation.yaml: --set
# transform.kind=sigma --set transform.eta0=0.6 --set transform.H_hat=0.6 --set
# transform.D_min=0.15, alpha 1 in the reservoir to 4 at the top of the slope) carries the
# reservoir's particles to where alpha is 2-4, which needs particle splitting (issue 19).
name: flood_dry_slope

domain:
  x_min: 0.0
  x_max: 25.0              # real x [m] of the side walls
  z_top: 0.8               # real height [m] of the side-wall dummy columns

resolution:
  dx: 0.025                # analysis spacing [m]: 20 rows in the reservoir

transform:
  kind: bottom_fitted
  bottom:                  # bed z [m]: 0 for x <= 5 m, then rising 1 in 50 to 0.4 m at 25 m
    kind: piecewise_linear
    points: [[5.0, 0.0], [25.0, 0.4]]
    smooth_width: 0.1

fluid:
  - x: [0.0, 4.0]
    level: 0.5             # reservoir surface [m]; everything beyond x = 4 m is dry

scheme: proposed
free_surface: {pressure: half_particle, scan: true}   # thin water (cases/still_beach.yaml)

stabilisation:
  gamma: 0.0               # as cases/still_beach.yaml
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true}    # on the stored velocity, walls: none

time:
  end: 12.0                # [s]
  dt_max: 1.0e-3           # [s]; the CFL bound sets dt in the flood

output:
  interval: 0.25           # [s]
  gauge_interval: 0.02     # [s]
  fields: [position, velocity, pressure, kind, id, volume, free_surface]
  shoreline: {landward: +x}   # the flood front: columns shoreline_x, shoreline_z
  gauges:
    - {name: G1, x: 2.0}   # in the reservoir
    - {name: G2, x: 6.0}   # the foot of the slope
    - {name: G3, x: 10.0}
    - {name: G4, x: 15.0}
    - {name: G5, x: 20.0}

quick:
  resolution: {dx: 0.05}
  time: {end: 0.05}
