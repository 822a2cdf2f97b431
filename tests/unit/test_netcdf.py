"""NetCDF aggregation of finished runs: layout, values, units and long names, round trip.

The results come from the fake phase runners (tests/study_fakes.py) written to HDF5 and
read back through a ``read_results``-style reader, the same path the real runs take.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study, parse_study  # noqa: E402
from sleeperstudy.io.netcdf import build_dataset, roundtrip_problems, write_netcdf  # noqa: E402
from sleeperstudy.io.schema import RESULT_KEYS  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"


def _dataset(tmp_path, study):
    graph, store = build_graph(study.expand()), RunStore(tmp_path / "runs")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok
    return graph, store, build_dataset(graph, store, read=study_fakes.read_results, study=study)


def test_quick_study_is_gridded_by_bed_and_fmax_with_units_everywhere(tmp_path):
    study = load_study(STUDIES / "quick.toml")
    graph, _, ds = _dataset(tmp_path, study)
    assert ds.attrs["layout"] == "bed x fmax"
    assert list(ds["bed"].values) == [1, 2] and list(ds["fmax"].values) == [30e3, 40e3]
    assert ds["deflection_z"].dims == ("bed", "fmax", "cycle", "level", "x")
    assert ds["pressure"].dims == ("bed", "fmax", "cycle", "level", "bin")
    assert ds["bed_porosity"].dims == ("bed",)
    assert ds.sizes["cycle"] == 4 and ds.sizes["level"] == 2  # 3 cycles: 4 minima, 3 maxima
    for name in ds.variables:
        assert ds[name].attrs.get("units"), f"{name} has no units"
        assert ds[name].attrs.get("long_name"), f"{name} has no long_name"
    assert ds["pressure"].attrs["units"] == RESULT_KEYS["load"]["pressure"][1] == "Pa"
    # values are the run's own, at the right (cycle, level)
    cfg = next(c for _, c in study.expand() if c.seed == 2 and c.loading.fmax == 40e3)
    ref = study_fakes.load_results(cfg)
    cell = ds.sel(bed=2, fmax=40e3)
    is_max = ref["sample_is_max"] > 0
    np.testing.assert_allclose(cell["settlement_left"].sel(level=1).values[:3], ref["settlement_left"][is_max])
    np.testing.assert_allclose(cell["sample_time"].sel(level=0).values, ref["sample_time"][~is_max])
    assert np.isnan(cell["sample_time"].sel(level=1).values[3])  # no maximum in the final half cycle
    np.testing.assert_allclose(cell["contacts"].values, ref["contacts"])
    key = next(k for _, k in graph.loads if graph.nodes[k].config == cfg)
    assert str(cell["run_id"].values) == key.removeprefix("load-")


def test_round_trip_keeps_values_units_and_long_names(tmp_path):
    _, _, ds = _dataset(tmp_path, load_study(STUDIES / "quick.toml"))
    path = write_netcdf(ds, tmp_path / "out" / "results.nc")
    assert roundtrip_problems(ds, path) == []
    with xr.open_dataset(path, engine="netcdf4") as back:
        assert back["deflection_z"].attrs == {"units": "m", "long_name": "sleeper bottom height"}
        np.testing.assert_array_equal(back["deflection_z"].values, ds["deflection_z"].values)
    # a changed file is caught
    ds2 = ds.copy(deep=True)
    ds2["pressure"].attrs["units"] = "kPa"
    assert any("pressure: units" in p for p in roundtrip_problems(ds2, path))


def test_a_sweep_over_another_field_keeps_a_run_dimension(tmp_path):
    study = parse_study(
        'name = "e"\npreset = "small"\n[overrides]\n"loading.cycles" = 2\n'
        '[[sweep]]\nseed = [1]\n"sleeper.internal.E" = [424e9, 4240e9]\n'
    )
    _, _, ds = _dataset(tmp_path, study)
    assert ds.attrs["layout"] == "run" and ds.sizes["run"] == 2
    assert list(ds["sleeper.internal.E"].values) == [424e9, 4240e9]
    assert ds["sleeper.internal.E"].attrs["units"] == "Pa"
    assert ds["bed_mass"].dims == ("run",)
    assert roundtrip_problems(ds, write_netcdf(ds, tmp_path / "e.nc")) == []


def test_no_finished_run_is_a_clear_error(tmp_path):
    graph = build_graph(load_study(STUDIES / "quick.toml").expand())
    with pytest.raises(ValueError, match="no finished load run"):
        build_dataset(graph, RunStore(tmp_path), read=study_fakes.read_results)
