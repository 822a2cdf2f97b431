"""How much run time a study has left, from what its finished runs took (``sleeperstudy status``).

A study that spans sittings needs the question answered before it is asked of a clock: each
phase's runs cost about the same (the same preset, other seeds), so the median time of the
finished runs of a phase, times the runs of that phase still to do, estimates what is left.
The time of a run is its CPU time over its thread count where every finished run of the phase
recorded both: a pause (a stopped process, a sitting's end) adds to the wall time but not to
it; otherwise the wall time. A running or interrupted run counts with the share of its planned simulated time still
ahead (its last progress record's ``run_fraction``); stages that end on a condition plan their
longest time, so for them the share, and the estimate, err high.
"""

from __future__ import annotations

import math
import statistics

from ..config.phases import PHASES


def remaining_run_time(graph, states: dict[str, str], store) -> dict:
    """Per phase: finished runs, the median of their times [s] (``basis`` ``cpu``: CPU time per
    thread, ``wall``: wall time; ``median_wall_s`` beside it), runs to do (pending, failed, or
    the unfinished share of a started one) and the estimated time left [s] (``None`` while no
    run of the phase has a recorded time); ``total_s``: the sum (``None`` if a phase with runs
    to do has no estimate), the time one worker running them in turn would take."""
    walls: dict[str, list[float]] = {}  # per phase, the finished runs' wall times where recorded
    computes: dict[str, list[float | None]] = {}  # their CPU time per thread, None where not recorded
    finished: dict[str, int] = {}
    todo: dict[str, float] = {}
    for node in graph.order():
        state = states[node.key]
        if state == "done":
            summary = store.summary(node.key) or {}
            wall = summary.get("wall_time")
            if wall is not None and math.isfinite(float(wall)):
                walls.setdefault(node.phase, []).append(float(wall))
            computes.setdefault(node.phase, []).append(_compute_time(summary))
            finished[node.phase] = finished.get(node.phase, 0) + 1
            continue
        share = 1.0
        if state in ("running", "interrupted"):
            fraction = (store.progress(node.key) or {}).get("run_fraction")
            if fraction is not None:
                share = min(max(1.0 - float(fraction), 0.0), 1.0)
        todo[node.phase] = todo.get(node.phase, 0.0) + share
    phases = {}
    for phase in [p for p in PHASES if p in finished or p in todo]:
        cpu = computes.get(phase, [])
        wall = walls.get(phase, [])
        basis = "cpu" if cpu and None not in cpu else "wall"
        times = cpu if basis == "cpu" else wall
        median = statistics.median(times) if times else None
        runs = todo.get(phase, 0.0)
        phases[phase] = dict(finished=finished.get(phase, 0), median_s=median, basis=basis,
                             median_wall_s=statistics.median(wall) if wall else None, runs_to_do=runs,
                             left_s=None if median is None and runs > 0 else (median or 0.0) * runs)  # fmt: skip
    lefts = [p["left_s"] for p in phases.values()]
    return {"phases": phases, "total_s": None if None in lefts else sum(lefts)}


def _compute_time(summary: dict) -> float | None:
    """A finished run's CPU time over its threads [s] (None if either was not recorded)."""
    cpu = summary.get("cpu_time")
    threads = (summary.get("health") or {}).get("threads")
    if cpu is None or not threads or not math.isfinite(float(cpu)):
        return None
    return float(cpu) / int(threads)


def remaining_line(estimate: dict, duration) -> str:
    """``left: about 9 h 40 min for one worker (... bed 1 h 12 min of CPU per thread each, 3.0 to do; ...)``."""
    parts = []
    for phase, p in estimate["phases"].items():
        if p["runs_to_do"] <= 0:
            continue
        if p["median_s"] is None:
            each = "none finished yet"
        else:
            kind = "of CPU per thread" if p["basis"] == "cpu" else "of wall time"
            each = f"{duration(p['median_s'])} {kind} each"
        parts.append(f"{phase} {each}, {p['runs_to_do']:.1f} to do")
    if not parts:
        return "left: nothing"
    total = estimate["total_s"]
    head = f"about {duration(total)} for one worker" if total is not None else "not known yet"
    return f"left: {head} (the median of the finished runs per phase: {'; '.join(parts)})"
