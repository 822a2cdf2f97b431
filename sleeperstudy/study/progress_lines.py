"""Progress records (sleeperstudy.protocols.progress) as log lines, for terminals and logs alike.

Off a terminal (nohup, a batch scheduler) progress is one line per stage and one progress
line every :func:`log_interval` seconds; the interval is ``SLEEPERSTUDY_PROGRESS_EVERY``
(seconds, default 30).
"""

from __future__ import annotations

import math
import os

DEFAULT_INTERVAL = 30.0


def log_interval() -> float:
    """Seconds between two progress lines in a log (``SLEEPERSTUDY_PROGRESS_EVERY``, default 30)."""
    try:
        return max(0.0, float(os.environ.get("SLEEPERSTUDY_PROGRESS_EVERY", DEFAULT_INTERVAL)))
    except ValueError:
        return DEFAULT_INTERVAL


def duration(seconds: float | None) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``; ``?`` when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def stage_line(key: str, record: dict) -> str:
    """``bed-3f2a9c0d11e4: stage 2/9 settle (run ETA 12 min 30 s)``."""
    eta = duration(record.get("run_eta_s"))
    return f"{key}: stage {record['stage_index']}/{record['stages']} {record['stage']} (run ETA {eta})"


def progress_line(key: str, record: dict) -> str:
    """``bed-...: bed settle 2/9, t = 0.3120 s (stage 0.262 of 0.8 s), 1830 steps/s, stage ETA 25 s,
    run ETA 1 min 40 s``."""
    planned = record.get("stage_planned")
    stage = f"stage {record['stage_time']:.3g}" + (f" of {planned:.3g} s" if planned else " s")
    return (
        f"{key}: {record['phase']} {record['stage']} {record['stage_index']}/{record['stages']}, "
        f"t = {record['sim_time']:.4f} s ({stage}), {record['steps_per_s']:.0f} steps/s, "
        f"stage ETA {duration(record.get('stage_eta_s'))}, run ETA {duration(record.get('run_eta_s'))}"
    )
