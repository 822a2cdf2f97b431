"""Error metrics, recommendation, Pareto front and bed-count table of ``sleeperstudy convergence``
against hand-computed values (no simulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from sleeperstudy.config.models import preset
from sleeperstudy.convergence.plan import KNOBS, ConvergenceError, parse_levels, plan, sleeper_for_stations
from sleeperstudy.report.convergence import pareto_front
from sleeperstudy.report.convergence_metrics import (
    bed_count_table,
    errors,
    is_monotonic,
    key_outputs,
    noise_levels,
    profile_rms,
    recommend,
)
from sleeperstudy.report.summary import t975 as summary_t975


def _out(settlement=0.004, cmax=30.0, cmin=20.0, fb=-0.001, z=(0.0, -0.002, 0.0), x=(-1.0, 0.0, 1.0),
         p=(1e4, 2e4, 1e4), por=0.45):  # fmt: skip
    return {"settlement": settlement, "contacts_max": cmax, "contacts_min": cmin, "force_balance": fb,
            "deflection_x": np.array(x), "deflection": np.array(z), "pressure": np.array(p),
            "porosity": por, "porosity_interior": por - 0.05}  # fmt: skip


def test_errors_match_hand_computed_values():
    ref = _out()
    out = _out(settlement=0.005, cmax=27.0, cmin=21.0, fb=0.002, z=(0.0, -0.003, 0.0), p=(1e4, 1e4, 1e4), por=0.46)
    e = errors(out, ref)
    assert e["settlement_mm"] == pytest.approx(1.0)
    assert e["settlement_rel"] == pytest.approx(0.25)
    assert e["contacts_max_abs"] == 3 and e["contacts_max_rel"] == pytest.approx(0.1)
    assert e["contacts_min_abs"] == 1 and e["contacts_min_rel"] == pytest.approx(0.05)
    # for the budget a count resolves one contact: 3 off of 30 is 2 beyond, 1 off is none
    assert e["contacts_max_excess"] == pytest.approx(2 / 30) and e["contacts_min_excess"] == 0.0
    # profile: one station off by 1 mm of three -> RMS sqrt(1/3) mm, over max |ref| = 2 mm
    assert e["deflection_rms_mm"] == pytest.approx(math.sqrt(1 / 3))
    assert e["deflection_rel"] == pytest.approx(math.sqrt(1 / 3) / 2)
    # pressure: RMS of (0, 1e4, 0) over RMS of (1e4, 2e4, 1e4)
    assert e["pressure_rel"] == pytest.approx(math.sqrt(1e8 / 3) / math.sqrt(6e8 / 3))
    assert e["force_balance_pp"] == pytest.approx(0.3) and e["force_balance_rel"] == pytest.approx(0.003)
    assert e["porosity_abs"] == pytest.approx(0.01) and e["porosity_rel"] == pytest.approx(0.01 / 0.45)
    assert e["worst_rel"] == pytest.approx(math.sqrt(1 / 6))  # the pressure is the worst budgeted error
    assert errors(ref, ref)["worst_rel"] == 0.0


def test_profile_error_interpolates_onto_the_reference_stations():
    # z = 1 + x on two stations, read at three: (1, 2, 3) against 0
    assert profile_rms(np.array([0.0, 2.0]), np.array([1.0, 3.0]), np.array([0.0, 1.0, 2.0]), np.zeros(3)) == (
        pytest.approx(math.sqrt(14 / 3))
    )


def test_key_outputs_take_the_last_maximum_and_minimum():
    res = {
        "sample_is_max": np.array([0, 1, 0, 1, 0]),
        "settlement_left": np.array([0.0, 1.0, 0.5, 2.0, 1.5]),
        "settlement_right": np.array([0.0, 3.0, 0.5, 4.0, 1.5]),
        "sample_contacts": np.array([10, 20, 11, 22, 12]),
        "force_contacts": np.array([1.0, 2.0, 1.0, 99.0, 1.0]),
        "force_applied": np.array([1.0, 2.0, 1.0, 100.0, 1.0]),
        "deflection_x": np.array([-1.0, 1.0]),
        "deflection_z": np.array([[0.3, 0.3], [0.2, 0.1], [0.3, 0.3], [0.1, 0.0], [0.2, 0.2]]),
        "pressure": np.arange(10.0).reshape(5, 2),
    }
    o = key_outputs(res, {"porosity": 0.4, "porosity_interior": 0.38})
    assert o["settlement"] == 3.0 and o["contacts_max"] == 22 and o["contacts_min"] == 12
    assert o["force_balance"] == pytest.approx(-0.01)
    np.testing.assert_allclose(o["deflection"], [-0.2, -0.3])  # change since the first sample
    np.testing.assert_array_equal(o["pressure"], [6.0, 7.0])
    assert o["porosity"] == 0.4
    with pytest.raises(ValueError, match="no maximum"):
        key_outputs(res | {"sample_is_max": np.zeros(5, int)})


def _row(knob, level, wall, worst, ref=False, noise=None):
    return {"knob": knob, "field": f"x.{knob}", "level": level, "is_reference": ref, "status": "done",
            "wall_time": wall, "errors": {"worst_rel": worst}, "within_noise": noise}  # fmt: skip


def test_recommendation_is_the_cheapest_level_within_the_budget():
    rows = [_row("dt", 0.9, 10.0, 0.20), _row("dt", 0.5, 20.0, 0.04), _row("dt", 0.35, 30.0, 0.01),
            _row("dt", 0.2, 50.0, 0.0, ref=True)]  # fmt: skip
    rec = recommend(rows, 0.05)["dt"]
    assert rec["level"] == 0.5 and rec["reason"] == "within the budget"
    assert rec["speedup"] == pytest.approx(2.5)
    assert recommend(rows, 0.3)["dt"]["level"] == 0.9
    assert recommend(rows, 0.001)["dt"]["level"] == 0.2  # nothing coarser: the reference
    assert recommend(rows, 0.001)["dt"]["reason"] == "the reference (no cheaper level is as good)"
    with pytest.raises(ValueError, match="--budget"):
        recommend(rows, 0.0)


def test_bed_knob_level_within_noise_qualifies_and_is_flagged():
    rows = [_row("bedk", 1.0, 60.0, 0.3, noise=True), _row("bedk", 2.0, 100.0, 0.0, ref=True)]
    rec = recommend(rows, 0.05)["bedk"]
    assert rec["level"] == 1.0 and "noise" in rec["reason"]
    rows[0]["within_noise"] = False
    assert recommend(rows, 0.05)["bedk"]["level"] == 2.0


def test_level_within_the_chaos_floor_qualifies_and_is_flagged():
    rows = [_row("dt", 0.9, 10.0, 0.08), _row("dt", 0.5, 20.0, 0.06), _row("dt", 0.2, 50.0, 0.0, ref=True)]
    rows[1]["within_floor"] = True  # e.g. a 6 % error where rerunning the reference differs by 4 %
    rec = recommend(rows, 0.05)["dt"]
    assert rec["level"] == 0.5 and "chaos floor" in rec["reason"]


def test_noise_level_is_sqrt2_std_for_scalars():
    outs = [_out(settlement=s) for s in (0.001, 0.002, 0.003)]
    n = noise_levels(outs)
    assert n["settlement_mm"] == pytest.approx(1e3 * math.sqrt(2) * 0.001)  # std of (1, 2, 3) mm is 1 mm
    assert n["contacts_max_abs"] == 0.0 and n["deflection_rms_mm"] == 0.0


def test_monotonic_means_never_increasing():
    assert is_monotonic([3.0, 2.0, 2.0, 0.5]) and not is_monotonic([3.0, 1.0, 2.0])
    assert not is_monotonic([1.0, float("nan")])


def test_pareto_front_keeps_only_undominated_points():
    t = [1.0, 2.0, 3.0, 4.0, 2.5]
    e = [0.5, 0.2, 0.3, 0.01, 0.2]
    assert pareto_front(t, e) == [True, True, False, True, False]


def test_bed_count_table_uses_student_t_and_projects_beyond_the_measured_beds():
    values = {"settlement": [1.0, 2.0, 3.0, 4.0], "force_balance": [0.01, -0.01, 0.02, 0.0]}
    tab = bed_count_table(values, wall_per_bed=100.0, budget=0.5)
    s = np.std([1, 2, 3, 4], ddof=1)
    assert tab["stats"]["settlement"]["std"] == pytest.approx(s)
    rows = {r["n"]: r for r in tab["rows"]}
    assert min(rows) == 2 and max(rows) == 10 and rows[4]["projected"] is False and rows[5]["projected"] is True
    # n = 3: t_{0.975, 2} = 4.3027 (tables), hand value and scipy
    assert rows[3]["settlement"]["half_width"] == pytest.approx(4.302653 * s / math.sqrt(3), rel=1e-6)
    for n, r in rows.items():
        assert r["settlement"]["se"] == pytest.approx(s / math.sqrt(n))
        assert r["settlement"]["half_width"] == pytest.approx(stats.t.ppf(0.975, n - 1) * s / math.sqrt(n))
        assert r["settlement"]["rel_half_width"] == pytest.approx(r["settlement"]["half_width"] / 2.5)
        assert r["wall_time"] == 100.0 * n
    # the force balance is judged absolutely (already a fraction of the load)
    assert rows[3]["force_balance"]["rel_half_width"] == rows[3]["force_balance"]["half_width"]
    # fewest beds with t s / sqrt(n) <= 0.5 x 2.5
    need = next(n for n in range(2, 100) if stats.t.ppf(0.975, n - 1) * s / math.sqrt(n) <= 1.25)
    assert tab["beds_needed"]["settlement"] == {"n": need, "wall_time": 100.0 * need}


def test_report_t975_matches_the_tabulated_student_quantiles():
    # hand values of a printed t table, including beyond 30 degrees of freedom
    for df, t in ((1, 12.706), (2, 4.303), (10, 2.228), (30, 2.042), (31, 2.040), (60, 2.000), (120, 1.980)):
        assert summary_t975(df) == pytest.approx(t, abs=6e-4)


def test_levels_are_sorted_coarse_to_fine_with_the_finest_as_reference():
    base = preset("small")
    lv = plan(base, ["dt_safety", "stations"], parse_levels(["dt_safety=0.2,0.9,0.5", "stations=61,9"]))
    assert [(x.knob.name, x.value, x.is_reference) for x in lv] == [
        ("dt_safety", 0.9, False), ("dt_safety", 0.5, False), ("dt_safety", 0.2, True),
        ("stations", 9, False), ("stations", 61, True),
    ]  # fmt: skip
    assert lv[0].config.numerics.dt_safety == 0.9 and lv[3].config.sleeper.stations == 9
    assert KNOBS["rainfall_E"].default_levels(base)[-1] == base.ballast.E  # reference: no scaling
    assert KNOBS["free_speed"].default_levels(base)[-1] == base.compaction.plate_speed


@pytest.mark.parametrize(
    "levels, match",
    [
        (["dt_safety=0.5"], "at least two distinct levels"),
        (["nope=1,2"], "KNOB one of"),
        (["dt_safety=a,b"], "comma-separated numbers"),
    ],
)
def test_bad_levels_name_the_option_and_what_is_allowed(levels, match):
    with pytest.raises(ConvergenceError, match=match):
        parse_levels(levels)


def test_out_of_range_level_names_the_field():
    with pytest.raises(ConvergenceError, match=r"dt_safety=3.*numerics\.dt_safety"):
        plan(preset("small"), ["dt_safety"], {"dt_safety": [3.0, 0.5]})
    with pytest.raises(ConvergenceError, match=r"free_speed.*plate_speed"):
        plan(preset("small"), ["free_speed"], {"free_speed": [0.1, 0.05]})
    with pytest.raises(ConvergenceError, match="add --knob skin"):
        plan(preset("small"), ["dt_safety"], {"skin": [0.1, 0.2]})


def test_stations_levels_keep_the_sleeper_mass_and_bending_stiffness():
    from sleeperstudy.sleeper.calibrate import static_cantilever
    from sleeperstudy.sleeper.mesh import node_masses, prism_mesh

    base = preset("small")
    s = base.sleeper
    m0 = node_masses(prism_mesh(s.length, s.width, s.height, s.stations, s.node_radius), s.internal.rho)[0].sum()
    tip0 = static_cantilever(s.internal.E, s).tip
    for n in (9, 61):
        mat = sleeper_for_stations(base, n)
        m = node_masses(prism_mesh(s.length, s.width, s.height, n, s.node_radius), mat["rho"])[0].sum()
        assert m == pytest.approx(m0, rel=1e-12)
        assert static_cantilever(mat["E"], s.model_copy(update={"stations": n})).tip == pytest.approx(tip0, rel=1e-8)
