"""The study report's "Run time": each finished run's own steps, wall and CPU time from its
summary, and sums per phase that say how many runs the CPU sum covers; fake phase runners."""

from __future__ import annotations

import json
import socket
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study  # noqa: E402
from sleeperstudy.io.netcdf import build_dataset  # noqa: E402
from sleeperstudy.report import make_report  # noqa: E402
from sleeperstudy.report.run_time import run_time_section, run_time_totals, run_times  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"


@pytest.fixture(scope="module")
def timed_store(tmp_path_factory):
    """The quick study run by the fakes, each summary then given stages, a wall time and (but
    for the first load, as if begun by an older version) a CPU time."""
    tmp = tmp_path_factory.mktemp("timed")
    study = load_study(STUDIES / "quick.toml")
    graph, store = build_graph(study.expand()), RunStore(tmp / "runs")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok
    given = {}
    for i, node in enumerate(graph.order()):
        stages = [{"name": "a", "steps": 100 * (i + 1)}, {"name": "b", "steps": 7}]
        cpu = None if node.key == graph.by_phase("load")[0].key else 50.0 + i
        path = store.run_dir(node.key) / "summary.json"
        data = json.loads(path.read_text())
        path.write_text(json.dumps(data | {"stages": stages, "wall_time": 60.0 + i, "cpu_time": cpu,
                                           "health": {"threads": 1}}))  # fmt: skip
        given[node.key] = (100 * (i + 1) + 7, 60.0 + i, cpu)
    return tmp, study, graph, store, given


def test_every_finished_run_gets_its_own_steps_wall_and_cpu_time(timed_store):
    _, _, graph, store, given = timed_store
    rows = run_times(graph, store)
    assert [r["run"] for r in rows] == [n.key for n in graph.order()]
    for r in rows:
        steps, wall, cpu = given[r["run"]]
        assert (r["steps"], r["wall_time"], r["cpu_time"], r["threads"]) == (steps, wall, cpu, 1)
        assert (r["fmax_kN"] is not None) == (r["phase"] == "load")
        assert r["host"] == socket.gethostname()  # the machine that finished it, from its status


def test_the_sums_count_every_wall_time_and_say_how_many_cpu_times_they_hold(timed_store):
    _, _, graph, store, given = timed_store
    rows = run_times(graph, store)
    totals = run_time_totals(rows)
    assert totals["all"]["runs"] == len(given) == sum(totals[p]["runs"] for p in ("bed", "placement", "load"))
    assert totals["all"]["wall_time"] == pytest.approx(sum(w for _, w, _ in given.values()))
    assert totals["all"]["steps"] == sum(s for s, _, _ in given.values())
    known = [c for _, _, c in given.values() if c is not None]
    assert totals["all"]["cpu_runs"] == len(known) == len(given) - 1
    assert totals["all"]["cpu_time"] == pytest.approx(sum(known))
    assert totals["load"]["cpu_runs"] == totals["load"]["runs"] - 1
    md = "\n".join(run_time_section(rows))
    assert "## Run time" in md and "n/a" in md  # the load without a CPU time
    assert f"({len(known)} runs)" in md
    assert run_time_section([]) == []


def test_the_report_carries_the_run_time_section_and_numbers(timed_store):
    tmp, study, graph, store, given = timed_store
    ds = build_dataset(graph, store, read=study_fakes.read_results, study=study)
    result = make_report(ds, tmp / "out", title="Study quick", run_times=run_times(graph, store))
    assert "## Run time" in (tmp / "out" / "summary.md").read_text()
    assert result["run_times"]["totals"]["all"]["runs"] == len(given)
