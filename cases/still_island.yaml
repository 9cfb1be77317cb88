# An emerged island at rest (issue 18): a basin 0.1 m deep with a Gaussian bump 0.15 m high in the
# middle (bed z = 0.15 exp(-((x - 1.5)/0.6)^2) [m], steepest slope 0.21), so two shorelines face
# each other across the dry top (x = 1.5 -+ 0.38 m), one on a rising and one on a falling bed.
# Same checks as cases/still_beach.yaml: max |v| <= 1e-3 sqrt(g d) = 1.0e-3 m/s to
# t = 20 sqrt(d/g) = 2.02 s, relative L2 pressure error <= 1e-3, both shorelines within dx.
name: still_island

domain:
  x_min: 0.0
  x_max: 3.0               # real x [m] of the side walls
  wall_source: impermeable # as the run-up cases: the dummies mirror the wall-normal flow
  z_top: 0.25              # real height [m] of the side-wall dummy columns

resolution:
  dx: 0.01                 # analysis spacing [m]: 10 rows in the basin

transform:
  kind: bottom_fitted      # uniform particles (alpha = 1) fitted to the bed
  bottom: {kind: gaussian, A: 0.15, x0: 1.5, w: 0.6}   # height [m], centre [m], width [m]

fluid:
  - x: [0.0, 3.0]
    level: 0.1             # still level eta0 [m]; the island's top stays dry

scheme: proposed
free_surface: {pressure: half_particle, scan: true}   # as cases/still_beach.yaml

stabilisation:
  gamma: 0.0               # as cases/still_beach.yaml
  ops: {enabled: true}
  ds: {enabled: true, walls: plane}   # DS keeps particles off the bed line: no DS bed friction
  xsph: {enabled: true}    # on the stored velocity, walls: none (as the run-up cases)

time:
  end: 2.02                # 20 sqrt(d/g) [s]
  fixed_dt: true
  dt_max: 5.0e-4           # [s]

output:
  interval: 0.2            # [s]
  fields: [position, velocity, pressure, kind, id, volume, free_surface]

quick:
  resolution: {dx: 0.02}
  time: {end: 0.2, dt_max: 1.0e-3}
