"""``sleeperstudy convergence``: error against run time, one accuracy knob at a time.

Registered by ``sleeperstudy/cli/app.py``; heavy imports inside the command.
"""

from __future__ import annotations

from pathlib import Path

import typer

from .common import UserError, clean_errors, emit


def _f(v, spec: str = ".3g") -> str:
    return "n/a" if v is None else format(v, spec)


def _human(result: dict) -> str:
    if result.get("dry_run"):
        lines = [f"convergence (dry run) in {result['store']}:"]
        for r in result["rows"]:
            runs = ", ".join(f"{k} {s}" for k, s in r["runs"].values())
            level = "levels" if r["level"] is None else format(r["level"], "g")
            tag = "ref " if r["is_reference"] else ("floor " if r.get("what") == "floor" else "")
            lines.append(f"  {r['knob']:<11} {level:<12} {tag:<6}{runs}")
        return "\n".join(lines)
    b = result["base"]
    lines = [
        f"convergence of preset {b['preset']}, bed {b['seed']}, {b['cycles']} cycle(s) at {b['fmax'] / 1e3:g} kN "
        f"(reference: the finest level of each knob; budget {100 * result['budget']:g} %)",
        f"  {'knob':<11}{'level':>10}{'wall [s]':>10}{'settl. [mm]':>12}{'contacts':>10}{'profile [mm]':>13}"
        f"{'pressure':>10}{'balance [pp]':>13}{'porosity':>10}{'worst':>8}",
    ]
    for r in result["rows"]:
        e = r.get("errors") or {}
        if r["status"] != "done":
            lines.append(f"  {r['knob']:<11}{r['level']:>10g}  failed: {r['error']}")
            continue
        cont = f"{_f(e.get('contacts_max_abs'), '.0f')}/{_f(e.get('contacts_min_abs'), '.0f')}"
        lines.append(
            f"  {r['knob']:<11}{r['level']:>10g}{_f(r['wall_time'], '.1f'):>10}{_f(e.get('settlement_mm'), '.4f'):>12}"
            f"{cont:>10}{_f(e.get('deflection_rms_mm'), '.4f'):>13}{_f(e.get('pressure_rel'), '.3f'):>10}"
            f"{_f(e.get('force_balance_pp'), '.3f'):>13}{_f(e.get('porosity_abs'), '.4f'):>10}"
            f"{_f(e.get('worst_rel'), '.3f'):>8}" + ("  ref" if r["is_reference"] else "")
        )
    for knob, r in (result.get("floor") or {}).items():
        e = r.get("errors") or {}
        lines.append(
            f"  {knob:<11}{'floor':>10}{_f(r.get('wall_time'), '.1f'):>10}{_f(e.get('settlement_mm'), '.4f'):>12}"
            f"{_f(e.get('contacts_max_abs'), '.0f') + '/' + _f(e.get('contacts_min_abs'), '.0f'):>10}"
            f"{_f(e.get('deflection_rms_mm'), '.4f'):>13}{_f(e.get('pressure_rel'), '.3f'):>10}"
            f"{_f(e.get('force_balance_pp'), '.3f'):>13}{'':>10}{_f(e.get('worst_rel'), '.3f'):>8}"
        )
    lines.append("  contacts: |error| at the last maximum / minimum; pressure and worst: relative")
    if result.get("floor"):
        lines.append("  floor: the reference rerun with a 1e-6 perturbation (dt_safety or drop gap): equally accurate")
    for knob, rec in result["recommendation"].items():
        if rec.get("level") is None:
            lines.append(f"  recommended {knob}: none ({rec['reason']})")
        else:
            lines.append(
                f"  recommended {knob} = {rec['level']:g}: {rec['reason']}, {_f(rec['wall_time'], '.1f')} s "
                f"({_f(rec['speedup'], '.2f')}x faster than the reference)"
            )
    sc = result.get("scatter")
    if sc:
        lines.append(
            f"  bed-to-bed scatter over beds {sc['seeds']} ({_f(sc['wall_time_per_bed'], '.0f')} s per bed): "
            + ", ".join(
                f"{k} std {_f(v['std'])}"
                for k, v in sc["stats"].items()
                if k in ("settlement", "contacts_max", "porosity")
            )
        )
        if any(r["scope"] == "bed" for r in result["rows"]):
            lines.append("  bed knobs make a new bed: their errors include the bed-to-bed randomness (see the scatter)")
    lines.append(f"  table: {result['json']} and {result['netcdf']}")
    if result.get("report"):
        lines.append(f"  report: {result['report']['summary']}")
    return "\n".join(lines)


