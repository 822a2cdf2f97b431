"""Numerical error against run time, one accuracy knob at a time (issue 7).

``run_convergence`` runs one scenario (a preset, a bed seed, ``loading.cycles``) at several
levels of each knob and compares the key outputs of every level with those of the knob's
finest level, the reference. Orchestration only: every run is an ordinary phase run in the
run store (reruns skip finished runs), and every number comes from ``io.results.read_results``
and the phase summaries.

Knobs, by the phase they first change:

- ``load``: ``dt_safety`` (``numerics.dt_safety``), ``dt_fixed`` (``numerics.dt_fixed``:
  divisors of the half load period, so every extreme falls on a step; opt-in), ``skin``
  (``numerics.skin``). Varied in the cyclic load only, from the baseline's placed state
  (``loading.apply_numerics`` gives the placed scene the variant's numerics), so the error
  is the numerical one alone.
- ``placement``: ``stations`` (``sleeper.stations``). A new placement on the baseline's bed,
  the same physical sleeper: node density and link modulus rescaled so that mass and the
  static cantilever bending stiffness equal the base mesh's (``sleeper_for_stations``).
- ``bed``: ``rainfall_E`` (``rainfall.E``; reference = the ballast E, no scaling),
  ``free_speed`` (``compaction.free_speed``; reference = ``compaction.plate_speed``, the
  thesis's constant speed), ``scale`` (``clump.scale``; expensive, opt-in). A new bed: its
  error includes the bed-to-bed randomness, so the measured scatter of ``scatter_beds`` beds
  is reported next to it (``noise``).

Key outputs of a load run (``key_outputs``), all at the last load maximum unless stated:
settlement (mean of the left and right railhead), contacts (and at the last minimum), the
change of the bottom profile since the start of cyclic loading, the pressure bins, the
force-balance offset, and the bed porosity (whole bed, interior box).

Errors against the reference (``errors``): settlement |s - s_ref| [mm] and relative to
|s_ref|; contacts |n - n_ref| and relative to n_ref (for the budget, the error beyond one
contact, max(|n - n_ref| - 1, 0) / n_ref: a count resolves one contact); profile RMS
difference [mm] on the reference's stations (linear interpolation when the stations differ)
and relative to max |profile_ref|; pressure ||p - p_ref|| / ||p_ref||; force balance
|o - o_ref| in percentage points; porosity |phi - phi_ref| and relative. The recommendation
for an error budget b (``recommend``) is, per knob, the cheapest level whose relative errors
(``BUDGET``) are all <= b; a level within twice the chaos floor, or for a bed knob within
the bed-to-bed noise, also qualifies (flagged).

The chaos floor (``floor_level``, opt-in): each knob's reference run once more with a
perturbation of 1e-6 (relative) that changes no accuracy (dt_safety, or dt_fixed when set,
for a load knob; the sleeper's drop gap for a placement knob). A granular packing is chaotic, so two equally
accurate runs drift apart; a level's error at or below this floor is not a numerical error
that refinement can remove. A bed knob's floor is the bed-to-bed scatter.

Bed-count cost (``bed_count_table``): for a key output with sample standard deviation s over
N beds, SE(n) = s / sqrt(n) and the 95 % half-width t_{0.975, n-1} s / sqrt(n) (Student t) for
n = 2 .. n_max (rows with n > N are projections with the same s), against the total run
time n x (mean wall time of bed + placement + load per bed).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config.models import RunConfig
from ..config.phases import phase_spec
from ..report.convergence_metrics import (
    BUDGET,
    ERRORS,
    NOISE_FACTOR,
    OUTPUTS,
    bed_count_table,
    errors,
    is_monotonic,
    noise_levels,
    recommend,
    to_dataset,
)
from .plan import (
    DEFAULT_KNOBS,
    FLOOR_NUDGE,
    KNOBS,
    MESH_KNOBS,
    SCOPES,
    ConvergenceError,
    Level,
    floor_level,
    plan,
)
from .runs import (
    chain_keys,
    chain_steps,
    chain_walls,
    critical_step,
    ensure_level,
    level_keys,
    outputs_of,
    short_hash,
    wall_time,
)
from .warmup import warm_up


def _run_row(lv: Level, store, log) -> tuple[dict, dict | None]:
    """Run (or reuse) one level; its table row and key outputs (None if it failed)."""
    row = {"knob": lv.knob.name, "field": lv.knob.field, "scope": lv.knob.scope, "unit": lv.knob.unit,
           "level": lv.value, "is_reference": lv.is_reference, "status": "done", "error": None}  # fmt: skip
    if lv.knob.name in MESH_KNOBS:
        row["sleeper_internal"] = {"rho": lv.config.sleeper.internal.rho, "E": lv.config.sleeper.internal.E}
    try:
        keys = ensure_level(lv, store, log)
        walls = chain_walls(store, keys)
        own = SCOPES[: SCOPES.index(lv.knob.scope) + 1]
        steps = chain_steps(store, keys)
        row.update(runs=keys, wall=walls, wall_time=sum(walls[ph] for ph in own),
                   wall_time_chain=sum(walls.values()), steps=steps,
                   sphere_steps=steps["spheres"] * sum(steps[ph] for ph in own))  # fmt: skip
        return row, outputs_of(store, keys)
    except (KeyboardInterrupt, ConvergenceError):
        raise
    except Exception as e:  # noqa: BLE001 - an unstable or failing level is a result, not a crash
        row.update(status="failed", error=" ".join(str(e).split()) or type(e).__name__, runs=level_keys(lv),
                   wall_time=math.nan, wall_time_chain=math.nan)  # fmt: skip
        log(f"{lv.knob.name}={lv.value:g}: failed: {row['error']}")
        return row, None


def _judge(rows: list[dict], outputs: dict[int, dict], noise: dict[str, float], floors: dict[str, dict],
           budget: float) -> dict[str, dict[str, bool]]:  # fmt: skip
    """Fill every row's outputs, errors (against its knob's reference), bed-noise ratios and,
    where the knob's chaos floor was measured, whether each budgeted error is within the budget
    or within ``NOISE_FACTOR`` x the floor's; return per knob which errors fall monotonically
    from coarse to fine."""
    monotonic: dict[str, dict[str, bool]] = {}
    for name in dict.fromkeys(r["knob"] for r in rows):
        idx = [i for i, r in enumerate(rows) if r["knob"] == name]
        ref_i = next(i for i in idx if rows[i]["is_reference"])
        for i in idx:
            r = rows[i]
            if i not in outputs or ref_i not in outputs:
                r["errors"] = {k: math.nan for k in ERRORS}
                continue
            r["outputs"] = {k: outputs[i][k] for k in OUTPUTS}
            r["errors"] = errors(outputs[i], outputs[ref_i])
            if r["scope"] == "bed" and noise:
                ratios = {k: r["errors"][k] / noise[k] for k in noise if math.isfinite(noise[k]) and noise[k] > 0}
                r["noise_ratio"] = ratios
                r["within_noise"] = bool(ratios) and all(v <= NOISE_FACTOR for v in ratios.values())
            fe = (floors.get(name) or {}).get("errors")
            if fe and not r["is_reference"]:
                r["within_floor"] = all(
                    r["errors"][k] <= max(budget, NOISE_FACTOR * fe[k]) for k in BUDGET if math.isfinite(fe[k])
                )
        coarse = [rows[i]["errors"] for i in idx if i != ref_i]
        monotonic[name] = {k: is_monotonic([e[k] for e in coarse]) for k in ERRORS}
    return monotonic


def run_convergence(
    base: RunConfig,
    knobs: Sequence[str] = DEFAULT_KNOBS,
    levels: dict[str, list[float]] | None = None,
    store_root: Path | str = "runs",
    budget: float = 0.05,
    scatter_beds: int | None = None,
    floor: bool = False,
    log: Callable[[str], None] = lambda s: None,
    dry_run: bool = False,
    warm: bool = True,
) -> dict[str, Any]:
    """Run (or reuse) every level of ``knobs`` on ``base`` and tabulate error and wall time.

    ``scatter_beds``: beds (seeds base.seed, base.seed + 1, ...) at the base settings whose
    scatter is reported next to the numerical error (default 3 when a bed knob is selected,
    else 0). ``floor``: also measure each knob's chaos floor (:func:`floor_level`). ``warm``:
    when anything is to run, compile every kernel first (:func:`warm_up`) so that no wall time
    includes compilation. Writes ``convergence-<id>.json`` and ``.nc`` into the store; returns
    the table.

    Long because it is the one sequence of the command: plan, run, floor, judge, recommend,
    write; each step calls out.
    """
    from ..study.store import RunStore

    if not budget > 0:
        raise ConvergenceError(f"--budget: {budget} -- must be a relative error > 0 (e.g. 0.05)")
    store = RunStore(store_root)
    todo = plan(base, knobs, levels)
    if scatter_beds is None:
        scatter_beds = 3 if any(lv.knob.scope == "bed" for lv in todo) else 0
    if scatter_beds < 0 or scatter_beds == 1:
        raise ConvergenceError(f"--scatter-beds: {scatter_beds} -- must be 0 or >= 2")
    seeds = [base.seed + i for i in range(scatter_beds)]
    scatter_levels = [Level(KNOBS["dt_safety"], s, False, base.model_copy(update={"seed": s})) for s in seeds]
    floors = [f for f in (floor_level(lv) for lv in todo if lv.is_reference) if f] if floor else []
    deferred = "dt_fixed" in knobs and not (levels or {}).get("dt_fixed")
    if deferred and store.state(chain_keys(base)["placement"]) == "done":  # dt_fixed levels known now
        todo = plan(base, knobs, levels, critical_step(store, chain_keys(base)))
        floors = [f for f in (floor_level(lv) for lv in todo if lv.is_reference) if f] if floor else []
        deferred = False
    if dry_run:
        listed = [(lv.knob.name, lv) for lv in todo] + [("floor", lv) for lv in floors]
        listed += [("scatter", lv) for lv in scatter_levels]
        rows = []
        for what, lv in listed:
            keys = level_keys(lv)
            rows.append({"knob": lv.knob.name if what != "scatter" else "scatter", "what": what,
                         "level": lv.value, "is_reference": lv.is_reference,
                         "runs": {ph: [keys[ph], store.state(keys[ph])] for ph in SCOPES}})  # fmt: skip
        if deferred and not any(r["knob"] == "dt_fixed" for r in rows):
            rows.append({"knob": "dt_fixed", "what": "dt_fixed", "level": None, "is_reference": False,
                         "runs": {"placement": [chain_keys(base)["placement"], "levels once it is done"]}})  # fmt: skip
        return {"dry_run": True, "store": str(store_root), "rows": rows}

    t_start, load_start = time.time(), os.getloadavg()
    everything = [Level(KNOBS["dt_safety"], base.numerics.dt_safety, False, base), *todo, *floors, *scatter_levels]
    pending = deferred or any(store.state(k) != "done" for lv in everything for k in level_keys(lv).values())
    warm_time = None
    if warm and pending:
        log("compiling the kernels on a tiny box (no measured run includes compilation)")
        warm_time = warm_up(base.numerics.threads)
    base_keys = ensure_level(Level(KNOBS["dt_safety"], base.numerics.dt_safety, False, base), store, log)
    if deferred:
        todo = plan(base, knobs, levels, critical_step(store, base_keys))
        floors = [f for f in (floor_level(lv) for lv in todo if lv.is_reference) if f] if floor else []
    rows, outputs = [], {}
    for i, lv in enumerate(todo):
        row, out = _run_row(lv, store, log)
        rows.append(row)
        if out is not None:
            outputs[i] = out

    scatter = None
    if seeds:
        scatter_out, walls = [], []
        for lv in scatter_levels:
            keys = ensure_level(lv, store, log)
            scatter_out.append(outputs_of(store, keys))
            walls.append(sum(chain_walls(store, keys).values()))
        values = {name: [o[name] for o in scatter_out] for name in OUTPUTS}
        scatter = bed_count_table(values, float(np.mean(walls)), budget=budget)
        scatter.update(seeds=seeds, wall_time_per_bed_each=walls, noise=noise_levels(scatter_out))
    floor_rows = {}
    for fl in floors:
        ref_i = next(i for i, r in enumerate(rows) if r["knob"] == fl.knob.name and r["is_reference"])
        row, out = _run_row(fl, store, log)
        if out is not None and ref_i in outputs:
            row["errors"] = errors(out, outputs[ref_i])
        row.update(is_floor=True, nudge=FLOOR_NUDGE)
        floor_rows[fl.knob.name] = row
    monotonic = _judge(rows, outputs, scatter["noise"] if scatter else {}, floor_rows, budget)

    result = {
        "base": {"preset": base.preset, "seed": base.seed, "cycles": base.loading.cycles, "fmax": base.loading.fmax,
                 "frequency": base.loading.frequency, "runs": base_keys, "config": base.model_dump(mode="json")},
        "knobs": {n: {"field": KNOBS[n].field, "scope": KNOBS[n].scope, "doc": KNOBS[n].doc} for n in knobs},
        "reference": "per knob, its finest level",
        "budget": budget,
        "rows": rows,
        "floor": floor_rows,
        "recommendation": recommend(rows, budget),
        "monotonic": monotonic,
        "scatter": scatter,
        "machine": {"cpus": os.cpu_count(), "numba_threads": os.environ.get("NUMBA_NUM_THREADS"),
                    "load_average_start": load_start, "load_average_end": os.getloadavg(), "warm_up": warm_time,
                    "wall_time_this_call": time.time() - t_start},
    }  # fmt: skip
    result["id"] = short_hash({"base": phase_spec(base, "load"), "plan": [(lv.knob.name, lv.value) for lv in todo],
                          "seeds": seeds, "floor": floor})  # fmt: skip
    return write_result(result, store_root)


def write_result(result: dict, store_root: Path | str) -> dict:
    """``<store>/convergence-<id>.json`` and ``.nc``; adds their paths to ``result``."""
    import json

    from ..study.store import write_json_atomic

    root = Path(store_root)
    root.mkdir(parents=True, exist_ok=True)
    stem = root / f"convergence-{result['id']}"
    result = _clean(result) | {"json": str(stem) + ".json", "netcdf": str(stem) + ".nc"}
    write_json_atomic(Path(result["json"]), json.loads(json.dumps(result, default=float)))
    from ..io.netcdf import write_netcdf

    write_netcdf(to_dataset(result), result["netcdf"])
    return result


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def find_results(store_root: Path | str) -> list[dict]:
    """Every ``convergence-*.json`` in the store, newest first."""
    import json

    root = Path(store_root)
    files = sorted(root.glob("convergence-*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    out = []
    for f in files:
        try:
            out.append(json.loads(f.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            continue
    return out


def study_upstream_walls(graph, store) -> dict[int, float]:
    """Per bed seed of a study: wall time of its bed plus the mean of its placements [s]."""
    out: dict[int, float] = {}
    for bed in graph.by_phase("bed"):
        places = [n for n in graph.by_phase("placement") if n.parent == bed.key]
        pw = [wall_time(store, p.key) for p in places]
        out[int(bed.config.seed)] = wall_time(store, bed.key) + (float(np.mean(pw)) if pw else 0.0)
    return out
