"""Sleeper pressure rebinned from frames (report.rebin): exact bins of known forces, the
railhead verdict on a known profile, and the report option's one-line error."""

import numpy as np
import pytest
from typer.testing import CliRunner

from sleeperstudy.cli.app import app
from sleeperstudy.report.rebin import binned, railhead_ratios, railhead_test, railhead_verdict


def test_forces_land_in_their_bins_and_the_ends_take_the_overhang():
    x, p = binned(np.array([-1.4, -0.2, 0.1, 0.1, 1.35]), np.array([1.0, 2.0, 3.0, 4.0, 5.0]), 2.6, 0.26, 4)
    np.testing.assert_allclose(x, [-0.975, -0.325, 0.325, 0.975])
    area = 0.65 * 0.26
    np.testing.assert_allclose(p * area, [1.0, 2.0, 7.0, 5.0], rtol=1e-14)


def test_the_verdict_finds_a_peak_outboard_of_the_railhead():
    x = np.linspace(-1.3, 1.3, 27)[:-1] + 0.05  # 26 bins of 0.1 m
    p = np.ones(26)
    k_left_rail = int(np.argmin(np.abs(x + 0.75)))
    k_right_rail = int(np.argmin(np.abs(x - 0.75)))
    p[k_left_rail - 1] = 5.0  # left: peak one bin outboard
    p[k_right_rail] = 4.0  # right: peak on the railhead
    v = railhead_verdict(x, p, 0.75)
    assert not v["left_peak_at_railhead"] and v["left_peak"] == 5.0
    assert v["left_peak_x"] == pytest.approx(x[k_left_rail - 1])
    assert v["right_peak_at_railhead"] and v["right_railhead_bin"] == 4.0


@pytest.mark.parametrize("value", ["abc", "0", "20,x", "2000"])
def test_bad_pressure_bins_are_one_line_naming_the_value(tmp_path, value):
    out = CliRunner().invoke(app, ["report", "--store", str(tmp_path / "none"), "--pressure-bins", value])
    assert out.exit_code == 2
    lines = [line for line in out.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "--pressure-bins" in lines[0] and repr(value) in lines[0], out.output


def _bins26():
    return np.linspace(-1.3, 1.3, 27)[:-1] + 0.05  # 26 bins of 0.1 m, a railhead at each 0.75 bin centre


def test_railhead_ratios_are_the_railhead_and_neighbour_bins_over_the_mean():
    x = _bins26()
    p = np.ones(26)
    kl, kr = int(np.argmin(np.abs(x + 0.75))), int(np.argmin(np.abs(x - 0.75)))
    p[kl], p[kr] = 3.0, 5.0  # railhead bins
    p[kl - 1], p[kr + 1] = 2.0, 2.0  # outboard neighbours (towards the ends)
    mean = p.mean()
    r = railhead_ratios(x, np.vstack([p, p]), 0.75)
    assert r["rail_ratio"] == pytest.approx(4.0 / mean, rel=1e-14)
    assert r["outboard_ratio"] == pytest.approx(2.0 / mean, rel=1e-14)
    assert r["inboard_ratio"] == pytest.approx(1.0 / mean, rel=1e-14)


def _row(seed, rail, outboard=1.0, inboard=1.0, fmax=40e3, bins=26):
    return dict(seed=seed, fmax=fmax, bins=bins, rail_ratio=rail, outboard_ratio=outboard, inboard_ratio=inboard)


def test_the_bed_test_gives_students_interval_and_holds_only_above_one_and_the_neighbours():
    rows = [_row(1, 1.2), _row(2, 1.4), _row(3, 1.3), _row(1, 9.0, fmax=30e3)]  # one 30 kN bed: no test
    (t,) = railhead_test(rows)
    assert (t["fmax"], t["bins"], t["beds"], t["seeds"]) == (40e3, 26, 3, [1, 2, 3])
    half = 4.302652729911275 * 0.1 / np.sqrt(3)  # t_{0.975, 2} s / sqrt(n), s = 0.1
    assert t["rail_ratio"] == pytest.approx(1.3) and t["half_width"] == pytest.approx(half, rel=1e-9)
    assert t["low"] > 1.0 and t["holds"]
    wide = railhead_test([_row(1, 0.9), _row(2, 1.4), _row(3, 1.3)])[0]  # interval reaches below 1
    assert wide["low"] < 1.0 and not wide["holds"]
    outboard = railhead_test([_row(s, 1.3 + 0.01 * s, outboard=1.5) for s in (1, 2, 3)])[0]
    assert outboard["low"] > 1.0 and not outboard["holds"]  # near the railheads, not below them


def test_the_force_magnitude_test_over_beds_is_students_interval_around_the_beds_mean():
    from sleeperstudy.report.force_sums import magnitude_test

    rows = [dict(seed=s, fmax=40e3, sum_abs_f_excess_max_mean=e) for s, e in ((1, 0.030), (2, 0.040), (3, 0.035))]
    (t,) = magnitude_test(rows + [dict(seed=1, fmax=30e3, sum_abs_f_excess_max_mean=0.03)])  # one 30 kN bed: none
    half = 4.302652729911275 * 0.005 / np.sqrt(3)
    assert t["excess"] == pytest.approx(0.035) and t["half_width"] == pytest.approx(half, rel=1e-9)
    assert t["thesis_inside"]  # 4.06 % within 3.5 +- 1.24 %
    (far,) = magnitude_test([dict(r, sum_abs_f_excess_max_mean=r["sum_abs_f_excess_max_mean"] - 0.02) for r in rows])
    assert not far["thesis_inside"]
