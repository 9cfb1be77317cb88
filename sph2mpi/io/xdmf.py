"""The XDMF 3 index of a run, ``<name>.xdmf``: a temporal collection over its frame files.

Rewritten whole after each frame (:func:`sph2mpi.io.layout.replace_text`): always valid XML, and
it lists a frame only after the frame file is in place under its final name.

XDMF syntax restricted to what both ParaView readers (legacy Xdmf2 "XDMF Reader" and the "Xdmf3
Reader") accept: ``Grid CollectionType="Temporal"`` of ``Uniform`` grids, each with ``<Time>``,
``Polyvertex`` topology with an explicit connectivity (``/polyvertex`` in the frame file; the
Xdmf3 reader builds none, it would show points but no cells), ``GeometryType="XY"`` from
``/position`` (both readers pad z = 0), and one node-centred Attribute per other field: (N,)
Scalar, (N, 2) and (N, 3) Vector, (N, 9) Tensor, other (N, k) Matrix; higher ranks stay in HDF5.
Heavy data is referenced relative to the XDMF: ``frames/<name>_000123.h5:/position``.
"""

from xml.sax.saxutils import escape, quoteattr

from sph2mpi.io import layout

#: numpy dtype name -> (XDMF NumberType, Precision), understood by Xdmf2 and Xdmf3
NUMBER = {
    "int8": ("Char", 1), "uint8": ("UChar", 1),
    "int16": ("Int", 2), "int32": ("Int", 4), "int64": ("Int", 8),
    "uint16": ("UInt", 2), "uint32": ("UInt", 4), "uint64": ("UInt", 8),
    "float32": ("Float", 4), "float64": ("Float", 8),
}


def _item(href, d, name):
    ntype, prec = NUMBER[d.dtype.name]
    return (f'<DataItem Dimensions="{" ".join(map(str, d.shape))}" NumberType="{ntype}" '
            f'Precision="{prec}" Format="HDF">{escape(href)}:/{name}</DataItem>')


def grid(name, index, f):
    """The ``<Grid>`` text of frame ``index`` of run ``name``, its frame file open as ``f``."""
    href = layout.frame_path("", name, index)
    sets = {k: d for k, d in f.items() if hasattr(d, "shape")}       # datasets, not groups, types
    lines = [f'    <Grid Name="frame_{index:06d}" GridType="Uniform">',
             f'      <Time Value="{float(f.attrs["time"])!r}"/>',
             f'      <Topology TopologyType="Polyvertex" NumberOfElements="{len(sets["position"])}"'
             ' NodesPerElement="1">',
             f'        {_item(href, sets["polyvertex"], "polyvertex")}',
             '      </Topology>',
             '      <Geometry GeometryType="XY">',
             f'        {_item(href, sets["position"], "position")}',
             '      </Geometry>']
    for key in sorted(sets):               # name order: a resume rebuilds the same text
        shape = sets[key].shape
        if key in ("position", "polyvertex") or len(shape) > 2:
            continue
        kind = "Scalar" if len(shape) == 1 else {2: "Vector", 3: "Vector", 9: "Tensor"}.get(
            shape[1], "Matrix")
        lines += [f'      <Attribute Name={quoteattr(key)} AttributeType="{kind}" Center="Node">',
                  f'        {_item(href, sets[key], key)}',
                  '      </Attribute>']
    return "\n".join(lines + ['    </Grid>']) + "\n"


def write(path, name, grids):
    """Write the index of the frames ``grids`` (their :func:`grid` texts) to ``path`` at once."""
    text = ('<?xml version="1.0" encoding="utf-8"?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            f'   <Grid Name={quoteattr(name)} GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + '   </Grid>\n  </Domain>\n</Xdmf>\n')
    layout.replace_text(path, text)
