"""Sleeper pressure in other bins than the run's, from its stored frames (``frames = true``).

The pressure bins (``loading.pressure_bins``) are part of a load's run id, so finer bins would
mean new runs. A run that stored frames keeps every contact of every extreme (point and force
on the sleeper), from which any binning follows exactly as the run's own (sleeper.measure):
vertical forces summed by the contact point's x in equal bins of the nominal length, over bin
length x sleeper width. Used for the thesis's conclusion 4 (pressure highest below the
railheads): is the peak bin the one holding a railhead?
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io import schema as S
from ..io.frames import frame_indices, read_frame
from .convergence_metrics import t975


def binned(x: np.ndarray, fz: np.ndarray, length: float, width: float, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres [m], pressure [Pa]) of vertical forces ``fz`` [N] at ``x`` [m]; contacts
    beyond the nominal ends count in the end bins (as in the run's own pressure)."""
    edges = np.linspace(-0.5 * length, 0.5 * length, bins + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
    sums = np.zeros(bins)
    np.add.at(sums, idx, fz)
    return 0.5 * (edges[1:] + edges[:-1]), sums / ((length / bins) * width)


def extremes_from_frames(run_dir: Path, length: float, width: float, bins: int) -> dict:
    """Pressure at every stored load extreme of a run: ``x`` (bins,), ``pressure`` (frames,
    bins), ``is_max`` (frames,) from the frame labels (``cycle k max|min``)."""
    path = Path(run_dir) / S.RESULT_FILE
    rows, is_max, x = [], [], None
    for i in frame_indices(path):
        arrays, _, label = read_frame(path, i, names=("sleeper_contact_point", "sleeper_contact_force"))
        point = arrays.get("sleeper_contact_point", np.zeros((0, 3)))
        force = arrays.get("sleeper_contact_force", np.zeros((0, 3)))
        x, p = binned(point[:, 0], force[:, 2], length, width, bins)
        rows.append(p)
        is_max.append(label.endswith("max"))
    if x is None:
        x = binned(np.zeros(0), np.zeros(0), length, width, bins)[0]
    return dict(x=x, pressure=np.array(rows).reshape(-1, bins), is_max=np.array(is_max, dtype=bool))


def railhead_verdict(x: np.ndarray, pressure: np.ndarray, railhead_x: float) -> dict:
    """Where the peak of one pressure profile lies against the railheads: the pressure in the
    bins holding the left and right railhead, the peak bin's x and value, and whether the peak
    is a railhead bin (on each side of the centre separately)."""
    half = 0.5 * (x[1] - x[0]) if x.size > 1 else math.inf
    at = lambda x0: int(np.clip(np.searchsorted(x - half, x0, side="right") - 1, 0, x.size - 1))  # noqa: E731
    out = {}
    for side, xr, mask in (("left", -railhead_x, x < 0.0), ("right", railhead_x, x > 0.0)):
        k_rail = at(xr)
        k_peak = int(np.flatnonzero(mask)[np.argmax(pressure[mask])])
        out[f"{side}_railhead_bin"] = float(pressure[k_rail])
        out[f"{side}_peak"] = float(pressure[k_peak])
        out[f"{side}_peak_x"] = float(x[k_peak])
        out[f"{side}_peak_at_railhead"] = bool(k_peak == k_rail)
    return out


# the six-bed test of conclusion 4 averages each bed over its last few peaks: one peak's bins
# hold 2-7 stones each, so a single peak is mostly the stone arrangement
LAST_MAXIMA = 5


def railhead_ratios(x: np.ndarray, pressure: np.ndarray, railhead_x: float) -> dict:
    """Pressure in the railhead bins and in their outboard and inboard neighbours, each over
    the profile's mean pressure (both sides averaged): a ratio above 1 is a bin carrying more
    than its share. ``pressure`` is (maxima, bins); each maximum's ratios are averaged."""
    half = 0.5 * (x[1] - x[0]) if x.size > 1 else math.inf
    last = x.size - 1
    rail = {s: int(np.clip(np.searchsorted(x - half, s * railhead_x, side="right") - 1, 0, last)) for s in (-1, 1)}
    mean = pressure.mean(axis=1)
    mean = np.where(mean > 0.0, mean, np.nan)  # a peak without contacts has no share to compare
    out = {}
    for name, step in (("rail", 0), ("outboard", 1), ("inboard", -1)):
        cols = [int(np.clip(k + s * step, 0, last)) for s, k in rail.items()]  # outboard: away from 0
        out[f"{name}_ratio"] = float(np.nanmean(pressure[:, cols].mean(axis=1) / mean))
    return out


def railhead_test(rows: list[dict]) -> list[dict]:
    """Conclusion 4 over the beds: per (F_max, bin count) with two beds or more, the beds' mean
    railhead ratio (``railhead_ratios`` over each bed's last maxima) with its 95 % Student-t
    interval, beside the outboard and inboard neighbours' means. The conclusion holds when the
    interval lies above 1 and the mean is above both neighbours' (pressure highest below the
    railheads, not just near them)."""
    groups: dict[tuple[float, int], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["fmax"], r["bins"]), []).append(r)
    tests = []
    for (fmax, bins), members in sorted(groups.items()):
        by_bed = {r["seed"]: r for r in members}  # one run per bed
        if len(by_bed) < 2:
            continue
        rail = np.array([r["rail_ratio"] for r in by_bed.values()])
        n = rail.size
        half = t975(n - 1) * float(np.std(rail, ddof=1)) / math.sqrt(n)
        mean = float(rail.mean())
        outboard = float(np.mean([r["outboard_ratio"] for r in by_bed.values()]))
        inboard = float(np.mean([r["inboard_ratio"] for r in by_bed.values()]))
        holds = mean - half > 1.0 and mean > outboard and mean > inboard
        tests.append(dict(fmax=fmax, bins=bins, beds=n, seeds=sorted(by_bed), rail_ratio=mean,
                          half_width=half, low=mean - half, high=mean + half, outboard_ratio=outboard,
                          inboard_ratio=inboard, holds=bool(holds)))  # fmt: skip
    return tests


