"""Progress off a terminal (nohup, batch schedulers): a line per stage, a progress line at a
steady interval with the run's ETA; ``status`` shows seed, F_max, stage and ETA."""

from __future__ import annotations

import io
import json
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import typer
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.cli import study_cmds  # noqa: E402
from sleeperstudy.cli.common import Progress  # noqa: E402
from sleeperstudy.config.study import parse_study  # noqa: E402
from sleeperstudy.protocols.progress import RATE_WINDOW_S, RECORD_KEYS, PhaseProgress  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.progress import Reporter  # noqa: E402
from sleeperstudy.study.store import RunStore, write_json_atomic  # noqa: E402

STUDY = 'name = "one"\npreset = "small"\n[[sweep]]\nseed = [7]\nfmax = [30e3]\n'


class Scene(SimpleNamespace):
    """What PhaseProgress reads of a scene: its clock and step counter."""


def _scene(t: float, step: int) -> Scene:
    return Scene(time=t, step=np.array([step]))


class Clock:
    """A wall clock the test sets."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_the_run_eta_counts_the_planned_time_of_the_stages_still_to_come():
    records = []
    sink = SimpleNamespace(update=records.append)
    clock = Clock()
    progress = PhaseProgress("bed", ["rainfall", "settle", "relax"], {"settle": 1.0, "relax": 3.0}, sink, clock)
    ctl: dict = {}
    progress.stage_started(1, _scene(0.0, 0), ctl)
    progress.tick(_scene(0.1, 200), ctl)
    clock.now += 2.0  # 2 s of wall time for 0.4 s of simulated time: 0.2 simulated s per s
    progress.tick(_scene(0.5, 1200), ctl)
    start, first, tick = records
    assert start["event"] == "stage" and start["stage"] == "settle" and start["stage_index"] == 2
    assert set(tick) == set(RECORD_KEYS)
    assert first["stage_eta_s"] is None and first["steps_per_s"] == 0.0  # no rate from one tick
    assert abs(tick["steps_per_s"] - 500) < 1e-6
    assert abs(tick["stage_eta_s"] - 2.5) < 1e-6  # 0.5 s of settling left at 0.2 s/s
    assert abs(tick["run_eta_s"] - 17.5) < 1e-6  # plus 3 s of relaxation: 3.5 s at 0.2 s/s
    assert abs(tick["run_fraction"] - 0.125) < 1e-9  # 0.5 of 4 planned simulated seconds


def test_the_rate_leaves_out_the_first_chunk_and_follows_the_machine_within_the_window():
    records = []
    clock = Clock()
    progress = PhaseProgress("bed", ["settle"], {"settle": 10.0}, SimpleNamespace(update=records.append), clock)
    ctl: dict = {}
    progress.stage_started(0, _scene(0.0, 0), ctl)
    clock.now += 200.0  # a resume: the first chunk of 100 steps took 200 s (compiling)
    progress.tick(_scene(0.001, 100), ctl)
    step = 100
    for _ in range(10):  # then 1000 steps/s
        clock.now += 1.0
        step += 1000
        progress.tick(_scene(step * 1e-5, step), ctl)
    assert abs(records[-1]["steps_per_s"] - 1000.0) < 1e-6  # not 10 100 steps in 210 s
    for _ in range(int(3 * RATE_WINDOW_S)):  # the machine at half speed for three windows
        clock.now += 1.0
        step += 500
        progress.tick(_scene(step * 1e-5, step), ctl)
    assert abs(records[-1]["steps_per_s"] - 500.0) < 1e-6
    assert len(progress._ticks) <= RATE_WINDOW_S + 2  # the window holds its span, no more


def test_a_pause_between_two_chunks_is_left_out_of_the_rate():
    records = []
    clock = Clock()
    progress = PhaseProgress("load", ["cyclic"], {"cyclic": 1.0}, SimpleNamespace(update=records.append), clock)
    ctl: dict = {}
    progress.stage_started(0, _scene(0.0, 0), ctl)
    step = 0
    for _ in range(20):  # 200 steps/s in chunks of 0.5 s
        clock.now += 0.5
        step += 100
        progress.tick(_scene(step * 1e-5, step), ctl)
    assert abs(records[-1]["steps_per_s"] - 200.0) < 1e-6
    clock.now += 600.0  # the process stopped (SIGSTOP) for ten minutes inside a chunk
    step += 100
    progress.tick(_scene(step * 1e-5, step), ctl)
    assert records[-1]["steps_per_s"] == 0.0 and records[-1]["run_eta_s"] is None  # no rate yet
    for _ in range(4):
        clock.now += 0.5
        step += 100
        progress.tick(_scene(step * 1e-5, step), ctl)
    assert abs(records[-1]["steps_per_s"] - 200.0) < 1e-6  # not 600 steps in 602 s
    clock.now += 20.0  # one slow chunk (40 times the one before, under PAUSE_MIN_S) is no pause
    step += 100
    progress.tick(_scene(step * 1e-5, step), ctl)
    assert abs(records[-1]["steps_per_s"] - 500 / 22.0) < 1e-6


def _record(event: str, stage: str, index: int) -> dict:
    return dict(event=event, phase="bed", stage=stage, stage_index=index, stages=3, sim_time=0.25, stage_time=0.1,
                stage_planned=1.0, steps_per_s=1234.0, stage_eta_s=20.0, run_eta_s=130.0, run_fraction=0.3)  # fmt: skip


def test_off_a_terminal_a_phase_prints_each_stage_and_progress_at_an_interval(monkeypatch):
    monkeypatch.setenv("SLEEPERSTUDY_PROGRESS_EVERY", "0.2")
    log = io.StringIO()  # not a terminal, like nohup's file
    progress = Progress("bed-abc", stream=log)
    progress.update(_record("stage", "settle", 2))
    for _ in range(5):
        progress.update(_record("tick", "settle", 2))  # within the interval: nothing
    time.sleep(0.25)
    progress.update(_record("tick", "settle", 2))
    lines = log.getvalue().splitlines()
    assert lines == [
        "bed-abc: stage 2/3 settle (run ETA 2 min 10 s)",
        "bed-abc: bed settle 2/3, t = 0.2500 s (stage 0.1 of 1 s), 1234 steps/s, stage ETA 20 s, run ETA 2 min 10 s",
    ]
    assert "\r" not in log.getvalue()


def _staged_bed(config, run_dir, progress=None):
    """A fake bed that reports like the real phases: a record per stage, ticks in between."""
    for index, stage in enumerate(["rainfall", "settle"], start=1):
        progress.update(_record("stage", stage, index))
        for _ in range(6):
            time.sleep(0.1)
            progress.update(_record("tick", stage, index))
    return study_fakes.fake_bed(config, run_dir)


def test_run_in_a_log_prints_a_line_per_stage_and_progress_lines(tmp_path):
    graph = build_graph(parse_study(STUDY).expand())
    log = io.StringIO()
    store = RunStore(tmp_path)
    reporter = Reporter(store, stream=log, every=0.3)
    reporter.poll = 0.05
    outcome = run_local(graph, store, dict(study_fakes.RUNNERS, bed=_staged_bed), workers=1, reporter=reporter)
    assert outcome.ok
    lines = log.getvalue().splitlines()
    bed = graph.by_phase("bed")[0].key
    assert f"  {bed}: stage 1/3 rainfall (run ETA 2 min 10 s)" in lines
    assert f"  {bed}: stage 2/3 settle (run ETA 2 min 10 s)" in lines
    assert any(line.startswith(f"  {bed}: bed settle 2/3, t = 0.2500 s") for line in lines), lines
    assert any(line.startswith("  done   " + bed) for line in lines)


def test_status_shows_seed_fmax_stage_and_eta_of_a_running_run(tmp_path, monkeypatch):
    monkeypatch.setattr(study_cmds, "RUNNERS", study_fakes.RUNNERS)
    app = typer.Typer()
    app.command("status")(study_cmds.status_command)
    app.command("run")(study_cmds.run_command)  # two commands: "status" stays a subcommand
    study = tmp_path / "one.toml"
    study.write_text(STUDY)
    graph = build_graph(parse_study(STUDY).expand())
    load = graph.by_phase("load")[0].key
    store = RunStore(tmp_path / "runs")
    store.begin(load, graph.nodes[load].spec)
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        status = json.loads((store.run_dir(load) / "status.json").read_text())
        write_json_atomic(store.run_dir(load) / "status.json", dict(status, pid=alive.pid, host=socket.gethostname()))
        write_json_atomic(store.run_dir(load) / "progress.json", _record("tick", "cyclic", 2) | {"time": time.time()})
        res = CliRunner().invoke(app, ["status", str(study), "--store", str(store.root)])
    finally:
        alive.kill()
        alive.wait()
    assert res.exit_code == 0, res.output
    row = next(line for line in res.output.splitlines() if load in line)
    assert row.split()[0] == "running"
    assert row.endswith("seed 7, F_max 30 kN, stage 2/3 cyclic, run ETA 2 min 10 s"), row
    bed_row = next(line for line in res.output.splitlines() if "bed-" in line)
    assert bed_row.endswith("seed 7")
