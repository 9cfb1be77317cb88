"""Input and output of a run: frames, gauges and probes, quick-look plots.

=====================  =======================================================================
``frames``             particle frames (HDF5), the XDMF index for ParaView, the gauge CSV
``diagnostics``        hydrostatic error (seed eq. 27), water levels, probes (METHOD.md §9.3)
``plot``               ``python -m sph2mpi.io.plot RUN``: pressure field and gauge pictures
=====================  =======================================================================
"""
