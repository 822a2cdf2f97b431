"""The sleeper's contact forces summed three ways at every stored load extreme (thesis sec. 4.1.3).

The thesis reports the contact forces at peak load 4.06 % above the applied load. Equilibrium
makes the sum of the vertical components equal to the load at a quasi-static peak (our
``force_contacts``); the sum of the forces' magnitudes, friction parts included, exceeds it by
what friction is mobilised. A run stored with ``frames = true`` keeps every sleeper contact's
force and normal at every extreme, so the three sums follow for every load and bed without
stepping anything again (``tools/peak_forces`` steps a checkpoint to a peak instead).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io import schema as S
from ..io.frames import frame_indices, read_frame
from ..io.timeseries import read_group
from .convergence_metrics import t975

THESIS_EXCESS = 0.0406  # sum of contact forces over the applied load - 1 at 40 kN (sec. 4.1.3)


def frame_sums(run_dir: Path) -> dict:
    """Per stored extreme: ``is_max``, ``contacts``, ``sum_fz``, ``sum_abs_fn``, ``sum_abs_f``
    [N] and ``applied`` [N] (both railheads and the sleeper's weight, from the run's samples,
    which are taken at the same instants as its frames; NaN where the counts differ)."""
    path = Path(run_dir) / S.RESULT_FILE
    names = ("is_max", "contacts", "sum_fz", "sum_abs_fn", "sum_abs_f")
    rows = []
    for i in frame_indices(path):
        arrays, _, label = read_frame(path, i, names=("sleeper_contact_force", "sleeper_contact_normal"))
        force = arrays.get("sleeper_contact_force", np.zeros((0, 3)))
        normal = arrays.get("sleeper_contact_normal", np.zeros((0, 3)))
        normal_part = np.abs(np.einsum("ij,ij->i", force, normal)).sum()
        magnitude = np.linalg.norm(force, axis=1).sum()
        rows.append((label.endswith("max"), force.shape[0], force[:, 2].sum(), normal_part, magnitude))
    out = {k: np.array([r[j] for r in rows]) for j, k in enumerate(names)}
    out["is_max"] = out["is_max"].astype(bool)
    applied = np.asarray(read_group(path, S.SAMPLES).get("force_applied", []), float)
    out["applied"] = applied if applied.size == len(rows) else np.full(len(rows), math.nan)
    return out


def magnitude_rows(runs: list[tuple[str, Path, object]]) -> list[dict]:
    """For each (label, run dir, RunConfig) with frames: the three sums over the applied load
    at the last maximum and averaged over the maxima, and the same at the last minimum."""
    rows = []
    for label, run_dir, cfg in runs:
        if not frame_indices(Path(run_dir) / S.RESULT_FILE):
            continue
        f = frame_sums(run_dir)
        excess = {k: f[k] / f["applied"] - 1.0 for k in ("sum_fz", "sum_abs_fn", "sum_abs_f")}
        row = dict(run=label, seed=cfg.seed, fmax=cfg.loading.fmax, maxima=int(f["is_max"].sum()))
        for level, mask in (("max", f["is_max"]), ("min", ~f["is_max"])):
            if not mask.any():
                continue
            last = int(np.flatnonzero(mask)[-1])
            row[f"contacts_{level}_last"] = int(f["contacts"][last])
            for k, e in excess.items():
                row[f"{k}_excess_{level}_last"] = float(e[last])
                row[f"{k}_excess_{level}_mean"] = float(np.mean(e[mask]))
        rows.append(row)
    return rows


def magnitude_test(rows: list[dict]) -> list[dict]:
    """Over the beds at each F_max (two or more): the mean excess of sum |F| over the applied
    load at the maxima (each bed's mean over its maxima) with its 95 % Student-t interval, and
    whether the thesis's +4.06 % lies inside it."""
    groups: dict[float, dict[int, dict]] = {}
    for r in rows:
        if "sum_abs_f_excess_max_mean" in r:
            groups.setdefault(r["fmax"], {})[r["seed"]] = r
    tests = []
    for fmax, by_bed in sorted(groups.items()):
        if len(by_bed) < 2:
            continue
        e = np.array([r["sum_abs_f_excess_max_mean"] for r in by_bed.values()])
        half = t975(e.size - 1) * float(np.std(e, ddof=1)) / math.sqrt(e.size)
        mean = float(e.mean())
        inside = abs(THESIS_EXCESS - mean) <= half
        tests.append(dict(fmax=fmax, beds=int(e.size), seeds=sorted(by_bed), excess=mean, half_width=half,
                          low=mean - half, high=mean + half, thesis_inside=bool(inside)))  # fmt: skip
    return tests


def magnitude_section(rows: list[dict]) -> list[str]:
    """Markdown: per run the three sums over the applied load, and the beds' test."""
    if not rows:
        return []
    pct = lambda v: "-" if v is None else f"{100 * v:+.2f}"  # noqa: E731
    bar = "&#124;"  # a literal | would end the table cell
    header = ["run", "contacts (last max)", "sum F_z", f"sum {bar}F_n{bar}", f"sum {bar}F{bar}",
              f"sum {bar}F{bar}, mean over maxima", f"sum {bar}F{bar} at the last min"]  # fmt: skip
    lines = ["## Force balance three ways (from the stored frames; thesis sec. 4.1.3)", "",
             "Each sum of the sleeper's contact forces over the applied load (both railheads and the weight) "
             "minus 1, in %, at the last maximum unless stated; the thesis: +4.06 % at 40 kN.", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]  # fmt: skip
    for r in rows:
        cells = [r["run"], str(r.get("contacts_max_last", "-")), pct(r.get("sum_fz_excess_max_last")),
                 pct(r.get("sum_abs_fn_excess_max_last")), pct(r.get("sum_abs_f_excess_max_last")),
                 pct(r.get("sum_abs_f_excess_max_mean")), pct(r.get("sum_abs_f_excess_min_last"))]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    tests = magnitude_test(rows)
    if tests:
        header = ["F_max [kN]", "beds", "sum &#124;F&#124; at the maxima, beds' mean [95 % interval]",
                  "the thesis's +4.06 % inside"]  # fmt: skip
        lines += ["", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for t in tests:
            interval = f"{pct(t['excess'])} [{pct(t['low'])}, {pct(t['high'])}]"
            lines.append(
                f"| {t['fmax'] / 1e3:g} | {t['beds']} | {interval} | {'yes' if t['thesis_inside'] else 'no'} |"
            )
    return lines + [""]
