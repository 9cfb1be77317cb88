"""Initial particles of a case: column-fitted fluid and wall dummies (METHOD.md §6), waves.

=====================  =======================================================================
``layout``             fluid columns and wall/dummy layers in analysis space (§6.1, §6.3)
``waves``              initial waves over a region: the solitary wave (Synolakis 1987)
=====================  =======================================================================
"""
