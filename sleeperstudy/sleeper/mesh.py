"""The PFM sleeper mesh: nodes, connections (beam links) and PFacets (docs/model.md sec. 4).

A mesh is generated from parameters (:func:`prism_mesh`, the thesis's timber sleeper and the
calibration cantilever) or imported from Gmsh (``mesh_io.read_mesh``: MEDIT ``.mesh`` as the
thesis did, and ``.msh`` ASCII versions 2.2 and 4.1). Imported vertices closer than a tolerance are
merged; degenerate triangles, edges shared by more than two triangles, bow-tie vertices and
vertices used by nothing raise :class:`MeshError` naming the offending items (never a silent
drop). Gmsh readers live in :mod:`sleeperstudy.sleeper.mesh_io`.

Mass (Yade's PFM rule, thesis sec. 3.3.2): each connection puts half its cylinder mass
``rho pi R^2 L / 2`` on each of its two nodes; nodes and PFacets carry none. Node inertia is
isotropic, ``(2/5) m R^2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config.models import Sleeper
from ..errors import SleeperstudyError

THESIS = Sleeper()  # prism_mesh's defaults: config/models.py's thesis sleeper


class MeshError(SleeperstudyError, ValueError):
    """A sleeper mesh that cannot be used; the message names the offending items."""


@dataclass(frozen=True)
class SleeperMesh:
    """Skeleton of a PFM shell.

    nodes  : (nn, 3) [m] node centres
    links  : (nl, 2) int64 node pairs of the connections (i < j), sorted
    facets : (nf, 3) int64 node triples of the PFacets, counter-clockwise seen from outside
    radius : [m] node, connection and PFacet radius R
    facet_links : (nf, 3) int64 link of edge k = (facets[f, k], facets[f, (k + 1) % 3])
    link_facets : (nl, 2) int64 the (at most two) facets on each link, -1 where none
    """

    nodes: np.ndarray
    links: np.ndarray
    facets: np.ndarray
    radius: float
    facet_links: np.ndarray = field(repr=False, default=None)
    link_facets: np.ndarray = field(repr=False, default=None)

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_links(self) -> int:
        return int(self.links.shape[0])

    @property
    def n_facets(self) -> int:
        return int(self.facets.shape[0])

    def link_lengths(self) -> np.ndarray:
        """(nl,) [m] connection lengths."""
        return np.linalg.norm(self.nodes[self.links[:, 1]] - self.nodes[self.links[:, 0]], axis=1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.nodes.min(axis=0), self.nodes.max(axis=0)


def _topology(nodes, links, facets, radius, where: str = "mesh") -> SleeperMesh:
    """Sorted links (triangle edges added), facet-link maps; validates manifoldness."""
    nodes = np.ascontiguousarray(nodes, float).reshape(-1, 3)
    facets = np.ascontiguousarray(facets, np.int64).reshape(-1, 3)
    links = np.ascontiguousarray(links, np.int64).reshape(-1, 2)
    nn = nodes.shape[0]
    if nn == 0:
        raise MeshError(f"{where}: no nodes")
    for name, arr in (("facet", facets), ("link", links)):
        if arr.size and (arr.min() < 0 or arr.max() >= nn):
            bad = np.flatnonzero((arr < 0).any(axis=1) | (arr >= nn).any(axis=1))
            raise MeshError(f"{where}: {name}s {bad[:10].tolist()} refer to nodes outside 0..{nn - 1}")
    # degenerate facets: repeated node or (near) zero area
    rep = (facets[:, 0] == facets[:, 1]) | (facets[:, 1] == facets[:, 2]) | (facets[:, 0] == facets[:, 2])
    if rep.any():
        raise MeshError(f"{where}: degenerate triangles (a repeated vertex) {np.flatnonzero(rep)[:10].tolist()}")
    if facets.size:
        a, b, c = nodes[facets[:, 0]], nodes[facets[:, 1]], nodes[facets[:, 2]]
        area2 = np.linalg.norm(np.cross(b - a, c - a), axis=1)
        scale = max(float(np.ptp(nodes, axis=0).max()), 1e-300)
        flat = area2 < 1e-10 * scale * scale
        if flat.any():
            raise MeshError(f"{where}: degenerate triangles (zero area) {np.flatnonzero(flat)[:10].tolist()}")
    if (links[:, 0] == links[:, 1]).any():
        raise MeshError(f"{where}: zero-length connections {np.flatnonzero(links[:, 0] == links[:, 1])[:10].tolist()}")
    edges = np.concatenate([facets[:, [0, 1]], facets[:, [1, 2]], facets[:, [2, 0]], links]) if facets.size else links
    edges = np.sort(edges, axis=1)
    uniq = np.unique(edges, axis=0)
    key = {(int(i), int(j)): k for k, (i, j) in enumerate(uniq)}
    nl = uniq.shape[0]
    facet_links = np.zeros((facets.shape[0], 3), np.int64)
    link_facets = np.full((nl, 2), -1, np.int64)
    used = np.zeros(nl, np.int64)
    for f, (i, j, k) in enumerate(facets):
        for e, (p, q) in enumerate(((i, j), (j, k), (k, i))):
            lk = key[(min(p, q), max(p, q))]
            facet_links[f, e] = lk
            if used[lk] >= 2:
                others = link_facets[lk].tolist() + [f]
                raise MeshError(f"{where}: non-manifold edge {(int(p), int(q))} shared by facets {others}")
            link_facets[lk, used[lk]] = f
            used[lk] += 1
    dup = np.unique(np.sort(facets, axis=1), axis=0, return_counts=True)[1] if facets.size else np.zeros(0)
    if (dup > 1).any():
        raise MeshError(f"{where}: {int((dup > 1).sum())} duplicated triangles")
    # bow-tie vertices: the facets around a node must form one edge-connected fan
    if facets.size:
        for v in range(nn):
            around = np.flatnonzero((facets == v).any(axis=1))
            if around.size <= 1:
                continue
            seen = {int(around[0])}
            stack = [int(around[0])]
            while stack:
                f = stack.pop()
                for e in range(3):
                    lk = facet_links[f, e]
                    if v not in uniq[lk]:
                        continue
                    for g in link_facets[lk]:
                        if g >= 0 and g not in seen:
                            seen.add(int(g))
                            stack.append(int(g))
            if len(seen) != around.size:
                raise MeshError(
                    f"{where}: non-manifold vertex {v} (its facets form {around.size - len(seen) + 1}+ fans)"
                )
    lonely = np.setdiff1d(np.arange(nn), uniq.ravel())
    if lonely.size:
        raise MeshError(
            f"{where}: {lonely.size} vertices used by no triangle or edge (e.g. {lonely[:10].tolist()}); "
            "export the surface mesh only, or pass drop_unused=True"
        )
    return SleeperMesh(nodes.copy(), uniq, facets.copy(), float(radius), facet_links, link_facets)


def orient_outward(nodes: np.ndarray, facets: np.ndarray) -> np.ndarray:
    """Flip facets whose normal points towards the centroid of the node cloud (star-shaped shells).

    Used for generated prisms; imported meshes keep the file's orientation (Gmsh writes it
    consistently). Orientation only matters for the fallback normal of a contact whose sphere
    centre lies on the skeleton itself.
    """
    facets = facets.copy()
    c = nodes.mean(axis=0)
    a, b, d = nodes[facets[:, 0]], nodes[facets[:, 1]], nodes[facets[:, 2]]
    nrm = np.cross(b - a, d - a)
    flip = (((a + b + d) / 3.0 - c) * nrm).sum(axis=1) < 0
    facets[flip] = facets[flip][:, [0, 2, 1]]
    return facets


def prism_mesh(
    length: float = THESIS.length,
    width: float = THESIS.width,
    height: float = THESIS.height,
    stations: int = THESIS.stations,
    radius: float = THESIS.node_radius,
    centre=(0.0, 0.0, 0.0),
    symmetric: bool = True,
) -> SleeperMesh:
    """Shell of a prismatic sleeper along x: nodes only on the 4 long edges (thesis sec. 3.3.1).

    Node centres sit at the corners (+-width/2, +-height/2) about the axis, ``stations`` per
    edge, evenly spaced. Connections: 4 (stations - 1) edge segments, a ring of 4 per station,
    one diagonal per side panel, one per end face. PFacets: 2 per side panel, 2 per end face.
    The thesis sleeper (31 stations) has 124 nodes, 366 connections, 244 PFacets.
    ``symmetric``: panel diagonals mirror about the mid-length plane (the thesis mesh is
    symmetric about the centre plane), so a symmetric load gives a symmetric response.
    Node ids: ``4 k + c``, station k from x = -length/2, corner c counter-clockwise seen from
    +x starting at (-y, -z).
    """
    if stations < 2:
        raise MeshError(f"prism_mesh: stations = {stations}, need >= 2")
    if min(length, width, height, radius) <= 0:
        raise MeshError("prism_mesh: length, width, height and radius must be > 0")
    ns = int(stations)
    xs = np.linspace(-0.5 * length, 0.5 * length, ns)
    corners = np.array(
        [
            [-0.5 * width, -0.5 * height],
            [0.5 * width, -0.5 * height],
            [0.5 * width, 0.5 * height],
            [-0.5 * width, 0.5 * height],
        ]
    )
    nodes = np.zeros((4 * ns, 3))
    nodes[:, 0] = np.repeat(xs, 4)
    nodes[:, 1] = np.tile(corners[:, 0], ns)
    nodes[:, 2] = np.tile(corners[:, 1], ns)
    nodes += np.asarray(centre, float)
    links = []
    facets = []
    half = (ns - 1) / 2.0
    for k in range(ns):
        for c in range(4):
            a = 4 * k + c
            b = 4 * k + (c + 1) % 4
            links.append((a, b))  # ring
            if k + 1 < ns:
                links.append((a, a + 4))  # long edge
                a1, b1 = a + 4, b + 4
                if symmetric and k + 0.5 > half:
                    links.append((b, a1))
                    facets += [(a, b, a1), (b, b1, a1)]
                else:
                    links.append((a, b1))
                    facets += [(a, b, b1), (a, b1, a1)]
    for k in (0, ns - 1):  # end faces: one diagonal corner 0 - corner 2
        o = 4 * k
        links.append((o, o + 2))
        facets += [(o, o + 1, o + 2), (o, o + 2, o + 3)]
    facets = orient_outward(nodes, np.array(facets, np.int64))
    return _topology(nodes, np.sort(np.array(links, np.int64), axis=1), facets, radius, "prism_mesh")


def merge_vertices(vertices: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices closer than ``tol`` [m]; returns (unique vertices, old -> new index).

    Clusters are formed transitively (union-find over all pairs within tol); the merged
    position is the cluster's first vertex. Deterministic: new ids follow first occurrence.
    """
    v = np.ascontiguousarray(vertices, float).reshape(-1, 3)
    n = v.shape[0]
    parent = np.arange(n)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if n and tol > 0:
        cell = np.floor((v - v.min(axis=0)) / tol).astype(np.int64)
        order = np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))
        buckets: dict[tuple, list[int]] = {}
        for i in order:
            buckets.setdefault(tuple(cell[i]), []).append(int(i))
        offsets = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
        for key, members in buckets.items():
            for d in offsets:
                other = buckets.get((key[0] + d[0], key[1] + d[1], key[2] + d[2]))
                if not other:
                    continue
                for i in members:
                    for j in other:
                        if j > i and np.sum((v[i] - v[j]) ** 2) <= tol * tol:
                            ri, rj = find(i), find(j)
                            if ri != rj:
                                parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(n)], np.int64)
    uniq_roots, first = np.unique(roots, return_index=True)
    order = np.argsort(first)
    new_id_of_root = np.empty(n, np.int64)
    new_id_of_root[uniq_roots[order]] = np.arange(uniq_roots.size)
    return v[np.sort(first)], new_id_of_root[roots]


