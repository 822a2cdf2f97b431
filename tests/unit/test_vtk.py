"""ParaView export: hand-written VTK XML parses, counts match, the .pvd carries physical time."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from sleeperstudy.io.vtk import export_run, write_pvd, write_spheres_vtp, write_surface_vtp


def _arrays(root):
    return {a.get("Name"): np.array(a.text.split(), dtype=float) for a in root.iter("DataArray")}


def test_sphere_vtp_holds_positions_radii_and_fields(tmp_path):
    pos = np.random.default_rng(0).random((5, 3))
    path = write_spheres_vtp(tmp_path / "s.vtp", pos, np.full(5, 0.02), {"velocity": np.ones((5, 3))})
    root = ET.parse(path).getroot()
    piece = root.find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == "5" and piece.get("NumberOfVerts") == "5"
    arrays = _arrays(root)
    np.testing.assert_allclose(arrays["Points"].reshape(-1, 3), pos, rtol=1e-8)
    np.testing.assert_array_equal(arrays["radius"], 0.02)
    np.testing.assert_array_equal(arrays["offsets"], np.arange(1, 6))
    assert arrays["velocity"].size == 15


def test_surface_vtp_and_bad_indices(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    root = ET.parse(write_surface_vtp(tmp_path / "m.vtp", pts, tri)).getroot()
    arrays = _arrays(root)
    assert root.find("PolyData/Piece").get("NumberOfPolys") == "2"
    np.testing.assert_array_equal(arrays["connectivity"], tri.ravel())
    np.testing.assert_array_equal(arrays["offsets"], [3, 6])
    with pytest.raises(ValueError, match="triangles index nodes 0..3"):
        write_surface_vtp(tmp_path / "x.vtp", pts, [[0, 1, 4]])


def test_pvd_lists_every_time_in_order(tmp_path):
    root = ET.parse(write_pvd(tmp_path / "a.pvd", [(0.0, "a.vtp", 0), (1.5, "b.vtp", 0)])).getroot()
    sets = root.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.0, 1.5]
    assert [d.get("file") for d in sets] == ["a.vtp", "b.vtp"]


def _checkpoint(folder, t, n, with_sleeper=False):
    folder.mkdir(parents=True, exist_ok=True)
    with h5py.File(folder / "checkpoint.h5", "w") as fh:
        fh.attrs["clock"] = t
        fh["spheres/pos"] = np.zeros((n, 3))
        fh["spheres/radius"] = np.full(n, 0.01)
        if with_sleeper:
            fh["sleeper/node_pos"] = np.eye(3)
            fh["sleeper/facets"] = np.array([[0, 1, 2]])


def test_export_run_follows_the_upstream_chain(tmp_path):
    _checkpoint(tmp_path / "bed-a", 2.0, 4)
    _checkpoint(tmp_path / "placement-b", 2.5, 4, with_sleeper=True)
    (tmp_path / "bed-a" / "spec.json").write_text(json.dumps({"parent": None}))
    (tmp_path / "placement-b" / "spec.json").write_text(json.dumps({"parent": "bed-a"}))
    result = export_run(tmp_path / "placement-b", tmp_path / "vtk")
    assert [f["time"] for f in result["frames"]] == [2.0, 2.5]
    sets = ET.parse(result["pvd"]).getroot().findall("Collection/DataSet")
    assert [d.get("file") for d in sets] == ["spheres_0000.vtp", "spheres_0001.vtp", "sleeper_0001.vtp"]
    assert [d.get("part") for d in sets] == ["0", "0", "1"]
    with pytest.raises(ValueError, match="no checkpoint.h5"):
        export_run(tmp_path / "vtk", tmp_path / "v2")


def test_export_reads_a_real_checkpoint(tmp_path):
    """A checkpoint written by the lead's ``save_checkpoint`` (via the tiny demo scene)."""
    demo = pytest.importorskip("sleeperstudy.tools.demo")
    demo.run_demo(tmp_path / "demo.h5", clumps=5, duration=0.002, seed=0)
    run = tmp_path / "bed-x"
    run.mkdir()
    (tmp_path / "demo.checkpoint.h5").rename(run / "checkpoint.h5")
    result = export_run(run, tmp_path / "vtk")
    assert result["frames"][0]["spheres"] == 15 and result["frames"][0]["time"] > 0
    root = ET.parse(tmp_path / "vtk" / "spheres_0000.vtp").getroot()
    assert root.find("PolyData/Piece").get("NumberOfPoints") == "15"


def test_sleeper_nodes_are_the_sphereless_bodies_when_not_named():
    from types import SimpleNamespace

    from sleeperstudy.io.vtk import _sleeper_from_extra

    bodies = SimpleNamespace(pos=np.arange(15.0).reshape(5, 3), first_sphere=np.array([0, 3, 6, 6, 6, 6]))
    nodes, tri = _sleeper_from_extra(SimpleNamespace(bodies=bodies), {"sleeper": {"facets": np.array([[0, 1, 2]])}})
    np.testing.assert_array_equal(nodes, bodies.pos[2:])
    np.testing.assert_array_equal(tri, [[0, 1, 2]])
