"""Tables and statistics of a study report (Markdown), next to the thesis's numbers.

Bed-to-bed statistics (issue 7, statistical side): for a quantity measured on n beds,
mean, sample standard deviation s (ddof = 1), standard error s / sqrt(n) and the 95 %
confidence interval of the mean, mean +- t_{0.975, n-1} s / sqrt(n) (Student t).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..sleeper.profile_shape import w_shape
from .cases import Case, extremes, station_axis

# Thesis table 7 (bed mass [kg], height [mm], clumps [-], porosity [-])
THESIS_TABLE7 = [
    {"bed": 1, "mass_kg": 1476, "height_mm": 294.5, "clumps": 8979, "porosity": 0.4043},
    {"bed": 2, "mass_kg": 1479, "height_mm": 294.5, "clumps": 8999, "porosity": 0.4013},
    {"bed": 3, "mass_kg": 1479, "height_mm": 294.3, "clumps": 8998, "porosity": 0.4015},
    {"bed": 4, "mass_kg": 1482, "height_mm": 295.5, "clumps": 9012, "porosity": 0.4014},
    {"bed": 5, "mass_kg": 1478, "height_mm": 295.4, "clumps": 8991, "porosity": 0.4033},
    {"bed": 6, "mass_kg": 1478, "height_mm": 295.6, "clumps": 8994, "porosity": 0.4019},
]
THESIS_CONTACTS = {"min": 30, "max": 70}  # about, at 5 and 40 kN (thesis sec. 4.1.1)
THESIS_FORCE_BALANCE = {"contact_kN": 84.01, "applied_kN": 80.73, "offset_percent": 4.06}


def t975(df: int) -> float:
    """Two-sided 95 % Student t quantile for ``df`` degrees of freedom (t_{0.975, df})."""
    if df < 1:
        return float("nan")
    from scipy.stats import t

    return float(t.ppf(0.975, df))


def describe(values: list[float] | np.ndarray) -> dict[str, float]:
    """n, mean, std (ddof 1), standard error and 95 % interval of the mean of the finite ``values``."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "se": math.nan, "ci95_low": math.nan, "ci95_high": math.nan}
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else math.nan
    se = std / math.sqrt(n) if n > 1 else math.nan
    half = t975(n - 1) * se if n > 1 else math.nan
    return {"n": n, "mean": mean, "std": std, "se": se, "ci95_low": mean - half, "ci95_high": mean + half}


def case_numbers(case: Case) -> dict[str, float]:
    """Key outputs of one load run (SI units)."""
    out: dict[str, float] = {}
    for level, tag in ((0, "min"), (1, "max")):
        _, n = extremes(case.data, "sample_contacts", level)
        out[f"contacts_{tag}_first"] = float(n[0]) if len(n) else math.nan
        out[f"contacts_{tag}_last"] = float(n[-1]) if len(n) else math.nan
        out[f"contacts_{tag}_mean"] = float(np.mean(n)) if len(n) else math.nan
        for other, short in (("sample_contacts_loaded", "loaded"), ("sample_contact_stones", "stones")):
            _, m = extremes(case.data, other, level) if other in case.data else ([], [])
            out[f"contacts_{short}_{tag}_last"] = float(m[-1]) if len(m) else math.nan
    _, fc = extremes(case.data, "force_contacts", 1)
    _, fa = extremes(case.data, "force_applied", 1)
    out["force_contacts_peak"] = float(fc[-1]) if len(fc) else math.nan
    out["force_applied_peak"] = float(fa[-1]) if len(fa) else math.nan
    out["force_balance_peak"] = (out["force_contacts_peak"] - out["force_applied_peak"]) / out["force_applied_peak"]
    out["force_balance_mean_abs"] = float(np.mean(np.abs((fc - fa) / fa))) if len(fc) else math.nan
    for side in ("left", "right"):
        _, s = extremes(case.data, f"settlement_{side}", 0)
        out[f"settlement_{side}_final"] = float(s[-1]) if len(s) else math.nan
    out.update(shape_numbers(case))
    _, area = extremes(case.data, "contact_area_fraction", 1)
    out["contact_area_fraction_max_last"] = float(area[-1]) if len(area) else math.nan
    out.update(pressure_numbers(case))
    for name in ("mass", "height", "clumps", "porosity", "porosity_interior", "coordination"):
        out[f"bed_{name}"] = case.bed_value(f"bed_{name}")
    if "wall_time" in case.data:
        out["wall_time"] = float(case.data["wall_time"].values)
    return out


