"""ParaView files written by hand (VTK XML, ASCII; no VTK dependency).

- spheres: ``.vtp`` PolyData, one vertex per sphere, point data ``radius`` [m] (and any
  extra per-sphere arrays); in ParaView use the *Glyph* filter, glyph type Sphere,
  scale array ``radius``, scale factor 2 (the glyph source has radius 0.5);
- sleeper surface: ``.vtp`` PolyData of the PFacet triangles over the node positions;
- series: ``.pvd`` collection with the physical time of each frame.

Reading a run's state (:func:`read_frames`) uses ``sleeperstudy.io.checkpoint`` when it
offers a reader, otherwise scans the checkpoint HDF5 for sphere and sleeper arrays.
"""

from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import quoteattr

import h5py
import numpy as np

from ..errors import ResultsError
from .checkpoint import load_checkpoint

_HEADER = '<?xml version="1.0"?>\n<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian">\n'


def _array(name: str, values: np.ndarray, components: int = 1, kind: str | None = None) -> str:
    values = np.asarray(values)
    if kind is None:
        kind = "Int64" if values.dtype.kind in "iu" else "Float64"
    fmt = "{:d}" if kind.startswith("Int") else "{:.9g}"
    body = " ".join(fmt.format(v) for v in values.ravel().tolist())
    return (
        f'<DataArray type="{kind}" Name={quoteattr(name)} NumberOfComponents="{components}" format="ascii">'
        f"{body}</DataArray>\n"
    )


def write_spheres_vtp(path: Path | str, pos: np.ndarray, radius: np.ndarray, point_data: dict | None = None) -> Path:
    """Spheres as vertices with a ``radius`` point array (plus ``point_data`` arrays, per sphere)."""
    pos = np.asarray(pos, dtype=float).reshape(-1, 3)
    n = len(pos)
    radius = np.asarray(radius, dtype=float).reshape(n)
    arrays = _array("radius", radius)
    for name, values in (point_data or {}).items():
        values = np.asarray(values)
        comps = 1 if values.ndim == 1 else values.shape[1]
        arrays += _array(name, values, comps)
    text = (
        _HEADER.format(kind="PolyData")
        + "<PolyData>\n"
        + f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">\n'
        + f'<PointData Scalars="radius">\n{arrays}</PointData>\n'
        + f"<Points>\n{_array('Points', pos, 3)}</Points>\n"
        + "<Verts>\n"
        + _array("connectivity", np.arange(n, dtype=np.int64))
        + _array("offsets", np.arange(1, n + 1, dtype=np.int64))
        + "</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n"
    )
    path = Path(path)
    path.write_text(text, encoding="ascii")
    return path