def rebin_runs(runs: list[tuple[str, Path, object]], bins_list: list[int]) -> list[dict]:
    """For each (label, run dir, RunConfig) with frames and each bin count: the verdict at
    every maximum (last one and the share of maxima whose peak is a railhead bin)."""
    rows = []
    for label, run_dir, cfg in runs:
        if not frame_indices(Path(run_dir) / S.RESULT_FILE):
            continue
        s = cfg.sleeper
        rx = 0.5 * s.length - cfg.placement.railhead_offset
        for bins in bins_list:
            ext = extremes_from_frames(run_dir, s.length, s.width, bins)
            peaks = ext["pressure"][ext["is_max"]]
            maxima = [railhead_verdict(ext["x"], p, rx) for p in peaks]
            if not maxima:
                continue
            hits = [m["left_peak_at_railhead"] + m["right_peak_at_railhead"] for m in maxima]
            ratios = railhead_ratios(ext["x"], peaks[-LAST_MAXIMA:], rx)
            rows.append(dict(run=label, seed=cfg.seed, fmax=cfg.loading.fmax, bins=bins, maxima=len(maxima),
                             **maxima[-1], railhead_peak_share=float(np.sum(hits)) / (2 * len(maxima)),
                             **ratios))  # fmt: skip
    return rows


def rebin_section(rows: list[dict]) -> list[str]:
    """Markdown: per run and bin count, the last maximum's railhead bins against its peaks."""
    if not rows:
        return []
    lines = ["## Pressure below the railheads in finer bins (from the stored frames; thesis conclusion 4)", ""]
    side = "railhead bin / peak [kPa], peak x [m]"
    header = ["run", "bins", f"left: {side}", f"right: {side}", "maxima with the peak in the railhead bin [%]"]
    body = []
    for r in rows:
        cells = [f"{r[f'{s}_railhead_bin'] / 1e3:.0f} / {r[f'{s}_peak'] / 1e3:.0f}, {r[f'{s}_peak_x']:+.3f}"
                 for s in ("left", "right")]  # fmt: skip
        body.append([r["run"], str(r["bins"]), *cells, f"{100 * r['railhead_peak_share']:.0f}"])
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    lines += ["", "Last maximum; the peak is searched on each side of the centre. The thesis: pressure "
              "highest below the railheads.", ""]  # fmt: skip
    return lines + railhead_test_section(railhead_test(rows))


def railhead_test_section(tests: list[dict]) -> list[str]:
    """Markdown: the beds' railhead ratio with its 95 % interval per F_max and bin count."""
    if not tests:
        return []
    header = ["F_max [kN]", "bins", "beds", "railhead bin / mean: mean [95 % interval]", "outboard bin / mean",
              "inboard bin / mean", "pressure highest below the railheads"]  # fmt: skip
    lines = ["### Conclusion 4 over the beds", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for t in tests:
        cells = [f"{t['fmax'] / 1e3:g}", str(t["bins"]), str(t["beds"]),
                 f"{t['rail_ratio']:.2f} [{t['low']:.2f}, {t['high']:.2f}]", f"{t['outboard_ratio']:.2f}",
                 f"{t['inboard_ratio']:.2f}", "holds" if t["holds"] else "not shown"]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Each bed: the railhead bins' pressure over the profile's mean, both sides, averaged over its "
              f"last {LAST_MAXIMA} maxima; the interval is Student's t over the beds. Holds: the interval above 1 "
              "and the mean above both neighbour bins'.", ""]  # fmt: skip
    return lines
