"""The three phases of a box-test run, as the study layer calls them.

Contract (the study layer owns run ids, run folders, spec.json and the status marker;
these functions own what is inside a run folder):

- ``run_bed(config, run_dir)``: rainfall, vibration, compaction, trimming. Resumes from
  the last phase checkpoint in ``run_dir``; writes ``run_dir/checkpoint.h5`` (the bed
  state later phases start from) and ``run_dir/result.h5``; returns the bed summary.
- ``run_placement(config, run_dir, bed_dir)``: sleeper placement and consolidation to F_min
  on the bed of ``bed_dir``; writes ``run_dir/checkpoint.h5`` and ``result.h5``.
- ``run_load(config, run_dir, placed_dir)``: cyclic loading from the placed state.
- ``read_results(run_dir)``: the measured arrays of a finished run (see ``RESULT_KEYS``).

``phase_spec(config, phase)`` is the part of the configuration a phase depends on; the
hash of its canonical JSON names the run, so a bed is shared by every placement on it and
a placement by every load amplitude.
"""

from __future__ import annotations

from pathlib import Path

from .config.models import RunConfig

PHASES = ("bed", "placement", "load")

# sections of RunConfig each phase depends on (cumulative along bed -> placement -> load)
_BED_KEYS = ("seed", "gravity", "box", "ballast", "clump", "numerics", "rainfall", "compaction")
_PLACEMENT_KEYS = _BED_KEYS + ("sleeper", "placement")

# What read_results returns for each phase: name -> (dims, units, long_name)
RESULT_KEYS = {
    "bed": {
        "mass": ((), "kg", "bed mass"),
        "clumps": ((), "1", "clump count"),
        "height": ((), "m", "bed height"),
        "porosity": ((), "1", "porosity over the whole bed"),
        "porosity_interior": ((), "1", "porosity in an interior sampling box"),
        "coordination": ((), "1", "mean contacts per clump"),
        "energy_balance_error": ((), "1", "energy balance residual of the bed phase / its largest term"),
        "dt": ((), "s", "time step at the end of the bed phase"),
        "peak_overlap_ratio": ((), "1", "largest overlap / radius in the bed phase"),
    },
    "load": {
        "time": (("t",), "s", "time since the start of cyclic loading"),
        "contacts": (("t",), "1", "sleeper-ballast contacts"),
        "load_left": (("t",), "N", "left railhead force"),
        "load_right": (("t",), "N", "right railhead force"),
        "sleeper_kinetic": (("t",), "J", "sleeper kinetic energy"),
        "sample_time": (("sample",), "s", "time of each load extreme"),
        "sample_cycle": (("sample",), "1", "load cycle of each extreme"),
        "sample_is_max": (("sample",), "1", "1 at a maximum, 0 at a minimum"),
        "sample_contacts": (("sample",), "1", "sleeper-ballast contacts at each extreme"),
        "deflection_x": (("x",), "m", "position along the sleeper"),
        "deflection_z": (("sample", "x"), "m", "sleeper bottom height"),
        "pressure_x": (("bin",), "m", "pressure bin centre"),
        "pressure": (("sample", "bin"), "Pa", "contact pressure under the sleeper"),
        "settlement_left": (("sample",), "m", "settlement under the left railhead"),
        "settlement_right": (("sample",), "m", "settlement under the right railhead"),
        "force_contacts": (("sample",), "N", "sum of vertical sleeper-ballast contact forces"),
        "force_applied": (("sample",), "N", "railhead loads plus sleeper weight"),
        "contact_area_fraction": (("sample",), "1", "fraction of the bottom face in contact"),
        "wall_time": ((), "s", "wall time of the load phase"),
        "energy_balance_error": ((), "1", "energy balance residual of the load phase / its largest term"),
        "dt": ((), "s", "time step at the end of the load phase"),
        "peak_overlap_ratio": ((), "1", "largest overlap / radius in the load phase"),
    },
}


# Fields added after runs were stored, with the value that reproduces those runs: left out of
# the spec at that value, so a stored run keeps its id (and is reused) when a later version
# adds an option whose default changes nothing.
ADDED_FIELDS = {("placement", "railhead_shares"): "equal", ("compaction", "trim_by"): "centre"}


def phase_spec(config: RunConfig, phase: str) -> dict:
    """The JSON-able part of ``config`` that ``phase`` (and its upstream phases) depend on.

    The thread count and the preset label change no result, so they are left out.
    """
    data = config.model_dump(mode="json")
    data["numerics"].pop("threads")
    data.pop("preset")
    for (section, key), legacy in ADDED_FIELDS.items():
        if data[section].get(key) == legacy:
            data[section].pop(key)
    if phase == "bed":
        return {k: data[k] for k in _BED_KEYS}
    if phase == "placement":
        out = {k: data[k] for k in _PLACEMENT_KEYS}
        out["loading_fmin"] = data["loading"]["fmin"]  # placement ramps to F_min
        return out
    if phase == "load":
        return data
    raise ValueError(f"phase: unknown phase {phase!r}; allowed: {', '.join(PHASES)}")


def run_bed(config: RunConfig, run_dir: Path, progress=None) -> dict:
    from .scene.bed import prepare_bed

    return prepare_bed(config, Path(run_dir), progress=progress)


def run_placement(config: RunConfig, run_dir: Path, bed_dir: Path, progress=None) -> dict:
    from .scene.placement import place_sleeper

    return place_sleeper(config, Path(run_dir), Path(bed_dir), progress=progress)


def run_load(config: RunConfig, run_dir: Path, placed_dir: Path, progress=None) -> dict:
    from .scene.loading import cyclic_load

    return cyclic_load(config, Path(run_dir), Path(placed_dir), progress=progress)


def read_results(run_dir: Path) -> dict:
    from .io.results import read_results as _read

    return _read(Path(run_dir))
