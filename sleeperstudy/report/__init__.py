"""Study report: NetCDF of every finished run, PNG figures (thesis figs. 28-39), Markdown tables.

Entry point :func:`make_report`; heavy imports (xarray, matplotlib) happen inside it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def make_report(
    ds: Any,
    out: Path | str,
    title: str = "sleeperstudy report",
    upstream_walls: dict[int, float] | None = None,
    convergence: list[dict] | None = None,
    pressure_rebinned: list[dict] | None = None,
    force_magnitudes: list[dict] | None = None,
    bed_surfaces: dict[int, dict] | None = None,
    run_times: list[dict] | None = None,
) -> dict[str, Any]:
    """Write ``results.nc``, the figures and ``summary.md`` (+ ``summary.json``) into ``out``.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`sleeperstudy.io.netcdf.build_dataset`.
    out : path
        Output folder (created).
    upstream_walls : dict, optional
        Wall time [s] of bed + placement per bed seed, for the bed-count cost table.
    convergence : list of dict, optional
        ``sleeperstudy convergence`` tables to show next to the bed-to-bed error.
    pressure_rebinned : list of dict, optional
        :func:`sleeperstudy.report.rebin.rebin_runs` rows (pressure in finer bins from frames).
    force_magnitudes : list of dict, optional
        :func:`sleeperstudy.report.force_sums.magnitude_rows` rows (the contact forces summed
        three ways at the extremes, from frames).
    bed_surfaces : dict, optional
        :func:`sleeperstudy.report.surface.bed_surfaces` (each bed's surface under the sleeper).
    run_times : list of dict, optional
        :func:`sleeperstudy.report.run_time.run_times` rows (each finished run's steps, wall and
        CPU time), for the section "Run time".

    Returns
    -------
    dict
        Paths written and the key numbers (JSON-able, NaN as ``None``).
    """
    from ..io.netcdf import roundtrip_problems, write_netcdf
    from . import figures as fg
    from .cases import amplitude, cases, reference, repeatability
    from .convergence import study_sections
    from .force_sums import magnitude_section, magnitude_test
    from .long_runs import long_cases, long_numbers, long_section
    from .rebin import railhead_test, rebin_section
    from .run_time import run_time_section, run_time_totals
    from .summary import bed_statistics, case_numbers, markdown, plastic_cases
    from .surface import surface_section
    from .variants import variant_section, variant_summary, variants

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    nc = write_netcdf(ds, out / "results.nc")
    problems = roundtrip_problems(ds, nc)
    if problems:
        raise RuntimeError("NetCDF round trip failed: " + "; ".join(problems[:5]))
    all_cases = cases(ds)
    ref = reference(all_cases)
    beds = repeatability(all_cases)
    amps = amplitude(all_cases)
    rx = float(ds.attrs["railhead_x_m"]) if "railhead_x_m" in ds.attrs else None
    files = [
        fg.contacts_time(ref, out),
        fg.deflection(ref, out, 0, rx),
        fg.deflection(ref, out, 1, rx),
        fg.settlement(ref, out),
        fg.load_history(ref, out),
        fg.pressure(ref, out, 0, rx),
        fg.pressure(ref, out, 1, rx),
        fg.group_contacts_time(beds, out),
        fg.group_contacts_extremes(beds, out, 35, [f"bed {c.seed}" for c in beds], "contacts for the beds"),
        fg.group_settlement(beds, out, 36, [f"bed {c.seed}" for c in beds], "railhead settlement for the beds"),
        fg.group_deflection(beds, out, rx),
        fg.group_contacts_extremes(amps, out, 37, [f"{c.fmax / 1e3:g} kN" for c in amps], "contacts per F_max"),
        fg.group_settlement(amps, out, 38, [f"{c.fmax / 1e3:g} kN" for c in amps], "settlement per F_max"),
        fg.amplitude_pressure(amps, out, rx),
        fg.bed_table_chart(beds, out),
    ]
    floors = [c for c in all_cases if "floor_pressure" in c.data]
    if floors:  # runs stored before the floor record have none
        files.append(fg.floor_pressure(floors, out, rx))
    damaged = plastic_cases(all_cases)
    if damaged:  # the CDM's map, only where a law did plastic work
        files.append(fg.plastic_maps(damaged, out, rx))
    long = long_cases(all_cases)
    if long:  # only runs of many cycles: a short study's report is unchanged
        files.append(fg.long_runs(long, out))
    groups = variants(all_cases)
    if groups:  # cases differing in a swept field (the plate of studies/tamping.toml)
        files.append(fg.variants(groups, out, rx))
    names = [f.name for f in files]
    extra_md, cost_files, cost_numbers = study_sections(beds, out, upstream_walls, convergence)
    extra_md = extra_md + (long_section(long) if long else []) + rebin_section(pressure_rebinned or [])
    extra_md = extra_md + magnitude_section(force_magnitudes or [])
    shapes = {c.seed: case_numbers(c) for c in beds}
    extra_md = extra_md + surface_section(bed_surfaces or {}, shapes)
    extra_md = extra_md + variant_section(groups, rx) + run_time_section(run_times or [])
    md = markdown(title, dict(ds.attrs), all_cases, beds, amps, names, extra_md)
    (out / "summary.md").write_text(md, encoding="utf-8")
    result = {
        "netcdf": str(nc),
        "summary": str(out / "summary.md"),
        "figures": [str(f) for f in files],
        "reference": ref.label,
        "repeatability_beds": [c.seed for c in beds],
        "amplitudes_kN": [c.fmax / 1e3 for c in amps],
        "runs": {c.label: case_numbers(c) for c in all_cases},
        "bed_statistics": bed_statistics(beds),
        "cost_figures": [str(f) for f in cost_files],
        "long_runs": {c.label: long_numbers(c) for c in long},
        "pressure_rebinned": pressure_rebinned or [],
        "railhead_test": railhead_test(pressure_rebinned or []),
        "force_magnitudes": {"runs": force_magnitudes or [], "beds": magnitude_test(force_magnitudes or [])},
        "bed_surfaces": {str(k): v for k, v in (bed_surfaces or {}).items()},
        "variants": variant_summary(groups, rx),
        "run_times": {"runs": run_times or [], "totals": run_time_totals(run_times or [])},
        **cost_numbers,
    }
    result = _clean(result)
    (out / "summary.json").write_text(json.dumps(result, indent=2), encoding="utf-8")
    return result
