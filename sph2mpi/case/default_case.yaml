# sph2mpi default case: every key, what it means, its unit and its allowed values.
#
# A case file holds only the keys it changes; it is merged over this file:
#   * maps merge key by key and the case file wins; unknown keys are errors;
#   * lists (fluid, output.fields, output.gauges) replace the default list;
#   * a map whose `kind` changes (transform, transform.bottom) replaces the default map as a whole,
#     because its parameters belong to the kind;
#   * solver options are merged option by option.
# A case may also hold a `quick:` block: case keys (same rules) for a coarse, short variant, merged over
# the case by `python -m sph2mpi CASE.yaml --quick` (the test suite runs every shipped case that way).
# Units: SI. Lengths are metres in REAL space unless stated; times are simulated seconds unless stated.
# Numbers: integers are accepted where a real number is expected; 1e-6 and 1.0e-6 are both numbers.

# Name of the case; replaces "{name}" in output.directory. Letters, digits, '_', '.', '+', '-'.
name: case

domain:                    # the tank: two vertical side walls and their height
  x_min: 0.0               # real x [m] of the left side wall (its dummy columns sit outside, x < x_min)
  x_max: 0.5               # real x [m] of the right side wall; > x_min
  # Real height [m] up to which the side-wall dummy columns extend (METHOD.md §6.1);
  # must be above every fluid level.
  z_top: 0.5
  # The wall dummies' velocity in the divergence of the PPE source (METHOD.md §5 steps 6-7):
  #   copy         the Shepard copy of the fluid's predicted velocity v* (zero gradient, METHOD.md
  #                note A): the divergence does not see the wall, which stays impermeable only
  #                through the pressure's Neumann rows, DS and the reflection safety net. Fluid next
  #                to a wall creeps into it (5 mm/s at the upwave wall of
  #                cases/sigma_solitary_wave.yaml, held at 0.8 dx by DS), and a long wave loses
  #                height over a sloping bed: uniform particles, dx = 2 cm, crest 0.0376 m at x = 5 m
  #                against 0.0455 m in the 5 mm reference (measured).
  #   impermeable  the same copy with the wall-normal component of the flow v^N mirrored (the
  #                normal of the analysis wall: u_hat at the side walls, w_hat = s u + alpha w at the
  #                bed, both in the corners). The increment v* - v^N (gravity, viscosity) is still
  #                copied, so a still tank is unchanged (note A's spurious divergence came from
  #                mirroring gravity). The same wave: crest 0.0436 m (measured; README, "Walls").
  #                Not yet the default: the dam-break validations were measured with copy.
  wall_source: copy

resolution:                # particle spacing, kernel and wall layers
  # Particle spacing [m] in ANALYSIS space (METHOD.md §4.1), > 0. The real vertical spacing is dx/alpha.
  dx: 0.01
  # Smoothing kernel: wendland_c2 (h = 1.5 dx, support 2h) or quintic_spline (h = dx, support 3h).
  kernel: wendland_c2
  # Smoothing length in units of dx (h = h_ratio dx), > 0; null = the kernel's own ratio.
  h_ratio: null
  # Layers of dummy particles behind every wall (METHOD.md §6.1), integer >= 1;
  # null = ceil(support radius / dx), i.e. 3 for wendland_c2 at its own h.
  wall_layers: null

