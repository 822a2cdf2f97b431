"""Typer commands of the study layer: ``run``, ``status``, ``report``, ``archive``, ``export-paraview``.

Registered by ``sleeperstudy/cli/app.py``. Imports of numpy, xarray, matplotlib, dask and
pydantic happen inside the commands so ``sleeperstudy --help`` stays instant. Every error is
one line per problem on stderr and exit code 2 (bad input) or 1 (a run failed).
"""

from __future__ import annotations

import json as _json
from pathlib import Path
from typing import Annotated, Any

import typer

from ..study.lock import BUSY_POLICIES
from .common import clean_errors

# Test hooks: phase runners and result reader used instead of the real pipeline when set.
RUNNERS: dict | None = None
READER: Any = None

StudyArg = Annotated[
    Path | None,
    typer.Argument(help="study file (TOML); default: the embedded studies/quick.toml", show_default=False),
]
StoreOpt = Annotated[Path, typer.Option("--store", help="run store root (one folder per run)")]
StoresOpt = Annotated[
    list[Path] | None,
    typer.Option(
        "--store",
        help="run store root or results archive (repeatable: a run is read from the first that has it finished)",
        show_default="runs",
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="print the result as JSON")]


def _fail(message: str, code: int = 2) -> None:
    for line in str(message).splitlines() or [""]:
        typer.echo(f"error: {line}", err=True)
    raise typer.Exit(code)


def _load(study: Path | None):
    from ..config.study import StudyError, load_study
    from ..study.graph import build_graph

    try:
        spec = load_study(study)
        graph = build_graph(spec.expand())
    except StudyError as err:
        _fail(str(err))
    return spec, graph


def _emit(data: Any) -> None:
    typer.echo(_json.dumps(data, indent=2, default=str, allow_nan=False) if data is not None else "null")


def _runs_table(graph, states: dict[str, str], store) -> list[dict]:
    rows = []
    for node in graph.order():
        state = states[node.key]
        action = {"done": "skip", "interrupted": "resume", "running": "busy"}.get(state, "run")
        record = store.status(node.key)
        progress = (store.progress(node.key) or {}) if state == "running" else {}
        rows.append(
            {
                "key": node.key,
                "phase": node.phase,
                "state": state,
                "action": action,
                "parent": node.parent,
                "points": node.points,
                "error": record.get("error"),
                "attempts": record.get("attempts", 0),
                "seed": node.config.seed,
                "fmax_kN": node.config.loading.fmax / 1e3 if node.phase == "load" else None,
                "stage": progress.get("stage"),
                "stage_index": progress.get("stage_index"),
                "stages": progress.get("stages"),
                "eta_s": progress.get("run_eta_s"),
            }
        )
    return rows


def _status_tail(row: dict) -> str:
    """``seed 1, F_max 40 kN, stage 2/2 cyclic, run ETA 5 min 10 s`` (what the run is and where it is)."""
    from ..study.progress_lines import duration

    parts = [f"seed {row['seed']}"] + ([f"F_max {row['fmax_kN']:g} kN"] if row["fmax_kN"] is not None else [])
    if row["stage"]:
        parts.append(f"stage {row['stage_index']}/{row['stages']} {row['stage']}, run ETA {duration(row['eta_s'])}")
    if row["error"] and row["state"] in ("failed", "interrupted"):
        parts.append(row["error"])
    return ", ".join(parts)


