"""W-shape numbers of a sleeper bottom profile against profiles whose rises are known exactly."""

import numpy as np
import pytest

from sleeperstudy.sleeper.profile_shape import w_shape

HALF, RAIL = 1.3, 0.75  # thesis sleeper half length and railhead x [m]


def _piecewise(z_end, z_rail_left, z_centre, z_rail_right, n=31):
    """Linear between the ends, the railheads and the centre: interpolation is exact there."""
    knots_x = [-HALF, -RAIL, 0.0, RAIL, HALF]
    knots_z = [z_end, z_rail_left, z_centre, z_rail_right, z_end]
    x = np.unique(np.concatenate([np.linspace(-HALF, HALF, n), knots_x]))
    return x, np.interp(x, knots_x, knots_z)


def test_a_w_profile_gives_the_rises_of_its_construction():
    x, z = _piecewise(z_end=0.5e-3, z_rail_left=-1.0e-3, z_centre=0.2e-3, z_rail_right=-1.4e-3)
    s = w_shape(x, z, -RAIL, RAIL)
    # railhead mean -1.2 mm: centre 1.4 mm and ends 1.7 mm above it, right railhead 0.4 mm lower
    assert s["centre_rise"] == pytest.approx(1.4e-3, abs=1e-12)
    assert s["end_rise"] == pytest.approx(1.7e-3, abs=1e-12)
    assert s["tilt"] == pytest.approx(-0.4e-3, abs=1e-12)
    assert s["is_w"]


def test_a_middle_sagging_below_the_railheads_is_not_a_w():
    x, z = _piecewise(z_end=0.5e-3, z_rail_left=-1.0e-3, z_centre=-2.0e-3, z_rail_right=-1.0e-3)
    s = w_shape(x, z, -RAIL, RAIL)
    assert s["centre_rise"] == pytest.approx(-1.0e-3, abs=1e-12) and not s["is_w"]


def test_a_rigid_tilted_sleeper_has_no_rise():
    x = np.linspace(-HALF, HALF, 31)
    z = 0.3 + 1e-3 * x  # straight: centre on the railheads' chord, ends balance each other
    s = w_shape(x, z, -RAIL, RAIL)
    assert abs(s["centre_rise"]) < 1e-15 and abs(s["end_rise"]) < 1e-15
    assert s["tilt"] == pytest.approx(1.5e-3, rel=1e-12) and not s["is_w"]


def test_a_missing_profile_gives_nan_not_a_shape():
    s = w_shape(np.zeros(0), np.zeros(0), -RAIL, RAIL)
    assert np.isnan(s["centre_rise"]) and not s["is_w"]


def test_a_tilted_profile_that_the_chord_calls_a_w_is_not_one_on_its_high_side():
    """Left railhead 1.5 mm below the right one: against the chord the centre and ends rise,
    but the centre sits 0.5 mm below the right railhead, so the absolute profile is no W."""
    knots_x = [-HALF, -RAIL, 0.0, RAIL, HALF]
    knots_z = [0.2e-3, -1.0e-3, 0.0, 0.5e-3, 1.5e-3]
    x = np.unique(np.concatenate([np.linspace(-HALF, HALF, 31), knots_x]))
    s = w_shape(x, np.interp(x, knots_x, knots_z), -RAIL, RAIL)
    assert s["is_w"]  # chord: centre 0.25 mm, ends 1.1 mm above the railheads' mean
    assert s["centre_rise"] == pytest.approx(0.25e-3, abs=1e-12)
    assert s["left_end_rise"] == pytest.approx(1.2e-3, abs=1e-12)
    assert s["right_end_rise"] == pytest.approx(1.0e-3, abs=1e-12)
    assert s["centre_over_left"] == pytest.approx(1.0e-3, abs=1e-12)
    assert s["centre_over_right"] == pytest.approx(-0.5e-3, abs=1e-12)
    assert not s["is_w_absolute"]


def test_a_level_w_is_a_w_on_both_sides():
    x, z = _piecewise(z_end=0.5e-3, z_rail_left=-1.0e-3, z_centre=0.2e-3, z_rail_right=-1.0e-3)
    s = w_shape(x, z, -RAIL, RAIL)
    assert s["is_w"] and s["is_w_absolute"]
    assert s["centre_over_left"] == pytest.approx(s["centre_over_right"], abs=1e-15)


def test_a_centre_bound_arch_is_the_centre_up_and_the_ends_down_and_no_w():
    """Centre 1.0 mm and ends -0.6 mm against the railheads (revision-1 thesis bed 1 at its
    peaks): bent the other way from a W."""
    x, z = _piecewise(z_end=-1.6e-3, z_rail_left=-1.0e-3, z_centre=0.0, z_rail_right=-1.0e-3)
    s = w_shape(x, z, -RAIL, RAIL)
    assert s["centre_rise"] == pytest.approx(1.0e-3, abs=1e-12) and s["end_rise"] == pytest.approx(-0.6e-3, abs=1e-12)
    assert s["is_arch"] and not s["is_w"]
    w = w_shape(*_piecewise(z_end=0.5e-3, z_rail_left=-1.0e-3, z_centre=0.2e-3, z_rail_right=-1.0e-3), -RAIL, RAIL)
    assert not w["is_arch"]
