"""Frames for ParaView (issue 20): storage in result.h5, the views ParaView shows (force split,
sphere velocity, wall quads), the XDMF + HDF5 writer, and the export's refusals of bad input."""

import json

import numpy as np
import pytest
from xdmf_reader import read_xdmf_series

from sleeperstudy.errors import NotFoundError, ResultsError
from sleeperstudy.io.frame_views import BALLAST, SLEEPER, WALL, contact_view, frame_views, sphere_view, wall_view
from sleeperstudy.io.frames import frame_indices, read_frame, truncate_frames, write_frame
from sleeperstudy.io.xdmf import TIME_BUMP, write_series
from sleeperstudy.study.export import check_finished, select_frames


def _frame() -> dict:
    """Two single-sphere clumps touching along x; sphere 0 on the floor; sphere 1 on the sleeper."""
    r = 0.01
    return dict(
        sphere_pos=np.array([[0.0, 0.0, 0.009], [0.019, 0.0, 0.009]]),
        sphere_radius=np.array([r, r]),
        sphere_body=np.array([0, 1], np.int32),
        body_pos=np.array([[0.0, 0.0, 0.009], [0.019, 0.0, 0.009]]),
        body_quat=np.array([[1.0, 0, 0, 0], [0.0, 1, 0, 0]]),
        body_vel=np.array([[0.0, 0, 0], [0.0, 0, -1]]),
        body_omega=np.zeros((2, 3)),
        pair_spheres=np.array([[0, 1]], np.int32),
        pair_force=np.array([[-10.0, 3.0, 0.0]]),  # pushes sphere 0 away from sphere 1
        pair_overlap=np.array([0.001]),
        wall_contact=np.array([[0, 0]], np.int32),
        wall_contact_force=np.array([[1.0, 0.0, 5.0]]),
        wall_contact_overlap=np.array([0.001]),
        wall_pos=np.array([[0.0, 0.0, 0.0]]),
        wall_normal=np.array([[0.0, 0.0, 1.0]]),
        wall_u=np.array([[1.0, 0.0, 0.0]]),
        wall_half=np.array([[2.0, 0.5]]),
        wall_active=np.array([1], np.int8),
        sleeper_contact_sphere=np.array([1], np.int32),
        sleeper_contact_point=np.array([[0.019, 0.0, 0.02]]),
        sleeper_contact_force=np.array([[0.0, 0.0, 7.0]]),
        sleeper_contact_normal=np.array([[0.0, 0.0, 1.0]]),
        sleeper_contact_overlap=np.array([0.0005]),
        facet_pressure=np.array([100.0]),
    )


def _static() -> dict:
    return dict(node_body=np.array([0, 1, 1]), facets=np.array([[0, 1, 2]], np.int32), node_pos_placed=np.zeros((3, 3)))


def test_writing_a_frame_again_replaces_it_and_truncation_keeps_the_first_n(tmp_path):
    path = tmp_path / "result.h5"
    frame = _frame()
    for k in range(3):
        write_frame(path, k, 0.1 * k, f"instant {k}", frame)
    moved = dict(frame, sphere_pos=frame["sphere_pos"] + 1.0)
    write_frame(path, 1, 0.1, "instant 1 again", moved)
    assert frame_indices(path) == [0, 1, 2]
    arrays, t, label = read_frame(path, 1)
    assert (t, label) == (0.1, "instant 1 again")
    np.testing.assert_array_equal(arrays["sphere_pos"], moved["sphere_pos"])
    truncate_frames(path, 1)
    assert frame_indices(path) == [0]
    with pytest.raises(ResultsError, match="no frame 2"):
        read_frame(path, 2)


def test_a_frame_array_not_named_in_the_schema_is_refused(tmp_path):
    with pytest.raises(KeyError, match="sphere_posn"):
        write_frame(tmp_path / "result.h5", 0, 0.0, "x", dict(sphere_posn=np.zeros((1, 3))))


