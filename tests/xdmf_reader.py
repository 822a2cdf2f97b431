"""Read back what io/xdmf.py wrote the way an XDMF reader does: the XML names each array's file,
path, shape and type; h5py reads the array. For the export tests."""

import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

_TYPES = {("Float", "8"): np.float64, ("Int", "4"): np.int32, ("Int", "8"): np.int64, ("Char", "1"): np.int8}


def _array(item: ET.Element, folder: Path) -> np.ndarray:
    assert item.get("Format") == "HDF"
    file, path = item.text.strip().split(":", 1)
    with h5py.File(folder / file, "r") as h5:
        a = h5[path][()]
    assert a.shape == tuple(int(n) for n in item.get("Dimensions").split()), path
    assert a.dtype == _TYPES[(item.get("NumberType"), item.get("Precision"))], path
    return a


def read_xdmf_series(path: Path) -> list[dict]:
    """Per grid of the temporal collection: time, name, topology type, cells, points and every
    attribute by name (with its centre)."""
    path = Path(path)
    root = ET.parse(path).getroot()
    series = root.find("Domain/Grid")
    assert series.get("CollectionType") == "Temporal"
    out = []
    for grid in series.findall("Grid"):
        topo = grid.find("Topology")
        cells = _array(topo.find("DataItem"), path.parent)
        assert cells.shape == (int(topo.get("NumberOfElements")), int(topo.get("NodesPerElement")))
        out.append(dict(
            time=float(grid.find("Time").get("Value")),
            name=grid.get("Name"),
            topology=topo.get("TopologyType"),
            cells=cells,
            points=_array(grid.find("Geometry/DataItem"), path.parent),
            data={a.get("Name"): (_array(a.find("DataItem"), path.parent), a.get("Center"))
                  for a in grid.findall("Attribute")},
        ))  # fmt: skip
    return out