def shape_numbers(case: Case) -> dict[str, float]:
    """W shape of the bottom profile at the last minimum and the last maximum (sleeper.profile_shape)."""
    out: dict[str, float] = {}
    rx = case.data.attrs.get("railhead_x_m")
    x = station_axis(case.data, "x", "deflection_x")
    for level, tag in ((0, "min"), (1, "max")):
        _, z = extremes(case.data, "deflection_z", level)
        # an empty profile gives NaN numbers and no W
        shape = w_shape(x, z[-1], -float(rx), float(rx)) if rx is not None and len(z) else w_shape([], [], 0, 0)
        out[f"w_centre_rise_{tag}_last"] = shape["centre_rise"]
        out[f"w_end_rise_{tag}_last"] = shape["end_rise"]
        out[f"tilt_{tag}_last"] = shape["tilt"]
        out[f"is_w_{tag}_last"] = float(shape["is_w"])
        for side in ("left_end_rise", "right_end_rise", "centre_over_left", "centre_over_right"):
            out[f"{side}_{tag}_last"] = shape[side]
        out[f"is_w_absolute_{tag}_last"] = float(shape["is_w_absolute"])
    peaks = peak_shapes(case)
    out["peaks"] = float(len(peaks))
    out["w_peaks"] = float(sum(p["is_w"] for p in peaks))
    out["w_absolute_peaks"] = float(sum(p["is_w_absolute"] for p in peaks))
    out["arch_peaks"] = float(sum(p["is_arch"] for p in peaks))
    return out


def peak_shapes(case: Case) -> list[dict[str, float]]:
    """The W-shape numbers at every peak, not only the last: a W may come and go as the bed
    consolidates under the sleeper and as it tilts."""
    rx = case.data.attrs.get("railhead_x_m")
    if rx is None:
        return []
    x = station_axis(case.data, "x", "deflection_x")
    _, zs = extremes(case.data, "deflection_z", 1)
    return [w_shape(x, z, -float(rx), float(rx)) for z in zs]


PEAK_COLUMNS = 12  # a run with more peaks shows its first and last PEAK_COLUMNS // 2


def _peak_columns(n: int) -> list[int | None]:
    """Indices of the peaks to show; ``None`` marks the gap of a long run."""
    if n <= PEAK_COLUMNS:
        return list(range(n))
    half = PEAK_COLUMNS // 2
    return list(range(half)) + [None] + list(range(n - half, n))


def _mm(value: float) -> str:
    return f"{1e3 * value:+.2f}" if math.isfinite(value) else "n/a"


def _peak_shape_lines(all_cases: list[Case]) -> list[str]:
    """End and centre rise over the railheads at each peak, one row per run and quantity."""
    shapes = {c.label: peak_shapes(c) for c in all_cases}
    n = max((len(v) for v in shapes.values()), default=0)
    if n == 0:
        return []
    cols = _peak_columns(n)
    rows = []
    for label, peaks in shapes.items():
        for key, name in (("end_rise", "ends"), ("centre_rise", "centre")):
            cells = ["..." if k is None else (_mm(peaks[k][key]) if k < len(peaks) else "") for k in cols]
            rows.append([label, name, *cells])
    header = ["run", "over the railheads [mm]"] + ["..." if k is None else f"peak {k + 1}" for k in cols]
    return ["At each peak (ends: mean of the end stations; both above zero: a W, the centre above and the "
            "ends below: an arch):", "", *_table(header, rows), ""]  # fmt: skip


