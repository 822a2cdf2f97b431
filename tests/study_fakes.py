"""Fake phase runners for the study-layer tests (module level, so a spawn pool can pickle them).

They honour the phase contract (``sleeperstudy.protocols``): each writes ``checkpoint.h5``
and ``result.h5`` into its run folder, resumes from its own checkpoint, and returns a
JSON-able summary. The results are deterministic functions of the config (plausible
shapes: W-shaped deflection, settlement growing with the cycles, contacts rising with the
load), with every key and shape of ``RESULT_KEYS``; :func:`read_results` reads them back.

Behaviour switches (environment variables, inherited by pool workers):

- ``FAKE_CALLS``: file to which every call appends ``<phase> <run folder name>``;
- ``FAKE_KILL_LOAD_AT``: the n-th load call (1-based, counted in ``FAKE_CALLS``) writes a
  partial checkpoint and then kills its own process (``os._exit``), like a SIGKILL;
- ``FAKE_SLOW_ROWS``: the bed appends this many rows to ``/series/row`` of ``rows.h5``,
  one every 0.1 s (a writer slow enough for a second process to meet it);
- ``FAKE_BED_HOLD_UNTIL``: a file; the bed then waits (up to 120 s) until it exists, so a
  test decides when the first writer finishes, however slowly the others start;
- ``FAKE_LOAD_UNTIL_STOPPED``: a file; a load that starts afresh writes it, then steps in
  chunks of 10 ms (up to 60 s) inside a stop region (``protocols.stop``) until a stop signal
  asks it to stop, then writes its checkpoint (``stopped = 1``) and stops like a real phase;
- ``FAKE_ONLY_FIRST_LOAD_UNTIL_STOPPED``: with the switch above, only the first load call does.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import h5py
import numpy as np

from sleeperstudy.io.schema import OPTIONAL_KEYS, RESULT_KEYS


def _log(phase: str, run_dir: Path) -> int:
    path = os.environ.get("FAKE_CALLS")
    if not path:
        return 0
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(f"{phase} {Path(run_dir).name}\n")
    return sum(1 for line in Path(path).read_text().splitlines() if line.startswith(phase))


def _write(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as fh:
        for key, value in data.items():
            fh.create_dataset(key, data=np.asarray(value), track_times=False)
    tmp.replace(path)


def read_results(run_dir: Path) -> dict:
    """Read ``result.h5`` of a fake run (the same keys the real reader returns)."""
    with h5py.File(Path(run_dir) / "result.h5", "r") as fh:
        return {k: fh[k][()] for k in fh}


def _append_slowly(path: Path, rows: int) -> None:
    for k in range(rows):
        with h5py.File(path, "a") as fh:
            if "series/row" not in fh:
                fh.create_dataset("series/row", shape=(0,), maxshape=(None,), dtype="i8")
            d = fh["series/row"]
            d.resize(d.shape[0] + 1, axis=0)
            d[-1] = k
        time.sleep(0.1)


def fake_bed(config, run_dir, progress=None) -> dict:
    _log("bed", run_dir)
    slow = int(os.environ.get("FAKE_SLOW_ROWS", "0"))
    if slow:
        _append_slowly(Path(run_dir) / "rows.h5", slow)
    hold = os.environ.get("FAKE_BED_HOLD_UNTIL")
    for _ in range(12000 if hold else 0):
        if Path(hold).exists():
            break
        time.sleep(0.01)
    rng = np.random.default_rng(config.seed)
    bed = {
        "mass": 1478.0 + rng.normal(0, 2),
        "clumps": float(8990 + rng.integers(-12, 12)),
        "height": 0.295 + rng.normal(0, 0.0005),
        "porosity": 0.402 + rng.normal(0, 0.001),
        "porosity_interior": 0.395 + rng.normal(0, 0.001),
        "coordination": 5.1 + rng.normal(0, 0.05),
        "energy_balance_error": 1e-3 * rng.normal(),
        "dt": 2.2e-6,
        "peak_overlap_ratio": 0.02,
    }
    if progress:
        progress(0.5, "rainfall")
    _write(Path(run_dir) / "checkpoint.h5", {"seed": config.seed})
    _write(Path(run_dir) / "result.h5", bed)
    return {k: float(v) for k, v in bed.items()}


def fake_placement(config, run_dir, bed_dir, progress=None) -> dict:
    _log("placement", run_dir)
    assert (Path(bed_dir) / "checkpoint.h5").exists(), "bed checkpoint missing"
    _write(Path(run_dir) / "checkpoint.h5", {"seed": config.seed, "z0": 0.3})
    _write(Path(run_dir) / "result.h5", {"placed": 1.0})
    return {"sleeper_z": 0.3}


def _fake_plastic(config) -> np.ndarray:
    if config.contact.model_of("ballast") != "cdm":
        return np.zeros((6, 14))
    x, z = np.linspace(-1.625, 1.625, 14), np.linspace(0.03, 0.33, 6)
    return np.outer(np.exp(-((z - 0.3) ** 2) / 0.01), np.exp(-((np.abs(x) - 0.75) ** 2) / 0.1))


def load_results(config) -> dict:
    """Deterministic fake measurements for a load run of ``config``."""
    lc = config.loading
    rng = np.random.default_rng(config.seed * 1000 + int(lc.fmax))
    n_cyc, f = lc.cycles, lc.frequency
    t = np.linspace(0.0, n_cyc / f, 40 * n_cyc + 1)
    force = lc.fmin + 0.5 * (lc.fmax - lc.fmin) * (1 - np.cos(2 * np.pi * f * t))
    contacts = np.round(30 + 40 * (force - lc.fmin) / 35e3 + rng.normal(0, 1, t.size))
    k = np.arange(n_cyc + 1)
    sample_time = np.concatenate([k / f, (k[:-1] + 0.5) / f])
    sample_cycle = np.concatenate([k, k[:-1]])
    is_max = np.concatenate([np.zeros(n_cyc + 1), np.ones(n_cyc)])
    order = np.argsort(sample_time)
    sample_time, sample_cycle, is_max = sample_time[order], sample_cycle[order], is_max[order]
    s_force = lc.fmin + is_max * (lc.fmax - lc.fmin)
    half = config.sleeper.length / 2
    x = np.linspace(-half, half, config.sleeper.stations)
    rail = half - config.placement.railhead_offset
    shape = np.exp(-((np.abs(x) - rail) ** 2) / 0.1)
    settle = 1e-4 * np.log1p(sample_time * f) * lc.fmax / 40e3
    z = 0.3 - settle[:, None] - 2e-4 * (s_force / 40e3)[:, None] * shape[None, :]
    nb = lc.pressure_bins
    xb = -half + (np.arange(nb) + 0.5) * (2 * half / nb)
    area = (2 * half / nb) * config.sleeper.width
    weights = 1 + np.exp(-((np.abs(xb) - rail) ** 2) / 0.1)
    weights /= weights.sum()
    applied = 2 * s_force + 730.0
    pressure = (applied[:, None] * weights[None, :]) / area
    # the floor carries the bed's weight evenly and the sleeper's load spread under it
    box = config.box
    xf = np.linspace(-box.length / 2, box.length / 2, 15)
    xf = 0.5 * (xf[1:] + xf[:-1])
    spread = np.exp(-(xf**2) / 1.0)
    spread /= spread.sum()
    floor = (1500 * 9.81 / 14 + applied[:, None] * spread[None, :]) / ((box.length / 14) * box.width)
    out = {
        "time": t,
        "contacts": contacts,
        "load_left": force,
        "load_right": force,
        "sleeper_kinetic": 1e-3 * np.sin(2 * np.pi * f * t) ** 2,
        "sample_time": sample_time,
        "sample_cycle": sample_cycle,
        "sample_is_max": is_max,
        "sample_contacts": np.round(30 + 40 * (s_force - lc.fmin) / 35e3),
        "sample_contacts_loaded": np.round(29 + 40 * (s_force - lc.fmin) / 35e3),
        "sample_contact_stones": np.round(24 + 30 * (s_force - lc.fmin) / 35e3),
        "deflection_x": x,
        "deflection_z": z,
        "pressure_x": xb,
        "pressure": pressure,
        "floor_x": xf,
        "floor_pressure": floor,
        "settlement_left": settle * 1.1,
        "settlement_right": settle * 0.9,
        "force_contacts": applied * (1 + 0.02 * rng.normal(size=applied.size)),
        "force_applied": applied,
        "contact_area_fraction": 0.1 + 0.1 * is_max,
        # per-extreme energies: the loads' work grows by cycle, most of it dissipated
        "sample_work_loads": 10.0 * sample_time * f,
        "sample_dissipated": 9.5 * sample_time * f,
        "sample_elastic": 0.2 + 0.3 * is_max,
        "sample_kinetic": np.full(sample_time.size, 1e-4),
        # the linear law does no plastic work; the CDM most of it under the railheads, near the top
        "plastic_x": np.linspace(-1.625, 1.625, 14),
        "plastic_z": np.linspace(0.03, 0.33, 6),
        "plastic_map": _fake_plastic(config),
        "plastic_work": float(_fake_plastic(config).sum()),
        "wall_time": 1.0,
        "energy_balance_error": 1e-4 * rng.normal(),
        "dt": 2.2e-6,
        "peak_overlap_ratio": 0.01 + 0.001 * rng.random(),
    }
    assert set(out) == set(RESULT_KEYS["load"]) - set(OPTIONAL_KEYS["load"])
    return out


def fake_load(config, run_dir, placed_dir, progress=None) -> dict:
    calls = _log("load", run_dir)
    assert (Path(placed_dir) / "checkpoint.h5").exists(), "placement checkpoint missing"
    ck = Path(run_dir) / "checkpoint.h5"
    resumed = ck.exists()
    if not resumed:
        _write(ck, {"cycle": 1})
        kill_at = int(os.environ.get("FAKE_KILL_LOAD_AT", "0"))
        if kill_at and calls == kill_at:
            os._exit(9)  # killed mid-run: a checkpoint exists, no result, status still "running"
    started = os.environ.get("FAKE_LOAD_UNTIL_STOPPED")
    only_first = os.environ.get("FAKE_ONLY_FIRST_LOAD_UNTIL_STOPPED")
    if started and not resumed and (not only_first or calls == 1):
        _run_until_stopped(ck, Path(started))
    if progress:
        progress(3, 4)
    _write(Path(run_dir) / "result.h5", load_results(config))
    return {"fmax": config.loading.fmax, "resumed": resumed}


def _run_until_stopped(checkpoint: Path, started: Path) -> None:
    from sleeperstudy.protocols import stop

    with stop.graceful():
        started.write_text(str(os.getpid()))
        for _ in range(6000):
            time.sleep(0.01)  # a chunk
            if stop.requested() is not None:
                _write(checkpoint, {"cycle": 1, "stopped": 1})
                stop.check()


RUNNERS = {"bed": fake_bed, "placement": fake_placement, "load": fake_load}