def run_command(
    study: StudyArg = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="list what would run, run nothing")] = False,
    store: StoreOpt = Path("runs"),
    workers: Annotated[int | None, typer.Option("--workers", min=1, help="parallel runs (local pool)")] = None,
    threads: Annotated[int | None, typer.Option("--threads", min=1, help="numba threads per run")] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address (tcp://host:port): run on Dask")
    ] = None,
    emit_slurm: Annotated[
        Path | None, typer.Option("--emit-slurm", help="write SLURM job-array scripts into DIR, run nothing")
    ] = None,
    if_busy: Annotated[
        str, typer.Option("--if-busy", help="a run another process is writing: skip it (and its dependents) or wait")
    ] = "skip",
    json: JsonOpt = False,
) -> None:
    """Run a study: expand it into bed -> placement -> load runs, skip finished ones, resume interrupted ones.

    Most of its length is the Typer option declarations.
    """
    from ..study.executors import ExecutorError, plan, run_dask, run_local
    from ..study.progress import Reporter
    from ..study.store import RunStore

    if if_busy not in BUSY_POLICIES:
        _fail(f"--if-busy: {if_busy!r} -- allowed: {', '.join(BUSY_POLICIES)}")
    spec, graph = _load(study)
    runs = RunStore(store)
    states = plan(graph, runs)
    counts = graph.counts()
    if not dry_run and emit_slurm is None:
        try:
            runs.require_writable()  # a results archive has no checkpoints to run from
        except ValueError as err:
            _fail(str(err))
    if dry_run:
        rows = _runs_table(graph, states, runs)
        if json:
            _emit({"study": spec.name, "store": str(store), "counts": counts, "runs": rows})
            return
        pushes = f", {counts['lateral']} push test(s)" if "lateral" in counts else ""
        typer.echo(
            f"study {spec.name}: {counts['bed']} bed(s), {counts['placement']} placement(s), {counts['load']} load(s)"
            + pushes
        )
        for r in rows:
            typer.echo(f"  {r['action']:<6} {r['key']:<22} {r['state']}")
        return
    if emit_slurm is not None:
        from ..study.slurm import emit_slurm as emit

        n = emit(graph, runs, emit_slurm, study=spec.name, threads=threads or spec.executor.threads or 2)
        if json:
            _emit({"study": spec.name, "slurm_dir": str(emit_slurm), "array_tasks": n})
        else:
            typer.echo(f"wrote {emit_slurm}/submit.sh ({', '.join(f'{k}: {v}' for k, v in n.items())} array tasks)")
        return
    reporter = Reporter(runs, enabled=False if json else None)
    ex = spec.executor
    scheduler = scheduler or (ex.scheduler if ex.kind == "dask" else None)
    try:
        if scheduler or ex.kind in ("dask", "slurm"):
            from ..study.executors import available_cores, dask_client

            slurm = ex.slurm.model_dump() if ex.kind == "slurm" and ex.slurm is not None else None
            if ex.kind == "slurm" and slurm is None and not scheduler:
                _fail("executor.slurm: missing -- kind 'slurm' needs an [executor.slurm] block")
            # kind = "dask" without an address: a LocalCluster of one-slot workers on this machine
            local = (
                (workers or ex.workers or max(1, available_cores() // (threads or ex.threads or 1)))
                if not slurm
                else None
            )
            client = dask_client(scheduler, slurm, local)
            try:
                outcome = run_dask(graph, runs, client, RUNNERS, threads or ex.threads, reporter, if_busy)
            finally:
                client.close()
        else:
            outcome = run_local(
                graph, runs, RUNNERS, workers or ex.workers, threads or ex.threads, reporter, if_busy=if_busy
            )
    except typer.Exit:
        raise
    except (ExecutorError, OSError, RuntimeError, ValueError) as err:
        _fail(" ".join(str(err).split()) or type(err).__name__)
    except KeyboardInterrupt as e:
        typer.echo("interrupted: finished runs are kept, running ones resume from their last checkpoint; "
                   "run again to resume", err=True)  # fmt: skip
        raise typer.Exit(128 + getattr(e, "signum", 2)) from None
    result = {"study": spec.name, "store": str(store), "counts": counts, **outcome.as_dict()}
    if json:
        _emit(result)
    else:
        done = outcome.counts()
        typer.echo(f"study {spec.name}: " + ", ".join(f"{v} {k}" for k, v in sorted(done.items())))
        for key, message in outcome.errors.items():
            typer.echo(f"  {outcome.states[key]}: {key}: {message}", err=True)
    if not outcome.ok:
        raise typer.Exit(1)


def status_command(study: StudyArg = None, store: StoreOpt = Path("runs"), json: JsonOpt = False) -> None:
    """Show the state of every run of a study (pending / running / interrupted / done / failed)."""
    from ..errors import NotFoundError
    from ..study.executors import plan
    from ..study.progress_lines import duration
    from ..study.remaining import remaining_line, remaining_run_time
    from ..study.store import RunStore

    spec, graph = _load(study)
    runs = RunStore(store)
    if not runs.root.is_dir():
        try:
            runs.require_runs()
        except NotFoundError as err:
            _fail(str(err))
    states = plan(graph, runs)
    rows = _runs_table(graph, states, runs)
    totals: dict[str, int] = {}
    for s in states.values():
        totals[s] = totals.get(s, 0) + 1
    left = remaining_run_time(graph, states, runs)
    if json:
        _emit({"study": spec.name, "store": str(store), "states": totals, "runs": rows, "remaining": left})
        return
    empty = "" if runs.keys() else " (the store holds no runs yet)"
    typer.echo(f"study {spec.name} in {store}: " + ", ".join(f"{v} {k}" for k, v in sorted(totals.items())) + empty)
    for r in rows:
        typer.echo(f"  {r['state']:<11} {r['key']:<22}  {_status_tail(r)}")
    typer.echo(remaining_line(left, duration))


def report_command(
    study: StudyArg = None,
    store: StoresOpt = None,
    out: Annotated[Path | None, typer.Option("--out", help="output folder (default: reports/<study name>)")] = None,
    pressure_bins: Annotated[
        str | None,
        typer.Option("--pressure-bins", help="e.g. 20,26: also bin the sleeper pressure so, from runs with frames"),
    ] = None,
    json: JsonOpt = False,
) -> None:
    """Aggregate a study's finished runs: results.nc (NetCDF), thesis figures 28-39, summary.md;
    push tests: lateral.png and lateral.md."""
    from ..io.netcdf import build_dataset
    from ..report import make_report
    from ..study.store import StoreView

    bins = _bin_counts(pressure_bins) if pressure_bins else None  # bad input before anything is read
    spec, graph = _load(study)
    out = out or Path("reports") / spec.name
    roots = store or [Path("runs")]
    view = StoreView(roots)
    lateral = _lateral_report(graph, view, out) if graph.laterals else None
    if lateral is not None and not graph.loads:  # a push-test study: its figure and table only
        if json:
            _emit(lateral)
            return
        typer.echo(f"report of {spec.name}: {len(lateral['runs'])} push test(s), {lateral['figure']}, "
                   f"tables in {lateral['markdown']}")  # fmt: skip
        return
    try:
        view.require_runs()
        ds = build_dataset(graph, view, read=READER, study=spec)
    except (ValueError, OSError, KeyError) as err:
        _fail(" ".join(str(err).split()))
    from ..convergence.study import find_results, study_upstream_walls

    # bed-count cost from the stores' wall times; convergence tables of the same preset beside it
    walls = study_upstream_walls(graph, view)
    found = [r for root in roots for r in find_results(root)]
    conv = [r for r in found if r.get("base", {}).get("preset") == ds.attrs.get("preset")]
    rebinned = _rebinned(graph, view, bins) if bins else None
    from ..report.force_sums import magnitude_rows
    from ..report.run_time import run_times
    from ..report.surface import bed_surfaces

    beds = [
        (n.config.seed, view.run_dir(n.key), n.config) for n in graph.by_phase("bed") if view.state(n.key) == "done"
    ]

    try:
        result = make_report(ds, out, title=f"Study {spec.name}", upstream_walls=walls, convergence=conv,
                             pressure_rebinned=rebinned, run_times=run_times(graph, view),
                             force_magnitudes=magnitude_rows(_finished_loads(graph, view)),
                             bed_surfaces=bed_surfaces(beds))  # fmt: skip
    except (ValueError, OSError, RuntimeError, KeyError) as err:
        _fail(" ".join(str(err).split()))
    if lateral is not None:
        result["lateral"] = lateral
    if json:
        _emit(result)
        return
    typer.echo(f"report of {spec.name}: {len(result['figures'])} figures, tables in {result['summary']}")
    typer.echo(f"  NetCDF: {result['netcdf']}")


def archive_command(
    study: StudyArg = None,
    store: StoreOpt = Path("runs"),
    to: Annotated[Path, typer.Option("--to", help="archive folder (created; runs already in it are kept)")] = Path(
        "archive"
    ),
    checkpoints: Annotated[
        bool, typer.Option("--checkpoints", help="keep each run's final state too (~7 MB a thesis bed), for `restore`")
    ] = False,
    json: JsonOpt = False,
) -> None:
    """Copy a study's finished runs into a results archive with frames cut to the sleeper's contacts
    (0.35 MB for a thesis-scale bed) and, with --checkpoints, their final states:
    `report --store RUNS --store ARCHIVE` reads both, `restore` puts them into a store to go on from."""
    from ..study.archive import archive_runs
    from ..study.store import RunStore

    spec, graph = _load(study)
    runs = RunStore(store)
    try:
        runs.require_runs()
        result = archive_runs(graph, runs, to, checkpoints)
    except (ValueError, OSError) as err:
        _fail(" ".join(str(err).split()))
    result = {"study": spec.name, "store": str(store), **result}
    if json:
        _emit(result)
        return
    n = result["counts"]
    carried = f", {n['carried unfinished']} unfinished carried" if checkpoints else ""
    differs = f", {n['differs']} differing from the archived making (left as archived)" if n["differs"] else ""
    typer.echo(f"archive of {spec.name} in {to}: {n['archived']} run(s) archived, {n['kept']} kept{carried}{differs}, "
               f"{n['not finished']} not finished; {result['archive_mb']:.1f} MB "
               f"(the runs take {result['store_mb']:.1f} MB in the store)")  # fmt: skip


def restore_command(
    study: StudyArg = None,
    source: Annotated[Path, typer.Option("--from", help="results archive written by `archive --checkpoints`")] = Path(
        "archive"
    ),
    store: StoreOpt = Path("runs"),
    json: JsonOpt = False,
) -> None:
    """Put a study's runs from a results archive back into a run store (another machine's, a later
    sitting's), so that `run` skips them and starts their dependents from their checkpoints."""
    from ..study.archive import restore_runs
    from ..study.store import RunStore

    spec, graph = _load(study)
    archive = RunStore(source)
    if not archive.root.is_dir():
        _fail(f"--from: {str(source)!r} does not exist -- name the folder `sleeperstudy archive --to` wrote")
    try:
        result = restore_runs(graph, archive, RunStore(store))
    except (ValueError, OSError) as err:
        _fail(" ".join(str(err).split()))
    result = {"study": spec.name, **result}
    if json:
        _emit(result)
        return
    n = result["counts"]
    typer.echo(f"restore of {spec.name} into {store}: {n['restored']} run(s) restored, "
               f"{n['restored unfinished']} unfinished to resume, {n['kept']} kept, "
               f"{n['not archived']} not in the archive, {n['no checkpoint']} left out (no checkpoint to start "
               f"their dependents from), {n['running']} being written")  # fmt: skip


def _bin_counts(text: str) -> list[int]:
    """``--pressure-bins`` as bin counts, or one error line naming the value and what is allowed."""
    try:
        counts = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        counts = []
    if not counts or any(not 1 <= n <= 1000 for n in counts):
        _fail(f"--pressure-bins: {text!r} -- not a list of bin counts; allowed: integers 1 to 1000, comma separated")
    return counts


def _finished_loads(graph, store) -> list[tuple[str, Path, object]]:
    """(label, run dir, RunConfig) of every finished load run of the study, each once."""
    runs = []
    for key in dict.fromkeys(key for _, key in graph.loads):  # a load shared by two points once
        if store.state(key) == "done":
            cfg = graph.nodes[key].config
            runs.append((f"bed {cfg.seed}, {cfg.loading.fmax / 1e3:g} kN ({key})", store.run_dir(key), cfg))
    return runs


def _rebinned(graph, store, bins: list[int]) -> list[dict]:
    """The finer-bin pressure of every finished load run of the study that stored frames."""
    from ..report.rebin import rebin_runs

    rows = rebin_runs(_finished_loads(graph, store), bins)
    if not rows:
        _fail("--pressure-bins: no finished load run of this study stored frames; run it with --set frames=true")
    return rows


def _lateral_report(graph, st, out: Path) -> dict:
    """``lateral.png`` and ``lateral.md`` of the study's finished push tests (report.lateral)."""
    from ..io.results import read_results
    from ..report.lateral import lateral_report

    runs, seen = [], set()
    for _point, key in graph.laterals:
        if key in seen or st.state(key) != "done":
            continue
        seen.add(key)
        cfg = graph.nodes[key].config
        label = f"bed {cfg.seed}, {cfg.lateral.vertical_load / 1e3:g} kN" + ("" if cfg.lateral.crib else ", no crib")
        runs.append((label, read_results(st.run_dir(key), phase="lateral")))
    if not runs:
        _fail(f"no finished lateral run in {st.root} for this study (run `sleeperstudy run` first)")
    try:
        return lateral_report(runs, out)
    except (ValueError, OSError, KeyError) as err:
        _fail(" ".join(str(err).split()))


def export_paraview_command(
    run: Annotated[Path, typer.Argument(help="finished run folder, e.g. runs/load-0123456789ab")],
    out: Annotated[Path | None, typer.Option("--out", help="output folder (default: <run>/paraview)")] = None,
    every: Annotated[int, typer.Option("--every", help="every N-th stored frame (1: all)")] = 1,
    frame: Annotated[int | None, typer.Option("--frame", help="only this frame")] = None,
    json: JsonOpt = False,
) -> None:
    """ParaView files of a run (XDMF + HDF5): spheres, force chains, sleeper and walls at every sampling
    instant of a run stored with --set frames=true, else its final state; docs/paraview.md."""
    from ..study.export import export_paraview

    with clean_errors():
        result = export_paraview(run, out, every=every, frame=frame)
    if json:
        _emit(result)
        return
    n = len(result["frames"])
    typer.echo(f"wrote {n} frame(s) to {result['h5']} ({result['megabytes']:.1f} MB, {result['write_time']:.2f} s);")
    typer.echo(f"  open in ParaView: {', '.join(Path(p).name for p in result['xdmf'].values())}")
    if result["cut_frames"]:
        cut = result["cut_frames"]
        typer.echo(f"  left out frames {cut[0]}..{cut[-1]}: their ballast was cut when the run was carried unfinished")
    if not result["stored_frames"]:
        typer.echo("  the run stored no frames, so this is its final state; for every sampling instant delete the")
        typer.echo("  run folder and run it again with --set frames=true (same run id, same results)")
