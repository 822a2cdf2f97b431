"""Report of ``sleeperstudy convergence``: the error-against-run-time plot with its Pareto
front, the error table and the recommendation, and the bed-count cost (how the 95 % interval
of a study mean narrows with the number of beds, against the total run time).

``write_report(result, out)`` writes ``convergence.md`` and the figures for one convergence
table; ``study_sections`` gives the study report (:func:`sleeperstudy.report.make_report`)
the same sections for its own beds and for the convergence tables found in its store.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .convergence_metrics import BUDGET, bed_count_table


def zero_level(values) -> float:
    """Where errors of exactly 0 (the references) are drawn on a log axis: a third of the
    smallest positive error (1e-4 when there is none)."""
    pos = [v for v in values if v is not None and math.isfinite(v) and v > 0]
    return min(pos) / 3 if pos else 1e-4


def _log_axes(ax) -> None:
    """Log scales on the axes whose plotted data has positive finite values (else linear)."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    xs, ys = [], []
    for line in ax.get_lines():
        if line.get_transform() != ax.transData:
            continue  # axhline: x in axes coordinates, no data extent
        xs += list(np.asarray(line.get_xdata(), float))
        ys += list(np.asarray(line.get_ydata(), float))
    for coll in ax.collections:
        off = np.asarray(coll.get_offsets(), float).reshape(-1, 2)
        xs += list(off[:, 0])
        ys += list(off[:, 1])

    def positive(v):
        v = np.asarray(v, float)
        return bool((np.isfinite(v) & (v > 0)).any())

    if positive(xs):
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    if positive(ys):
        ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")


# relative budgets of the study report's bed-count table: 5 % and the 10 % a settlement study
# is usually asked for
REPORT_BUDGETS = (0.05, 0.10)


def pareto_front(times: list[float], errs: list[float]) -> list[bool]:
    """True for the points no other point beats: none has time <= and error <= with one strict."""
    t, e = np.asarray(times, float), np.asarray(errs, float)
    ok = np.isfinite(t) & np.isfinite(e)
    out = []
    for i in range(t.size):
        if not ok[i]:
            out.append(False)
            continue
        better = ok & (t <= t[i]) & (e <= e[i]) & ((t < t[i]) | (e < e[i]))
        out.append(not bool(better.any()))
    return out


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, name: str) -> Path:
    path = Path(out) / name
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    _plt().close(fig)
    return path


def _rows(result: dict) -> list[dict]:
    return [r for r in result["rows"] if r["status"] == "done" and r.get("wall_time") is not None]


