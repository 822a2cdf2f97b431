"""The ``sleeperstudy`` command line."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import ConfigError
from .common import OneLineErrors, clean_errors, emit

app = typer.Typer(
    cls=OneLineErrors,
    add_completion=False,
    no_args_is_help=True,
    help="DEM box tests of an elastic sleeper on discrete ballast: beds, loading, studies, reports.",
)

ThreadsOpt = typer.Option(None, "--threads", min=1, help="numba threads (default: NUMBA_NUM_THREADS)")
JsonOpt = typer.Option(False, "--json", help="print the figures as JSON")


@app.command()
def demo(
    out: Path = typer.Option(Path("runs/demo.h5"), help="HDF5 file for the time series and final checkpoint"),
    clumps: int = typer.Option(300, min=1, max=100000, help="number of clumps"),
    duration: float = typer.Option(0.5, min=0.0, help="simulated time [s]"),
    seed: int = typer.Option(0, min=0, help="random seed"),
    threads: int | None = ThreadsOpt,
    json_out: bool = JsonOpt,
):
    """Drop thesis clumps into a small box and record energy, contacts and wall forces."""
    with clean_errors():
        from ..dem._jit import set_threads
        from ..tools.demo import run_demo

        set_threads(threads)
        res = run_demo(out, clumps=clumps, duration=duration, seed=seed)
        emit(
            res,
            json_out,
            f"demo: {res['clumps']} clumps, {res['steps']} steps in {res['wall_time']:.1f} s "
            f"({res['sphere_steps_per_s']:.3g} sphere-steps/s); floor carries {res['floor_force_ratio']:.3f} x weight;"
            f" wrote {res['file']}",
        )


@app.command()
def bench(
    clumps: int = typer.Option(9000, min=10, help="clumps in the bed (thesis: 9000)"),
    steps: int = typer.Option(2000, min=10, help="steps timed per thread count"),
    threads: str = typer.Option("1,2", help="comma-separated thread counts to time"),
    bed: Path | None = typer.Option(None, help="use this bed checkpoint instead of building one"),
    cache: Path = typer.Option(Path("runs/bench_bed.h5"), help="where the built bed is kept between runs"),
    skip_compile: bool = typer.Option(False, help="skip the compile-time measurement (two subprocesses)"),
    spheres: str = typer.Option("", help="comma-separated bed sizes (sphere counts) for a cost-against-size sweep"),
    loaded: bool = typer.Option(False, help="also time the bed under the thesis sleeper loaded to 40 kN"),
    contact: str = typer.Option(
        "linear", help="comma-separated contact laws (linear, hertz_mindlin, cdm) to time on every pair family"
    ),
    json_out: bool = JsonOpt,
):
    """Sphere-steps per second of a dense settled bed (thesis clumps, E 30 GPa, mu 0.45)."""
    with clean_errors():
        from ..tools.bench import run_bench

        counts = _int_list("--threads", threads, low=1)
        sizes = _int_list("--spheres", spheres, low=100)
        laws = _law_list(contact)
        res = run_bench(clumps=clumps, steps=steps, thread_counts=counts, bed=bed, cache=cache,
                        compile_time=not skip_compile, sizes=sizes, loaded=loaded, contacts=laws)  # fmt: skip
        lines = [f"bench: {res['spheres']} spheres, {res['contacts']} contacts, dt {res['dt']:.3g} s"]
        for size in res.get("sizes", [dict(spheres=res["spheres"], runs=res.get("runs", []))]):
            for r in size["runs"]:
                lines.append(
                    f"  {size['spheres']} spheres, {r['threads']} thread(s): {r['sphere_steps_per_s']:.3g} "
                    f"sphere-steps/s ({r['ns_per_sphere_step']:.0f} ns per sphere-step), "
                    f"{r['rebuilds_per_1000_steps']:.2g} rebuilds / 1000 steps, "
                    f"{r['contacts_per_sphere']:.2f} contacts / sphere"
                    + (f", peak {size['peak_rss_mb']:.0f} MB" if "peak_rss_mb" in size else "")
                )
        for r in res.get("loaded", {}).get("runs", []):
            lines.append(
                f"  under load, {r['threads']} thread(s): {r['sphere_steps_per_s']:.3g} sphere-steps/s"
                + (f" ({r['ratio_to_resting']:.2f} x resting)" if "ratio_to_resting" in r else "")
            )
        for row in res.get("contact", []):
            for r in row["runs"]:
                ratio = [v for k, v in r.items() if k.startswith("cost_ratio_to_")]
                lines.append(
                    f"  {row['contact']}, {r['threads']} thread(s): {r['sphere_steps_per_s']:.3g} sphere-steps/s"
                    + (f" ({ratio[0]:.2f} x the cost of {laws[0]})" if ratio else "")
                )
        if "speedup" in res:
            lines.append(f"  speed-up: {res['speedup']:.2f}x")
        if "compile_first_s" in res:
            lines.append(f"  compile: {res['compile_first_s']:.1f} s first, {res['compile_cached_s']:.1f} s cached")
        lines.append(f"  peak memory: {res['peak_rss_mb']:.0f} MB")
        emit(res, json_out, "\n".join(lines))


def _law_list(text: str) -> list[str]:
    """Comma-separated contact-law names (one-line error naming the option otherwise)."""
    from ..config.contact import LAW_NAMES

    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in LAW_NAMES]
    if bad or not names:
        raise ConfigError(
            f"--contact: {bad[0] if bad else text!r} is not a contact law; allowed: {', '.join(LAW_NAMES)}"
        )
    return names


def _int_list(option: str, text: str, low: int) -> list[int]:
    """Comma-separated integers >= ``low`` (one-line error naming the option otherwise)."""
    try:
        values = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ConfigError(f"{option}: {text!r} is not a comma-separated list of integers") from None
    bad = [v for v in values if v < low]
    if bad:
        raise ConfigError(f"{option}: {bad[0]} is below the smallest allowed value {low}")
    return values


def _register_phase_commands() -> None:
    from .phase_cmds import lateral_command, load_command, prepare_bed_command

    app.command("prepare-bed")(prepare_bed_command)
    app.command("load")(load_command)
    app.command("lateral")(lateral_command)
    from .calibrate import calibrate_command

    app.command("calibrate")(calibrate_command)


_register_phase_commands()


def _register_study_commands() -> None:
    from .study_cmds import (
        archive_command,
        export_paraview_command,
        report_command,
        restore_command,
        run_command,
        status_command,
    )

    app.command("run")(run_command)
    app.command("status")(status_command)
    app.command("report")(report_command)
    app.command("archive")(archive_command)
    app.command("restore")(restore_command)
    app.command("export-paraview")(export_paraview_command)
    app.command("export-vtk", hidden=True)(export_paraview_command)  # the command's earlier name


_register_study_commands()


def _register_convergence_command() -> None:
    from .convergence_cmd import convergence_command

    app.command("convergence")(convergence_command)


_register_convergence_command()


def _register_verify_command() -> None:
    from .verify_cmd import verify_command

    app.command("verify")(verify_command)


_register_verify_command()


def main() -> None:
    app()
