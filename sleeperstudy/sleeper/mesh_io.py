"""Readers for Gmsh surface meshes: MEDIT ``.mesh`` and Gmsh ``.msh`` (ASCII 2.2 and 4.1).

Each returns ``(vertices (n, 3) [m], triangles (nt, 3), edges (ne, 2))`` with 0-based
indices into ``vertices``; merging, validation and topology happen in
:func:`sleeperstudy.sleeper.mesh.from_triangles`. Quadrangles are split into two triangles;
volume elements are ignored (their interior vertices are then reported as unused).
"""

from __future__ import annotations

import numpy as np

from .mesh import MeshError, SleeperMesh, from_triangles


def _tokens(path):
    with open(path) as fh:
        for line in fh:
            line = line.split("#", 1)[0]
            yield from line.split()


def read_medit(path):
    """MEDIT/INRIA ``.mesh`` (as written by Gmsh): Vertices, Triangles, Quadrilaterals, Edges."""
    tok = _tokens(path)
    verts = tris = None
    edges = []
    quads = []
    try:
        for t in tok:
            key = t.lower()
            if key == "meshversionformatted":
                next(tok)
            elif key == "dimension":
                dim = int(next(tok))
                if dim != 3:
                    raise MeshError(f"{path}: Dimension {dim}, need 3")
            elif key == "vertices":
                n = int(next(tok))
                verts = np.array([[float(next(tok)) for _ in range(4)] for _ in range(n)]).reshape(n, 4)[:, :3]
            elif key == "triangles":
                n = int(next(tok))
                tris = np.array([[int(next(tok)) for _ in range(4)] for _ in range(n)], np.int64).reshape(n, 4)[:, :3]
            elif key == "quadrilaterals":
                n = int(next(tok))
                quads = np.array([[int(next(tok)) for _ in range(5)] for _ in range(n)], np.int64).reshape(n, 5)[:, :4]
            elif key == "edges":
                n = int(next(tok))
                edges = np.array([[int(next(tok)) for _ in range(3)] for _ in range(n)], np.int64).reshape(n, 3)[:, :2]
            elif key in ("tetrahedra", "hexahedra", "corners", "ridges", "requiredvertices", "prisms"):
                n = int(next(tok))
                width = {"tetrahedra": 5, "hexahedra": 9, "prisms": 7}.get(key, 1)
                for _ in range(n * width):
                    next(tok)
            elif key == "end":
                break
    except (StopIteration, ValueError) as exc:
        raise MeshError(f"{path}: truncated or malformed MEDIT file ({exc})") from None
    if verts is None:
        raise MeshError(f"{path}: no Vertices section")
    tri = np.zeros((0, 3), np.int64) if tris is None else tris - 1
    if len(quads):
        q = np.asarray(quads) - 1
        tri = np.concatenate([tri, q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    if tri.size == 0:
        raise MeshError(f"{path}: no Triangles (a PFM shell needs a surface mesh)")
    ed = np.asarray(edges, np.int64).reshape(-1, 2) - 1 if len(edges) else np.zeros((0, 2), np.int64)
    return verts, tri, ed


def _msh_sections(path):
    sections = {}
    with open(path, "rb") as fh:
        raw = fh.read()
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise MeshError(f"{path}: binary .msh is not supported; export ASCII (Gmsh: Mesh.Binary = 0)") from None
    name = None
    buf: list[str] = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("$End"):
            sections[name] = buf
            name, buf = None, []
        elif s.startswith("$"):
            name, buf = s[1:], []
        elif name is not None:
            buf.append(s)
    return sections


# element type -> (number of nodes, kind)
_MSH_TYPES = {
    1: (2, "edge"),
    2: (3, "tri"),
    3: (4, "quad"),
    4: (4, "vol"),
    5: (8, "vol"),
    6: (6, "vol"),
    7: (5, "vol"),
    15: (1, "point"),
    8: (3, "edge2"),
    9: (6, "tri2"),
}


def read_msh(path):
    """Gmsh ``.msh`` ASCII 2.2 or 4.1: linear lines, triangles, quadrangles (others ignored)."""
    sec = _msh_sections(path)
    if "MeshFormat" not in sec:
        raise MeshError(f"{path}: no $MeshFormat section (not a Gmsh .msh file)")
    fmt = sec["MeshFormat"][0].split()
    version = float(fmt[0])
    if int(fmt[1]) != 0:
        raise MeshError(f"{path}: binary .msh is not supported; export ASCII")
    tags: list[int] = []
    coords: list[list[float]] = []
    elems: list[tuple[int, list[int]]] = []
    try:
        if version < 3:
            lines = sec["Nodes"]
            for ln in lines[1 : 1 + int(lines[0])]:
                p = ln.split()
                tags.append(int(p[0]))
                coords.append([float(p[1]), float(p[2]), float(p[3])])
            lines = sec["Elements"]
            for ln in lines[1 : 1 + int(lines[0])]:
                p = [int(x) for x in ln.split()]
                etype, ntag = p[1], p[2]
                elems.append((etype, p[3 + ntag :]))
        else:
            lines = sec["Nodes"]
            nblocks = int(lines[0].split()[0])
            k = 1
            for _ in range(nblocks):
                dim, ent, param, nin = (int(x) for x in lines[k].split())
                k += 1
                block_tags = [int(lines[k + i]) for i in range(nin)]
                k += nin
                for i in range(nin):
                    p = lines[k + i].split()
                    coords.append([float(p[0]), float(p[1]), float(p[2])])
                k += nin
                tags += block_tags
            lines = sec["Elements"]
            nblocks = int(lines[0].split()[0])
            k = 1
            for _ in range(nblocks):
                dim, ent, etype, nin = (int(x) for x in lines[k].split())
                k += 1
                for i in range(nin):
                    p = [int(x) for x in lines[k + i].split()]
                    elems.append((etype, p[1:]))
                k += nin
    except (KeyError, IndexError, ValueError) as exc:
        raise MeshError(f"{path}: truncated or malformed .msh {version} file ({exc!r})") from None
    index = {t: i for i, t in enumerate(tags)}
    tri, ed = [], []
    try:
        for etype, nodes in elems:
            kind = _MSH_TYPES.get(etype, (0, "other"))[1]
            ids = [index[t] for t in nodes]
            if kind == "tri":
                tri.append(ids[:3])
            elif kind == "quad":
                tri += [[ids[0], ids[1], ids[2]], [ids[0], ids[2], ids[3]]]
            elif kind == "edge":
                ed.append(ids[:2])
            elif kind in ("tri2", "edge2"):
                raise MeshError(f"{path}: second-order elements; mesh with order 1 (Gmsh: Mesh.ElementOrder = 1)")
    except KeyError as exc:
        raise MeshError(f"{path}: an element refers to an undefined node tag {exc}") from None
    if not tri:
        raise MeshError(f"{path}: no triangles (a PFM shell needs a surface mesh)")
    return (
        np.array(coords, float).reshape(-1, 3),
        np.array(tri, np.int64).reshape(-1, 3),
        np.array(ed, np.int64).reshape(-1, 2),
    )


def write_medit(path, vertices, triangles, edges=()):
    """MEDIT ``.mesh`` (1-based, reference 0), the format the thesis imported into Yade."""
    v = np.asarray(vertices, float).reshape(-1, 3)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    e = np.asarray(edges, np.int64).reshape(-1, 2)
    with open(path, "w") as fh:
        fh.write("MeshVersionFormatted 2\nDimension 3\n")
        fh.write(f"Vertices\n{len(v)}\n" + "".join(f"{float(a)!r} {float(b)!r} {float(c)!r} 0\n" for a, b, c in v))
        fh.write(f"Triangles\n{len(t)}\n" + "".join(f"{a + 1} {b + 1} {c + 1} 0\n" for a, b, c in t))
        if len(e):
            fh.write(f"Edges\n{len(e)}\n" + "".join(f"{a + 1} {b + 1} 0\n" for a, b in e))
        fh.write("End\n")


def write_msh22(path, vertices, triangles):
    """Gmsh ``.msh`` ASCII 2.2 with triangles only (node tags 1..n)."""
    v = np.asarray(vertices, float).reshape(-1, 3)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    with open(path, "w") as fh:
        fh.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n")
        fh.write(
            f"$Nodes\n{len(v)}\n"
            + "".join(f"{i + 1} {float(a)!r} {float(b)!r} {float(c)!r}\n" for i, (a, b, c) in enumerate(v))
        )
        fh.write("$EndNodes\n")
        fh.write(f"$Elements\n{len(t)}\n")
        fh.write("".join(f"{i + 1} 2 2 0 1 {a + 1} {b + 1} {c + 1}\n" for i, (a, b, c) in enumerate(t)))
        fh.write("$EndElements\n")


def read_mesh(path, radius: float = 0.006, tol: float | None = None, drop_unused: bool = False) -> SleeperMesh:
    """Import a Gmsh mesh: MEDIT ``.mesh`` or Gmsh ``.msh`` (ASCII 2.2 / 4.1), by extension."""
    p = str(path)
    if p.lower().endswith(".mesh"):
        v, tri, ed = read_medit(p)
    elif p.lower().endswith(".msh"):
        v, tri, ed = read_msh(p)
    else:
        raise MeshError(f"{p}: unknown mesh format (expected .mesh or .msh)")
    return from_triangles(v, tri, ed, radius=radius, tol=tol, drop_unused=drop_unused, where=p)
