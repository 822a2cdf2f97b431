"""What a study cost: every finished run's steps, wall time and CPU time, and their sums per
phase and in all (summary.md "Run time").

The wall time of a run counts every sitting of it, with whatever else the machine ran (other
runs, pauses); the CPU time is the run's own compute, which neither a pause nor a wait
counts (protocols.job). A run begun by a version that did not count CPU time has none, and the
CPU sums say how many runs they cover.
"""

from __future__ import annotations

import math
from typing import Any

from .convergence import _f, _table

HOUR = 3600.0


def run_times(graph, store) -> list[dict[str, Any]]:
    """One row per finished run of ``graph`` in ``store``, in the graph's order: key, phase, bed
    seed, F_max [kN] (loads), own steps (its stages'), wall time and CPU time [s] (None if not
    counted), threads, and the host that finished it (runs joined from archives may come from
    several machines)."""
    rows = []
    for node in graph.order():
        s = store.summary(node.key)
        if not s:
            continue
        cpu = s.get("cpu_time")
        rows.append(
            dict(
                run=node.key,
                phase=node.phase,
                seed=int(node.config.seed),
                fmax_kN=node.config.loading.fmax / 1e3 if node.phase == "load" else None,
                steps=int(sum(int(st.get("steps", 0)) for st in s.get("stages", []))),
                wall_time=float(s.get("wall_time", math.nan)),
                cpu_time=None if cpu is None else float(cpu),
                threads=(s.get("health") or {}).get("threads"),
                host=store.status(node.key).get("host"),
            )
        )
    return rows


def run_time_totals(rows: list[dict]) -> dict[str, dict[str, Any]]:
    """Per phase and for ``all``: runs, steps, the sum of the wall times, the sum of the CPU times
    of the runs that have one, and how many do."""
    out: dict[str, dict[str, Any]] = {}
    for key in [r["phase"] for r in rows] + ["all"]:
        sel = [r for r in rows if key in ("all", r["phase"])]
        cpu = [r["cpu_time"] for r in sel if r["cpu_time"] is not None]
        out[key] = dict(runs=len(sel), steps=sum(r["steps"] for r in sel), wall_time=sum(r["wall_time"] for r in sel),
                        cpu_time=sum(cpu), cpu_runs=len(cpu))  # fmt: skip
    return out


def run_time_section(rows: list[dict]) -> list[str]:
    """Markdown: the run table and the sums (nothing when no run has finished)."""
    if not rows:
        return []

    def seconds(v):
        return "n/a" if v is None else _f(v, ".0f")

    def both(v):
        return "n/a" if v is None else f"{_f(v, '.0f')} s = {_f(v / HOUR, '.2f')} h"

    lines = ["## Run time", ""]
    body = [[r["run"], r["phase"], str(r["seed"]), "" if r["fmax_kN"] is None else _f(r["fmax_kN"], "g"),
             str(r["steps"]), seconds(r["wall_time"]), seconds(r["cpu_time"]), str(r["threads"] or ""),
             str(r.get("host") or "")] for r in rows]  # fmt: skip
    lines += _table(["run", "phase", "bed", "F_max [kN]", "steps", "wall [s]", "CPU [s]", "threads", "host"], body)
    totals = run_time_totals(rows)
    body = []
    for k, t in totals.items():
        cpu = both(t["cpu_time"] if t["cpu_runs"] else None)
        body.append([k, str(t["runs"]), str(t["steps"]), both(t["wall_time"]), f"{cpu} ({t['cpu_runs']} runs)"])
    lines += ["", *_table(["phase", "runs", "steps", "wall time, summed", "CPU time, summed"], body)]
    lines += [
        "",
        "Wall time: every sitting of a run, with whatever else the machine ran meanwhile (other runs, "
        "pauses); the sum is the run time of one worker doing them in turn. CPU time: the run's own "
        "compute (one thread: about its wall time on an idle core); n/a for a run begun by a version "
        "that did not count it.",
        "",
    ]
    return lines
