"""The study report shows the numerical error (convergence tables in its store) next to the
bed-to-bed error and what more beds cost; fake phase runners, hand-made convergence table."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import t as t_dist

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study  # noqa: E402
from sleeperstudy.convergence.study import find_results, study_upstream_walls, write_result  # noqa: E402
from sleeperstudy.io.netcdf import build_dataset  # noqa: E402
from sleeperstudy.report import make_report  # noqa: E402
from sleeperstudy.report.convergence_metrics import ERRORS, recommend  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"
WALLS = {"bed": {1: 100.0, 2: 110.0}, "placement": {1: 10.0, 2: 20.0}}


def convergence_table() -> dict:
    """A small hand-made table in the shape run_convergence writes."""
    rows = []
    for level, wall, worst in ((0.9, 20.0, 0.08), (0.5, 40.0, 0.03), (0.2, 100.0, 0.0)):
        errs = {k: worst for k in ERRORS}
        rows.append({"knob": "dt_safety", "field": "numerics.dt_safety", "scope": "load", "unit": "-",
                     "level": level, "is_reference": level == 0.2, "status": "done", "error": None,
                     "wall_time": wall, "wall_time_chain": wall + 150.0, "errors": errs,
                     "outputs": {"settlement": 0.004, "contacts_max": 30.0}})  # fmt: skip
    return {
        "id": "0123456789ab",
        "base": {"preset": "small", "seed": 1, "cycles": 1, "fmax": 40e3},
        "knobs": {"dt_safety": {"field": "numerics.dt_safety", "scope": "load", "doc": ""}},
        "reference": "per knob, its finest level",
        "budget": 0.05,
        "rows": rows,
        "floor": {"dt_safety": {"wall_time": 100.0, "errors": {k: 0.01 for k in ERRORS}}},
        "recommendation": recommend(rows, 0.05),
        "monotonic": {"dt_safety": {k: True for k in ERRORS}},
        "scatter": None,
        "machine": {"cpus": 2},
    }


@pytest.fixture(scope="module")
def study_store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    study = load_study(STUDIES / "quick.toml")
    graph, store = build_graph(study.expand()), RunStore(tmp / "runs")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok
    for phase, walls in WALLS.items():  # the fakes record no wall time: give each run one
        for node in graph.by_phase(phase):
            path = store.run_dir(node.key) / "summary.json"
            data = json.loads(path.read_text())
            path.write_text(json.dumps(data | {"wall_time": walls[node.config.seed]}))
    return tmp, study, graph, store


def test_upstream_wall_time_is_bed_plus_placement_per_seed(study_store):
    _, _, graph, store = study_store
    assert study_upstream_walls(graph, store) == {1: 110.0, 2: 130.0}


def test_convergence_table_round_trips_through_the_store(tmp_path):
    written = write_result(convergence_table(), tmp_path)
    assert Path(written["json"]).exists() and Path(written["netcdf"]).exists()
    (found,) = find_results(tmp_path)
    assert found["id"] == "0123456789ab" and found["recommendation"]["dt_safety"]["level"] == 0.5


def test_study_report_puts_numerical_error_next_to_the_bed_count_cost(study_store):
    tmp, study, graph, store = study_store
    ds = build_dataset(graph, store, read=study_fakes.read_results, study=study)
    walls = study_upstream_walls(graph, store)
    result = make_report(ds, tmp / "out", title="Study quick", upstream_walls=walls, convergence=[convergence_table()])
    md = (tmp / "out" / "summary.md").read_text()
    scatter = md.index("## Bed-to-bed scatter")
    numerical = md.index("## Numerical error against run time")
    cost = md.index("## Bed-to-bed error and its cost")
    assert scatter < numerical < cost < md.index("## Figures")
    assert "| dt_safety | numerics.dt_safety | 0.5 | within the budget |" in md
    assert "| dt_safety | floor |" in md
    names = [Path(f).name for f in result["cost_figures"]]
    assert names == ["convergence_pareto_0123456789ab.png", "convergence_errors_0123456789ab.png", "bedcount_cost.png"]
    for f in result["cost_figures"]:
        assert Path(f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = result["bed_count"]
    # per bed: bed + placement + the 40 kN load (the fakes' load wall time is 1 s)
    assert table["wall_time_per_bed"] == pytest.approx(np.mean([110.0 + 1.0, 130.0 + 1.0]))
    rows = {r["n"]: r for r in table["rows"]}
    assert rows[2]["projected"] is False and rows[3]["projected"] is True
    assert rows[5]["wall_time"] == pytest.approx(5 * table["wall_time_per_bed"])
    s = table["stats"]["bed_porosity"]["std"]
    assert rows[2]["bed_porosity"]["half_width"] == pytest.approx(12.706204736 * s / math.sqrt(2))
    # the fewest beds for a 95 % half-width within 5 % and within 10 % of the mean, each the first
    # n with t(0.975, n-1) s / sqrt(n) <= budget |mean| (t from scipy), and both in the summary
    budgets = [e["budget"] for e in table["beds_needed_by_budget"]]
    assert budgets == [0.05, 0.10] and table["beds_needed"] == table["beds_needed_by_budget"][0]["beds_needed"]
    checked = 0
    for entry in table["beds_needed_by_budget"]:
        for key, need in entry["beds_needed"].items():
            st = table["stats"][key]
            if need is None:
                continue
            limit = entry["budget"] * (1.0 if key == "force_balance_peak" else abs(st["mean"]))
            n = next(n for n in range(2, 10001) if t_dist.ppf(0.975, n - 1) * st["std"] / math.sqrt(n) <= limit)
            assert need["n"] == n and need["wall_time"] == pytest.approx(n * table["wall_time_per_bed"])
            checked += 1
    assert checked >= 2
    assert "Beds for a 95 % half-width within 5 %" in md and "Beds for a 95 % half-width within 10 %" in md


def test_study_report_without_wall_times_says_the_cost_is_the_load_only(study_store):
    tmp, study, graph, store = study_store
    ds = build_dataset(graph, store, read=study_fakes.read_results, study=study)
    result = make_report(ds, tmp / "out2", title="Study quick")
    assert result["bed_count"]["cost_note"].startswith("load phase only")
    assert "Numerical error against run time" not in (tmp / "out2" / "summary.md").read_text()


def test_figures_survive_unknown_wall_times_and_zero_scatter(tmp_path):
    """A study whose runs record no wall time and whose beds agree exactly still gets its
    figures (linear axes where a log axis has nothing positive to show)."""
    from sleeperstudy.report.convergence import bedcount_figure, pareto_figure
    from sleeperstudy.report.convergence_metrics import bed_count_table

    table = bed_count_table({"settlement": [0.004, 0.004], "porosity": [0.4, 0.41]}, math.nan, budget=0.05)
    assert bedcount_figure(table, tmp_path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    conv = convergence_table()
    for r in conv["rows"]:
        r["wall_time"] = 0.0
        r["errors"] = {k: 0.0 for k in ERRORS}
    assert pareto_figure(conv, tmp_path).exists()
