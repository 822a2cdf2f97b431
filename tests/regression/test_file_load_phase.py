"""The load phase driven by a load file on the tiny box (docs/loading.md, "Loads from a file"):
simulated time follows the file's window, samples at its peaks and troughs carry the file's
force, a resume mid-load is bit-identical, and the report draws it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from phase_configs import tiny_config

from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import read_results
from sleeperstudy.protocols.loading import cyclic_load
from sleeperstudy.study.graph import run_id

# two axle-like peaks per railhead (right at 0.8 x left) on the 1 kN the placement holds,
# sampled every 5 ms; loaded window 0.02 .. 0.14 s of the file
T = np.arange(0.0, 0.1601, 0.005)
BASE, PEAKS = 1.0, ((0.05, 7.0), (0.10, 5.0))
LEFT = np.round(BASE + sum(a * np.exp(-(((T - c) / 0.012) ** 2)) for c, a in PEAKS), 6)  # [kN] as written
WINDOW = (0.02, 0.14)


@pytest.fixture(scope="module")
def file_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("fileload")
    path = root / "axles.csv"
    rows = [f"{t:.3f},{f:.6f},{0.8 * f:.7f}" for t, f in zip(T, LEFT)]
    path.write_text("time [s],F_left [kN],F_right [kN]\n" + "\n".join(rows) + "\n")
    cfg = tiny_config(1, file=str(path), file_start=WINDOW[0], file_end=WINDOW[1])
    summary, key = run_phase("load", cfg, root / "runs", quiet=True)
    return cfg, summary, root / "runs" / key, path


def test_the_run_lasts_the_window_and_samples_the_peaks_with_the_files_force(file_run):
    cfg, summary, run_dir, _ = file_run
    stages = {row["name"]: row for row in summary["stages"]}
    assert stages["file-load"]["simulated_time"] == pytest.approx(WINDOW[1] - WINDOW[0], rel=1e-3)
    r = read_results(run_dir)
    # start, peak, trough, peak, end of the window (file time - window start)
    trough = T[(T > 0.05) & (T < 0.1)][np.argmin(LEFT[(T > 0.05) & (T < 0.1)])]
    expected = np.array([WINDOW[0], 0.05, trough, 0.10, WINDOW[1]]) - WINDOW[0]
    np.testing.assert_allclose(r["sample_time"], expected, atol=1e-4)
    np.testing.assert_array_equal(r["sample_is_max"], [0, 1, 0, 1, 0])
    weight = r["force_applied"][0] - 1.8 * 1e3 * np.interp(WINDOW[0], T, LEFT)
    applied = r["force_applied"] - weight  # both railheads: 1.8 x the left column
    np.testing.assert_allclose(applied, 1.8e3 * np.interp(expected + WINDOW[0], T, LEFT), rtol=1e-3)
    # the series records each railhead's interpolated force
    t = r["time"]
    np.testing.assert_allclose(r["load_left"], 1e3 * np.interp(t + WINDOW[0], T, LEFT), rtol=1e-9)
    np.testing.assert_allclose(r["load_right"], 0.8e3 * np.interp(t + WINDOW[0], T, LEFT), rtol=1e-6)
    assert summary["cycles"] == 2 and summary["fmax"] == pytest.approx(8e3, rel=0.01)
    off = (r["force_contacts"] - r["force_applied"]) / r["force_applied"]
    # the ballast carries the peaks: within 5 % on an Intel machine's trajectory, 16 % at one peak
    # of an AMD one (docs/dem.md)
    assert np.all(np.abs(off[1::2]) < 0.2), off
    assert summary["settlement_left"] > 0


def test_resume_during_a_file_load_equals_the_uninterrupted_run(file_run, tmp_path):
    cfg, _, ref_dir, _ = file_run
    placed = ref_dir.parent / f"placement-{run_id(cfg, 'placement')}"
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):
        calls["n"] += 1
        if phase == "file-load" and calls["n"] > 15:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, tmp_path, placed, progress=interrupt, checkpoint_every=0.0)
    info = json.loads(load_checkpoint(tmp_path / "resume.h5")[1]["stage"])
    assert info["stage"] == 1 and "t_end" in info["ctl"]  # interrupted inside the file load
    cyclic_load(cfg, tmp_path, placed)
    ref, _ = load_checkpoint(ref_dir / "checkpoint.h5")
    got, _ = load_checkpoint(tmp_path / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    a, b = read_results(ref_dir), read_results(tmp_path)
    for k in ("sample_time", "deflection_z", "settlement_left", "force_contacts", "load_left"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_the_report_draws_the_applied_force_and_the_settlement_of_a_file_load(file_run, tmp_path):
    from sleeperstudy.io.netcdf import build_dataset
    from sleeperstudy.report import make_report
    from sleeperstudy.report.cases import cases
    from sleeperstudy.study.graph import build_graph
    from sleeperstudy.study.store import RunStore

    cfg, _, run_dir, path = file_run
    ds = build_dataset(build_graph([({}, cfg)]), RunStore(run_dir.parent))
    assert ds.attrs["load_files"] == path.name
    assert cases(ds)[0].label == f"bed 1, {path.name}"  # not the unused loading.fmax
    result = make_report(ds, tmp_path / "out", title="file load")
    figure = tmp_path / "out" / "load_history.png"
    assert str(figure) in result["figures"] and figure.read_bytes()[:4] == b"\x89PNG"
    assert np.isfinite(list(result["runs"].values())[0]["settlement_left_final"])
