"""Errors, recommendation and bed-count statistics of ``sleeperstudy convergence`` (definitions
in :mod:`sleeperstudy.convergence.study`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError, ResultsError

# relative errors the budget applies to (name -> what it measures)
BUDGET = {
    "settlement_rel": "settlement at the last maximum, relative to the reference's",
    "contacts_max_excess": "contacts at the last maximum, error beyond one contact, relative",
    "contacts_min_excess": "contacts at the last minimum, error beyond one contact, relative",
    "deflection_rel": "profile change RMS, relative to the reference's largest",
    "pressure_rel": "pressure bins, RMS relative",
    "force_balance_rel": "force-balance offset difference (a fraction of the applied load)",
    "porosity_rel": "bed porosity, relative",
}
# every error: name -> (unit, long name)
ERRORS = {
    "settlement_mm": ("mm", "settlement error at the last maximum"),
    "settlement_rel": ("1", "settlement error, relative"),
    "contacts_max_abs": ("1", "contact-count error at the last maximum"),
    "contacts_max_rel": ("1", "contact-count error at the last maximum, relative"),
    "contacts_min_abs": ("1", "contact-count error at the last minimum"),
    "contacts_min_rel": ("1", "contact-count error at the last minimum, relative"),
    "contacts_max_excess": ("1", "contact-count error at the last maximum beyond one contact, relative"),
    "contacts_min_excess": ("1", "contact-count error at the last minimum beyond one contact, relative"),
    "deflection_rms_mm": ("mm", "RMS error of the profile change at the last maximum"),
    "deflection_rel": ("1", "RMS error of the profile change, relative to its largest reference value"),
    "pressure_rel": ("1", "RMS error of the pressure bins at the last maximum, relative"),
    "force_balance_pp": ("%", "force-balance offset difference at the last maximum (percentage points)"),
    "force_balance_rel": ("1", "force-balance offset difference (fraction)"),
    "porosity_abs": ("1", "porosity error (whole bed)"),
    "porosity_rel": ("1", "porosity error (whole bed), relative"),
    "porosity_interior_abs": ("1", "porosity error (interior box)"),
    "worst_rel": ("1", "largest of the budgeted relative errors"),
}
# scalar key outputs: name -> (unit, long name)
OUTPUTS = {
    "settlement": ("m", "settlement at the last maximum, mean of both railheads"),
    "contacts_max": ("1", "sleeper-ballast contacts at the last maximum"),
    "contacts_min": ("1", "sleeper-ballast contacts at the last minimum"),
    "force_balance": ("1", "force-balance offset at the last maximum"),
    "porosity": ("1", "bed porosity (whole bed)"),
    "porosity_interior": ("1", "bed porosity (interior box)"),
}
# bed-to-bed noise of an abs error: error name -> output it compares (profiles: pairwise RMS)
_NOISE_OF = {
    "settlement_mm": ("settlement", 1e3),
    "contacts_max_abs": ("contacts_max", 1.0),
    "contacts_min_abs": ("contacts_min", 1.0),
    "force_balance_pp": ("force_balance", 100.0),
    "porosity_abs": ("porosity", 1.0),
    "porosity_interior_abs": ("porosity_interior", 1.0),
    "deflection_rms_mm": ("deflection", 1e3),
    "pressure_rel": ("pressure", 1.0),
}
NOISE_FACTOR = 2.0  # a bed-knob error below 2 x the bed-to-bed level is not resolved by one bed each

# ------------------------------------------------------------------------------ metrics


def key_outputs(res: dict, bed: dict | None = None) -> dict[str, Any]:
    """Key outputs of one load run (``read_results``) and its bed summary (SI units)."""
    is_max = np.asarray(res["sample_is_max"]) == 1
    imax, imin = np.flatnonzero(is_max), np.flatnonzero(~is_max)
    if imax.size == 0 or imin.size == 0:
        raise ResultsError("convergence: the load run sampled no maximum or no minimum (is it finished?)")
    k, j = int(imax[-1]), int(imin[-1])
    fc, fa = float(res["force_contacts"][k]), float(res["force_applied"][k])
    dz = np.asarray(res["deflection_z"], float)
    bed = bed or {}
    return {
        "settlement": 0.5 * float(res["settlement_left"][k] + res["settlement_right"][k]),
        "contacts_max": float(res["sample_contacts"][k]),
        "contacts_min": float(res["sample_contacts"][j]),
        "force_balance": (fc - fa) / fa,
        "deflection_x": np.asarray(res["deflection_x"], float),
        "deflection": dz[k] - dz[0],
        "pressure": np.asarray(res["pressure"][k], float),
        "porosity": float(bed.get("porosity", math.nan) or math.nan),
        "porosity_interior": float(bed.get("porosity_interior", math.nan) or math.nan),
    }


def _rel(err: float, ref: float) -> float:
    return err / abs(ref) if ref != 0 else (0.0 if err == 0 else math.inf)


def profile_rms(x: np.ndarray, z: np.ndarray, x_ref: np.ndarray, z_ref: np.ndarray) -> float:
    """RMS of z - z_ref on the reference stations (z linearly interpolated onto x_ref)."""
    order = np.argsort(x)
    zi = np.interp(x_ref, np.asarray(x)[order], np.asarray(z)[order])
    return float(np.sqrt(np.mean((zi - z_ref) ** 2)))


def errors(out: dict, ref: dict) -> dict[str, float]:
    """Errors of the outputs ``out`` against ``ref`` (see the module docstring)."""
    e: dict[str, float] = {}
    d = abs(out["settlement"] - ref["settlement"])
    e["settlement_mm"], e["settlement_rel"] = 1e3 * d, _rel(d, ref["settlement"])
    for tag in ("max", "min"):
        d = abs(out[f"contacts_{tag}"] - ref[f"contacts_{tag}"])
        e[f"contacts_{tag}_abs"], e[f"contacts_{tag}_rel"] = d, _rel(d, ref[f"contacts_{tag}"])
        # a count resolves one contact: one that opens or closes at the sampling instant is no error
        e[f"contacts_{tag}_excess"] = _rel(max(d - 1.0, 0.0), ref[f"contacts_{tag}"])
    rms = profile_rms(out["deflection_x"], out["deflection"], ref["deflection_x"], ref["deflection"])
    e["deflection_rms_mm"] = 1e3 * rms
    e["deflection_rel"] = _rel(rms, float(np.max(np.abs(ref["deflection"]))))
    p, pr = out["pressure"], ref["pressure"]
    e["pressure_rel"] = _rel(float(np.sqrt(np.mean((p - pr) ** 2))), float(np.sqrt(np.mean(pr**2))))
    d = abs(out["force_balance"] - ref["force_balance"])
    e["force_balance_pp"], e["force_balance_rel"] = 100 * d, d
    d = abs(out["porosity"] - ref["porosity"])
    e["porosity_abs"], e["porosity_rel"] = d, _rel(d, ref["porosity"]) if math.isfinite(d) else math.nan
    e["porosity_interior_abs"] = abs(out["porosity_interior"] - ref["porosity_interior"])
    finite = [e[k] for k in BUDGET if math.isfinite(e[k])]
    e["worst_rel"] = max(finite) if finite else math.nan
    return e


def noise_levels(outputs: list[dict]) -> dict[str, float]:
    """Bed-to-bed level of each abs error (``_NOISE_OF``), from the outputs of several beds:
    sqrt(2) s for a scalar (the std of a difference of two beds), the mean pairwise RMS
    difference for a profile (relative to the RMS for the pressure)."""
    out: dict[str, float] = {}
    n = len(outputs)
    for err, (name, scale) in _NOISE_OF.items():
        if n < 2:
            out[err] = math.nan
        elif name == "deflection":
            pairs = [profile_rms(a["deflection_x"], a["deflection"], b["deflection_x"], b["deflection"])
                     for i, a in enumerate(outputs) for b in outputs[i + 1:]]  # fmt: skip
            out[err] = scale * float(np.mean(pairs))
        elif name == "pressure":
            pairs = [errors(a, b)["pressure_rel"] for i, a in enumerate(outputs) for b in outputs[i + 1 :]]
            out[err] = float(np.mean(pairs))
        else:
            v = np.array([o[name] for o in outputs], float)
            out[err] = scale * math.sqrt(2.0) * float(np.std(v, ddof=1)) if np.isfinite(v).all() else math.nan
    return out


def is_monotonic(errs: Sequence[float]) -> bool:
    """Errors of the non-reference levels, coarse to fine, never increase (NaNs: False)."""
    v = np.asarray(errs, float)
    return bool(np.isfinite(v).all() and np.all(np.diff(v) <= 0))


def recommend(rows: list[dict], budget: float) -> dict[str, dict]:
    """Per knob, the cheapest finished level that is as good as the reference: its budgeted
    relative errors are all <= ``budget``, or (flagged) it is within the chaos floor
    (``within_floor``) or, for a bed knob, within the bed-to-bed noise (``within_noise``);
    the reference always qualifies."""
    if not budget > 0:
        raise ConfigError(f"--budget: {budget} -- must be a relative error > 0 (e.g. 0.05)")
    out = {}
    for knob in dict.fromkeys(r["knob"] for r in rows):
        group = [r for r in rows if r["knob"] == knob and r["status"] == "done"]
        ref = next((r for r in group if r["is_reference"]), None)
        if ref is None:
            out[knob] = {"level": None, "reason": "the reference level did not finish"}
            continue
        ok = []
        for r in group:
            worst = r["errors"]["worst_rel"]
            if r["is_reference"]:
                why = "the reference (no cheaper level is as good)"
            elif math.isfinite(worst) and worst <= budget:
                why = "within the budget"
            elif r.get("within_floor"):
                why = "within twice the chaos floor (not the budget): as good as rerunning the reference"
            elif r.get("within_noise"):
                why = "within the bed-to-bed noise (not the budget)"
            else:
                continue
            ok.append((r["wall_time"], r, why))
        wall, best, why = min(ok, key=lambda t: t[0])
        out[knob] = {
            "level": best["level"],
            "field": best["field"],
            "wall_time": wall,
            "reference_wall_time": ref["wall_time"],
            "speedup": ref["wall_time"] / wall if wall > 0 else math.nan,
            "worst_rel": best["errors"]["worst_rel"],
            "reason": why,
        }
    return out


# ------------------------------------------------------------------------------ bed count

# relative to |mean| for the budget, except the force balance (already a fraction of the load)
BED_COUNT_ABSOLUTE = ("force_balance",)


def t975(df: int) -> float:
    """Two-sided 95 % Student t quantile t_{0.975, df} (scipy.stats.t)."""
    from scipy.stats import t

    return float(t.ppf(0.975, df)) if df >= 1 else math.nan


def bed_count_table(values: dict[str, Sequence[float]], wall_per_bed: float, n_max: int | None = None,
                    budget: float | None = None, absolute: Sequence[str] = BED_COUNT_ABSOLUTE,
                    max_beds: int = 10000) -> dict[str, Any]:  # fmt: skip
    """How the error of a study mean falls with the number of beds, against the run time.

    ``values``: per key output, its value on each of the N measured beds. Returns per output
    mean, std (ddof 1) and n; rows n = 2 .. n_max (default max(10, 2 N)) with the standard
    error s / sqrt(n), the 95 % half-width t_{0.975, n-1} s / sqrt(n) (also relative to
    |mean|), the total run time n x ``wall_per_bed`` and whether the row is projected
    (n > N); with ``budget``, the fewest beds (up to ``max_beds``) whose relative half-width
    is <= budget. For the outputs in ``absolute`` the half-width is not divided by |mean|.
    """
    stats = {}
    n_meas = 0
    for name, vals in values.items():
        v = np.asarray(vals, float)
        v = v[np.isfinite(v)]
        n_meas = max(n_meas, v.size)
        stats[name] = {
            "n": int(v.size),
            "mean": float(v.mean()) if v.size else math.nan,
            "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
        }
    n_max = n_max or max(10, 2 * n_meas)
    rows = []
    for n in range(2, n_max + 1):
        t = t975(n - 1)
        row: dict[str, Any] = {"n": n, "projected": n > n_meas, "wall_time": n * wall_per_bed, "t975": t}
        for name, s in stats.items():
            se = s["std"] / math.sqrt(n)
            denom = 1.0 if name in absolute else abs(s["mean"])
            row[name] = {"se": se, "half_width": t * se, "rel_half_width": _rel(t * se, denom)}
        rows.append(row)
    needed = {}
    if budget is not None:
        for name, s in stats.items():
            denom = 1.0 if name in absolute else abs(s["mean"])
            needed[name] = None
            if not (math.isfinite(s["std"]) and denom > 0):
                continue
            for n in range(2, max_beds + 1):
                if t975(n - 1) * s["std"] / math.sqrt(n) <= budget * denom:
                    needed[name] = {"n": n, "wall_time": n * wall_per_bed}
                    break
    return {"stats": stats, "wall_time_per_bed": wall_per_bed, "measured_beds": n_meas, "rows": rows,
            "beds_needed": needed, "budget": budget}  # fmt: skip


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def to_dataset(result: dict):
    """The table as an xarray Dataset: dim ``case`` (one per knob level), and ``beds`` (the
    bed-count rows) when there is a scatter; every variable with units and long_name."""
    import xarray as xr

    rows = result["rows"]
    ds = xr.Dataset(coords={"case": np.arange(len(rows))})
    ds["case"].attrs.update(units="1", long_name="knob level index")
    ds["knob"] = ("case", np.array([r["knob"] for r in rows], str), {"units": "1", "long_name": "accuracy knob"})
    ds["field"] = ("case", np.array([r["field"] for r in rows], str), {"units": "1", "long_name": "config field"})
    ds["level"] = ("case", np.array([_num(r["level"]) for r in rows]), {"units": "1", "long_name": "knob level"})
    ds["is_reference"] = ("case", np.array([int(r["is_reference"]) for r in rows]),
                          {"units": "1", "long_name": "1 for the knob's reference (finest) level"})  # fmt: skip
    ds["failed"] = ("case", np.array([int(r["status"] != "done") for r in rows]),
                    {"units": "1", "long_name": "1 if the level's run failed"})  # fmt: skip
    ds["wall_time"] = ("case", np.array([_num(r.get("wall_time")) for r in rows]),
                       {"units": "s", "long_name": "wall time of the phases the knob changes"})  # fmt: skip
    long_name = "ballast spheres x time steps of the phases the knob changes"
    ds["sphere_steps"] = ("case", np.array([_num(r.get("sphere_steps")) for r in rows]),
                          {"units": "1", "long_name": long_name})  # fmt: skip
    ds["wall_time_chain"] = ("case", np.array([_num(r.get("wall_time_chain")) for r in rows]),
                             {"units": "s", "long_name": "wall time of bed + placement + load"})  # fmt: skip
    for name, (unit, long_name) in OUTPUTS.items():
        vals = [_num((r.get("outputs") or {}).get(name)) for r in rows]
        ds[name] = ("case", np.array(vals), {"units": unit, "long_name": long_name})
    for name, (unit, long_name) in ERRORS.items():
        vals = [_num((r.get("errors") or {}).get(name)) for r in rows]
        ds[f"error_{name}"] = ("case", np.array(vals), {"units": unit, "long_name": long_name})
    sc = result.get("scatter")
    if sc:
        ns = [row["n"] for row in sc["rows"]]
        ds = ds.assign_coords(beds=np.array(ns))
        ds["beds"].attrs.update(units="1", long_name="number of beds")
        ds["beds_projected"] = ("beds", np.array([int(row["projected"]) for row in sc["rows"]]),
                                {"units": "1", "long_name": "1 where n exceeds the measured beds"})  # fmt: skip
        ds["beds_wall_time"] = ("beds", np.array([_num(row["wall_time"]) for row in sc["rows"]]),
                                {"units": "s", "long_name": "total run time of n beds"})  # fmt: skip
        for name, (unit, long_name) in OUTPUTS.items():
            for what, u, lab in (("se", unit, "standard error"), ("half_width", unit, "95 % half-width")):
                vals = [_num(row[name][what]) for row in sc["rows"]]
                ds[f"{what}_{name}"] = (
                    "beds",
                    np.array(vals),
                    {"units": u, "long_name": f"{lab} of the mean {long_name}"},
                )
    base = result["base"]
    ds.attrs.update(title="sleeperstudy convergence", preset=base["preset"], seed=int(base["seed"]),
                    cycles=int(base["cycles"]), fmax_N=float(base["fmax"]), budget=float(result["budget"]),
                    reference=result["reference"], source="sleeperstudy convergence")  # fmt: skip
    return ds
