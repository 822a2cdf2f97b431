"""What a running phase reports: its stage, simulated time, steps/s and the ETA of the stage
and of the whole run.

A progress sink with an ``update(record)`` method gets a record (a JSON-able dict) at the
start of each stage (``event: "stage"``) and after every chunk (``event: "tick"``); a plain
callable gets ``(stage, t, t_span, steps, wall)`` after every chunk, as before. ETAs come
from the phase's planned simulated time per stage (``planned``; a stage that ends on a
condition plans its longest time, a stage without a plan counts as 0) at the simulated
time per wall second this stage runs at, measured over the last ``RATE_WINDOW_S`` of wall
time from the end of the stage's first chunk on: that chunk carries the compiling or the
loading of the kernels after a start or a resume (minutes on a cold cache), and a shared
machine's speed drifts within hours. A chunk that took far longer than the one before it
(``PAUSE_FACTOR`` times and at least ``PAUSE_MIN_S``) held a pause (a stopped process, a
suspended machine): the window starts again after it instead of averaging the pause in.
"""

from __future__ import annotations

import time
from collections import deque

RATE_WINDOW_S = 300.0
PAUSE_FACTOR = 20.0
PAUSE_MIN_S = 30.0

RECORD_KEYS = ("event", "phase", "stage", "stage_index", "stages", "sim_time", "stage_time", "stage_planned",
               "steps_per_s", "stage_eta_s", "run_eta_s", "run_fraction")  # fmt: skip


class PhaseProgress:
    """Progress records of one phase run, sent to ``sink.update``."""

    def __init__(self, phase: str, names: list[str], planned: dict[str, float], sink, clock=time.time) -> None:
        self.phase = phase
        self.clock = clock
        self.names = names
        self.planned = planned
        self.sink = sink
        self.index = 0
        self._ticks: deque[tuple[float, float, int]] = deque()  # (wall, simulated time, step) per tick

    def stage_started(self, index: int, scene, ctl: dict) -> None:
        """A stage begins (or resumes): restart the stage's clocks, send a ``stage`` record."""
        self.index = index
        now = scene.time if scene is not None else 0.0
        ctl.setdefault("_t0", now)  # kept in mid-stage checkpoints: a resumed stage keeps its start
        self._ticks.clear()
        self.sink.update(self.record("stage", scene, ctl))

    def tick(self, scene, ctl: dict) -> None:
        """After a chunk: send a ``tick`` record."""
        now = self.clock()
        sim, step = (scene.time, int(scene.step[0])) if scene is not None else (0.0, 0)
        if len(self._ticks) >= 2:
            last = self._ticks[-1][0] - self._ticks[-2][0]
            if now - self._ticks[-1][0] > max(PAUSE_MIN_S, PAUSE_FACTOR * last):
                self._ticks.clear()  # the rate from the chunks after the pause only
        self._ticks.append((now, sim, step))
        while len(self._ticks) > 2 and now - self._ticks[1][0] >= RATE_WINDOW_S:
            self._ticks.popleft()  # the oldest point left still spans the window
        self.sink.update(self.record("tick", scene, ctl))

    def record(self, event: str, scene, ctl: dict) -> dict:
        """The record now (keys :data:`RECORD_KEYS`; an ETA is ``None`` until there is a rate)."""
        name = self.names[self.index]
        now = scene.time if scene is not None else 0.0
        # rates from the window's oldest tick to its newest (none before the second tick)
        wall, sim, steps = (0.0, 0.0, 0)
        if len(self._ticks) >= 2:
            (w0, t0, n0), (w1, t1, n1) = self._ticks[0], self._ticks[-1]
            wall, sim, steps = w1 - w0, t1 - t0, n1 - n0
        sim_rate = sim / wall if wall > 0 else 0.0
        stage_time = now - float(ctl.get("_t0", now))
        plan = self.planned.get(name)
        stage_left = max(plan - stage_time, 0.0) if plan is not None else 0.0
        later = sum(self.planned.get(n) or 0.0 for n in self.names[self.index + 1 :])
        total = sum(self.planned.get(n) or 0.0 for n in self.names)
        done = sum(self.planned.get(n) or 0.0 for n in self.names[: self.index]) + min(stage_time, plan or 0.0)
        return dict(
            event=event, phase=self.phase, stage=name, stage_index=self.index + 1, stages=len(self.names),
            sim_time=now, stage_time=stage_time, stage_planned=plan, steps_per_s=steps / wall if wall > 0 else 0.0,
            stage_eta_s=stage_left / sim_rate if sim_rate > 0 and plan is not None else None,
            run_eta_s=(stage_left + later) / sim_rate if sim_rate > 0 else None,
            run_fraction=done / total if total > 0 else None,
        )  # fmt: skip
