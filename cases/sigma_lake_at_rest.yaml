# Lake at rest over a sloping bed, sigma-coordinate particles (METHOD.md §8): the well-balanced test.
# Still water at eta0 = 0.5 m; the bed is flat (0.5 m deep) for 0 <= x <= 1 m, rises at 1:20 to
# 0.4 m at x = 9 m (0.1 m deep) and stays flat to the wall at x = 10 m. The sigma map
# z_hat = H_hat (z - h) / D puts the bed at z_hat = 0 and the still surface at z_hat = H_hat in
# every column, so each column holds H_hat / dx = 10 particle rows whatever its depth: real
# vertical spacing 5 cm in the deep part, 1 cm on the shelf (alpha = 0.5 ... 2.5).
# Check after 10 s: max |v| < 1e-3 sqrt(g D_max) = 2.2 mm/s and the offset-free pressure error
# (METHOD.md §6.2) < 1 %.
name: sigma_lake_at_rest

domain:
  x_min: 0.0
  x_max: 10.0
  z_top: 0.65

resolution:
  dx: 0.025                # analysis spacing = horizontal spacing; H_hat / dx = 10 rows

transform:
  kind: sigma
  eta0: 0.5
  H_hat: 0.25
  D_min: 0.05
  bottom:
    kind: piecewise_linear
    points: [[1.0, 0.0], [9.0, 0.4]]
    smooth_width: 0.1

fluid:
  - x: [0.0, 10.0]
    level: 0.5

scheme: proposed

# p = rho g dx / (2 alpha) on the surface particles: with p = 0 the pressure surface would lie
# dx / (2 alpha(x)) below the water, 2.5 cm in the deep part and 0.5 cm on the shelf, and its
# tilt drives a current (0.023 m/s after 1 s, measured).
free_surface: {pressure: half_cell}

stabilisation:
  gamma: 0.01
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true, walls: mirror}

time:
  end: 10.0
  fixed_dt: true
  dt_max: 1.0e-3

output:
  interval: 0.5
  gauges:
    - {name: deep, x: 0.5}
    - {name: slope, x: 5.0}
    - {name: shelf, x: 9.5}

quick:
  resolution: {dx: 0.05}
  time: {end: 0.05}