transform:                 # vertical coordinate transform and bed
  # Vertical coordinate transform z_hat = alpha(x) z + beta(x) (METHOD.md §3.5, §8). Its parameters
  # sit directly under `transform:`, e.g.  transform: {kind: ellipsoidal, alpha: 2.5}
  #   identity                   alpha = 1, beta = 0; no parameters
  #   ellipsoidal                constant alpha: `alpha` (> 0), or `H_hat` and `H` [m] (alpha = H_hat/H)
  #   bottom_fitted              alpha = 1, beta = -h(x); uses `bottom`
  #   bottom_fitted_ellipsoidal  constant alpha, beta = -alpha h(x): `alpha` (or H_hat, H); uses `bottom`
  #   sigma                      bed -> z_hat = 0, still level -> z_hat = H_hat: `eta0` [m] (still level),
  #                              `H_hat` [m] (> 0), `D_min` [m] (> 0: the map's smallest depth; a C2
  #                              blend from eta0 - h at 1.5 D_min to D_min at D_min/2 and over dry land,
  #                              so alpha <= H_hat/D_min and a shore can be wetted); uses `bottom`
  kind: identity
  # Bed profile h(x) [m, real z] (METHOD.md §3.5, eq. 28). identity and ellipsoidal have a flat bed at
  # z = 0 and accept only this default. Kinds and their parameters:
  #   flat              z0: bed elevation [m]
  #   cosine            R: amplitude [m], Lx: wavelength [m] (> 0); h = R cos(2 pi x / Lx)
  #   piecewise_linear  points: [[x, h], ...] [m] (>= 2, x increasing), smooth_width: half-width [m]
  #                     (> 0) of the C2 smoothing of every kink
  #   tabulated         x: [...] [m] (>= 4, increasing), h: [...] [m]; natural cubic spline
  bottom:
    kind: flat             # flat, cosine, piecewise_linear or tabulated (parameters above)
    z0: 0.0                # bed elevation [m] of the flat bed

# Water at rest at t = 0: at least one region. Each fills from the bed h(x) up to `level` for
# x0 <= x <= x1; regions must not overlap in x.
fluid:
  - x: [0.0, 0.5]          # [x0, x1], real [m]: x0 < x1, inside [domain.x_min, domain.x_max]
    level: 0.25            # real z [m] of the still free surface: above the bed somewhere, below domain.z_top
    velocity: [0.0, 0.0]   # initial real velocity (u, w) [m/s]

physics:                   # material constants (METHOD.md §9: water)
  rho: 1000.0              # reference density rho0 [kg/m^3], > 0
  nu: 1.0e-6               # kinematic viscosity [m^2/s], >= 0
  gravity: 9.81            # gravitational acceleration g [m/s^2], >= 0, pointing to -z

# Operator set (METHOD.md §2.6, seed Table 1):
#   proposed      SPH(2) second derivatives, first-order pressure gradient (eq. 10)
#   conventional  Espanol-Revenga second derivatives (eq. 22), sum-form pressure gradient (eq. 8)
scheme: proposed

# Where the corrected operators (eq. 10 and SPH(2)) take their Taylor moments:
#   analysis  the seed's: moments of analysis-space displacements, then the chain rule (METHOD.md §3);
#             exact for polynomials of (x, z_hat)
#   real      moments of the real displacements mapped by the transform linearised at particle i,
#             (x_ij, s_i x_ij + alpha_i z_ij); the kernel stays in analysis space. Exact for polynomials of
#             the real (x, z), e.g. the hydrostatic pressure over any bed, and as well conditioned as "analysis".
#             The same operator as "analysis" when alpha is constant and beta = 0 (ellipsoidal particles).
#             Over the cosine bed (R = 5 cm, t = 1 s) offset-free pressure error 3.1e-5 and |v| 1.0e-5 m/s,
#             against 1.2e-2 and 1.6e-2 m/s with "analysis" (both with free_surface.scan; bench/paper_hydrostatics.py).
moments: real

# What a particle keeps when alpha varies along x (sigma, METHOD.md §8 item 2; for a constant alpha both
# are the same):
#   constant         its mass m = rho0 V_hat / alpha(x) at t = 0 (Lagrangian, METHOD.md §8 (b)); its analysis
#                    volume follows V_hat = alpha(x) m / rho0 as it moves. Mass is conserved exactly.
#   analysis_volume  its analysis volume V_hat (§8 (a)); its mass rho0 V_hat / alpha(x) changes as it moves.
#                    The fluid volume drifts: -2.3e-3 after 1 s in cases/sigma_solitary_wave.yaml (measured).
particle_mass: constant