def test_contact_forces_split_into_compressive_normal_and_tangential_parts():
    view = contact_view(_frame())
    np.testing.assert_array_equal(view["cell_data"]["kind"], [BALLAST, WALL, SLEEPER])
    np.testing.assert_allclose(view["cell_data"]["normal_force"], [10.0, 5.0, 7.0], rtol=1e-15)
    np.testing.assert_allclose(view["cell_data"]["tangential_force"], [3.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(view["cell_data"]["overlap"], [0.001, 0.001, 0.0005])
    # lines: centre to centre, centre to its foot on the floor, centre to the sleeper contact point
    ends = view["points"][view["cells"]]
    np.testing.assert_array_equal(ends[0], _frame()["sphere_pos"])
    np.testing.assert_allclose(ends[1], [[0.0, 0.0, 0.009], [0.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_array_equal(ends[2], [[0.019, 0.0, 0.009], [0.019, 0.0, 0.02]])


def test_sphere_velocity_adds_spin_times_lever_and_depth_is_below_the_top():
    frame = _frame()
    frame["sphere_pos"] = frame["body_pos"] + np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    frame["body_omega"] = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]])
    view = sphere_view(frame)
    np.testing.assert_allclose(view["point_data"]["velocity"], [[0.0, 0.2, 0.0], [0.0, 0.0, -1.0]], atol=1e-15)
    np.testing.assert_array_equal(view["point_data"]["orientation"], frame["body_quat"])
    top = 0.009 + 0.01
    np.testing.assert_allclose(view["point_data"]["depth"], [top - 0.009, top - 0.009], rtol=1e-12)


def test_walls_are_quads_centred_on_their_position_with_their_extents():
    view = wall_view(_frame())
    corners = view["points"][view["cells"][0]]
    np.testing.assert_array_equal(corners, [[-2, -0.5, 0], [2, -0.5, 0], [2, 0.5, 0], [-2, 0.5, 0]])


def test_xdmf_names_every_array_with_its_shape_and_type_and_times_increase(tmp_path):
    frame = _frame()
    views = frame_views(frame, _static())
    files = write_series(tmp_path / "run.h5", [(1.0, "before trim", views), (1.0, "after trim", views)])
    assert sorted(files) == ["contacts", "sleeper", "spheres", "walls"]
    spheres = read_xdmf_series(files["spheres"])
    assert [g["name"] for g in spheres] == ["before trim", "after trim"]
    assert spheres[1]["time"] == 1.0 + TIME_BUMP  # readers merge equal times
    np.testing.assert_array_equal(spheres[0]["points"], frame["sphere_pos"])
    np.testing.assert_array_equal(spheres[0]["data"]["radius"][0], frame["sphere_radius"])
    assert spheres[0]["data"]["radius"][1] == "Node"
    contacts = read_xdmf_series(files["contacts"])[0]
    assert contacts["topology"] == "Polyline" and contacts["data"]["normal_force"][1] == "Cell"
    sleeper = read_xdmf_series(files["sleeper"])[0]
    assert sleeper["topology"] == "Triangle"
    np.testing.assert_array_equal(sleeper["data"]["pressure"][0], frame["facet_pressure"])


def test_a_view_without_cells_is_left_out_of_that_frame(tmp_path):
    """XDMF readers fail on empty arrays: a bed before its first contact has no contact lines."""
    frame = _frame()
    empty = dict(frame, **{k: v[:0] for k, v in frame.items() if k.startswith(("pair_", "wall_contact", "sleeper_"))})
    files = write_series(tmp_path / "run.h5", [(0.0, "rained", frame_views(empty, {})),
                                              (1.0, "settled", frame_views(frame, {}))])  # fmt: skip
    assert [g["name"] for g in read_xdmf_series(files["contacts"])] == ["settled"]
    assert [g["name"] for g in read_xdmf_series(files["spheres"])] == ["rained", "settled"]


def test_frame_selection_thins_and_refuses_an_index_out_of_range():
    assert select_frames(list(range(5)), every=2) == [0, 2, 4]
    assert select_frames(list(range(5)), frame=3) == [3]
    with pytest.raises(ResultsError) as err:
        select_frames(list(range(5)), frame=7)
    assert str(err.value) == "export: frame 7 -- out of range; this run has frames 0..4"
    with pytest.raises(ResultsError, match="at least 1"):
        select_frames(list(range(5)), every=0)


def test_export_refuses_a_missing_or_unfinished_run(tmp_path):
    with pytest.raises(NotFoundError, match="no such run folder"):
        check_finished(tmp_path / "load-nope")
    run = tmp_path / "load-0123456789ab"
    run.mkdir()
    with pytest.raises(ResultsError, match="not finished"):
        check_finished(run)
    (run / "status.json").write_text(json.dumps(dict(state="failed")))
    with pytest.raises(ResultsError, match="is failed, not done"):
        check_finished(run)
