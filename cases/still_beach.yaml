# Still water on a 1:19.85 beach (issue 18): a flat basin 0.1 m deep (x < 0.5 m) joined to a plane
# slope that rises 1 in 19.85 above the still level; the shoreline is at x = 0.5 + 19.85 * 0.1 =
# 2.485 m and the beach above it is dry. Nothing should move: the check (bench/shoreline.py,
# tests/test_shoreline.py) is max |v| <= 1e-3 sqrt(g d) = 1.0e-3 m/s to t = 20 sqrt(d/g) = 2.02 s,
# the relative L2 pressure error against rho g (eta0 - z) <= 1e-3, and the most landward wet
# particle moving less than dx. Try the maps with --set: transform.kind=bottom_fitted_ellipsoidal
# --set transform.alpha=2 (twice the rows), or transform.kind=sigma --set transform.eta0=0.1
# --set transform.H_hat=0.1 --set transform.D_min=0.025 (10 rows in every column deeper than
# 2.5 cm, fewer towards the shore).
name: still_beach

domain:
  x_min: 0.0
  x_max: 3.0               # real x [m] of the side walls
  wall_source: impermeable # as the run-up cases: the dummies mirror the wall-normal flow
  z_top: 0.25              # real height [m] of the side-wall dummy columns

resolution:
  dx: 0.01                 # analysis spacing [m]: 10 rows in the basin

transform:
  kind: bottom_fitted      # uniform particles (alpha = 1) fitted to the bed
  bottom:                  # bed z [m]: 0 for x <= 0.5, then rising 1 in 19.85 (0.12594 m at 3 m)
    kind: piecewise_linear
    points: [[0.5, 0.0], [3.0, 0.12594]]
    smooth_width: 0.03     # the toe's kink smoothed over +-3 cm (METHOD.md §9.3)

fluid:
  - x: [0.0, 3.0]
    level: 0.1             # still level eta0 [m]; columns whose bed is above it stay dry

scheme: proposed

# The shoreline's one- to three-row columns: the cone scan keeps the bottom row of a two-row
# column interior (without it div r flags it and its Dirichlet value is a third of its
# hydrostatic pressure); half_particle is the top particle's depth in those thin columns.
free_surface: {pressure: half_particle, scan: true}

stabilisation:
  # gamma 0: the column-fitted layout's number density is off by up to 0.8 % where the row count
  # changes along the slope, and the density term turns that into a 1.3 mm/s flow at 0.1 s
  # (docs/validation.md#the-still-shoreline).
  gamma: 0.0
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
  transform: {bottom: {smooth_width: 0.06}}
  time: {end: 0.2, dt_max: 1.0e-3}
