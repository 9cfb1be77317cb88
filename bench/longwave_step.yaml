# A long wave crosses a 10:1 step in depth (issue 19: where sigma should save). Still water
# d1 = 0.1 m deep for 0 <= x <= 3.8 m, a 1:4.4 slope up to a shelf d2 = 0.01 m deep from x = 4.2 m
# to the wall at x = 5.6 m. A solitary wave H = 2 mm (H/d1 = 0.02, about 35 depths long) starts with
# its crest at x = 2 m and moves shoreward (c1 = 1.0 m/s); at the step about half of it is
# reflected and the transmitted crest is about 1.5 H high (linear long-wave theory: R = 0.52,
# T = 1.52, Lamb 1932 §176), so the shelf carries a wave of a / d2 ~ 0.3 with c2 = 0.31 m/s.
# Uniform particles need dx <= d2 / 4 for four rows on the shelf, so 40 rows offshore; sigma keeps
# H_hat / dx rows in every column (here 6: 1.7 cm apart offshore, 1.7 mm on the shelf).
# Compared (bench/step_savings.py): the gauges against a 1D nonlinear shallow-water reference
# (bench/swe_reference.py) over [0, 4.5 s], before the shelf's wave steepens into a bore.
# A bench scene, not a validated case: at the shelf's edge every particle layout tried leaves its
# rows once the wave's flow onto the shelf passes about 0.06 m/s, and the largest speed there
# grows to 2-4 times the reference's (docs/validation.md, "A long wave over a 10:1 step").
name: longwave_step

domain:
  x_min: 0.0
  x_max: 5.6               # real x [m] of the side walls
  z_top: 0.15              # real height [m] of the side-wall dummy columns
  wall_source: impermeable # the dummies mirror the wall-normal flow in the PPE source

resolution:
  dx: 0.008                # analysis (= horizontal) spacing [m]

# Sigma particles: H_hat / dx = 6 rows in every column deeper than 1.5 D_min (the shelf is 1.67
# D_min): alpha = 0.48 offshore, 4.8 on the shelf, at most H_hat / D_min = 8 (the bound).
transform:
  kind: sigma
  eta0: 0.1                # still level [m] the map is fitted to
  H_hat: 0.048             # analysis height of the still water column [m]
  D_min: 0.006             # the map's smallest depth [m]
  bottom:                  # bed z [m]: 0 offshore, the step's slope from x = 3.8 to 4.2 m
    kind: piecewise_linear
    points: [[3.8, 0.0], [4.2, 0.09]]
    smooth_width: 0.15     # both kinks smoothed over +-15 cm (METHOD.md §9.3; +-5 cm: the edge
                           # left its rows 0.5 s sooner)

# Water crossing the slope changes alpha by up to 10x: particles split above 1.4 dx^2 of analysis
# volume and merge below 0.6 dx^2 (sph2mpi.isph.refinement; docs/case_defaults.md)
refinement: {enabled: true}

fluid:
  - x: [0.0, 5.6]
    level: 0.1             # still level d1 [m]
    wave: {kind: solitary, height: 0.002, x0: 2.0, direction: 1}   # H = 0.02 d1 [m]

scheme: proposed

# thin water on the shelf (cases/still_beach.yaml): the cone scan, half_particle
free_surface: {pressure: half_particle, scan: true}

stabilisation:
  gamma: 0.0
  ops: {enabled: true}
  # DS keeps particles off the bed line (no DS bed friction), its pair distance in the metric of
  # the columns' stretch (sigma only: the shelf's crest squeezes its columns to 0.77 dx)
  ds: {enabled: true, walls: plane, stretch: column}
  xsph: {enabled: true, target: advection}

time:
  end: 4.5                 # [s]: the transmitted crest is 0.6 m onto the shelf
  dt_max: 2.5e-3           # [s]

output:
  interval: 0.25           # [s]
  gauge_interval: 0.01     # [s]
  fields: [position, velocity, pressure, kind, id, volume, free_surface]
  gauges:
    - {name: G1, x: 3.0}   # offshore: the incident and the reflected wave
    - {name: G2, x: 3.8}   # the slope's toe
    - {name: G3, x: 4.5}   # on the shelf, 0.3 m from its edge
    - {name: G4, x: 4.8}   # on the shelf, 0.6 m from its edge

quick:
  resolution: {dx: 0.02}
  transform: {H_hat: 0.06, D_min: 0.008}
  time: {end: 0.05}
