"""Run ids and the run graph bed -> placement -> load, deduplicated by phase hash.

A run's id is ``sha256(canonical JSON of {"phase": phase, "revision": TRAJECTORY_REVISION,
"spec": phase_spec(config, phase)})`` cut to 12 hex digits. ``phase_spec``
(``sleeperstudy.config.phases``) holds only what a phase depends on, so every placement on a bed
shares one bed run and every F_max on a placement shares one placement run. The revision names
the code's trajectories: it goes up when the same spec gives a different run, so a store never
resumes or reuses a run that this code would not have made.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from ..config.models import RunConfig
from ..config.phases import CHAINS, PHASES, last_phase, phase_spec

ID_LENGTH = 12
# 0 (no key in the hash): until 17 Dec 2026, beds depended on the CPU type (numpy's and OpenBLAS's
# CPU-dispatched loops); 1: scene.portable, the same bits on every x86-64 CPU with FMA.
TRAJECTORY_REVISION = 1


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys, no whitespace and no NaN: the same bytes for the same content."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def run_id(config: RunConfig, phase: str) -> str:
    """Short hash naming the ``phase`` run of ``config`` (12 hex digits of sha256)."""
    payload = canonical_json({"phase": phase, "revision": TRAJECTORY_REVISION, "spec": phase_spec(config, phase)})
    return hashlib.sha256(payload.encode("ascii")).hexdigest()[:ID_LENGTH]


@dataclass
class RunNode:
    """One run of the graph.

    Attributes
    ----------
    phase : str
        ``bed``, ``placement`` or ``load``.
    run_id : str
        Hash of the phase spec (see :func:`run_id`).
    config : RunConfig
        The first resolved configuration that needs this run (only its phase spec matters).
    parent : str or None
        Key of the upstream run (``None`` for a bed).
    points : list of dict
        Sweep points of the study that use this run.
    """

    phase: str
    run_id: str
    config: RunConfig
    parent: str | None = None
    points: list[dict[str, Any]] = field(default_factory=list)

    @property
    def key(self) -> str:
        """Folder name of the run in the store: ``<phase>-<id>``."""
        return f"{self.phase}-{self.run_id}"

    @property
    def spec(self) -> dict:
        """What ``spec.json`` holds: phase, id, parent, trajectory revision and the phase spec."""
        return {
            "phase": self.phase,
            "run_id": self.run_id,
            "parent": self.parent,
            "revision": TRAJECTORY_REVISION,
            "spec": phase_spec(self.config, self.phase),
        }

    def payload(self) -> dict:
        """A picklable, JSON-able description from which a worker can rebuild the node."""
        return {
            "phase": self.phase,
            "run_id": self.run_id,
            "parent": self.parent,
            "config": self.config.model_dump(mode="json"),
        }


@dataclass
class RunGraph:
    """Runs in dependency order (every bed before its placements before their loads)."""

    nodes: dict[str, RunNode]
    loads: list[tuple[dict[str, Any], str]]  # (sweep point, load key) per resolved run of the study
    # (sweep point, lateral key) per resolved push-test run (``lateral`` set: no load run)
    laterals: list[tuple[dict[str, Any], str]] = field(default_factory=list)

    def by_phase(self, phase: str) -> list[RunNode]:
        """The runs of one phase, in order."""
        return [n for n in self.nodes.values() if n.phase == phase]

    def counts(self) -> dict[str, int]:
        """Number of distinct runs per phase (``lateral`` only where the study has push tests)."""
        return {p: len(self.by_phase(p)) for p in PHASES if p != "lateral" or self.laterals}

    def order(self) -> list[RunNode]:
        """Topological order: all beds, then placements, then loads."""
        return [n for p in PHASES for n in self.by_phase(p)]

    def depth_first(self) -> list[RunNode]:
        """Each bed followed by every run that depends on it (its placement, then that
        placement's loads), the beds in :meth:`order`: the order a study starts its runs in, so
        that a bed's whole chain finishes early and an interrupted study leaves whole chains."""
        children: dict[str | None, list[RunNode]] = {}
        for node in self.order():
            children.setdefault(node.parent, []).append(node)
        out: list[RunNode] = []
        stack = list(reversed(children.get(None, [])))
        while stack:
            node = stack.pop()
            out.append(node)
            stack.extend(reversed(children.get(node.key, [])))
        return out

    def upstream(self, key: str) -> list[str]:
        """Keys of every run ``key`` depends on, nearest first."""
        out = []
        node = self.nodes[key]
        while node.parent is not None:
            out.append(node.parent)
            node = self.nodes[node.parent]
        return out

    def dependents(self, key: str) -> list[str]:
        """Keys of every run that depends (directly or not) on ``key``."""
        out = []
        frontier = [key]
        while frontier:
            k = frontier.pop()
            children = [n.key for n in self.nodes.values() if n.parent == k]
            out.extend(children)
            frontier.extend(children)
        return out


def build_graph(runs: list[tuple[dict[str, Any], RunConfig]]) -> RunGraph:
    """Expand resolved runs into the bed -> placement -> load graph (-> lateral instead of the
    load for a push test), sharing equal phases."""
    nodes: dict[str, RunNode] = {}
    loads: list[tuple[dict[str, Any], str]] = []
    laterals: list[tuple[dict[str, Any], str]] = []
    for point, config in runs:
        parent = None
        for phase in CHAINS[last_phase(config)]:
            node = RunNode(phase, run_id(config, phase), config, parent)
            if node.key not in nodes:
                nodes[node.key] = node
            nodes[node.key].points.append(point)
            parent = node.key
        (laterals if last_phase(config) == "lateral" else loads).append((point, parent))
    return RunGraph(nodes, loads, laterals)


def node_from_payload(payload: dict) -> RunNode:
    """Rebuild a :class:`RunNode` in a worker (checks the id against the config)."""
    config = RunConfig.model_validate(payload["config"])
    node = RunNode(payload["phase"], payload["run_id"], config, payload.get("parent"))
    if run_id(config, node.phase) != node.run_id:
        raise ValueError(f"run {node.key}: its config hashes to {run_id(config, node.phase)}")
    return node
