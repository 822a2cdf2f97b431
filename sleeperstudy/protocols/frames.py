"""Frames for ParaView at a phase's sampling instants (``RunConfig.frames``; io/frames.py).

The instants are the ones a phase already measures at: every load extreme of a load run, the
end of every stage of a bed or placement run. Recording reads the state and never changes it,
so a run with frames gives the same results as one without.
"""

from __future__ import annotations

from ..io.frames import write_frame, write_frame_static
from ..scene.frame import ballast_frame
from ..sleeper.frame import sleeper_frame, sleeper_static


def record_frame(job, index: int, label: str, model=None) -> None:
    """Frame ``index`` of ``job``'s scene (with the sleeper ``model`` where there is one)."""
    arrays = ballast_frame(job.scene)
    if model is not None:
        arrays |= sleeper_frame(job.scene, model)
    write_frame(job.result, index, job.scene.time, label, arrays)


def record_reference(job, model) -> None:
    """The sleeper's facets and its nodes now: the state the frames' displacements start from."""
    write_frame_static(job.result, sleeper_static(job.scene, model))


def stage_end_frames(enabled: bool, model_of=lambda: None, then=None):
    """An ``after_stage`` hook (protocols.job.PhaseHooks) recording frame ``job.stage`` named
    after the stage, after ``then(job)`` (the phase's own hook); ``model_of()`` gives the
    sleeper model or None."""

    def hook(job):
        if then is not None:
            then(job)
        if enabled:
            record_frame(job, job.stage, job.stage_name, model_of())

    return hook