def from_triangles(
    vertices,
    triangles,
    edges=None,
    radius: float = 0.006,
    tol: float | None = None,
    drop_unused: bool = False,
    where: str = "mesh",
) -> SleeperMesh:
    """SleeperMesh from a triangle soup (+ optional extra edges), duplicates merged within ``tol``.

    tol defaults to 1e-9 times the bounding-box diagonal. Connections are the triangle edges
    plus the given edges; every triangle becomes a PFacet.
    """
    v = np.asarray(vertices, float).reshape(-1, 3)
    tri = np.asarray(triangles, np.int64).reshape(-1, 3)
    ed = np.zeros((0, 2), np.int64) if edges is None else np.asarray(edges, np.int64).reshape(-1, 2)
    if v.shape[0] == 0:
        raise MeshError(f"{where}: no vertices")
    if tol is None:
        extent = np.ptp(v, axis=0)  # its length written out: a 1-D norm is a BLAS dot
        tol = 1e-9 * math.sqrt(float(extent[0] ** 2 + extent[1] ** 2 + extent[2] ** 2))
    for name, arr in (("triangle", tri), ("edge", ed)):
        if arr.size and (arr.min() < 0 or arr.max() >= v.shape[0]):
            raise MeshError(f"{where}: a {name} refers to a vertex outside 1..{v.shape[0]}")
    merged, remap = merge_vertices(v, tol)
    tri = remap[tri]
    ed = remap[ed]
    ed = ed[ed[:, 0] != ed[:, 1]] if ed.size else ed  # an edge collapsed by the merge is a duplicate
    if drop_unused:
        used = np.unique(np.concatenate([tri.ravel(), ed.ravel()]))
        newid = np.full(merged.shape[0], -1, np.int64)
        newid[used] = np.arange(used.size)
        merged, tri, ed = merged[used], newid[tri], newid[ed]
    return _topology(merged, np.sort(ed, axis=1), tri, radius, where)


