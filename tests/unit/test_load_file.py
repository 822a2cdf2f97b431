"""Load files (config.load_file): formats and units, one-line errors naming the file, the row
and the problem, and the run id that follows the file's bytes (docs/loading.md, "Loads from a file")."""

from __future__ import annotations

import numpy as np
import pytest
from preset_ids import PRESET_IDS
from typer.testing import CliRunner

from sleeperstudy.cli.app import app
from sleeperstudy.config.load_file import LoadFileError, load_window, read_load_file
from sleeperstudy.config.models import RunConfig, preset
from sleeperstudy.config.study import parse_study
from sleeperstudy.study.graph import run_id

GOOD = "time [s],F_left [kN],F_right [kN]\n0,5,5\n0.1,40,30\n0.2,5,5\n"


def _write(tmp_path, text, name="load.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _with_file(path, **loading) -> RunConfig:
    d = preset("small").model_dump()
    d["loading"].update(file=str(path), **loading)
    return RunConfig.model_validate(d)


def test_csv_units_scale_to_seconds_and_newtons(tmp_path):
    text = "# a comment line\ntime [ms],F_left [MN],F_right,F_left_lateral [kN]\n0,0.01,100,1\n250,0.02,200,2\n"
    t = read_load_file(_write(tmp_path, text))
    np.testing.assert_array_equal(t.time, [0.0, 0.25])
    np.testing.assert_allclose(t.vertical, [[1e4, 100.0], [2e4, 200.0]])  # no unit: N
    np.testing.assert_allclose(t.lateral, [[1e3, 0.0], [2e3, 0.0]])  # a missing lateral column is zero
    assert t.forces().shape == (2, 2, 2)


def test_netcdf_with_units_attributes_reads_like_the_csv(tmp_path):
    import netCDF4

    path = tmp_path / "load.nc"
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("time", 3)
        for name, unit, values in (("time", "ms", [0, 100, 200]), ("F_left", "kN", [5, 40, 5]),
                                   ("F_right", "kN", [5, 30, 5]), ("F_right_lateral", "N", [0, 7, 0])):  # fmt: skip
            v = ds.createVariable(name, "f8", ("time",))
            v.units = unit
            v[:] = values
    nc, csv = read_load_file(path), read_load_file(_write(tmp_path, GOOD))
    np.testing.assert_allclose(nc.time, csv.time)
    np.testing.assert_allclose(nc.vertical, csv.vertical)
    np.testing.assert_allclose(nc.lateral[:, 1], [0, 7, 0])


@pytest.mark.parametrize(
    "text, where, problem",
    [
        ("time [s],F_left [kN]\n0,1\n1,2\n", "line 1", "missing column(s) F_right"),
        ("time,F_left,F_rigth\n0,1,1\n1,2,2\n", "line 1", "missing column(s) F_right"),
        ("time,F_left,F_right,F_left_y\n0,1,1,0\n1,2,2,0\n", "line 1", "unknown column(s) F_left_y"),
        ("time [s],F_left [lbf],F_right\n0,1,1\n1,2,2\n", "line 1", "F_left: unit 'lbf' does not parse"),
        ("time [min],F_left,F_right\n0,1,1\n1,2,2\n", "line 1", "time: unit 'min' does not parse"),
        ("time,F_left,F_right\n0,1,1\n0.2,2,2\n0.1,3,3\n", "line 4", "time 0.1 s is not after the previous 0.2 s"),
        ("time,F_left,F_right\n0,1,1\n0,2,2\n", "line 3", "time 0 s is not after the previous 0 s"),
        ("time,F_left,F_right\n-0.1,1,1\n0.1,2,2\n", "line 2", "negative time -0.1 s"),
        ("time,F_left,F_right\n0,1,1\n# skipped\n0.1,nan,2\n", "line 4", "F_left is nan"),
        ("time,F_left,F_right\n0,1,1\n0.1,2,inf\n", "line 3", "F_right is inf"),
        ("time,F_left,F_right\n0,1,1\n0.1,2,2 kN\n", "line 3", "F_right: '2 kN' is not a number"),
        ("time,F_left,F_right\n0,1,1\n0.1,2\n", "line 3", "2 values for 3 columns"),
        ("time,F_left [kN],F_right\n0,1,1\n0.1,2e5,2\n", "line 3", "F_left = 2e+08 N"),
        ("time,F_left,F_right\n0,1,1\n", "", "1 sample(s); a load needs at least 2"),
    ],
)
def test_a_bad_file_is_one_line_naming_the_file_the_row_and_the_problem(tmp_path, text, where, problem):
    path = _write(tmp_path, text)
    with pytest.raises(LoadFileError) as err:
        read_load_file(path)
    line = str(err.value)
    assert "\n" not in line
    assert line.startswith(f"loading.file: {path}" + (f", {where}: " if where else ": ")), line
    assert problem in line, line


def test_a_file_shorter_than_the_window_and_an_unreadable_file_are_one_line(tmp_path):
    path = _write(tmp_path, GOOD)
    for start, end, problem in ((None, 0.5, "ends at 0.2 s; the run asks for loads until 0.5 s"),
                                (None, None, None), (0.05, 0.15, None)):  # fmt: skip
        if problem is None:
            assert load_window(read_load_file(path), start, end) == (start or 0.0, end or 0.2)
            continue
        with pytest.raises(LoadFileError, match=problem):
            run_id(_with_file(path, file_end=end), "load")  # the run id checks the window
    late = _write(tmp_path, "time,F_left,F_right\n0.1,1,1\n0.2,1,1\n", "late.csv")
    with pytest.raises(LoadFileError, match=r"starts at 0.1 s, after loading.file_start = 0 s"):
        run_id(_with_file(late, file_start=0.0), "load")
    for bad, problem in ((tmp_path / "absent.csv", "cannot be read"), (tmp_path, "cannot be read"),
                         (_write(tmp_path, "not netcdf", "x.nc"), "not a readable NetCDF file")):  # fmt: skip
        with pytest.raises(LoadFileError) as err:
            read_load_file(bad)
        assert str(err.value).startswith(f"loading.file: {bad}: ") and problem in str(err.value)
        assert "\n" not in str(err.value)


def test_run_id_follows_the_files_bytes_and_a_cyclic_load_keeps_its_id(tmp_path):
    path = _write(tmp_path, GOOD)
    cyclic = preset("thesis")
    first = run_id(_with_file(path), "load")
    # the same bytes elsewhere are the same load; other bytes under the same name are another
    assert run_id(_with_file(_write(tmp_path, GOOD, "copy.csv")), "load") == first
    path.write_text(GOOD.replace("40,30", "40,31"))
    changed = run_id(_with_file(path), "load")
    assert changed != first and changed != run_id(cyclic, "load")
    assert run_id(_with_file(path), "placement") == run_id(preset("small"), "placement")
    # the cyclic loads keep their stored ids (computed before load files existed, at d347549):
    # the new fields at their defaults are not in the spec
    assert run_id(cyclic, "load") == PRESET_IDS["thesis"][2]
    assert run_id(preset("small"), "load") == PRESET_IDS["small"][2]


def test_dry_run_and_load_stop_at_a_bad_file_with_one_line_before_anything_runs(tmp_path):
    bad = _write(tmp_path, "time,F_left,F_right\n0,1,1\n0.2,2,2\n0.1,3,3\n", "bad.csv")
    message = f"loading.file: {bad}, line 4: time 0.1 s is not after the previous 0.2 s (time must increase)"
    runner = CliRunner()
    res = runner.invoke(app, ["load", "--preset", "small", "--set", f"loading.file={bad}",
                              "--store", str(tmp_path / "runs")])  # fmt: skip
    assert res.exit_code == 2, res.output
    assert res.output.strip() == f"error: {message}"
    assert not (tmp_path / "runs").exists()
    study = tmp_path / "s.toml"
    study.write_text('name = "s"\npreset = "small"\n[overrides]\n"loading.file" = "bad.csv"\n')
    res = runner.invoke(app, ["run", str(study), "--dry-run", "--store", str(tmp_path / "runs")])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and lines[0].endswith(message), res.output


def test_a_study_reads_its_load_file_relative_to_its_own_folder(tmp_path):
    _write(tmp_path, GOOD)
    study = parse_study('name = "s"\n[overrides]\n"loading.file" = "load.csv"\n', "s.toml", base_dir=tmp_path)
    ((_, cfg),) = study.expand()
    assert cfg.loading.file == str(tmp_path / "load.csv")
