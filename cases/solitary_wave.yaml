# A solitary wave on constant depth (issue 22): H/d = 0.1 on d = 10 cm, crest at x = 1.5 m, moving
# towards +x down a 6 m tank; by t = 2.9 s it has travelled 30 depths. Theory (third order in H/d,
# Grimshaw 1971 / Fenton 1972, the initial condition, sph2mpi.scene.waves): celerity 1.039 m/s and
# a wave of permanent form. bench/waves.py measures the crest height and celerity along the way
# (the water depth a volume gauge reads at the crest); --set fluid[0].wave.height=0.03 runs H/d = 0.3.
# Keys not set here take the default case's values (python -m sph2mpi --print-default-case).
name: solitary_wave

domain:
  x_min: 0.0
  x_max: 6.0
  z_top: 0.2               # side-wall dummies reach 10 cm above the still surface
  wall_source: impermeable # the PPE sees the walls' no-penetration (docs/waves.md)

resolution:
  dx: 0.01                 # 10 particles per depth

transform:
  kind: identity

fluid:
  - x: [0.0, 6.0]
    level: 0.1             # still-water depth d [m]
    wave: {kind: solitary, height: 0.01, x0: 1.5,   # crest height H [m] above the level, crest x [m]
           theory: third_order}                   # Grimshaw / Fenton (sph2mpi.scene.waves)

scheme: proposed

free_surface:
  pressure: dynamic        # p = 0 on the water surface, not at the surface particles' centres half a
                           # particle below it: their pressure is their depth below the surface times
                           # |grad p| (sph2mpi.isph.free_surface; docs/waves.md)

stabilisation:             # the wave settings (docs/waves.md): OPS + DS + XSPH as in the still tanks, but
  gamma: 0.01              # XSPH without the wall mirror (a no-slip drag: 40 % of the sloshing amplitude
  ops: {enabled: true}     # lost per period at dx = 1 cm) and without its first-moment term at the
  ds: {enabled: true, d_ds: 0.7}   # surface (correction: linear), and impermeable walls in the PPE
                           # source; DS at 0.7 dx: under a crest of H/d = 0.3 the columns close up to
                           # 0.77 dx and DS at 0.8 dx pushed them apart (15 % of the height lost in 3 d)
  xsph: {enabled: true, walls: none, correction: linear}

time:
  end: 2.9                 # 30 depths at the celerity
  dt_max: 5.0e-4

output:
  interval: 0.1
  gauge_interval: 0.005
  gauge_estimator: fill    # the highest point where the kernel fill reaches 1/2
  gauges:
    - {name: x2, x: 2.0}
    - {name: x3, x: 3.0}
    - {name: x4, x: 4.0}
    - {name: x4.5, x: 4.5}

quick:                     # python -m sph2mpi cases/solitary_wave.yaml --quick
  resolution: {dx: 0.025}
  time: {end: 0.1}
