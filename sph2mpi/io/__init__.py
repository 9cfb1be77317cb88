"""Input and output of a run: frames, gauges and probes, quick-look plots.

=====================  =======================================================================
``frames``             run output: one HDF5 file per frame (write, read, resume a run)
``layout``             where a run's files are, and which run a path names
``xdmf``               the XDMF index over the frame files, for ParaView / VisIt
``gauges_csv``         the gauge series, ``<name>_gauges.csv``
``diagnostics``        hydrostatic error (seed eq. 27), water levels, probes (METHOD.md §9.3)
``plot``               ``python -m sph2mpi.io.plot RUN``: pressure field and gauge pictures
=====================  =======================================================================
"""
