"""Long runs (issue 17, item 1) on the tiny box: the time series is kept only for the first and
last ``loading.series_cycles`` cycles while every extreme is sampled, trimming changes nothing
else, a run resumed in the trimmed and in the kept part equals an uninterrupted one, and a
short run stores what it stored before the change."""

import numpy as np
import pytest
from phase_configs import tiny_config
from preset_ids import PRESET_IDS
from stored_arrays import stored_arrays

from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.config.models import RunConfig, preset
from sleeperstudy.io.results import read_results
from sleeperstudy.protocols.loading import cyclic_load
from sleeperstudy.study.graph import run_id

CYCLES = 5


class Interrupt:
    """A progress sink that counts the chunks of the cyclic stage and stops the run at ``at``."""

    def __init__(self, at: int | None = None):
        self.at, self.calls = at, 0

    def __call__(self, phase, t, t_end, steps, wall):
        if phase == "cyclic":
            self.calls += 1
            if self.at is not None and self.calls >= self.at:
                raise KeyboardInterrupt


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The store with bed and placement, the 5-cycle load trimmed to cycles 1 and 5 (run
    directly, counting its chunks) and kept whole."""
    root = tmp_path_factory.mktemp("store")
    full = tiny_config(1, cycles=CYCLES, series_cycles=3)
    _, full_key = run_phase("load", full, root, quiet=True)
    trimmed = tiny_config(1, cycles=CYCLES, series_cycles=1)
    placed = root / f"placement-{run_id(trimmed, 'placement')}"
    counter = Interrupt()
    trimmed_dir = root / "trimmed"
    cyclic_load(trimmed, trimmed_dir, placed, progress=counter)
    return dict(root=root, placed=placed, full=root / full_key, trimmed=trimmed_dir, cfg=trimmed,
                chunks=counter.calls)  # fmt: skip


def test_series_is_kept_for_the_first_and_last_cycle_and_every_extreme_is_sampled(runs):
    cfg = runs["cfg"]
    f = cfg.loading.frequency
    r, full = read_results(runs["trimmed"]), read_results(runs["full"])
    assert r["sample_time"].shape == (2 * CYCLES + 1,)
    np.testing.assert_array_equal(r["sample_cycle"], np.arange(2 * CYCLES + 1) // 2)
    # a row at the end of a cycle (within round-off of it) is that cycle's last
    tol = 0.5 * r["summary"]["health"]["dt"]

    def in_kept_cycles(t):
        first, last = t < 1 / f + tol, t > (CYCLES - 1) / f + tol
        return first, last

    first, last = in_kept_cycles(r["time"])
    assert np.all(first | last)  # no row in cycles 2-4
    assert first.sum() > 10 and last.sum() > 10
    # trimming leaves out series rows and changes nothing else: the rows it keeps and every
    # sample are those of the run that keeps the whole series
    kept = np.logical_or(*in_kept_cycles(full["time"]))
    for k in ("time", "contacts", "load_left", "sleeper_kinetic"):
        np.testing.assert_array_equal(r[k], full[k][kept], err_msg=k)
    assert full["time"].size > 2.4 * kept.sum()  # the 5-cycle series, against 2 of its cycles
    samples = [k for k in r if k.startswith("sample_") or k in ("deflection_z", "pressure", "settlement_left",
                                                                 "settlement_right", "force_contacts")]  # fmt: skip
    assert {"sample_work_loads", "sample_dissipated", "sample_elastic", "sample_kinetic"} <= set(samples)
    for k in samples:
        np.testing.assert_array_equal(r[k], full[k], err_msg=k)


def test_per_cycle_energies_grow_with_the_load_work_and_end_near_the_summary_ledger(runs):
    r = read_results(runs["trimmed"])
    work, lost = r["sample_work_loads"], r["sample_dissipated"]
    assert work[0] == 0 and lost[0] == 0
    assert np.all(np.diff(lost) > 0)  # friction and damping only ever take energy out
    e = r["summary"]["health"]["energy"]
    # the cyclic stage's ledger (the load phase's start stage does no stepping)
    assert work[-1] == pytest.approx(e["loads"], rel=1e-9)
    assert lost[-1] == pytest.approx(e["damping"] + e["slip"] + e["viscous"] + e["plastic"], rel=1e-9)


def test_resume_in_the_trimmed_and_in_the_kept_cycles_equals_the_uninterrupted_run(runs, tmp_path):
    cfg, n = runs["cfg"], runs["chunks"]
    with pytest.raises(KeyboardInterrupt):  # in cycle 3, whose series is not kept
        cyclic_load(cfg, tmp_path, runs["placed"], progress=Interrupt(n // 2), checkpoint_every=0.0)
    assert read_results(tmp_path, phase="load", with_summary=False)["time"].max() < 1.001 / cfg.loading.frequency
    with pytest.raises(KeyboardInterrupt):  # then in cycle 5, whose series is
        cyclic_load(cfg, tmp_path, runs["placed"], progress=Interrupt(n // 2 - n // 20), checkpoint_every=0.0)
    cyclic_load(cfg, tmp_path, runs["placed"])
    a, b = stored_arrays(runs["trimmed"] / "result.h5"), stored_arrays(tmp_path / "result.h5")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(b[k], a[k], err_msg=k)


def test_a_short_run_keeps_its_id_and_stores_every_row(runs, tmp_path):
    """A run of up to 2 N cycles is not trimmed: its id is the one stored before the change
    (the thesis id is checked below) and its arrays equal those of the same run with trimming
    out of reach (N = 100000), bit for bit. (Against the code before the change the arrays were
    compared once, on the development machine: identical; a stored golden would hold only for
    the numba and CPU that wrote it.)"""
    cfg = tiny_config(1)
    _, key = run_phase("load", cfg, runs["root"], quiet=True)
    assert key == f"load-{run_id(cfg, 'load')}"
    d = cfg.model_dump()
    d["loading"]["series_cycles"] = 100000
    cyclic_load(RunConfig.model_validate(d), tmp_path, runs["placed"])
    a, b = stored_arrays(runs["root"] / key / "result.h5"), stored_arrays(tmp_path / "result.h5")
    assert a.keys() == b.keys() and "series/time" in a
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_series_cycles_enters_the_run_id_only_where_it_trims():
    ten = preset("thesis")
    assert run_id(ten, "load") == PRESET_IDS["thesis"][2]

    def with_loading(cfg, **kw):
        d = cfg.model_dump()
        d["loading"].update(kw)
        return RunConfig.model_validate(d)

    # 10 cycles store everything for any N >= 5; N = 4 would trim
    assert run_id(with_loading(ten, series_cycles=7), "load") == run_id(ten, "load")
    assert run_id(with_loading(ten, series_cycles=4), "load") != run_id(ten, "load")
    long = with_loading(ten, cycles=300)
    assert run_id(with_loading(long, series_cycles=5), "load") == run_id(long, "load")
    assert run_id(with_loading(long, series_cycles=3), "load") != run_id(long, "load")
    assert run_id(with_loading(long, series_cycles=3), "placement") == run_id(ten, "placement")


def test_a_run_checkpointed_before_the_energy_record_resumes_without_it(runs, tmp_path):
    """A load interrupted under the code before this change (its ctl has no ``e0``, its
    samples no energy columns) finishes with every sample and no partial energy column."""
    import json

    import h5py

    from sleeperstudy.io import schema as S

    cfg, n = runs["cfg"], runs["chunks"]
    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, tmp_path, runs["placed"], progress=Interrupt(n // 2), checkpoint_every=0.0)
    with h5py.File(tmp_path / "resume.h5", "a") as f:
        info = json.loads(f[S.META].attrs[S.STAGE_ATTR])
        del info["ctl"]["e0"]
        f[S.META].attrs[S.STAGE_ATTR] = json.dumps(info)
    with h5py.File(tmp_path / S.RESULT_FILE, "a") as f:
        for k in ("sample_work_loads", "sample_dissipated", "sample_elastic", "sample_kinetic"):
            del f[S.SAMPLES][k]
    cyclic_load(cfg, tmp_path, runs["placed"])
    got, ref = stored_arrays(tmp_path / S.RESULT_FILE), stored_arrays(runs["trimmed"] / S.RESULT_FILE)
    assert set(ref) - set(got) == {f"samples/sample_{k}" for k in ("work_loads", "dissipated", "elastic", "kinetic")}
    for k in got:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)
