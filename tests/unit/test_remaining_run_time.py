"""What `sleeperstudy status` says a study has left: the median time of each phase's finished
runs (CPU time per thread where recorded, else wall time) times the runs still to do, a
started run counted by its unfinished share."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from sleeperstudy.study.progress_lines import duration
from sleeperstudy.study.remaining import remaining_line, remaining_run_time


class Store:
    def __init__(self, walls: dict[str, float], fractions: dict[str, float], cpu: dict | None = None) -> None:
        self.walls, self.fractions, self.cpu = walls, fractions, cpu or {}

    def summary(self, key):
        if key not in self.walls:
            return None
        out = {"wall_time": self.walls[key]}
        if key in self.cpu:
            out.update(cpu_time=self.cpu[key][0], health={"threads": self.cpu[key][1]})
        return out

    def progress(self, key):
        return {"run_fraction": self.fractions[key]} if key in self.fractions else None


def _graph(nodes):
    return SimpleNamespace(order=lambda: [SimpleNamespace(key=k, phase=p) for k, p in nodes])


def test_left_is_the_phase_median_times_the_runs_to_do_and_a_started_run_counts_its_share():
    graph = _graph([("b1", "bed"), ("b2", "bed"), ("b3", "bed"), ("b4", "bed"), ("b5", "bed"), ("l1", "load")])
    states = {"b1": "done", "b2": "done", "b3": "done", "b4": "interrupted", "b5": "pending", "l1": "done"}
    store = Store({"b1": 100.0, "b2": 300.0, "b3": 200.0, "l1": 50.0}, {"b4": 0.25})
    left = remaining_run_time(graph, states, store)
    bed = left["phases"]["bed"]
    assert bed["finished"] == 3 and bed["median_s"] == 200.0 and bed["basis"] == "wall"
    assert bed["runs_to_do"] == pytest.approx(1.75)
    assert bed["left_s"] == pytest.approx(350.0)
    assert left["phases"]["load"]["runs_to_do"] == 0.0 and left["phases"]["load"]["left_s"] == 0.0
    assert left["total_s"] == pytest.approx(350.0)
    line = remaining_line(left, duration)
    assert line.startswith("left: about 5 min 50 s for one worker")
    assert "bed 3 min 20 s of wall time each, 1.8 to do" in line
    assert "load" not in line  # nothing left to do there


def test_a_phase_with_runs_to_do_and_none_finished_leaves_the_total_unknown():
    graph = _graph([("b1", "bed"), ("p1", "placement"), ("l1", "load")])
    states = {"b1": "done", "p1": "running", "l1": "pending"}
    left = remaining_run_time(graph, states, Store({"b1": 60.0}, {}))
    assert left["phases"]["placement"]["left_s"] is None and left["total_s"] is None
    line = remaining_line(left, duration)
    assert line.startswith("left: not known yet") and "placement none finished yet, 1.0 to do" in line


def test_a_finished_study_has_nothing_left():
    graph = _graph([("b1", "bed")])
    left = remaining_run_time(graph, {"b1": "done"}, Store({"b1": 60.0}, {}))
    assert left["total_s"] == 0.0 and remaining_line(left, duration) == "left: nothing"


def test_cpu_time_per_thread_is_the_basis_when_every_finished_run_of_the_phase_recorded_it():
    """A run paused for an hour has that hour in its wall time, not in its CPU time."""
    graph = _graph([("b1", "bed"), ("b2", "bed"), ("b3", "bed"), ("l1", "load"), ("l2", "load"), ("l3", "load")])
    states = {"b1": "done", "b2": "done", "b3": "pending", "l1": "done", "l2": "done", "l3": "pending"}
    walls = {"b1": 3600.0 + 1000.0, "b2": 1100.0, "l1": 500.0, "l2": 700.0}  # b1 paused for an hour
    cpu = {"b1": (1800.0, 2), "b2": (2200.0, 2), "l1": (400.0, 1)}  # l2 from a version without CPU time
    left = remaining_run_time(graph, states, Store(walls, {}, cpu))
    bed, load = left["phases"]["bed"], left["phases"]["load"]
    assert bed["basis"] == "cpu" and bed["median_s"] == pytest.approx(1000.0) and bed["left_s"] == pytest.approx(1000.0)
    assert bed["median_wall_s"] == pytest.approx(2850.0)
    assert load["basis"] == "wall" and load["left_s"] == pytest.approx(600.0)
    line = remaining_line(left, duration)
    assert "bed 16 min 40 s of CPU per thread each, 1.0 to do" in line and "load 10 min 00 s of wall time each" in line