def node_masses(mesh: SleeperMesh, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """Lumped node mass [kg] and isotropic inertia (nn, 3) [kg m2].

    m_k = sum over connections at k of rho pi R^2 L / 2 (Yade PFM rule); I_k = (2/5) m_k R^2.
    """
    L = mesh.link_lengths()
    half = 0.5 * rho * np.pi * mesh.radius**2 * L
    m = np.zeros(mesh.n_nodes)
    np.add.at(m, mesh.links[:, 0], half)
    np.add.at(m, mesh.links[:, 1], half)
    if (m <= 0).any():
        raise MeshError(f"nodes without connections: {np.flatnonzero(m <= 0)[:10].tolist()}")
    inertia = np.repeat((0.4 * m * mesh.radius**2)[:, None], 3, axis=1)
    return m, inertia


def density_for_mass(mesh: SleeperMesh, target_mass: float) -> float:
    """rho_node = target_mass / (pi R^2 sum L) (docs/model.md sec. 5)."""
    return float(target_mass / (np.pi * mesh.radius**2 * mesh.link_lengths().sum()))


def railhead_nodes(mesh: SleeperMesh, x: float, n: int = 4) -> np.ndarray:
    """The ``n`` top-surface nodes nearest to the railhead at ``x`` (docs/model.md sec. 7).

    Top surface: nodes within 1e-6 of the highest node z. Ties in distance are broken by
    node id, so the choice is deterministic.
    """
    z = mesh.nodes[:, 2]
    top = np.flatnonzero(z >= z.max() - 1e-6 * max(1.0, float(np.ptp(z))))
    d = np.abs(mesh.nodes[top, 0] - x) + 1e-12 * np.abs(mesh.nodes[top, 1])
    return np.sort(top[np.lexsort((top, np.round(d, 12)))][:n])


def railhead_shares(mesh: SleeperMesh, x: float, n: int = 4, mode: str = "equal") -> tuple[np.ndarray, np.ndarray]:
    """Nodes and force shares (summing to 1) of a railhead force at ``x``.

    ``equal`` (the thesis): the ``n`` nearest top nodes, 1/n each; the load's centroid then
    moves with the mesh (31 stations: 13 mm from the railhead, 9 stations: 62 mm).
    ``consistent``: the top nodes of the two top stations that bracket ``x``, weighted by
    linear interpolation in x (the nodal load of a point load on a beam element), split
    equally over each station's nodes, so the centroid is at ``x`` on every mesh.
    """
    if mode == "equal":
        sel = railhead_nodes(mesh, x, n)
        return sel, np.full(sel.size, 1.0 / sel.size)
    if mode != "consistent":
        raise ValueError(f"railhead shares {mode!r}: expected 'equal' or 'consistent'")
    z = mesh.nodes[:, 2]
    top = np.flatnonzero(z >= z.max() - 1e-6 * max(1.0, float(np.ptp(z))))
    xs = mesh.nodes[top, 0]
    keys = np.round(xs, 9)
    stations = np.unique(keys)
    hi = int(np.clip(np.searchsorted(stations, x), 1, stations.size - 1))
    at_lo, at_hi = (top[keys == stations[k]] for k in (hi - 1, hi))
    x_lo, x_hi = mesh.nodes[at_lo, 0].mean(), mesh.nodes[at_hi, 0].mean()
    w_hi = float(np.clip((x - x_lo) / (x_hi - x_lo), 0.0, 1.0))
    nodes, share = [], []
    for at, w in ((at_lo, 1.0 - w_hi), (at_hi, w_hi)):
        if w > 0:
            nodes += at.tolist()
            share += [w / at.size] * at.size
    order = np.argsort(nodes)
    return np.asarray(nodes, np.int64)[order], np.asarray(share)[order]


def station_nodes(mesh: SleeperMesh, tol: float = 1e-6) -> list[np.ndarray]:
    """Nodes grouped by x station (sorted by x), for profiles and clamps."""
    x = mesh.nodes[:, 0]
    order = np.argsort(x, kind="stable")
    groups: list[list[int]] = []
    last = None
    for i in order:
        if last is None or x[i] - last > tol:
            groups.append([])
            last = x[i]
        groups[-1].append(int(i))
    return [np.array(g, np.int64) for g in groups]