def pressure_numbers(case: Case) -> dict[str, float]:
    """Sleeper pressure at the last maximum in the bins holding the railheads (their mean) and
    the centre, and the floor pressure's peak and mean bin (runs stored before the floor record:
    NaN) [Pa]."""
    out = dict.fromkeys(("pressure_railheads_max_last", "pressure_centre_max_last",
                         "floor_pressure_peak_max_last", "floor_pressure_mean_max_last"), math.nan)  # fmt: skip
    rx = case.data.attrs.get("railhead_x_m")
    _, p = extremes(case.data, "pressure", 1)
    if len(p) and rx is not None:
        xb = station_axis(case.data, "bin", "pressure_x")
        half = 0.5 * (xb[1] - xb[0]) if len(xb) > 1 else math.inf
        at = lambda x0: int(np.clip(np.searchsorted(xb - half, x0, side="right") - 1, 0, len(xb) - 1))  # noqa: E731
        out["pressure_railheads_max_last"] = 0.5 * float(p[-1][at(-float(rx))] + p[-1][at(float(rx))])
        out["pressure_centre_max_last"] = float(p[-1][at(0.0)])
    if "floor_pressure" in case.data:
        _, f = extremes(case.data, "floor_pressure", 1)
        if len(f) and np.isfinite(f[-1]).any():
            out["floor_pressure_peak_max_last"] = float(np.nanmax(f[-1]))
            out["floor_pressure_mean_max_last"] = float(np.nanmean(f[-1]))
    return out


STAT_QUANTITIES = (
    ("settlement_left_final", "settlement, left railhead, after the last cycle", "mm", 1e3),
    ("settlement_right_final", "settlement, right railhead, after the last cycle", "mm", 1e3),
    ("contacts_max_last", "contacts at maximum load, last cycle", "-", 1.0),
    ("contacts_min_last", "contacts at minimum load, last cycle", "-", 1.0),
    ("force_balance_peak", "force-balance offset at the last peak", "%", 100.0),
    ("w_centre_rise_max_last", "W: centre above the railheads at the last maximum", "mm", 1e3),
    ("w_end_rise_max_last", "W: ends above the railheads at the last maximum", "mm", 1e3),
    ("bed_porosity", "bed porosity (whole bed)", "-", 1.0),
    ("bed_porosity_interior", "bed porosity (interior box)", "-", 1.0),
    ("bed_mass", "bed mass", "kg", 1.0),
    ("bed_height", "bed height", "mm", 1e3),
    ("bed_clumps", "clump count", "-", 1.0),
)


def bed_statistics(group: list[Case]) -> dict[str, dict[str, float]]:
    """Bed-to-bed statistics of the key outputs over the repeatability group (display units)."""
    numbers = [case_numbers(c) for c in group]
    out = {}
    for key, _, _, scale in STAT_QUANTITIES:
        out[key] = describe([scale * n[key] for n in numbers])
    return out


def _f(value: float, digits: int = 4) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _value(case: Case, name: str, scale: float = 1.0) -> str:
    return _f(scale * float(case.data[name].values), 3) if name in case.data else "n/a"


def _intro(title: str, attrs: dict[str, Any], all_cases: list[Case]) -> list[str]:
    """Title, description, what the report covers; a caveat off the thesis scale."""
    preset = attrs.get("preset", "?")
    lines = [f"# {title}", ""]
    if attrs.get("description"):
        lines += [attrs["description"], ""]
    lines += [
        f"Preset `{preset}`, {len(all_cases)} finished load run(s) on {len({c.seed for c in all_cases})} bed(s), "
        f"F_min {float(attrs.get('fmin_N', float('nan'))) / 1e3:g} kN per railhead.",
        "",
    ]
    if preset != "thesis":
        lines += [
            f"> The thesis columns are for the thesis scale; preset `{preset}` is coarser and softer, "
            "so only the trends, not the values, are comparable.",
            "",
        ]
    return lines