# Free-surface detection by the analysis-space position divergence d = div_hat r_hat (METHOD.md §6.2):
# interior ~2.0, top row ~1.24, second row ~1.82.
free_surface:
  threshold: 1.7           # d < threshold -> free-surface particle (p = 0, Dirichlet); in (0, 2)
  splash: 0.4              # d < splash -> splash particle (p = 0, no SPH(2), L = I); in [0, threshold)
  min_neighbors: 8         # fewer neighbours than this -> splash particle; integer >= 0
  # Confirm each candidate (d < threshold) by a scan in real space: it stays a free-surface particle
  # only if no fluid neighbour lies within 45 degrees of its outward normal (Marrone et al. 2010,
  # wall dummies not scanned; operators.surface_scan). For still water over sloping beds: there the
  # analysis surface is tilted and the second row's d drops to 1.58 (cosine bed, R = 8 cm); without
  # the scan it is flagged, gets p = 0 and drives a spurious current (1.6e-2 m/s at t = 1 s, measured;
  # cases/hydrostatic_cosine_bottom.yaml turns it on). Off by default: in a dam break (Lobovsky,
  # dx = 1 cm, t = 0.7 s) it un-flagged surface particles of the broken front and the fluid pressure
  # reached -3.1 / +8.0 kPa, against -0.39 / +1.5 kPa without it (measured).
  scan: false
  # Dirichlet value of the free-surface particles (not splash particles, which keep p = 0):
  #   zero       p = 0 (the seed's condition); the pressure surface then lies half a real cell,
  #              dx / (2 alpha), below the water surface
  #   half_cell  p = rho g dx / (2 alpha(x)), the hydrostatic pressure at the top particle's depth.
  #              Needed when alpha varies along x (sigma): with zero the pressure surface tilts with
  #              1/alpha and drives a current (cases/sigma_lake_at_rest.yaml: 0.023 m/s after 1 s).
  #   half_particle  p = rho g V / (2 dx), V = V_hat / alpha(x) the particle's real volume: half its
  #              own real height; the same on a full lattice, the top particle's depth also in the
  #              one- and two-row columns of a shore; under constant particle mass a surface particle
  #              keeps the value of the cell it started in (cases/sigma_inundation.yaml uses it)
  pressure: zero

# Stabilisation: every item is OFF unless the case asks for it (model only what the scene requires).
stabilisation:
  # Density-relaxation coefficient of the PPE source gamma rho0 (1 - n/n0) / dt^2 (METHOD.md §5 step 8,
  # §5.1), applied only to particles without a free-surface neighbour; in [0, 1); 0 = off.
  gamma: 0.0
  ops:                     # optimized particle shifting in analysis space (METHOD.md §7.1)
    enabled: false         # true or false
    A: 2.0                 # diffusion coefficient, D = A h |v_hat| dt; > 0
    max_shift: 0.1         # limiter |delta r_hat| <= max_shift dx; in (0, 0.5] (units of dx)
    R: 0.2                 # tensile-correction amplitude; >= 0
    n: 4                   # tensile-correction exponent; integer >= 1
    # carry the velocity to the shifted position, v += (dr_hat . grad_hat) v (METHOD.md §7.1);
    # true or false
    velocity_correction: false
  ds:                      # dynamic stabilisation, pairwise repulsion (METHOD.md §7.2)
    enabled: false         # true or false
    d_ds: 0.8              # minimum pair distance restored; in (0, 1) (units of dx)
  xsph:                    # XSPH velocity smoothing (METHOD.md §7.3)
    enabled: false         # true or false
    epsilon: 0.05          # XSPH coefficient; in [0, 0.5]
    target: velocity       # velocity: the smoothed velocity is stored (and advects the particles);
                           # advection: only the particles move with it (METHOD.md's choice), which
                           # leaves a projection mode below the free surface undamped (grows 0.24 %
                           # per step in a still tank, blow-up near t = 5 s); velocity | advection
    walls: none            # none: smooth over fluid neighbours only; mirror: wall dummies take the
                           # mirrored (no-slip) velocity, which in a dam break acts as a bed friction of
                           # ~3 % of the bottom row's speed per step (its front slowed, measured); none | mirror

