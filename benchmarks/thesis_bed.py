"""Issue 3 benchmark table from a finished bed run: per stage wall time, simulated time,
steps, sphere-steps/s, and the bed statistics next to thesis table 7.

    python benchmarks/thesis_bed.py runs/bed-<id> [--json out.json]

Reads the run's summary.json (written by `sleeperstudy prepare-bed`) and its time series
(result.h5) for the compaction: plate travel in contact and the peak stress of each stroke.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np

from sleeperstudy.io.results import phase_summary

TABLE_7 = {"clumps": (8979, 9012), "mass": (1476.0, 1482.0), "height": (0.2943, 0.2956), "porosity": (0.4013, 0.4043)}


def strokes(result: Path, target: float) -> list[dict]:
    """Compaction strokes from the series: start/end plate height and peak stress."""
    with h5py.File(result, "r") as f:
        s = f["series"]
        t, z, p = s["time"][:], s["plate_z"][:], s["plate_stress"][:]
    loaded = p > 0.0
    out, i = [], 0
    while i < t.size:
        if not loaded[i]:
            i += 1
            continue
        j = i
        while j + 1 < t.size and loaded[j + 1]:
            j += 1
        if p[i : j + 1].max() > 0.5 * target:
            out.append(dict(t_start=float(t[i]), t_end=float(t[j]), z_first_contact=float(z[i]),
                            z_reversal=float(z[i + int(np.argmax(p[i : j + 1]))]),
                            peak_stress=float(p[i : j + 1].max())))  # fmt: skip
        i = j + 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    summary = phase_summary(a.run_dir)  # result.h5 /summary: also there for a run outside a store
    spec = json.loads((a.run_dir / "spec.json").read_text())["spec"]
    rows = summary["stages"]
    total_wall = sum(r["wall_time"] for r in rows)
    print(f"{'stage':<14}{'wall [s]':>10}{'simulated [s]':>15}{'steps':>10}{'sphere-steps/s':>16}")
    for r in rows:
        print(f"{r['name']:<14}{r['wall_time']:>10.0f}{r['simulated_time']:>15.3f}{r['steps']:>10}"
              f"{r['sphere_steps_per_s']:>16.3g}")  # fmt: skip
    print(f"{'total':<14}{total_wall:>10.0f}{summary['simulated_time']:>15.3f}{summary['steps']:>10}")
    print()
    for k, (lo, hi) in TABLE_7.items():
        print(f"{k:<10} {summary[k]:>10.4g}   thesis table 7: {lo:g} - {hi:g}")
    print(f"{'interior porosity':<10} {summary['porosity_interior']:.4f}, coordination {summary['coordination']:.2f}")
    st = strokes(a.run_dir / "result.h5", spec["compaction"]["plate_stress"])
    for k, s in enumerate(st):
        print(f"stroke {k + 1}: first contact z {s['z_first_contact']:.4f} m, reversal z {s['z_reversal']:.4f} m, "
              f"peak {s['peak_stress'] / 1e3:.0f} kPa, {s['t_end'] - s['t_start']:.3f} s in contact")  # fmt: skip
    if a.json:
        a.json.write_text(json.dumps(dict(summary=summary, strokes=st, table_7=TABLE_7), indent=2))


if __name__ == "__main__":
    main()
