"""sleeper.mesh / sleeper.mesh_io: generated and imported PFM meshes, mass rule."""

import numpy as np
import pytest

from sleeperstudy.sleeper.mesh import (
    MeshError,
    density_for_mass,
    from_triangles,
    node_masses,
    prism_mesh,
    railhead_nodes,
    railhead_shares,
    station_nodes,
)
from sleeperstudy.sleeper.mesh_io import read_mesh, write_medit, write_msh22


def test_thesis_mesh_counts_and_mass():
    """Thesis sec. 3.3.1: 124 nodes, 366 connections, 244 PFacets; 74.63 kg at 10245 kg/m3,
    sum of connection lengths 64.412 m (docs/model.md sec. 4)."""
    m = prism_mesh()
    assert (m.n_nodes, m.n_links, m.n_facets) == (124, 366, 244)
    assert m.n_nodes - m.n_links + m.n_facets == 2  # closed shell (Euler)
    assert np.all(m.link_facets >= 0)  # every connection lies on two PFacets
    assert m.link_lengths().sum() == pytest.approx(64.412, abs=5e-4)
    mass, inertia = node_masses(m, 10245.0)
    assert mass.sum() == pytest.approx(74.63, abs=5e-3)
    np.testing.assert_allclose(inertia[:, 0], 0.4 * mass * 0.006**2)
    assert density_for_mass(m, 74.63) == pytest.approx(10245.0, rel=1e-3)
    # outward facet normals
    a, b, c = (m.nodes[m.facets[:, k]] for k in range(3))
    nrm = np.cross(b - a, c - a)
    assert np.all(((a + b + c) / 3 * nrm).sum(axis=1) > 0)


def test_symmetric_mesh_and_railheads():
    m = prism_mesh()
    mirrored = m.nodes * [-1, 1, 1]
    key = {tuple(np.round(p, 9)): i for i, p in enumerate(m.nodes)}
    mirror = np.array([key[tuple(np.round(p, 9))] for p in mirrored])
    links = {tuple(sorted(e)) for e in m.links.tolist()}
    assert {tuple(sorted(mirror[e])) for e in m.links.tolist()} == links
    left = railhead_nodes(m, -0.75)
    assert len(left) == 4 and np.all(m.nodes[left, 2] == 0.08)
    assert set(np.round(m.nodes[left, 0], 4)) == {-0.78, -0.6933}
    assert len(station_nodes(m)) == 31


@pytest.mark.parametrize("stations", [9, 16, 31, 61])
def test_consistent_railhead_shares_put_the_load_at_the_railhead_on_every_mesh(stations):
    m = prism_mesh(stations=stations)
    nodes, w = railhead_shares(m, -0.75, mode="consistent")
    assert w.sum() == pytest.approx(1.0, abs=1e-12) and np.all(m.nodes[nodes, 2] == 0.08)
    assert (m.nodes[nodes, 0] * w).sum() == pytest.approx(-0.75, abs=1e-12)
    # equal shares (the thesis) on the same nodes: the centroid is off by up to half a spacing
    eq, we = railhead_shares(m, -0.75, mode="equal")
    off = abs((m.nodes[eq, 0] * we).sum() + 0.75)
    assert np.array_equal(eq, nodes) and off <= 0.5 * 2.6 / (stations - 1) + 1e-12
    assert off == pytest.approx({9: 0.0625, 16: 0.0567, 31: 0.0133, 61: 0.0083}[stations], abs=1e-4)


def test_consistent_railhead_share_on_a_station_loads_that_station_only():
    m = prism_mesh(stations=27)  # spacing 0.1 m: x = -0.7 is a station
    nodes, w = railhead_shares(m, -0.7, mode="consistent")
    assert len(nodes) == 2 and np.allclose(m.nodes[nodes, 0], -0.7) and np.allclose(w, 0.5)
    with pytest.raises(ValueError, match="railhead shares"):
        railhead_shares(m, -0.7, mode="lumped")


@pytest.mark.parametrize("stations", [2, 16, 61])
def test_prism_node_link_and_facet_counts_follow_the_station_count(stations):
    m = prism_mesh(stations=stations)
    assert m.n_nodes == 4 * stations
    assert m.n_links == 4 * (stations - 1) * 2 + 4 * stations + 2
    assert m.n_facets == 8 * (stations - 1) + 4


def _soup(m):
    """Every triangle with its own three vertices (as a careless exporter writes them)."""
    v = m.nodes[m.facets.ravel()]
    return v, np.arange(v.shape[0]).reshape(-1, 3)


def test_medit_and_msh_import_merge_duplicates(tmp_path):
    m = prism_mesh(stations=7)
    v, t = _soup(m)
    v = v + np.random.default_rng(0).normal(scale=1e-12, size=v.shape)
    for name, writer in (("s.mesh", write_medit), ("s.msh", write_msh22)):
        writer(tmp_path / name, v, t)
        got = read_mesh(tmp_path / name, radius=0.006, tol=1e-7)
        assert (got.n_nodes, got.n_links, got.n_facets) == (m.n_nodes, m.n_links, m.n_facets)
        assert got.link_lengths().sum() == pytest.approx(m.link_lengths().sum(), rel=1e-9)


def test_gmsh_41_quadrangle_imports_as_two_triangles_with_five_links(tmp_path):
    text = """$MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
1 4 1 4
2 1 0 4
1
2
3
4
0 0 0
1 0 0
1 1 0
0 1 0
$EndNodes
$Elements
2 3 1 3
1 1 1 1
1 1 2
2 1 2 2
2 1 2 3
3 1 3 4
$EndElements
"""
    (tmp_path / "q.msh").write_text(text)
    m = read_mesh(tmp_path / "q.msh")
    assert (m.n_nodes, m.n_links, m.n_facets) == (4, 5, 2)


def test_bad_meshes_are_reported(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [2, 2, 2.0]])
    with pytest.raises(MeshError, match="zero area|repeated vertex"):
        from_triangles(v, [[0, 1, 2], [0, 1, 1]], drop_unused=True)
    with pytest.raises(MeshError, match="zero area"):
        from_triangles([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
    with pytest.raises(MeshError, match="non-manifold edge"):
        from_triangles(v, [[0, 1, 2], [0, 1, 3], [1, 0, 4]])
    with pytest.raises(MeshError, match="used by no triangle"):
        from_triangles(v, [[0, 1, 2]])
    # bow tie: two triangles sharing only vertex 0
    bt = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.5]])
    with pytest.raises(MeshError, match="non-manifold vertex 0"):
        from_triangles(bt, [[0, 1, 2], [0, 3, 4]])
    (tmp_path / "x.stl").write_text("solid")
    with pytest.raises(MeshError, match="unknown mesh format"):
        read_mesh(tmp_path / "x.stl")
    (tmp_path / "t.mesh").write_text("MeshVersionFormatted 2\nDimension 3\nVertices\n3\n0 0 0 0\n")
    with pytest.raises(MeshError, match="truncated"):
        read_mesh(tmp_path / "t.mesh")
    # merging that collapses a triangle is a degenerate triangle, not a silent drop
    with pytest.raises(MeshError, match="repeated vertex"):
        from_triangles([[0, 0, 0], [1, 0, 0], [1, 1e-9, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]], tol=1e-6)
