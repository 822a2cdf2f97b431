"""The sleeper-ballast forces at a load peak: their sums three ways (thesis sec. 4.1.3 reports the
sum of the contact forces at peak load 4.06 % above the applied load) and the contact pressure
in several bin counts (thesis conclusion 4: highest below the railheads?).

``python -m sleeperstudy.tools.peak_forces RUN_DIR [--bins 10,20,26] [--threads N]``: a copy of
a cyclic load's last checkpoint (``resume.h5``, or ``checkpoint.h5`` of a finished run) is
stepped to the next peak of its load signal; then it prints, as JSON, the applied load (both
railheads and the sleeper's weight), the contacts' sum of F_z, of |F_n| and of |F|, and per bin
count the pressure profile, the bins holding the rail seats and the bin of the peak. The run
itself is not touched; being deterministic, it passes through the same state.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..config.models import RunConfig, seat_x
from ..dem._jit import set_threads
from ..dem.links import load_signal
from ..dem.state import P_GZ, SIG_CYCLIC, SIG_FREQ, SIG_MODE, SIG_T0
from ..io.checkpoint import load_checkpoint
from ..sleeper.model import SleeperModel, run_coupled
from ..sleeper.persist import model_from_extra


def next_peak(t: float, freq: float, t0: float) -> tuple[float, int]:
    """Time of the first peak of ``F_min + F_a (1 - cos(2 pi f (t - t0)))`` at or after ``t``,
    and its cycle number (1 for the first peak)."""
    k = max(0, math.ceil((t - t0) * freq - 0.5))
    return t0 + (k + 0.5) / freq, k + 1


def force_sums(scene, model: SleeperModel) -> dict:
    """Applied load and the contacts' force sums now [N]; F is the force on the sleeper."""
    tab = model.contact_table()
    force, normal = tab["force"], tab["normal"]
    weight = -float(scene.bodies.mass[model.node_body].sum()) * scene.params[P_GZ]
    rails = sum(load_signal(scene.clock[0], model.loads.signal) * f for f in model.loads.factor)
    applied = float(rails) + weight
    sum_fz = float(force[:, 2].sum())
    sum_abs = float(np.linalg.norm(force, axis=1).sum())
    return dict(
        time=float(scene.clock[0]),
        contacts=int(force.shape[0]),
        applied=applied,
        sum_fz=sum_fz,
        sum_abs_fn=float(np.abs(np.einsum("ij,ij->i", force, normal)).sum()),
        sum_abs_f=sum_abs,
        abs_f_over_applied=sum_abs / applied if applied > 0 else math.nan,
        fz_over_applied=sum_fz / applied if applied > 0 else math.nan,
    )


def pressure_bins(model: SleeperModel, cfg: RunConfig, bins: int) -> dict:
    """The contacts' F_z summed in ``bins`` equal bins along the sleeper over bin area [Pa]
    (as the load phase's ``pressure``), the bins of the rail seats and of the peak."""
    tab = model.contact_table()
    half = 0.5 * cfg.sleeper.length
    edges = np.linspace(-half, half, bins + 1)
    sums = np.zeros(bins)
    if tab["force"].size:
        idx = np.clip(np.searchsorted(edges, tab["point"][:, 0], side="right") - 1, 0, bins - 1)
        np.add.at(sums, idx, tab["force"][:, 2])
    pressure = sums / ((cfg.sleeper.length / bins) * cfg.sleeper.width)
    seats = [int(np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)) for x in seat_x(cfg)]
    peak = int(np.argmax(pressure))
    return dict(
        pressure=[float(v) for v in pressure],
        seat_bins=seats,
        seat_pressure=[float(pressure[k]) for k in seats],
        peak_bin=peak,
        peak_pressure=float(pressure[peak]),
        peak_at_a_seat=peak in seats,
    )


def at_next_peak(run_dir: Path, bins: tuple[int, ...] = (10, 20, 26)) -> dict:
    """:func:`force_sums` at the next load peak of a copy of the run's last checkpoint."""
    run_dir = Path(run_dir)
    source = next((run_dir / f for f in ("resume.h5", "checkpoint.h5") if (run_dir / f).exists()), None)
    if source is None:
        raise FileNotFoundError(f"{run_dir}: no resume.h5 or checkpoint.h5")
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / source.name
        shutil.copy(source, copy)  # the run may rewrite its checkpoint meanwhile
        scene, meta = load_checkpoint(copy)
    model = model_from_extra(meta["extra"])
    sig = model.loads.signal
    if int(sig[SIG_MODE]) != SIG_CYCLIC:
        mode = int(sig[SIG_MODE])
        raise ValueError(f"{run_dir}: its load is not cyclic (signal mode {mode}); peaks need a cyclic load")
    t_peak, cycle = next_peak(float(scene.clock[0]), float(sig[SIG_FREQ]), float(sig[SIG_T0]))
    if t_peak > scene.clock[0]:
        run_coupled(scene, model, duration=t_peak - float(scene.clock[0]))
    cfg = RunConfig.model_validate_json(meta["config_json"])
    out = dict(run=run_dir.name, cycle=cycle, **force_sums(scene, model))
    out["bins"] = {str(n): pressure_bins(model, cfg, n) for n in bins}
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--bins", default="10,20,26", help="bin counts along the sleeper, comma-separated")
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    try:
        bins = tuple(int(b) for b in args.bins.split(","))
    except ValueError:
        parser.error(f"--bins: {args.bins!r} -- allowed: positive integers separated by commas")
    if not bins or min(bins) < 1:
        parser.error(f"--bins: {args.bins!r} -- allowed: positive integers separated by commas")
    set_threads(args.threads)
    try:
        out = at_next_peak(args.run_dir, bins)
    except (OSError, ValueError) as err:
        parser.exit(2, f"error: {err}\n")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
