"""Kernel warm-up for ``sleeperstudy convergence``: compile (or load from numba's cache) every
kernel a study's runs need before any of them is timed.
"""

from __future__ import annotations

import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from .. import protocols
from ..config.models import RunConfig, preset
from ..scene import engine


def warm_tiny(threads: int | None = None) -> RunConfig:
    """A complete box test on a 1.0 x 0.3 m box with ~100 coarse clumps (seconds): the same
    kernels and argument types as every preset, so running it compiles them all."""
    d = preset("small").model_dump()
    d["numerics"]["threads"] = threads
    d["box"].update(length=1.0, width=0.3, wall_height=0.6)
    d["rainfall"].update(height=0.4, target_height=0.15, settle_max_time=0.2, vib_bursts=1, vib_burst_time=0.025,
                         vib_relax=0.01)  # fmt: skip
    d["compaction"].update(trim_height=0.15, cycles=1, plate_speed=0.3, relax_material=0.01, relax_before_trim=0.01,
                           relax_final=0.01)  # fmt: skip
    d["sleeper"].update(length=0.8, width=0.2, height=0.1, stations=9)
    d["placement"].update(railhead_offset=0.15, drop_time=0.02, ramp_time=0.01, hold_time=0.01)
    d["loading"].update(cycles=1, frequency=100.0, fmax=8e3, fmin=1e3)
    return RunConfig.model_validate(d)


@contextmanager
def parallel_from(spheres: int):
    """Within the block, the engine runs its parallel stage kernels from ``spheres`` spheres on
    (``scene.engine.PARALLEL_MIN_SPHERES``, restored on leaving). The engine reads the threshold
    as a module setting: the phase functions pass no such argument down to it."""
    old = engine.PARALLEL_MIN_SPHERES
    engine.PARALLEL_MIN_SPHERES = spheres
    try:
        yield
    finally:
        engine.PARALLEL_MIN_SPHERES = old


def warm_up(threads: int | None = None, parallel_min_spheres: int = 0) -> float:
    """Compile (or load from numba's cache) every kernel the runs need, in this process, so that
    no measured wall time includes compilation (a stale cache costs tens of seconds); with
    several threads the parallel variants too (the tiny box runs them from
    ``parallel_min_spheres`` spheres on). Returns its wall time [s]."""
    cfg = warm_tiny(threads)
    nudged = cfg.model_copy(update={"numerics": cfg.numerics.model_copy(update={"dt_safety": 0.5})})
    t0 = time.time()
    with parallel_from(parallel_min_spheres), tempfile.TemporaryDirectory() as tmp:
        bed, placed, load, load2 = (Path(tmp) / x for x in ("bed", "placed", "load", "load2"))
        protocols.run_bed(cfg, bed)
        protocols.run_placement(cfg, placed, bed)
        protocols.run_load(cfg, load, placed)
        protocols.run_load(nudged, load2, placed)  # a load knob's rebuild with new numerics
    return time.time() - t0
