# A thin film at rest (issue 18): water 2 particle rows deep (2 cm at dx = 1 cm) over a flat bed
# between two side walls. Checks (bench/shoreline.py, tests/test_shoreline.py): max |v| <=
# 1e-3 sqrt(g h_film) to t = 20 sqrt(h_film/g) and the bed row's pressure within 5 % of
# hydrostatic. Other depths: --set fluid[0].level=0.01 (one row) ... 0.04 (four); the film over a
# 1:19.85 slope: --set transform.bottom.kind=piecewise_linear --set
# "transform.bottom.points=[[0.0, 0.0], [1.0, 0.05038]]" --set transform.bottom.smooth_width=0.03
# (6.5 rows at the left wall thinning to 1.5 rows at the right wall at --set fluid[0].level=0.065).
name: thin_film

domain:
  x_min: 0.0
  x_max: 1.0               # real x [m] of the side walls
  wall_source: impermeable # as the run-up cases: the dummies mirror the wall-normal flow
  z_top: 0.1               # real height [m] of the side-wall dummy columns

resolution:
  dx: 0.01                 # analysis spacing [m]

transform:
  kind: bottom_fitted
  bottom: {kind: flat}     # bed at z = 0

fluid:
  - x: [0.0, 1.0]
    level: 0.02            # film surface [m]: two rows

scheme: proposed
free_surface: {pressure: half_particle, scan: true}   # as cases/still_beach.yaml

stabilisation:
  gamma: 0.0
  ops: {enabled: true}
  ds: {enabled: true, walls: plane}   # DS keeps particles off the bed line: no DS bed friction
  xsph: {enabled: true}    # on the stored velocity, walls: none (as the run-up cases)

time:
  end: 0.9                 # 20 sqrt(h_film/g) [s] for the 2 cm film
  fixed_dt: true
  dt_max: 5.0e-4           # [s]

output:
  interval: 0.1            # [s]

quick:
  time: {end: 0.1, dt_max: 1.0e-3}
