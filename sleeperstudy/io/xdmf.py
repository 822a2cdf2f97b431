"""A time series of meshes (io/frame_views.py) as one HDF5 file and one XDMF file per view.

The HDF5 file holds the arrays, binary and uncompressed (``/<nnnnn>/<view>/<array>``); each
XDMF file (XML, written with ElementTree) holds only their names, shapes and meaning: a temporal
collection of one uniform grid per frame. ParaView opens a ``.xdmf`` (its XDMF Reader) as one
source and reads the arrays straight from the HDF5 file, so a frame costs one binary write and
nothing is parsed as text. One file per view, as DEM codes write spheres, contacts and walls,
so each view is its own source with its own colouring.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import h5py
import numpy as np

from .frame_views import LINE, QUAD, TRIANGLE, VERTEX

TIME_BUMP = 1e-6  # [s] between frames of one instant (below a DEM time step, visible in ParaView)
_TOPOLOGY = {VERTEX: "Polyvertex", LINE: "Polyline", TRIANGLE: "Triangle", QUAD: "Quadrilateral"}


def _number_type(a: np.ndarray) -> tuple[str, int]:
    if a.dtype.kind == "f":
        return "Float", a.dtype.itemsize
    if a.dtype.kind == "u":
        return "UInt" if a.dtype.itemsize > 1 else "UChar", a.dtype.itemsize
    return ("Int" if a.dtype.itemsize > 1 else "Char"), a.dtype.itemsize


def _data_item(parent: ET.Element, h5_name: str, path: str, a: np.ndarray) -> None:
    number, precision = _number_type(a)
    item = ET.SubElement(parent, "DataItem", Dimensions=" ".join(str(n) for n in a.shape), NumberType=number,
                         Precision=str(precision), Format="HDF")  # fmt: skip
    item.text = f"{h5_name}:{path}"


def _attribute_type(a: np.ndarray) -> str:
    if a.ndim == 1:
        return "Scalar"
    return "Vector" if a.shape[1] == 3 else "Matrix"


def _write_grid(series: ET.Element, h5: h5py.File, h5_name: str, prefix: str, time: float, label: str,
                view: dict) -> None:  # fmt: skip
    group = h5.create_group(prefix)

    def store(key: str, a: np.ndarray) -> str:
        group.create_dataset(key, data=a)
        return f"{prefix}/{key}"

    grid = ET.SubElement(series, "Grid", Name=label, GridType="Uniform")
    ET.SubElement(grid, "Time", Value=repr(float(time)))
    cells = np.ascontiguousarray(view["cells"], dtype=np.int32)
    topo = ET.SubElement(grid, "Topology", TopologyType=_TOPOLOGY[view["cell_type"]],
                         NumberOfElements=str(cells.shape[0]), NodesPerElement=str(cells.shape[1]))  # fmt: skip
    _data_item(topo, h5_name, store("cells", cells), cells)
    geometry = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
    points = np.ascontiguousarray(view["points"], dtype=np.float64)
    _data_item(geometry, h5_name, store("points", points), points)
    for center, arrays in (("Node", view["point_data"]), ("Cell", view["cell_data"])):
        for key, values in arrays.items():
            a = np.ascontiguousarray(values)
            attr = ET.SubElement(grid, "Attribute", Name=key, AttributeType=_attribute_type(a), Center=center)
            _data_item(attr, h5_name, store(key, a), a)


def write_series(h5_path: Path, frames: Iterable[tuple[float, str, dict[str, dict]]]) -> dict[str, Path]:
    """``frames``: (time [s], label, {view name: view}) in time order, written one at a time.
    Writes ``h5_path`` and ``<stem>_<view>.xdmf`` beside it; returns {view name: xdmf path}.

    A view with no cells in a frame is left out of that frame (the rained bed has no contacts):
    the XDMF readers fail on empty arrays. The readers also merge equal times, so a frame at the
    instant of the one before (a trimming, which takes no time) is shown :data:`TIME_BUMP` later.
    """
    h5_path = Path(h5_path)
    roots: dict[str, ET.Element] = {}
    series: dict[str, ET.Element] = {}
    with h5py.File(h5_path, "w") as h5:
        shown = -np.inf
        for n, (time, label, views) in enumerate(frames):
            shown = max(float(time), shown + TIME_BUMP)
            for name, view in views.items():
                if name not in series:
                    roots[name] = ET.Element("Xdmf", Version="3.0")
                    series[name] = ET.SubElement(ET.SubElement(roots[name], "Domain"), "Grid", Name=name,
                                                 GridType="Collection", CollectionType="Temporal")  # fmt: skip
                if len(view["cells"]):
                    _write_grid(series[name], h5, h5_path.name, f"/{n:05d}/{name}", shown, label, view)
    paths = {}
    for name, root in roots.items():
        paths[name] = h5_path.with_name(f"{h5_path.stem}_{name}.xdmf")
        ET.indent(root)
        with open(paths[name], "wb") as f:
            f.write(b'<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n')
            ET.ElementTree(root).write(f, encoding="utf-8", xml_declaration=False)
    return paths