def _bed_section(beds: list[Case]) -> list[str]:
    """Thesis table 7: mass, height, clumps, porosity, coordination of each bed."""
    lines = ["## Bed properties after preparation (thesis table 7)", ""]
    rows = [
        [f"bed {c.seed}", _f(c.bed_value("bed_mass")), _f(1e3 * c.bed_value("bed_height")),
         _f(c.bed_value("bed_clumps"), 6), _f(c.bed_value("bed_porosity")), _f(c.bed_value("bed_porosity_interior")),
         _f(c.bed_value("bed_coordination"))]
        for c in beds
    ]  # fmt: skip
    rows += [
        [f"thesis bed {r['bed']}", f"{r['mass_kg']}", f"{r['height_mm']}", f"{r['clumps']}", f"{r['porosity']}", "", ""]
        for r in THESIS_TABLE7
    ]
    header = [
        "bed",
        "mass [kg]",
        "height [mm]",
        "clumps [-]",
        "porosity [-]",
        "interior porosity [-]",
        "contacts/clump",
    ]
    lines += _table(header, rows) + [""]
    return lines


def _contacts_section(all_cases: list[Case]) -> list[str]:
    """Sleeper-ballast contacts at the first and last extremes."""
    lines = ["## Contacts at minimum and maximum load", ""]
    rows = []
    for c in all_cases:
        n = case_numbers(c)
        rows.append([c.label, _f(n["contacts_min_first"]), _f(n["contacts_min_last"]), _f(n["contacts_max_first"]),
                     _f(n["contacts_max_last"]), _f(n["contacts_max_mean"])])  # fmt: skip
    lines += _table(["run", "min, first", "min, last", "max, first", "max, last", "max, mean"], rows)
    lines += [
        "",
        f"Thesis (bed 1, 40 kN): about {THESIS_CONTACTS['min']} at 5 kN, {THESIS_CONTACTS['max']} at 40 kN.",
        "",
    ]
    counted = [(c, case_numbers(c)) for c in all_cases]
    counted = [(c, n) for c, n in counted if math.isfinite(n["contacts_stones_max_last"])]
    if counted:  # runs stored before the other counts have none
        lines += ["Counted three ways at the last extremes (min / max): touching sphere-surface contacts (above), "
                  "those with a compressive normal force, and the stones touching the sleeper.", ""]  # fmt: skip
        pair = lambda n, q: f"{_f(n[f'contacts_{q}min_last'])} / {_f(n[f'contacts_{q}max_last'])}"  # noqa: E731
        rows = [[c.label, pair(n, ""), pair(n, "loaded_"), pair(n, "stones_")] for c, n in counted]
        lines += _table(["run", "touching", "compressive", "stones"], rows) + [""]
    return lines


def _balance_section(all_cases: list[Case]) -> list[str]:
    """Contact forces against loads plus weight at peak load."""
    lines = ["## Force balance at peak load", ""]
    rows = []
    for c in all_cases:
        n = case_numbers(c)
        rows.append([c.label, _f(n["force_contacts_peak"] / 1e3), _f(n["force_applied_peak"] / 1e3),
                     _f(100 * n["force_balance_peak"], 3), _f(100 * n["force_balance_mean_abs"], 3)])  # fmt: skip
    lines += _table(["run", "contact forces [kN]", "loads + weight [kN]", "offset [%]", "mean abs offset [%]"], rows)
    fb = THESIS_FORCE_BALANCE
    lines += ["", f"Thesis: {fb['contact_kN']} kN against {fb['applied_kN']} kN ({fb['offset_percent']} %).", ""]
    return lines


