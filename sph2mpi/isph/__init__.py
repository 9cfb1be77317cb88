"""The stabilised projection ISPH method (METHOD.md §5-7), one module per phase of the step.

=====================  =======================================================================
``step``               ``ISPH.step``: the phases in the order of METHOD.md §5; ghost refreshes
``time_step``          the CFL, viscous and gravity-wave bounds on dt (§5.1)
``schemes``            the stencil (§4.2); ``proposed`` / ``conventional`` operators (§2.6)
``free_surface``       surface and splash flags (§5 step 2, §6.2), the Dirichlet value
``boundaries``         wall dummies: Shepard copies, no-slip, the PPE source velocity (§5 3-8)
``predictor``          viscosity and gravity: ``v*`` (§5 steps 4-5, seed eq. 2)
``pressure``           the PPE rows as local CSR (§5 step 8, seed eqs. 3, 9)
``correction``         ``v = v* - dt/rho grad p`` (§5 steps 9-10, seed eq. 4)
``stabilisation``      dynamic stabilisation DS (§7.2) and XSPH (§7.3)
``advection``          positions in real space, the reflection safety net, volumes (§5 13-15)
``shifting``           optimised particle shifting, OPS (§7.1)
``checks``             the stability monitors that stop a run (§5 step 16)
=====================  =======================================================================
"""
