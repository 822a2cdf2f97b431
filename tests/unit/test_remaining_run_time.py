"""What `sleeperstudy status` says a study has left: the median wall time of each phase's
finished runs times the runs still to do, a started run counted by its unfinished share."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from sleeperstudy.study.progress_lines import duration
from sleeperstudy.study.remaining import remaining_line, remaining_run_time


class Store:
    def __init__(self, walls: dict[str, float], fractions: dict[str, float]) -> None:
        self.walls, self.fractions = walls, fractions

    def summary(self, key):
        return {"wall_time": self.walls[key]} if key in self.walls else None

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
    assert bed["finished"] == 3 and bed["median_wall_s"] == 200.0
    assert bed["runs_to_do"] == pytest.approx(1.75)
    assert bed["left_s"] == pytest.approx(350.0)
    assert left["phases"]["load"] == {"finished": 1, "median_wall_s": 50.0, "runs_to_do": 0.0, "left_s": 0.0}
    assert left["total_s"] == pytest.approx(350.0)
    line = remaining_line(left, duration)
    assert line.startswith("left: about 5 min 50 s for one worker") and "bed 3 min 20 s each, 1.8 to do" in line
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