def _settlement_section(all_cases: list[Case]) -> list[str]:
    """Settlement per railhead after the last cycle."""
    lines = ["## Settlement after the last cycle (at minimum load)", ""]
    rows = []
    for c in all_cases:
        n = case_numbers(c)
        rows.append([c.label, _f(1e3 * n["settlement_left_final"]), _f(1e3 * n["settlement_right_final"]),
                     _f(n.get("wall_time", math.nan))])  # fmt: skip
    lines += _table(["run", "left [mm]", "right [mm]", "load-phase wall time [s]"], rows) + [""]
    return lines


def _shape_section(all_cases: list[Case]) -> list[str]:
    """W-shape numbers of the bottom profile at the last minimum and maximum."""
    lines = ["## Deflection shape after the last cycle (thesis figures 29-30)", ""]
    rows = []
    for c in all_cases:
        n = case_numbers(c)
        counts = " / ".join(f"{n[k]:.0f}" for k in ("w_peaks", "w_absolute_peaks", "arch_peaks"))
        rows.append([c.label] + [_f(1e3 * n[f"{q}_{tag}_last"], 3) for tag in ("min", "max")
                                 for q in ("w_centre_rise", "w_end_rise", "tilt")]
                    + ["yes" if n["is_w_max_last"] else "no", f"{counts} of {n['peaks']:.0f}"])  # fmt: skip
    header = ["run", "centre rise at min [mm]", "end rise at min [mm]", "tilt at min [mm]",
              "centre rise at max [mm]", "end rise at max [mm]", "tilt at max [mm]", "W at max",
              "peaks with a W / a W on both sides / an arch"]  # fmt: skip
    lines += _table(header, rows)
    lines += ["", "Rises: centre (midway between the railheads) and mean of the end stations above the mean "
              "railhead height of the bottom profile; W when both are positive (the thesis: a W after "
              "consolidation, more pronounced at peak load). Tilt: right minus left railhead height. Arch: the "
              "centre above the railheads and the ends below them, bent the other way from a W.", ""]  # fmt: skip
    rows = []
    for c in all_cases:
        n = case_numbers(c)
        rows.append([c.label] + [_f(1e3 * n[f"{q}_max_last"], 3) for q in
                                 ("left_end_rise", "centre_over_left", "centre_over_right", "right_end_rise")]
                    + ["yes" if n["is_w_absolute_max_last"] else "no"])  # fmt: skip
    header = ["run", "left end over left railhead [mm]", "centre over left railhead [mm]",
              "centre over right railhead [mm]", "right end over right railhead [mm]", "W on both sides"]  # fmt: skip
    lines += ["Each side against its own railhead at the last maximum (a tilted sleeper is a W only if all "
              "four are positive):", ""] + _table(header, rows) + [""]  # fmt: skip
    return lines + _peak_shape_lines(all_cases)


def plastic_cases(all_cases: list[Case]) -> list[Case]:
    """The cases whose load phase did plastic work (the CDM)."""
    return [c for c in all_cases if "plastic_map" in c.data and float(np.nansum(c.data["plastic_map"].values)) > 0]


def _plastic_section(all_cases: list[Case]) -> list[str]:
    """Where the load phase's plastic work is done: its total, by height and along the box."""
    damaged = plastic_cases(all_cases)
    if not damaged:
        return []
    lines = ["## Plastic work of the load phase (conical damage model)", ""]
    z = damaged[0].data["plastic_z"].values
    x = damaged[0].data["plastic_x"].values
    rows = []
    for c in damaged:
        grid = np.nan_to_num(c.data["plastic_map"].values)
        total = grid.sum()
        rows.append([c.label, _f(total)] + [_f(100 * v / total, 3) for v in grid.sum(axis=1)[::-1]])
    header = ["run", "plastic work [J]"] + [f"z {1e3 * v:.0f} mm [%]" for v in z[::-1]]
    lines += _table(header, rows)
    lines += ["", "Share of the load phase's plastic work done at the contacts of the spheres in each "
              "height band (bin centres, top band first); along the box:", ""]  # fmt: skip
    rows = []
    for c in damaged:
        grid = np.nan_to_num(c.data["plastic_map"].values)
        rows.append([c.label] + [_f(100 * v / grid.sum(), 3) for v in grid.sum(axis=0)])
    lines += _table(["run"] + [f"x {v:+.2f} m [%]" for v in x], rows) + [""]
    return lines


