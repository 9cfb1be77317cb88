# Dam break over a triangular sill: the seed's Fig. 9 geometry (METHOD.md §9.3), conventional variant:
# bottom-fitted particles (alpha = 1), Espanol-Revenga second derivatives and the sum-form gradient.
# Closed channel 5.6 m; reservoir 0 <= x <= 2.39 m, 0.111 m deep, gate removed at t = 0; dry flat bed
# to the sill, which rises 0.065 m from x = 4.00 to its crest at 4.45 and falls to 4.90 m; a still
# pool 0.02 m deep (as METHOD.md reads the figure) from where the down-slope reaches 0.02 m to the
# right wall. Gauges G1 x = 5.575, G2 4.925, G3 3.935 m. The bed's slope jumps are smoothed over
# 3 dx (C2 quintic) so that h'' (in c0) exists. The measured series is not available to us (the
# Soares-Frazao 2007 data were not found): compare with the proposed variant
# (dambreak_triangular_sill.yaml) and the seed's Fig. 11 statements.
name: dambreak_triangular_sill_conventional

domain:
  x_min: 0.0
  x_max: 5.6
  z_top: 0.25

resolution:
  dx: 0.01                 # 560 columns, 11 rows in the reservoir, 2 in the pool: at 1.4 cm (one row)
                           # the pool blew up at t = 0.54 s (README)

transform:
  kind: bottom_fitted
  bottom:
    kind: piecewise_linear
    points: [[4.00, 0.0], [4.45, 0.065], [4.90, 0.0]]
    smooth_width: 0.03     # 3 dx

fluid:
  - x: [0.0, 2.39]
    level: 0.111
  - x: [4.45, 5.6]         # the pool: only columns whose bed lies below 0.02 m get particles
    level: 0.02

scheme: conventional

stabilisation:
  gamma: 0.01
  ops: {enabled: true}
  ds: {enabled: true}
  xsph: {enabled: true}

time:
  end: 40.0
  dt_max: 5.0e-4           # 5e-4 s per cm of dx

output:
  interval: 0.2
  gauge_interval: 0.02
  fields: [position, velocity, pressure, kind, id, free_surface]
  gauges:
    - {name: G1, x: 5.575}
    - {name: G2, x: 4.925}
    - {name: G3, x: 3.935}

quick:
  resolution: {dx: 0.04}
  transform: {kind: bottom_fitted,
              bottom: {kind: piecewise_linear, points: [[4.00, 0.0], [4.45, 0.065], [4.90, 0.0]],
                       smooth_width: 0.12}}
  time: {end: 0.02, dt_max: 1.0e-3}
  output: {interval: 0.01, gauge_interval: 0.005}
