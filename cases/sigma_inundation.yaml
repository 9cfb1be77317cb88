# Inundation of a long gentle slope by a dam-break flood, on sigma-coordinate particles (METHOD.md §8),
# run on 2 ranks: mpirun -n 2 python -m sph2mpi cases/sigma_inundation.yaml
# A reservoir 0.5 m deep (0 <= x <= 4 m, closed at x = 0) is released at t = 0 onto a dry bed that is
# flat to x = 5 m and then rises at 1:50 for 20 m to 0.4 m at the far wall (x = 25 m). The map's
# reference level eta0 = 0.6 m lies above any water the flood can reach, so D = eta0 - h > 0
# everywhere (no depth cap): alpha = H_hat / D grows from 1 over the flat bed to 3 at the top of
# the slope, i.e. the real vertical spacing shrinks from 2.5 cm to 0.83 cm where the flood thins out
# on the slope (20 rows in the reservoir, 3200 fluid particles). With H_hat = 0.3 (alpha 0.5 ... 1.5,
# 5 cm rows in the reservoir) front particles were thrown up to 1 m above the bed by t = 1.5 s; at
# H_hat = 0.6 a few (4-6 of 3200) still leave the front, with either free-surface pressure
# (measured, one process). Gauges read the water surface along the way.
name: sigma_inundation

domain:
  x_min: 0.0
  x_max: 25.0
  z_top: 0.8

resolution:
  dx: 0.025

transform:
  kind: sigma
  eta0: 0.6                # the map's reference level (above the water everywhere)
  H_hat: 0.6              # 24 rows of dx under eta0
  D_min: 0.1
  bottom:
    kind: piecewise_linear
    points: [[5.0, 0.0], [25.0, 0.4]]
    smooth_width: 0.1

fluid:
  - x: [0.0, 4.0]
    level: 0.5

scheme: proposed

# min_neighbors 16 (default 8): a fluid particle with fewer neighbours is a splash particle (p = 0,
# no SPH(2)). With 8 the run blew up at the broken front tip at t = 6.93 s (x = 18.9 m; also with
# time.cfl 0.05); with 16 it gets to t = 8.09 s, where the same happens at x = 19.7 m (measured,
# 2 ranks): a growing mode of the pressure projection at a clumped interior particle (README).
free_surface: {pressure: half_cell, min_neighbors: 16}

stabilisation:
  gamma: 0.01
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true}

time:
  end: 12.0
  dt_max: 1.0e-3

output:
  interval: 0.25
  gauge_interval: 0.02
  fields: [position, velocity, pressure, kind, id, free_surface]
  gauges:
    - {name: G1, x: 2.0}
    - {name: G2, x: 6.0}
    - {name: G3, x: 10.0}
    - {name: G4, x: 15.0}
    - {name: G5, x: 20.0}

quick:
  resolution: {dx: 0.05}
  time: {end: 0.05}