def write_surface_vtp(path: Path | str, points: np.ndarray, triangles: np.ndarray) -> Path:
    """A triangulated surface (the sleeper's PFacets) as PolyData polygons."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if tri.size and (tri.min() < 0 or tri.max() >= len(points)):
        raise ValueError(f"triangles index nodes 0..{len(points) - 1}, got {tri.min()}..{tri.max()}")
    text = (
        _HEADER.format(kind="PolyData")
        + "<PolyData>\n"
        + f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" '
        + f'NumberOfPolys="{len(tri)}">\n'
        + f"<Points>\n{_array('Points', points, 3)}</Points>\n"
        + "<Polys>\n"
        + _array("connectivity", tri.ravel())
        + _array("offsets", 3 * np.arange(1, len(tri) + 1, dtype=np.int64))
        + "</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n"
    )
    path = Path(path)
    path.write_text(text, encoding="ascii")
    return path


def write_pvd(path: Path | str, entries: list[tuple[float, str, int]]) -> Path:
    """A ``.pvd`` series: ``entries`` of (physical time [s], file relative to the .pvd, part)."""
    rows = "".join(
        f'<DataSet timestep="{t:.9g}" group="" part="{part}" file={quoteattr(str(f))}/>\n' for t, f, part in entries
    )
    text = _HEADER.format(kind="Collection") + f"<Collection>\n{rows}</Collection>\n</VTKFile>\n"
    path = Path(path)
    path.write_text(text, encoding="ascii")
    return path


# --- reading run states ----------------------------------------------------------------------


def _find(h5, want: str, ndim: int, cols: int | None = None, kind: str = "f", under: tuple[str, ...] = ()):
    """First dataset whose name ends with ``want`` (and whose path contains one of ``under``)."""
    found = []

    def visit(name, obj):
        if not isinstance(obj, h5py.Dataset) or obj.ndim != ndim or obj.dtype.kind not in kind:
            return
        if cols is not None and obj.shape[-1] != cols:
            return
        low = name.lower()
        leaf = low.rsplit("/", 1)[-1]
        if (leaf.startswith(want) or leaf.endswith(want)) and (not under or any(u in low for u in under)):
            found.append(name)

    h5.visititems(visit)
    return h5[sorted(found, key=len)[0]][()] if found else None


def read_state_h5(path: Path) -> dict:
    """Spheres, sleeper surface and clock of a checkpoint, by scanning the HDF5 for their arrays."""
    with h5py.File(path, "r") as h5:
        pos = _find(h5, "pos", 2, 3, under=("sphere",))
        radius = _find(h5, "radius", 1, under=("sphere",))
        nodes = _find(h5, "pos", 2, 3, under=("sleeper", "node"))
        tri = _find(h5, "facet", 2, 3, kind="iu") if nodes is not None else None
        if tri is None and nodes is not None:
            tri = _find(h5, "tri", 2, 3, kind="iu")
        clock = None
        for name in ("clock", "time", "t"):
            if name in h5.attrs:
                clock = float(np.ravel(h5.attrs[name])[0])
                break
            item = h5.get(name)
            if item is not None and hasattr(item, "shape"):
                clock = float(np.ravel(item[()])[0])
                break
    if pos is None or radius is None:
        raise ResultsError(f"{path}: no sphere positions/radii found")
    return {"pos": pos, "radius": radius, "nodes": nodes, "triangles": tri, "time": clock}


def _sleeper_from_extra(scene, extra: dict) -> tuple:
    """(node positions, triangles) from a checkpoint's extra groups, or (None, None).

    A group holding ``facets`` gives the triangles; node positions come from its ``nodes`` /
    ``node_pos`` array, else from the bodies its ``node_body`` / ``bodies`` indices name, else
    from the bodies that own no sphere (the sleeper nodes), in body order.
    """
    for group in (extra or {}).values():
        if not isinstance(group, dict) or "facets" not in group:
            continue
        tri = np.asarray(group["facets"], dtype=np.int64)
        for key in ("nodes", "node_pos", "pos"):
            if key in group and np.ndim(group[key]) == 2:
                return np.asarray(group[key], float), tri
        bodies = getattr(scene, "bodies", None)
        if bodies is None:
            return None, None
        for key in ("node_body", "node_bodies", "bodies", "body"):
            if key in group:
                return np.asarray(bodies.pos)[np.asarray(group[key], np.int64)], tri
        first = np.asarray(bodies.first_sphere)
        bare = np.flatnonzero(first[1:] == first[:-1])
        if len(bare) and tri.max(initial=-1) < len(bare):
            return np.asarray(bodies.pos)[bare], tri
    return None, None


def read_state(path: Path) -> dict:
    """A checkpoint as ``{pos, radius, nodes, triangles, time}``.

    Uses :func:`sleeperstudy.io.checkpoint.load_checkpoint` (``(scene, meta)``) when it can read
    the file, otherwise scans the HDF5 for sphere and sleeper arrays.
    """
    try:
        scene, meta = load_checkpoint(path)
    except Exception:  # noqa: BLE001 - not a sleeperstudy checkpoint: scan it instead
        scene = None
    if scene is not None:
        nodes, tri = _sleeper_from_extra(scene, meta.get("extra", {}))
        return {
            "pos": np.asarray(scene.spheres.pos),
            "radius": np.asarray(scene.spheres.radius),
            "nodes": nodes,
            "triangles": tri,
            "time": float(np.ravel(scene.clock)[0]),
        }
    return read_state_h5(path)


def run_chain(run_dir: Path) -> list[Path]:
    """The run folder and its upstream folders (from ``spec.json``), upstream first."""
    chain = [Path(run_dir)]
    while True:
        try:
            parent = json.loads((chain[0] / "spec.json").read_text()).get("parent")
        except (OSError, ValueError):
            break
        if not parent or not (chain[0].parent / parent).is_dir():
            break
        chain.insert(0, chain[0].parent / parent)
    return chain


def export_run(run_dir: Path | str, out: Path | str) -> dict:
    """Write one frame per checkpoint of the run and its upstream runs, plus ``series.pvd``."""
    run_dir, out = Path(run_dir), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    checkpoints = []
    for folder in run_chain(run_dir):
        checkpoints += sorted((folder / "snapshots").glob("*.h5")) if (folder / "snapshots").is_dir() else []
        if (folder / "checkpoint.h5").exists():
            checkpoints.append(folder / "checkpoint.h5")
    if not checkpoints:
        raise ResultsError(f"{run_dir}: no checkpoint.h5 in the run or its upstream runs")
    entries: list[tuple[float, str, int]] = []
    frames = []
    for i, ck in enumerate(checkpoints):
        state = read_state(ck)
        t = state["time"] if state["time"] is not None else float(i)
        name = f"spheres_{i:04d}.vtp"
        write_spheres_vtp(out / name, state["pos"], state["radius"])
        entries.append((t, name, 0))
        if state["nodes"] is not None and state["triangles"] is not None:
            sname = f"sleeper_{i:04d}.vtp"
            write_surface_vtp(out / sname, state["nodes"], state["triangles"])
            entries.append((t, sname, 1))
        frames.append({"checkpoint": str(ck), "time": t, "spheres": len(state["pos"])})
    pvd = write_pvd(out / "series.pvd", entries)
    return {"pvd": str(pvd), "frames": frames}