def pareto_figure(result: dict, out: Path, name: str = "convergence_pareto.png") -> Path:
    """Largest budgeted relative error against the wall time of the phases each knob changes;
    per knob its levels, its Pareto front (line) and the recommended level (star)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    rows = _rows(result)
    rec = result.get("recommendation", {})
    floors = [(f.get("errors") or {}).get("worst_rel") for f in (result.get("floor") or {}).values()]
    zero = zero_level([r["errors"]["worst_rel"] for r in rows] + floors)
    for colour, knob in zip(plt.cm.tab10.colors, dict.fromkeys(r["knob"] for r in rows)):
        group = [r for r in rows if r["knob"] == knob]
        t = [r["wall_time"] for r in group]
        e = [max(r["errors"]["worst_rel"] or 0.0, zero) for r in group]
        ax.scatter(t, e, color=colour, label=knob, zorder=3)
        for r, ti, ei in zip(group, t, e):
            ax.annotate(f"{r['level']:g}" + (" (ref)" if r["is_reference"] else ""), (ti, ei), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")  # fmt: skip
        front = sorted((ti, ei) for ti, ei, f in zip(t, e, pareto_front(t, e)) if f)
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color=colour, lw=1, alpha=0.7)
        fl = (result.get("floor") or {}).get(knob, {}).get("errors") or {}
        if fl.get("worst_rel") is not None:
            ax.axhline(max(fl["worst_rel"], zero), color=colour, ls=":", lw=1)
        best = rec.get(knob, {}).get("level")
        for r, ti, ei in zip(group, t, e):
            if best is not None and r["level"] == best:
                ax.scatter([ti], [ei], marker="*", s=180, facecolor="none", edgecolor=colour, zorder=4)
    ax.axhline(result["budget"], color="red", ls="--", lw=1, label=f"budget {100 * result['budget']:g} %")
    _log_axes(ax)
    ax.set(xlabel="wall time of the phases the knob changes [s]", ylabel="largest relative error [-]")
    b = result["base"]
    ax.set_title(f"Error against run time: preset {b['preset']}, bed {b['seed']}, {b['cycles']} cycle(s)\n"
                 f"lines: Pareto front per knob; star: recommended; dotted: chaos floor; 0 drawn at {zero:.2g}",
                 fontsize=8)  # fmt: skip
    ax.legend(fontsize=7)
    return _save(fig, out, name)


_PANELS = (
    ("settlement_rel", "settlement (rel.)"),
    ("contacts_max_rel", "contacts at max (rel.)"),
    ("deflection_rel", "profile change RMS (rel.)"),
    ("pressure_rel", "pressure bins RMS (rel.)"),
    ("force_balance_rel", "force balance (fraction)"),
    ("porosity_rel", "porosity (rel.)"),
)


def errors_figure(result: dict, out: Path, name: str = "convergence_errors.png") -> Path:
    """Each budgeted error against the wall time, one panel per output, one colour per knob."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.5), sharex=True)
    rows = _rows(result)
    zero = zero_level([r["errors"].get(k) for r in rows for k, _ in _PANELS])
    for ax, (key, label) in zip(axes.ravel(), _PANELS):
        plotted = False
        for colour, knob in zip(plt.cm.tab10.colors, dict.fromkeys(r["knob"] for r in rows)):
            group = [r for r in rows if r["knob"] == knob and r["errors"].get(key) is not None]
            if not group or (key.startswith("porosity") and group[0]["scope"] != "bed"):
                continue  # a load or placement knob keeps the bed: no porosity error
            levels = [r for r in group if not r["is_reference"]]
            ax.plot([r["wall_time"] for r in levels], [max(r["errors"][key], zero) for r in levels], "o-",
                    color=colour, ms=4, lw=1, label=knob)  # fmt: skip
            refs = [r for r in group if r["is_reference"]]
            ax.plot([r["wall_time"] for r in refs], [zero] * len(refs), "x", color=colour, ms=6)
            plotted = True
        ax.axhline(result["budget"], color="red", ls="--", lw=0.8)
        if not plotted:
            ax.text(0.5, 0.5, "no knob changes it", ha="center", va="center", transform=ax.transAxes, fontsize=8)
        _log_axes(ax)
        ax.set_title(label, fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes[1]:
        ax.set_xlabel("wall time [s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Errors against the knob's reference (red: budget; x: the reference, its 0 drawn at {zero:.2g})",
                 fontsize=9)  # fmt: skip
    return _save(fig, out, name)


# output name -> (label, display unit, scale from SI) for the bed-count tables
_BED_LABELS = {
    "settlement": ("settlement at the last maximum", "mm", 1e3),
    "contacts_max": ("contacts at the last maximum", "-", 1.0),
    "contacts_min": ("contacts at the last minimum", "-", 1.0),
    "force_balance": ("force-balance offset", "%", 100.0),
    "porosity": ("porosity (whole bed)", "-", 1.0),
    "porosity_interior": ("porosity (interior box)", "-", 1.0),
}


_BED_COST = ["settlement", "contacts_max", "force_balance", "porosity_interior"]


def bedcount_figure(table: dict, out: Path, labels: dict | None = None, name: str = "bedcount_cost.png") -> Path:
    """95 % half-width of each study mean (relative to |mean|; the force balance absolute)
    against the total run time of n beds; measured n solid, projected dashed."""
    plt = _plt()
    labels = labels or _BED_LABELS
    fig, ax = plt.subplots(figsize=(7, 4))
    rows = table["rows"]
    for colour, (key, (label, _, _)) in zip(plt.cm.tab10.colors, labels.items()):
        if key not in table["stats"] or table["stats"][key]["std"] is None:
            continue
        t = np.array([r["wall_time"] for r in rows], float)
        h = np.array([np.nan if r[key]["rel_half_width"] is None else r[key]["rel_half_width"] for r in rows], float)
        proj = np.array([r["projected"] for r in rows])
        n_meas = int((~proj).sum())
        ax.plot(t[:n_meas], h[:n_meas], "o-", color=colour, ms=3, label=label)
        ax.plot(t[max(n_meas - 1, 0):], h[max(n_meas - 1, 0):], "--", color=colour, lw=1)  # fmt: skip
    if table.get("budget"):
        ax.axhline(table["budget"], color="red", ls="--", lw=1, label=f"budget {100 * table['budget']:g} %")
    _log_axes(ax)
    for r in rows[:: max(1, len(rows) // 8)]:
        ax.annotate(f"n={r['n']}", (r["wall_time"], ax.get_ylim()[0]), fontsize=6, rotation=90, va="bottom")
    ax.set(xlabel="total run time of n beds [s]", ylabel="95 % half-width of the mean (relative) [-]")
    ax.set_title(f"Bed-to-bed error of a study mean against run time ({table['measured_beds']} beds measured, "
                 "dashed: projected with the same scatter)", fontsize=8)  # fmt: skip
    ax.legend(fontsize=7)
    return _save(fig, out, name)


def _f(v: Any, spec: str = ".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"] + [
        "| " + " | ".join(r) + " |" for r in rows
    ]


def _error_cells(e: dict) -> list[str]:
    """The error columns a level row and a floor row share (settlement to force balance)."""
    return [
        f"{_f(e.get('settlement_mm'), '.3f')} ({_f(e.get('settlement_rel'), '.2g')})",
        f"{_f(e.get('contacts_max_abs'), '.0f')} / {_f(e.get('contacts_min_abs'), '.0f')}",
        f"{_f(e.get('deflection_rms_mm'), '.3f')} ({_f(e.get('deflection_rel'), '.2g')})",
        _f(e.get("pressure_rel"), ".3f"), _f(e.get("force_balance_pp"), ".3f"),
    ]  # fmt: skip


def _cost_cells(r: dict) -> list[str]:
    """Wall time of the knob's phases, of the chain, and sphere-steps [1e6]."""
    steps = r.get("sphere_steps")
    return [_f(r.get("wall_time"), ".1f"), _f(r.get("wall_time_chain"), ".1f"),
            _f(None if steps is None else steps / 1e6, ".0f")]  # fmt: skip


def _error_rows(r: dict, result: dict, budget: float) -> list[list[str]]:
    """The table rows of one level: the level itself, and the chaos floor after a reference."""
    e = r.get("errors") or {}
    if r["status"] != "done":
        return [[r["knob"], _f(r["level"], "g"), "", "", "", "failed", r["error"] or ""] + [""] * 7]
    ok = r["is_reference"] or (e.get("worst_rel") is not None and e["worst_rel"] <= budget)
    flag = "ref" if r["is_reference"] else "yes" if ok else "floor" if r.get("within_floor") else "noise" if (
        r.get("within_noise")
    ) else "no"  # fmt: skip
    rows = [[r["knob"], _f(r["level"], "g")] + _cost_cells(r) + _error_cells(e) + [
        _f(e.get("porosity_abs"), ".4f"), _f(e.get("worst_rel"), ".3f"), flag,
        _f(max((r.get("noise_ratio") or {}).values(), default=None), ".2f"),
    ]]  # fmt: skip
    floor = (result.get("floor") or {}).get(r["knob"])
    if r["is_reference"] and floor and floor.get("errors"):
        e = floor["errors"]
        rows.append([r["knob"], "floor"] + _cost_cells(floor) + _error_cells(e) + ["", _f(e.get("worst_rel"), ".3f")])
        rows[-1] += ["", ""]
    return rows


def _recommendation_section(result: dict, budget: float) -> list[str]:
    """The cheapest level of each knob within the budget, and why."""
    lines = [f"### Recommended settings for a {100 * budget:g} % error budget", ""]
    rows = []
    for knob, rec in result["recommendation"].items():
        rows.append([knob, result["knobs"].get(knob, {}).get("field", ""), _f(rec.get("level"), "g"),
                     rec["reason"], _f(rec.get("wall_time"), ".1f"), _f(rec.get("speedup"), ".2f")])  # fmt: skip
    lines += _table(["knob", "field", "level", "why", "wall [s]", "speed-up vs reference"], rows) + [""]
    return lines


def _monotonic_section(result: dict) -> list[str]:
    """Which errors fall monotonically from the coarsest to the finest level of each knob."""
    lines = []
    mono = result.get("monotonic") or {}
    if mono:
        lines += ["### Does the error fall monotonically with refinement?", ""]
        rows = []
        for knob, m in mono.items():
            yes = [k for k, v in m.items() if v and not k.startswith("porosity")]
            no = [k for k, v in m.items() if not v and not k.startswith("porosity")]
            rows.append([knob, ", ".join(yes) or "none", ", ".join(no) or "none"])
        lines += _table(["knob", "monotonic (coarse to fine, reference excluded)", "not monotonic"], rows) + [""]
    return lines


def error_sections(result: dict, figures: list[str]) -> list[str]:
    """Markdown: the scenario, the error table, the recommendation and the monotonicity check."""
    b = result["base"]
    budget = result["budget"]
    lines = [
        "## Numerical error against run time (`sleeperstudy convergence`)",
        "",
        f"Scenario: preset `{b['preset']}`, bed {b['seed']}, {b['cycles']} load cycle(s) at "
        f"{b['fmax'] / 1e3:g} kN. Each knob is varied alone; its finest level is the reference. "
        "Errors are at the last load maximum (contacts also at the last minimum); the profile is the "
        "change of the sleeper bottom since the start of cyclic loading. Wall time: the phases the knob "
        "changes (load knobs: the load from the shared placed state; stations: placement + load; bed "
        "knobs: bed + placement + load); `chain` adds the shared phases; sphere-steps (ballast spheres x "
        "time steps of those phases) is the same cost measured in work, which contention does not change.",
        "",
    ]
    rows = [row for r in result["rows"] for row in _error_rows(r, result, budget)]
    header = ["knob", "level", "wall [s]", "chain [s]", "1e6 sphere-steps", "settlement [mm] (rel.)",
              "contacts max / min", "profile RMS [mm] (rel.)", "pressure (rel.)", "force balance [pp]", "porosity",
              "worst (rel.)", f"within {100 * budget:g} %", "error / bed noise"]  # fmt: skip
    lines += _table(header, rows)
    lines += [
        "",
        f"`worst`: the largest of {', '.join(f'`{k}`' for k in BUDGET)}. `floor`: the reference rerun "
        "with a 1e-6 relative perturbation that changes no accuracy (dt_safety for a load knob, the drop gap "
        "for a placement knob), an equally accurate run: errors at or below it "
        "are the chaotic divergence of granular trajectories, not a numerical error refinement removes. "
        "In the `within` column, `floor`: every budgeted error is within the budget or within twice the "
        "floor's, so the level is as good as a rerun of the reference. `noise`: a bed knob level "
        "whose every error is below twice the bed-to-bed level (sqrt(2) x the std of a single bed for a "
        "scalar, the mean pairwise difference for a profile), so one bed per level cannot resolve it; "
        "`error / bed noise` is the largest such ratio.",
        "",
    ]
    if any(r["scope"] == "bed" for r in result["rows"]):
        lines += [
            "> Bed knobs make a new bed: their errors include the bed-to-bed randomness of a new "
            "random packing, not only the knob's systematic effect; compare them with the scatter below.",
            "",
        ]
    lines += _recommendation_section(result, budget) + _monotonic_section(result)
    lines += [f"![{f}]({f})" for f in figures] + [""]
    return lines


def bedcount_sections(table: dict, labels: dict, figure: str | None, what: str, cost_keys: list[str],
                      with_stats: bool = True) -> list[str]:  # fmt: skip
    """Markdown: the scatter over the measured beds (``with_stats``) and the bed-count cost table
    of the outputs ``cost_keys``."""
    stats = table["stats"]
    lines = [f"## Bed-to-bed error and its cost ({what})", ""]
    rows = []
    for key, (label, unit, scale) in labels.items():
        s = stats.get(key)
        if not s or not s["n"]:
            continue
        n = s["n"]
        se = s["std"] / math.sqrt(n) if s["std"] is not None and n > 1 else None
        std = None if s["std"] is None else s["std"] * scale
        rows.append([label, unit, str(n), _f(s["mean"] * scale, ".4g"), _f(std, ".3g"),
                     _f(None if se is None else se * scale, ".3g")])  # fmt: skip
    if with_stats:
        lines += _table(["quantity", "unit", "beds", "mean", "std", "std. error"], rows) + [""]
    keys = [k for k in cost_keys if k in stats and stats[k]["std"] is not None]
    header = ["beds n", "total run time [s]"]
    header += [f"{labels[k][0]}: 95 % half-width [{labels[k][1]}] (rel.)" for k in keys]
    rows = []
    for r in table["rows"]:
        row = [f"{r['n']}" + (" (projected)" if r["projected"] else ""), _f(r["wall_time"], ".0f")]
        for k in keys:
            hw, rel = r[k]["half_width"], r[k]["rel_half_width"]
            row.append(f"{_f(None if hw is None else hw * labels[k][2], '.3g')} ({_f(rel, '.2g')})")
        rows.append(row)
    lines += _table(header, rows)
    lines += [
        "",
        f"Half-width t(0.975, n-1) s / sqrt(n) of the 95 % interval of the mean over n beds, s the sample "
        f"std of the {table['measured_beds']} measured beds (rows beyond them are projections with the same s); "
        f"run time n x {_f(table['wall_time_per_bed'], '.0f')} s per bed "
        f"({table.get('cost_note', 'bed + placement + load')}). "
        "Relative to |mean|, the force balance absolute (a fraction of the applied load).",
        "",
    ]  # fmt: skip
    single = [{"budget": table.get("budget"), "beds_needed": table.get("beds_needed")}]
    budget_lines = []
    for entry in table.get("beds_needed_by_budget") or single:
        needed = entry["beds_needed"] or {}
        if not (needed and entry["budget"]):
            continue
        parts = [f"{labels[k][0]}: {v['n']} beds ({_f(v['wall_time'], '.0f')} s, {_f(v['wall_time'] / 3600, '.3g')} h)"
                 if v else f"{labels[k][0]}: n/a" for k, v in needed.items() if k in keys]  # fmt: skip
        budget_lines.append(f"Beds for a 95 % half-width within {100 * entry['budget']:g} %: " + "; ".join(parts) + ".")
    lines += budget_lines + ([""] if budget_lines else [])
    if figure:
        lines += [f"![{figure}]({figure})", ""]
    return lines


def write_report(result: dict, out: Path | str) -> dict:
    """``convergence.md`` with the Pareto and error figures and, with a scatter, the bed-count
    figure and tables, into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figs = [pareto_figure(result, out), errors_figure(result, out)]
    lines = ["# Numerical error against run time", ""]
    lines += error_sections(result, [f.name for f in figs])
    sc = result.get("scatter")
    if sc:
        fig = bedcount_figure(sc, out, {k: _BED_LABELS[k] for k in _BED_COST})
        figs.append(fig)
        what = f"beds {', '.join(str(s) for s in sc['seeds'])} at the base settings"
        lines += bedcount_sections(sc, _BED_LABELS, fig.name, what, _BED_COST)
    m = result.get("machine") or {}
    lines += [
        f"Machine: {m.get('cpus')} CPU(s), NUMBA_NUM_THREADS={m.get('numba_threads')}, load average "
        f"{_f((m.get('load_average_start') or [None])[0], '.2f')} at the start of this call. Wall times are "
        "those of the runs' own summaries (a reused run keeps the time it took when it ran).",
        "",
    ]
    path = out / "convergence.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return {"summary": str(path), "figures": [str(f) for f in figs]}


# ------------------------------------------------------------------------------ study report

# case_numbers keys (sleeperstudy.report.summary) -> (label, display unit, scale from SI)
_STUDY_LABELS = {
    "settlement_left_final": ("settlement, left railhead, last cycle", "mm", 1e3),
    "settlement_right_final": ("settlement, right railhead, last cycle", "mm", 1e3),
    "contacts_max_last": ("contacts at maximum load, last cycle", "-", 1.0),
    "contacts_min_last": ("contacts at minimum load, last cycle", "-", 1.0),
    "force_balance_peak": ("force-balance offset at the last peak", "%", 100.0),
    "bed_porosity": ("porosity (whole bed)", "-", 1.0),
    "bed_porosity_interior": ("porosity (interior box)", "-", 1.0),
}


_STUDY_COST = ["settlement_left_final", "settlement_right_final", "contacts_max_last", "force_balance_peak",
               "bed_porosity_interior"]  # fmt: skip


def study_bed_count(beds: list, upstream_walls: dict[int, float] | None,
                    budgets: tuple[float, ...] = REPORT_BUDGETS) -> dict:  # fmt: skip
    """Bed-count table of a study's repeatability group: per-bed cost = bed + placement
    (``upstream_walls``, by seed) + the case's load wall time; the beds needed for each of
    ``budgets`` in ``beds_needed_by_budget`` (the first also as ``beds_needed``)."""
    from .summary import case_numbers

    numbers = [case_numbers(c) for c in beds]
    values = {k: [n[k] for n in numbers] for k in _STUDY_LABELS}
    loads = [n.get("wall_time", math.nan) for n in numbers]
    known = [w for w in (upstream_walls or {}).values() if math.isfinite(w)]
    if known:
        walls = [upstream_walls.get(c.seed, math.nan) + w for c, w in zip(beds, loads)]
        note = "bed + placement + load"
    else:
        walls, note = loads, "load phase only: the bed and placement wall times are not known here"
    finite = [w for w in walls if math.isfinite(w)]
    per_bed = float(np.mean(finite)) if finite else math.nan
    tables = [bed_count_table(values, per_bed, budget=b, absolute=("force_balance_peak",)) for b in budgets]
    table = tables[0]
    table["beds_needed_by_budget"] = [{"budget": b, "beds_needed": t["beds_needed"]} for b, t in zip(budgets, tables)]
    table["cost_note"] = note
    return table


def study_sections(beds: list, out: Path, upstream_walls: dict[int, float] | None = None,
                   convergence: list[dict] | None = None) -> tuple[list[str], list[Path], dict]:  # fmt: skip
    """Sections for the study report: the numerical error of every convergence table given,
    then the bed-to-bed error of the study's beds and its cost. Returns (markdown lines,
    figures, JSON-able numbers)."""
    lines: list[str] = []
    figs: list[Path] = []
    numbers: dict[str, Any] = {}
    for result in convergence or []:
        f = [pareto_figure(result, out, f"convergence_pareto_{result['id']}.png"),
             errors_figure(result, out, f"convergence_errors_{result['id']}.png")]  # fmt: skip
        figs += f
        lines += error_sections(result, [p.name for p in f])
        numbers.setdefault("convergence", []).append({"id": result["id"], "recommendation": result["recommendation"]})
    if len(beds) >= 2:
        table = study_bed_count(beds, upstream_walls)
        fig = bedcount_figure(table, out, {k: _STUDY_LABELS[k] for k in _STUDY_COST})
        figs.append(fig)
        what = f"the {len(beds)} beds of this study at {beds[0].fmax / 1e3:g} kN"
        lines += bedcount_sections(table, _STUDY_LABELS, fig.name, what, _STUDY_COST, with_stats=False)
        numbers["bed_count"] = table
    return lines, figs, numbers
