"""Issue 5 benchmark table from a finished load run: per cycle the contacts at the minimum and
maximum load, the railhead settlement, the force balance at the peak and the W shape; the
wall time of the placement and the load against the 45-minute target; the thesis's numbers.

    python benchmarks/thesis_load.py runs/load-<id> runs/placement-<id> [--json out.json]

Reads only what the runs wrote (result.h5 through ``read_results``, the summaries).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np

from sleeperstudy.io.results import phase_summary, read_results
from sleeperstudy.sleeper.profile_shape import w_shape

THESIS = dict(contacts_min=30, contacts_max=70, force_balance_percent=4.06, target_wall_min=45.0)


def _summary(run_dir: Path, phase: str) -> dict:
    summary = phase_summary(run_dir)  # result.h5 /summary
    if summary.get("phase") != phase:
        raise FileNotFoundError(f"{run_dir}: no {phase} summary (is the {phase} run finished?)")
    return summary


def load_steps(run_dir: Path, summary: dict) -> int:
    """Steps of the load phase: from the summary's stages, else the series (sum of dt_i^-1 dt)."""
    if summary.get("stages"):
        return int(sum(r["steps"] for r in summary["stages"]))
    with h5py.File(run_dir / "result.h5", "r") as f:
        t, dt = f["series/time"][:], f["series/dt"][:]
    return int(round(float(np.sum(np.diff(t) / dt[1:]))))


def cycle_table(res: dict, railhead_x: float) -> list[dict]:
    """One row per cycle: the minimum that starts it, the maximum inside it."""
    cyc, is_max = res["sample_cycle"].astype(int), res["sample_is_max"] == 1
    x = res["deflection_x"]
    rows = []
    for c in np.unique(cyc[is_max]):
        i_min = np.flatnonzero((cyc == c) & ~is_max)[0]
        i_max = np.flatnonzero((cyc == c) & is_max)[0]
        shape = w_shape(x, res["deflection_z"][i_max], -railhead_x, railhead_x)
        fa, fc = res["force_applied"][i_max], res["force_contacts"][i_max]
        rows.append(dict(
            cycle=int(c) + 1,
            contacts_min=int(res["sample_contacts"][i_min]), contacts_max=int(res["sample_contacts"][i_max]),
            settlement_left_at_max=float(res["settlement_left"][i_max]),
            settlement_right_at_max=float(res["settlement_right"][i_max]),
            force_contacts_at_max=float(fc), force_applied_at_max=float(fa),
            force_balance_at_max=float((fc - fa) / fa),
            w_centre_rise_at_max=shape["centre_rise"], w_end_rise_at_max=shape["end_rise"],
            tilt_at_max=shape["tilt"],
        ))  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("load_dir", type=Path)
    ap.add_argument("placement_dir", type=Path)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    spec = json.loads((a.load_dir / "spec.json").read_text())["spec"]
    railhead_x = 0.5 * spec["sleeper"]["length"] - spec["placement"]["railhead_offset"]
    res = read_results(a.load_dir, phase="load")
    load, place = _summary(a.load_dir, "load"), _summary(a.placement_dir, "placement")
    rows = cycle_table(res, railhead_x)
    is_max = res["sample_is_max"] == 1
    final = dict(settlement_left=float(res["settlement_left"][-1]), settlement_right=float(res["settlement_right"][-1]))
    end_min = w_shape(res["deflection_x"], res["deflection_z"][-1], -railhead_x, railhead_x)
    walls = dict(placement=place["wall_time"], load=load["wall_time"])
    walls["total"] = walls["placement"] + walls["load"]
    steps = load_steps(a.load_dir, load)

    print(f"{'cycle':>5}{'n at min':>9}{'n at max':>9}{'settl. L':>10}{'settl. R':>10}{'balance':>9}"
          f"{'W centre':>10}{'W ends':>9}{'tilt':>8}   (at each maximum; mm, %)")  # fmt: skip
    for r in rows:
        print(f"{r['cycle']:>5}{r['contacts_min']:>9}{r['contacts_max']:>9}"
              f"{1e3 * r['settlement_left_at_max']:>10.2f}{1e3 * r['settlement_right_at_max']:>10.2f}"
              f"{100 * r['force_balance_at_max']:>+9.2f}{1e3 * r['w_centre_rise_at_max']:>+10.2f}"
              f"{1e3 * r['w_end_rise_at_max']:>+9.2f}{1e3 * r['tilt_at_max']:>+8.2f}")  # fmt: skip
    print(f"after the last cycle (F_min): settlement {1e3 * final['settlement_left']:.2f} / "
          f"{1e3 * final['settlement_right']:.2f} mm, contacts {int(res['sample_contacts'][-1])}, "
          f"W centre {1e3 * end_min['centre_rise']:+.2f} mm, ends {1e3 * end_min['end_rise']:+.2f} mm")  # fmt: skip
    n_min = res["sample_contacts"][~is_max]
    n_max = res["sample_contacts"][is_max]
    print(f"contacts at F_min {n_min.min():.0f}-{n_min.max():.0f}, at F_max {n_max.min():.0f}-{n_max.max():.0f} "
          f"(thesis about {THESIS['contacts_min']} and {THESIS['contacts_max']})")  # fmt: skip
    print(f"wall time: placement {walls['placement'] / 60:.1f} min, load {walls['load'] / 60:.1f} min, "
          f"total {walls['total'] / 60:.1f} min (target {THESIS['target_wall_min']:.0f} min); "
          f"load: {steps} steps, {1e3 * walls['load'] / steps:.2f} ms per step")  # fmt: skip
    if a.json:
        out = dict(cycles=rows, final=final, final_shape_at_min=end_min, wall=walls, load_summary=load,
                   placement_summary=place, load_steps=steps, thesis=THESIS)  # fmt: skip
        a.json.write_text(json.dumps(out, indent=2, default=float))


if __name__ == "__main__":
    main()
