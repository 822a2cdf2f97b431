"""How much run time a study has left, from what its finished runs took (``sleeperstudy status``).

A study that spans sittings needs the question answered before it is asked of a clock: each
phase's runs cost about the same (the same preset, other seeds), so the median wall time of
the finished runs of a phase, times the runs of that phase still to do, estimates what is
left. A running or interrupted run counts with the share of its planned simulated time still
ahead (its last progress record's ``run_fraction``); stages that end on a condition plan their
longest time, so for them the share, and the estimate, err high.
"""

from __future__ import annotations

import math
import statistics

from ..config.phases import PHASES


def remaining_run_time(graph, states: dict[str, str], store) -> dict:
    """Per phase: finished runs, the median of their recorded wall times [s], runs to do
    (pending, failed, or the unfinished share of a started one) and the estimated wall time
    left [s] (``None`` while no run of the phase has a recorded time); ``total_s``: the sum
    (``None`` if a phase with runs to do has no estimate), the time one worker running them in
    turn would take."""
    walls: dict[str, list[float]] = {}  # per phase, the finished runs' wall times where recorded
    finished: dict[str, int] = {}
    todo: dict[str, float] = {}
    for node in graph.order():
        state = states[node.key]
        if state == "done":
            wall = (store.summary(node.key) or {}).get("wall_time")
            timed = walls.setdefault(node.phase, [])
            if wall is not None and math.isfinite(float(wall)):
                timed.append(float(wall))
            finished[node.phase] = finished.get(node.phase, 0) + 1
            continue
        share = 1.0
        if state in ("running", "interrupted"):
            fraction = (store.progress(node.key) or {}).get("run_fraction")
            if fraction is not None:
                share = min(max(1.0 - float(fraction), 0.0), 1.0)
        todo[node.phase] = todo.get(node.phase, 0.0) + share
    phases = {}
    for phase in [p for p in PHASES if p in walls or p in todo]:
        done = walls.get(phase, [])
        median = statistics.median(done) if done else None
        runs = todo.get(phase, 0.0)
        phases[phase] = dict(finished=finished.get(phase, 0), median_wall_s=median, runs_to_do=runs,
                             left_s=None if median is None and runs > 0 else (median or 0.0) * runs)  # fmt: skip
    lefts = [p["left_s"] for p in phases.values()]
    return {"phases": phases, "total_s": None if None in lefts else sum(lefts)}


def remaining_line(estimate: dict, duration) -> str:
    """``left: about 14 h 10 min for one worker (bed 1 h 02 min each, 3.4 to do; load ...)``."""
    parts = []
    for phase, p in estimate["phases"].items():
        if p["runs_to_do"] <= 0:
            continue
        each = duration(p["median_wall_s"]) + " each" if p["median_wall_s"] is not None else "none finished yet"
        parts.append(f"{phase} {each}, {p['runs_to_do']:.1f} to do")
    if not parts:
        return "left: nothing"
    total = estimate["total_s"]
    head = f"about {duration(total)} for one worker" if total is not None else "not known yet"
    return f"left: {head} (median wall time of the finished runs per phase: {'; '.join(parts)})"