def convergence_command(
    preset: str = typer.Option("small", "--preset", help="thesis or small"),
    seed: int = typer.Option(1, "--seed", help="bed seed of the scenario (>= 0)"),
    knob: list[str] = typer.Option(
        None,
        "--knob",
        help="knob to vary (repeatable): dt_safety, dt_fixed, skin, stations, remesh, rainfall_E, free_speed, scale "
        "(default: dt_safety, skin, stations)",
    ),  # fmt: skip
    levels: list[str] = typer.Option(
        None, "--levels", help="KNOB=V1,V2,... levels of a knob (repeatable); the finest is the reference"
    ),
    cycles: int = typer.Option(1, "--cycles", min=1, help="load cycles of the scenario"),
    fmax: float = typer.Option(40.0, "--fmax", help="peak force per railhead [kN]"),
    sets: list[str] = typer.Option(None, "--set", help="override a config field of the scenario: FIELD=VALUE"),
    store: Path = typer.Option(Path("runs"), "--store", help="run store folder (finished runs are reused)"),
    budget: float = typer.Option(0.05, "--budget", help="relative error budget for the recommendation"),
    scatter_beds: int | None = typer.Option(
        None, "--scatter-beds", help="beds at the base settings for the bed-to-bed scatter (default 3 with a bed knob)"
    ),
    floor: bool = typer.Option(
        False, "--floor", help="rerun each reference perturbed by 1e-6 (dt_safety or the drop gap): the chaos floor"
    ),
    report: Path | None = typer.Option(None, "--report", help="write convergence.md and figures into DIR"),
    dry_run: bool = typer.Option(False, "--dry-run", help="list the runs and their state, run nothing"),
    threads: int | None = typer.Option(None, "--threads", min=1, help="numba threads"),
    json_out: bool = typer.Option(False, "--json", help="print the table as JSON"),
):
    """Run one scenario at several levels of each accuracy knob against its finest level; per level the
    wall time and the error of the key outputs, a recommendation for an error budget."""
    with clean_errors():
        from ..convergence.plan import DEFAULT_KNOBS, parse_levels
        from ..convergence.study import run_convergence
        from .phase_cmds import _config, parse_sets

        if seed < 0:
            raise UserError(f"--seed: {seed} -- must be >= 0")
        if fmax <= 0:
            raise UserError(f"--fmax: {fmax} kN -- must be > 0")
        if not 0 < budget < 10:
            raise UserError(f"--budget: {budget} -- must be a relative error in (0, 10), e.g. 0.05")
        over = parse_sets(sets)
        over.update({"loading.fmax": fmax * 1e3, "loading.cycles": cycles})
        if threads:
            over["numerics.threads"] = threads
        base = _config(preset, seed, over)
        knobs = list(dict.fromkeys(knob)) if knob else list(DEFAULT_KNOBS)
        log = (lambda s: None) if json_out else (lambda s: typer.echo(s, err=True))
        result = run_convergence(
            base,
            knobs,
            parse_levels(levels),
            store,
            budget=budget,
            scatter_beds=scatter_beds,
            floor=floor,
            log=log,
            dry_run=dry_run,
        )
        if report is not None and not dry_run:
            from ..report.convergence import write_report

            result["report"] = write_report(result, report)
        emit(result, json_out, _human(result))
        if not dry_run and any(r["status"] != "done" for r in result["rows"]):
            raise typer.Exit(1)
