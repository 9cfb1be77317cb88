"""The stabilised projection ISPH method (METHOD.md §5-7), one module per phase of the step.

=====================  =======================================================================
``step``               ``ISPH.step``: the phases in the order of METHOD.md §5
``schemes``            ``proposed`` / ``conventional``: which operators the step uses (§2.6)
``shifting``           optimised particle shifting, OPS (§7.1)
``stabilisation``      dynamic stabilisation DS (§7.2) and XSPH (§7.3)
=====================  =======================================================================
"""
