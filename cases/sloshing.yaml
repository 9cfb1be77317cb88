# Linear sloshing (issue 22): the first mode of a 50 cm tank 25 cm deep, released at rest with the
# surface eta = 5 mm cos(pi x / 0.5 m) (a standing wave of wavelength 1 m, its crest at the left
# wall). Linear theory: period T = 2 pi / sqrt(g k tanh(k d)), k = pi / L: 0.8357 s (kd = 1.571);
# nu = 1e-6 m^2/s damps it by 0.32 % per period in laminar Stokes layers (bench/waves.py), so what
# the run loses beyond that is numerical. bench/waves.py measures the period and the amplitude lost
# per period from the fluid's centre of mass (mode 1 only: x_cm - L/2 = -2 L eta_1 / (pi^2 d)).
# Measured at dx = 1 cm (docs/waves.md): period +0.42 %, 1.8 % of the amplitude lost per period.
# Keys not set here take the default case's values (python -m sph2mpi --print-default-case).
name: sloshing

domain:
  x_min: 0.0
  x_max: 0.5
  z_top: 0.35              # side-wall dummies reach 10 cm above the still surface
  wall_source: impermeable # the PPE sees the walls' no-penetration (with copy the surface particle at
                           # a wall drifts off it: noise from t = 0.9 s at dx = 1 cm)

resolution:
  dx: 0.01                 # 50 x 25 fluid particles

transform:
  kind: identity

fluid:
  - x: [0.0, 0.5]
    level: 0.25            # still-water level [m]
    wave: {kind: standing, height: 0.005, wavelength: 1.0, x0: 0.0}   # amplitude, 2 L, crest at x = 0

scheme: proposed

free_surface:
  pressure: dynamic        # p = 0 on the water surface, not at the surface particles' centres half a
                           # particle below it: their pressure is their depth below the surface times
                           # |grad p| (sph2mpi.isph.free_surface; docs/waves.md)

stabilisation:             # the wave settings (docs/waves.md): OPS + DS + XSPH as in the still tanks, but
  gamma: 0.01              # XSPH without the wall mirror (a no-slip drag: 40 % of the sloshing amplitude
  ops: {enabled: true}     # lost per period at dx = 1 cm) and without its first-moment term at the
  ds: {enabled: true, d_ds: 0.7}   # surface (correction: linear), and impermeable walls in the PPE
                           # source; DS at 0.7 dx lets a large wave's crest columns close up (0.77 dx
                           # at H/d = 0.3); it never acts in this tank (the same run at 0.6 and 0.8)
  xsph: {enabled: true, walls: none, correction: linear}

time:
  end: 3.3428              # 4 linear periods
  fixed_dt: true
  dt_max: 5.0e-4

output:
  interval: 0.05
  gauge_interval: 0.005
  gauge_estimator: volume  # the water volume over the gauge line as a depth (a resistive probe)
  gauges:
    - {name: left, x: 0.01}
    - {name: centre, x: 0.25}
    - {name: right, x: 0.49}

quick:                     # python -m sph2mpi cases/sloshing.yaml --quick
  resolution: {dx: 0.025}
  time: {end: 0.2}