# Time stepping (METHOD.md §5.1): dt = min of the four bounds below.
time:
  end: 1.0                 # end time [s]; >= 0
  cfl: 0.1                 # C_CFL in dt <= C_CFL dx / max|v_hat|; in (0, 1]
  viscous: 0.125           # coefficient of dx^2 / (nu max(alpha^2 + s^2)); in (0, 1]
  gravity_wave: 0.25       # coefficient of sqrt(h / (alpha_max g)); in (0, 1]
  dt_max: 5.0e-4           # largest dt [s]; > 0 (5e-4 s suits dx = 1 cm; scale it with dx)
  fixed_dt: false          # true: dt = dt_max every step (hydrostatic tests); false: adaptive

output:                    # frames, gauges, progress lines
  directory: runs/{name}   # output directory (relative to the working directory); "{name}" -> case name
  interval: 0.1            # simulated time between frames [s]; > 0
  # Particle fields written in every frame, any of: position, velocity, pressure, kind, id, volume,
  # free_surface, analysis_position (each at most once).
  fields: [position, velocity, pressure, kind, id]
  # Water-level gauges, e.g. [{name: centre, x: 0.25}]: name unique (letters, digits, '_', '.', '+',
  # '-'), x real [m] strictly between domain.x_min and domain.x_max.
  gauges: []
  # Pressure probes, e.g. [{name: P1, x: 1.61, z: 0.003}]: Shepard kernel interpolation of the fluid
  # pressure at the real point (x, z) (a wall sensor: x on the wall); nan where less than 10 % of a
  # full support holds fluid. Written beside the gauges (same CSV and HDF5 group; names unique over both).
  probes: []
  gauge_interval: null     # simulated time between gauge/probe samples [s], > 0; null = every step
  # How a gauge reads the water level (sph2mpi.diagnostics.water_levels):
  #   highest  the highest fluid particle within dx of the gauge with >= 5 fluid neighbours, + dx / (2 alpha)
  #   column   the top of the particle column standing on the bed (a jet above it is not water)
  #   fill     a kernel wave probe: the highest point of the line x = x_gauge where the fluid kernel sum
  #            reaches 1/2 (Lobovsky frames: RMSE lower than "highest" at every probe, 0.043 against 0.102 H at H1)
  #   volume   the fluid volume over the gauge as a depth (the fill ratio integrated over the vertical line):
  #            jets and spray count with their volume, not their height (what a resistive wave probe reads)
  gauge_estimator: highest
  progress_interval: 1.0   # wall-clock time between progress lines [s]; >= 0 (0 = every step)


# MPI slabs along x (mpirun -n N): edges move so that every rank owns about the same number of
# fluid particles.
parallel:
  rebalance_every: 50      # steps between load-balance checks; integer >= 1
  max_imbalance: 0.1       # rebalance when max/mean - 1 of the fluid counts exceeds this; >= 0

# PETSc options of the pressure solve (METHOD.md §5.2), without the leading '-'. Nested maps are joined
# with '_' (pc: {hypre: {boomeramg: {strong_threshold: 0.5}}} -> pc_hypre_boomeramg_strong_threshold);
# names use lower-case letters, digits and '_'. Values become strings (true/false -> "true"/"false";
# null = a flag without value). Options on the command line override these.
solver:
  ksp_type: gmres          # Krylov method (the PPE matrix is non-symmetric)
  ksp_rtol: 1.0e-8         # relative residual tolerance
  ksp_max_it: 500          # iteration limit
  pc_type: hypre           # preconditioner package
  pc_hypre_type: boomeramg # algebraic multigrid (METHOD.md §5.2)
