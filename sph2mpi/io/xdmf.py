"""The XDMF 3 index of a run, ``<name>.xdmf``: a temporal collection over its frame files.

Rewritten whole after each frame, through ``<name>.xdmf.tmp`` and ``os.replace``: always valid
XML, and it lists a frame only after the frame file is in place under its final name.

XDMF syntax restricted to what both ParaView readers (legacy Xdmf2 "XDMF Reader" and the "Xdmf3
Reader") accept: ``Grid CollectionType="Temporal"`` of ``Uniform`` grids, each with ``<Time>``,
``Polyvertex`` topology with an explicit connectivity (``/polyvertex`` in the frame file; the
Xdmf3 reader builds none, it would show points but no cells), ``GeometryType="XY"`` from
``/position`` (both readers pad z = 0), and one node-centred Attribute per other field: (N,)
Scalar, (N, 2) and (N, 3) Vector, (N, 9) Tensor, other (N, k) Matrix; higher ranks stay in HDF5.
Heavy data is referenced relative to the XDMF: ``frames/<name>_000123.h5:/position``.
"""

import os
from xml.sax.saxutils import escape, quoteattr

import numpy as np

#: numpy dtype name -> (XDMF NumberType, Precision), understood by Xdmf2 and Xdmf3
NUMBER = {
    "int8": ("Char", 1), "uint8": ("UChar", 1),
    "int16": ("Int", 2), "int32": ("Int", 4), "int64": ("Int", 8),
    "uint16": ("UInt", 2), "uint32": ("UInt", 4), "uint64": ("UInt", 8),
    "float32": ("Float", 4), "float64": ("Float", 8),
}


def _item(href, shape, dtype, name):
    ntype, prec = NUMBER[np.dtype(dtype).name]
    return (f'<DataItem Dimensions="{" ".join(map(str, shape))}" NumberType="{ntype}" '
            f'Precision="{prec}" Format="HDF">{escape(href)}:/{name}</DataItem>')


def grid(index, time, href, datasets):
    """The ``<Grid>`` text of one frame.

    ``href``: the frame file relative to the XDMF; ``datasets``: ``{name: (shape, dtype)}`` of
    its datasets, with ``position`` (N, 2) and ``polyvertex`` (N,) among them.
    """
    n = datasets["position"][0][0]
    lines = [f'    <Grid Name="frame_{index:06d}" GridType="Uniform">',
             f'      <Time Value="{float(time)!r}"/>',
             f'      <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1">',
             f'        {_item(href, *datasets["polyvertex"], "polyvertex")}',
             '      </Topology>',
             '      <Geometry GeometryType="XY">',
             f'        {_item(href, *datasets["position"], "position")}',
             '      </Geometry>']
    for name in sorted(datasets):          # name order: a resume rebuilds the same text
        shape, dtype = datasets[name]
        if name in ("position", "polyvertex") or len(shape) > 2:
            continue
        kind = "Scalar" if len(shape) == 1 else {2: "Vector", 3: "Vector", 9: "Tensor"}.get(
            shape[1], "Matrix")
        lines += [f'      <Attribute Name={quoteattr(name)} AttributeType="{kind}" Center="Node">',
                  f'        {_item(href, shape, dtype, name)}',
                  '      </Attribute>']
    return "\n".join(lines + ['    </Grid>']) + "\n"


def write(path, name, grids):
    """Write the index of the frames ``grids`` (their :func:`grid` texts) to ``path`` at once."""
    text = ('<?xml version="1.0" encoding="utf-8"?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            f'   <Grid Name={quoteattr(name)} GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + '   </Grid>\n  </Domain>\n</Xdmf>\n')
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)