def _health_section(all_cases: list[Case]) -> list[str]:
    """Energy balance, time step and peak overlap per run."""
    lines = ["## Numerical health (docs/health.md)", ""]
    rows = []
    for c in all_cases:
        rows.append([c.label, _value(c, "bed_energy_balance_error", 100), _value(c, "bed_dt", 1e6),
                     _value(c, "energy_balance_error", 100), _value(c, "dt", 1e6),
                     _value(c, "peak_overlap_ratio", 100)])  # fmt: skip
    header = ["run", "bed energy balance [%]", "bed dt [us]", "load energy balance [%]", "load dt [us]",
              "load peak overlap [% R]"]  # fmt: skip
    lines += _table(header, rows)
    lines += ["", "Energy balance: residual of d(kinetic + potential + elastic) = wall and load work - "
              "dissipation, relative to its largest term.", ""]  # fmt: skip
    return lines


def _scatter_section(beds: list[Case]) -> list[str]:
    """Bed-to-bed statistics of the key quantities (mean, std, 95 % interval)."""
    lines = [f"## Bed-to-bed scatter ({len(beds)} bed(s) at {beds[0].fmax / 1e3:g} kN)", ""]
    stats = bed_statistics(beds)
    rows = []
    for key, label, unit, _ in STAT_QUANTITIES:
        s = stats[key]
        rows.append([label, unit, str(s["n"]), _f(s["mean"]), _f(s["std"]), _f(s["se"]),
                     f"[{_f(s['ci95_low'])}, {_f(s['ci95_high'])}]"])  # fmt: skip
    lines += _table(["quantity", "unit", "n", "mean", "std", "std. error", "95 % interval of the mean"], rows)
    lines += ["", "Standard error s/sqrt(n); interval mean +- t(0.975, n-1) s/sqrt(n). "
              "The error of the mean falls as 1/sqrt(n): four times the beds halve it.", ""]  # fmt: skip
    return lines


def _amplitude_section(amps: list[Case]) -> list[str]:
    """Contacts and settlement against the load amplitude on one bed."""
    lines = [f"## Loading amplitude (bed {amps[0].seed})", ""]
    rows = []
    for c in amps:
        n = case_numbers(c)
        rows.append([f"{c.fmax / 1e3:g}", _f(n["contacts_max_last"]), _f(n["contacts_min_last"]),
                     _f(1e3 * n["settlement_left_final"]), _f(1e3 * n["settlement_right_final"])])  # fmt: skip
    lines += _table(["F_max [kN]", "contacts at max", "contacts at min", "left [mm]", "right [mm]"], rows) + [""]
    return lines


def markdown(
    title: str,
    attrs: dict[str, Any],
    all_cases: list[Case],
    beds: list[Case],
    amps: list[Case],
    figures: list[str],
    sections: list[str] | None = None,
) -> str:
    """The report's Markdown summary; ``sections`` (Markdown lines: numerical error and bed-count
    cost, :func:`sleeperstudy.report.convergence.study_sections`) follow the bed-to-bed scatter."""
    lines = _intro(title, attrs, all_cases) + _bed_section(beds)
    for section in (_contacts_section, _balance_section, _settlement_section, _shape_section, _plastic_section,
                    _health_section):  # fmt: skip
        lines += section(all_cases)
    if beds:
        lines += _scatter_section(beds)
    lines += sections or []
    if len(amps) > 1:
        lines += _amplitude_section(amps)
    lines += ["## Figures", ""] + [f"- ![{f}]({f})" for f in figures] + [""]
    return "\n".join(lines)
