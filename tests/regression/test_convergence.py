"""``sleeperstudy convergence`` on the tiny box (issue 7): error against run time per knob.

The scenario is the first peak of a short load (one 200 Hz cycle, 2.5 ms to the peak) from
one placed state. With a fixed time step that divides the half period (knob ``dt_fixed``:
every load extreme falls on a step) the errors of the profile, the pressure bins and the force
balance fall monotonically, about first order, each halving of dt; the settlement's error is
within a few times the chaos floor there. With the automatic step (``dt_safety``) the extremes
are met to within half a step, a saw-tooth error in dt, and at the thesis's quasi-static 3 Hz
every error sits at the chaos floor of the packing: neither is monotonic (measured in
docs/convergence.md), so neither is asserted.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from phase_configs import tiny_config
from typer.testing import CliRunner

from sleeperstudy import protocols
from sleeperstudy.cli.app import app
from sleeperstudy.config.models import RunConfig, preset
from sleeperstudy.convergence.runs import chain_keys
from sleeperstudy.convergence.study import run_convergence
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import read_results
from sleeperstudy.io.timeseries import read_group
from sleeperstudy.report.convergence import write_report

DT_LEVELS = [0.8, 0.4, 0.2, 0.1, 0.05]
LEVELS = {"dt_safety": DT_LEVELS, "skin": [0.4, 0.1], "stations": [5, 9]}  # dt_fixed: its default levels
KNOBS = ["dt_safety", "dt_fixed", "skin", "stations"]
MONOTONIC = ("deflection_rel", "pressure_rel", "force_balance_rel", "worst_rel")


def short_load(seed: int = 1) -> RunConfig:
    cfg = tiny_config(seed)
    return cfg.model_copy(update={"loading": cfg.loading.model_copy(update={"cycles": 1, "frequency": 200.0})})


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    store = tmp_path_factory.mktemp("conv")
    base = short_load()
    result = run_convergence(base, KNOBS, LEVELS, store, floor=True)
    return store, base, result


def _rows(result, knob):
    return [r for r in result["rows"] if r["knob"] == knob]


def test_dt_error_falls_monotonically_at_the_first_peak_of_a_short_load(table):
    _, base, result = table
    rows = _rows(result, "dt_fixed")
    half = 0.5 / base.loading.frequency
    steps = [half / r["level"] for r in rows]
    assert np.allclose(steps, np.round(steps)) and np.allclose(np.diff(np.log2(steps)), 1.0)  # halving divisors
    assert rows[-1]["is_reference"] and all(r["status"] == "done" for r in rows)
    for key in MONOTONIC:
        errs = [r["errors"][key] for r in rows[:-1]]
        assert result["monotonic"]["dt_fixed"][key], (key, errs)
        assert errs[0] > 3 * errs[-1] > 0, (key, errs)  # 4x the step: about 4x the error
    # the chaos floor (an equally accurate rerun, dt_fixed x (1 + 1e-6)) is far below
    assert result["floor"]["dt_fixed"]["errors"]["worst_rel"] < 0.1 * rows[-2]["errors"]["worst_rel"]
    assert all(isinstance(r["within_floor"], bool) for r in rows[:-1])


@pytest.mark.slow
def test_small_preset_dt_error_falls_monotonically_at_the_first_peak_of_a_short_load(tmp_path):
    """The issue's claim on the small preset itself (bed 1; a bed, a placement and five short
    loads: about 5 min on the shared 2-core machine): with fixed steps that divide the half period, halving from
    0.7 of the critical step, every error at the first 200 Hz peak falls, far above the floor."""
    d = preset("small").model_dump()
    d["loading"].update(cycles=1, frequency=200.0)
    base = RunConfig.model_validate(d)
    result = run_convergence(base, ["dt_fixed"], None, tmp_path, floor=True)
    rows = _rows(result, "dt_fixed")
    for key in MONOTONIC:
        assert result["monotonic"]["dt_fixed"][key], (key, [r["errors"][key] for r in rows])
    assert result["floor"]["dt_fixed"]["errors"]["worst_rel"] < 0.01 * rows[-2]["errors"]["worst_rel"]


REMESH_LEVELS = [3, 5, 9, 17, 33]
REMESH_MONOTONIC = ("deflection_rel", "pressure_rel", "worst_rel")


@pytest.fixture(scope="module")
def remesh_table(tmp_path_factory):
    """The mesh on one placed ballast state: each level's sleeper swapped in at the start of
    the short load (knob ``remesh``), railhead loads interpolated so that they act at the
    railhead on every mesh."""
    d = short_load().model_dump()
    d["placement"]["railhead_shares"] = "consistent"
    base = RunConfig.model_validate(d)
    store = tmp_path_factory.mktemp("remesh")
    # warm=False: the table fixture's warm-up has compiled every kernel in this process
    return store, base, run_convergence(base, ["remesh"], {"remesh": REMESH_LEVELS}, store, floor=True, warm=False)


def test_mesh_error_falls_from_the_coarsest_to_the_finest_on_one_placed_ballast_state(remesh_table):
    """Measured (docs/convergence.md): profile 17.7, 9.1, 4.3, 2.4 %, pressure 20, 8.2, 1.8,
    1.8 %, force balance 7.1, 3.2, 1.3, 0.9 points for 3, 5, 9, 17 stations against 33; the
    floor 1.6e-4. Three trajectories of the same physics (an Intel and an AMD machine before
    scene.portable, any machine after it: docs/dem.md) agree that the finest mesh's error is a
    fraction of the coarsest's, not that it falls at every level: after scene.portable profile
    5.4, 2.9, 7.2, 1.2 %, pressure 13.2, 6.8, 10.8, 2.7 %. Not asserted: the settlement (its
    error crosses zero near 9 stations) and the force balance at the peak (2.8, 4.9, 2.1, 2.3
    points after scene.portable, 0.5, 0.05, 3.1, 0.04 on the AMD machine before: on this short
    load it is the sleeper's ringing at the peak, not the mesh, with the floor at 1e-4)."""
    store, base, result = remesh_table
    rows = _rows(result, "remesh")
    assert [r["level"] for r in rows] == REMESH_LEVELS and all(r["status"] == "done" for r in rows)
    base_keys = chain_keys(base)
    assert all(r["runs"]["placement"] == base_keys["placement"] for r in rows)  # one placed state
    for key in REMESH_MONOTONIC:
        errs = [r["errors"][key] for r in rows[:-1]]
        # the finest mesh under a third of the coarsest's error (AMD before scene.portable:
        # deflection 7.4, 3.1, 4.3, 1.0 %)
        assert errs[0] > 3 * errs[-1] > 0, (key, errs)
    # the chaos floor of the same placed state is far below the mesh's error
    assert result["floor"]["remesh"]["errors"]["worst_rel"] < 0.05 * rows[-2]["errors"]["worst_rel"]
    # each level really ran its own mesh (same sleeper mass): the profile has its stations
    for r in rows:
        res = read_results(store / r["runs"]["load"])
        assert res["deflection_x"].size == r["level"]


@pytest.mark.slow
def test_small_preset_mesh_error_falls_from_the_coarsest_to_the_finest_on_one_placed_ballast_state(tmp_path):
    """The issue's mesh claim on the small preset (bed 1, 200 Hz first peak, remesh 9, 16, 31
    against 61; about 4 min). An Intel machine before scene.portable: settlement 20.8, 18.0,
    13.4 %, profile 7.6, 7.4, 5.1 %; revision 1 (docs/dem.md): settlement 18.1, 17.2, 14.9 %,
    profile 8.1, 8.2, 5.9 %, pressure 10.7, 9.4, 5.7 %, floor 2.4e-5. So the finest mesh's error
    lies under 90 % of the coarsest's (measured 64-82 %), far above the floor; the middle level
    is not asserted (revision 1's profile: 8.2 against 8.1 %), nor the force balance (2.3, 3.2,
    2.3 points; Intel 4.5, 4.7, 3.7) (docs/convergence.md)."""
    d = preset("small").model_dump()
    d["loading"].update(cycles=1, frequency=200.0)
    d["placement"]["railhead_shares"] = "consistent"
    base = RunConfig.model_validate(d)
    result = run_convergence(base, ["remesh"], None, tmp_path, floor=True)
    rows = _rows(result, "remesh")
    for key in ("settlement_rel", "deflection_rel", "worst_rel"):
        errs = [r["errors"][key] for r in rows[:-1]]
        assert errs[-1] < 0.9 * errs[0], (key, errs)
    assert result["floor"]["remesh"]["errors"]["worst_rel"] < 0.01 * rows[-2]["errors"]["worst_rel"]


def test_finer_time_step_takes_proportionally_more_steps(table):
    store, base, result = table
    placed, _ = load_checkpoint(store / chain_keys(base)["placement"] / "checkpoint.h5")
    steps = {}
    for r in _rows(result, "dt_safety"):
        total = json.loads((store / r["runs"]["load"] / "summary.json").read_text())["steps"]
        assert r["steps"]["load"] == total - int(placed.step[0])  # the load's own steps
        steps[r["level"]] = r["steps"]["load"]
        assert r["sphere_steps"] == r["steps"]["load"] * r["steps"]["spheres"]
    for level, n in steps.items():
        assert n / steps[0.8] == pytest.approx(0.8 / level, rel=0.05), steps


def test_load_knobs_run_from_the_base_placed_state_with_their_own_numerics(table):
    store, base, result = table
    base_keys = chain_keys(base)
    for r in _rows(result, "dt_safety") + _rows(result, "skin"):
        assert r["runs"]["placement"] == base_keys["placement"] and r["runs"]["bed"] == base_keys["bed"]
    # the base's own numerics reuse the ordinary load run; the others are loads of their own
    by_level = {r["level"]: r["runs"]["load"] for r in _rows(result, "skin")}
    assert by_level[base.numerics.skin] == base_keys["load"]
    dts = {}
    for r in _rows(result, "dt_safety"):
        series = read_group(store / r["runs"]["load"] / "result.h5", "series")
        dts[r["level"]] = float(np.median(series["dt"]))
    for level, dt in dts.items():
        assert dt / dts[0.8] == pytest.approx(level / 0.8, rel=0.02), dts  # the variant's factor is used
    r04 = next(r for r in _rows(result, "skin") if r["level"] == 0.4)
    scene, _ = load_checkpoint(store / r04["runs"]["load"] / "checkpoint.h5")
    from sleeperstudy.dem.state import P_SKIN
    from sleeperstudy.protocols.bed import template_for

    assert scene.params[P_SKIN] == pytest.approx(0.4 * float(template_for(base).radii.min()))


def test_stations_levels_share_the_bed_and_place_the_same_sleeper_mass(table):
    store, base, result = table
    rows = _rows(result, "stations")
    assert {r["runs"]["bed"] for r in rows} == {chain_keys(base)["bed"]}
    assert len({r["runs"]["placement"] for r in rows}) == 2
    masses = [json.loads((store / r["runs"]["placement"] / "summary.json").read_text())["sleeper_mass"] for r in rows]
    assert masses[0] == pytest.approx(masses[1], rel=1e-9)
    assert rows[0]["wall_time"] == pytest.approx(rows[0]["wall"]["placement"] + rows[0]["wall"]["load"])
    # its chaos floor: the reference sleeper placed again on the same bed, drop gap + 1e-6
    fl = result["floor"]["stations"]
    assert fl["runs"]["bed"] == chain_keys(base)["bed"]
    assert fl["runs"]["placement"] not in {r["runs"]["placement"] for r in rows}


def test_reference_has_zero_error_and_a_recommendation_within_the_budget(table):
    _, _, result = table
    for knob, rec in result["recommendation"].items():
        ref = next(r for r in _rows(result, knob) if r["is_reference"])
        assert ref["errors"]["worst_rel"] == 0.0

        def qualifies(r):
            return r["is_reference"] or r["errors"]["worst_rel"] <= result["budget"] or r.get("within_floor")

        chosen = next(r for r in _rows(result, knob) if r["level"] == rec["level"])
        assert qualifies(chosen)
        cheaper = [r for r in _rows(result, knob) if r["wall_time"] < chosen["wall_time"]]
        assert not any(qualifies(r) for r in cheaper)


def test_rerun_reuses_every_run(table):
    store, base, result = table
    ran = []
    again = run_convergence(base, KNOBS, LEVELS, store, floor=True, log=ran.append)
    assert ran == []
    assert again["id"] == result["id"]
    for a, b in zip(again["rows"], result["rows"]):
        assert a["errors"] == b["errors"] and a["wall_time"] == b["wall_time"]


def test_table_is_written_as_json_and_netcdf_with_units(table):
    _, _, result = table
    on_disk = json.loads(open(result["json"]).read())
    assert on_disk["id"] == result["id"] and len(on_disk["rows"]) == len(result["rows"])
    with xr.open_dataset(result["netcdf"]) as ds:
        for name in ds.variables:
            assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
        worst = ds["error_worst_rel"].values
        np.testing.assert_allclose(worst, [r["errors"]["worst_rel"] for r in result["rows"]])
        assert list(ds["knob"].values[:9]) == ["dt_safety"] * 5 + ["dt_fixed"] * 4


def test_report_draws_the_pareto_plot_and_the_recommendation(table, tmp_path):
    _, _, result = table
    out = write_report(result, tmp_path)
    for f in out["figures"]:
        assert open(f, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    md = open(out["summary"]).read()
    assert "convergence_pareto.png" in md and "Recommended settings" in md and "| dt_safety | floor |" in md


def test_failed_level_is_reported_not_raised(table, monkeypatch, tmp_path):
    from sleeperstudy.scene.engine import InstabilityError

    store, base, _ = table
    real = protocols.run_load

    def unstable(cfg, run_dir, placed_dir, progress=None):
        if cfg.numerics.dt_safety == 0.3:
            raise InstabilityError("unstable run at step 7: overlap beyond max_overlap")
        return real(cfg, run_dir, placed_dir, progress=progress)

    monkeypatch.setattr(protocols, "run_load", unstable)
    # warm=False: the kernels are compiled in this process already, and the warm-up's own tiny
    # chain (about a minute on two cores) proves nothing here
    result = run_convergence(base, ["dt_safety"], {"dt_safety": [0.3, 0.05]}, store, warm=False)
    bad = _rows(result, "dt_safety")[0]
    assert bad["status"] == "failed" and "overlap" in bad["error"]
    assert bad["errors"]["worst_rel"] is None  # NaN in the written table
    assert result["recommendation"]["dt_safety"]["level"] == 0.05


def test_bed_knob_reports_porosity_error_next_to_the_bed_scatter(table):
    store, base, _ = table
    levels = {"free_speed": [2 * base.compaction.free_speed, base.compaction.free_speed]}  # reference: the base bed
    result = run_convergence(base, ["free_speed"], levels, store, scatter_beds=2, warm=False)
    coarse, ref = _rows(result, "free_speed")
    assert coarse["runs"]["bed"] != ref["runs"]["bed"] == chain_keys(base)["bed"]  # a new bed per level
    assert math.isfinite(coarse["errors"]["porosity_abs"]) and ref["errors"]["porosity_abs"] == 0.0
    sc = result["scatter"]
    assert sc["seeds"] == [1, 2] and sc["stats"]["porosity"]["n"] == 2
    assert sc["noise"]["porosity_abs"] == pytest.approx(math.sqrt(2) * sc["stats"]["porosity"]["std"])
    assert set(coarse["noise_ratio"]) >= {"settlement_mm", "porosity_abs"}
    assert isinstance(coarse["within_noise"], bool)
    assert coarse["wall_time"] == pytest.approx(sum(coarse["wall"].values()))  # bed + placement + load


def _sets(cfg: RunConfig) -> list[str]:
    """--set FIELD=VALUE items that turn the small preset into ``cfg``."""

    def flat(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from flat(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}", v

    small = dict(flat(preset("small").model_dump(mode="json")))
    return [f"{k}={json.dumps(v)}" for k, v in flat(cfg.model_dump(mode="json")) if small.get(k) != v and k != "seed"]


def test_cli_prints_the_table_from_the_store(table):
    store, base, result = table
    args = ["convergence", "--preset", "small", "--cycles", "1", "--fmax", "8", "--store", str(store), "--floor"]
    args += [a for s in _sets(base) for a in ("--set", s)]
    args += [a for k in KNOBS for a in ("--knob", k)]
    args += [a for k, v in LEVELS.items() for a in ("--levels", f"{k}={','.join(map(str, v))}")]
    res = CliRunner().invoke(app, args + ["--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["id"] == result["id"]  # the same scenario: every run reused
    human = CliRunner().invoke(app, args)
    assert "recommended dt_safety" in human.output and "recommended dt_fixed" in human.output
    assert "floor" in human.output


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--knob", "nope"], "--knob: 'nope'"),
        (["--levels", "dt_safety=0.5"], "at least two distinct levels"),
        (["--levels", "dt_safety=3,0.5", "--knob", "dt_safety"], "numerics.dt_safety"),
        (["--budget", "0"], "--budget: 0.0"),
        (["--scatter-beds", "1"], "--scatter-beds: 1"),
    ],
)
def test_cli_bad_input_is_one_line_naming_the_option(tmp_path, extra, message):
    res = CliRunner().invoke(app, ["convergence", "--store", str(tmp_path), "--dry-run", *extra])
    assert res.exit_code == 2, res.output
    assert message in res.output and "Traceback" not in res.output


def test_cli_dry_run_lists_the_runs_without_running(tmp_path):
    res = CliRunner().invoke(app, ["convergence", "--store", str(tmp_path), "--dry-run", "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["rows"]
    assert {r["knob"] for r in rows} == {"dt_safety", "skin", "stations"}
    assert all(state == "pending" for r in rows for _, state in r["runs"].values())
    assert not any(tmp_path.iterdir())
