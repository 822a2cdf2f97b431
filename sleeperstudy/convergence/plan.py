"""The plan of ``sleeperstudy convergence``: the accuracy knobs, their levels and the variant
configs (which runs a study needs; nothing here runs or reads a run). ``study.py`` describes
the method.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..config.models import RunConfig
from ..errors import SleeperstudyError

SCOPES = ("load", "placement", "bed")


class ConvergenceError(SleeperstudyError, ValueError):
    """Bad convergence input; the message names the option, the value and what is allowed."""


@dataclass(frozen=True)
class Knob:
    """An accuracy knob: a config field, the first phase it changes and its refinement direction."""

    name: str
    field: str
    scope: str  # load | placement | bed
    finer: int  # -1: smaller is finer, +1: larger is finer
    integer: bool
    unit: str
    doc: str

    def default_levels(self, base: RunConfig) -> list[float]:
        return sorted_levels(self, _DEFAULTS[self.name](base))


def _geo(a: float, b: float) -> float:
    return math.sqrt(a * b)


_DEFAULTS: dict[str, Callable[[RunConfig], list[float]]] = {
    "dt_safety": lambda c: [0.9, 0.7, 0.5, 0.35, 0.2],
    "skin": lambda c: [0.4, 0.2, 0.1, 0.05, 0.025],
    # segments per edge /4, /2, x1, x2 (31 stations: 9, 16, 31, 61)
    "stations": lambda c: [max(2, round((c.sleeper.stations - 1) * f)) + 1 for f in (0.25, 0.5, 1, 2)],
    "remesh": lambda c: _DEFAULTS["stations"](c),
    "rainfall_E": lambda c: [c.rainfall.E / 3, c.rainfall.E, _geo(c.rainfall.E, c.ballast.E), c.ballast.E],
    "free_speed": lambda c: [
        2 * c.compaction.free_speed,
        c.compaction.free_speed,
        _geo(c.compaction.free_speed, c.compaction.plate_speed),
        c.compaction.plate_speed,
    ],
    "scale": lambda c: [1.25 * c.clump.scale, c.clump.scale, c.clump.scale / 1.25, c.clump.scale / 1.6],
}

KNOBS: dict[str, Knob] = {
    k.name: k
    for k in (
        Knob("dt_safety", "numerics.dt_safety", "load", -1, False, "-", "time step = factor x critical step"),
        Knob("dt_fixed", "numerics.dt_fixed", "load", -1, False, "s", "fixed time step, a divisor of the half period"),
        Knob("skin", "numerics.skin", "load", -1, False, "-", "Verlet skin / smallest radius"),
        Knob("stations", "sleeper.stations", "placement", +1, True, "-", "sleeper nodes per long edge"),
        Knob("remesh", "sleeper.stations", "load", +1, True, "-", "stations swapped in on the base's placed state"),
        Knob("rainfall_E", "rainfall.E", "bed", +1, False, "Pa", "Young's modulus during rainfall"),
        Knob("free_speed", "compaction.free_speed", "bed", -1, False, "m/s", "compaction plate speed off contact"),
        Knob("scale", "clump.scale", "bed", -1, False, "-", "particle scale"),
    )
}
DEFAULT_KNOBS = ("dt_safety", "skin", "stations")
MESH_KNOBS = ("stations", "remesh")  # the same sleeper: mass and bending stiffness kept


def sorted_levels(knob: Knob, values: Sequence[float]) -> list[float]:
    """Distinct levels from coarse to fine; the last one is the reference."""
    vals = [int(round(v)) if knob.integer else float(v) for v in values]
    out = sorted(set(vals), key=lambda v: knob.finer * v)
    if len(out) < 2:
        raise ConvergenceError(f"--levels {knob.name}: {list(values)} -- give at least two distinct levels")
    return out


def parse_levels(items: Sequence[str] | None) -> dict[str, list[float]]:
    """``["dt_safety=0.9,0.5,0.2", ...]`` -> {knob: levels}."""
    out: dict[str, list[float]] = {}
    for item in items or []:
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep or name not in KNOBS:
            raise ConvergenceError(f"--levels: {item!r} -- expected KNOB=V1,V2,... with KNOB one of {', '.join(KNOBS)}")
        try:
            out[name] = sorted_levels(KNOBS[name], [float(v) for v in values.split(",") if v.strip()])
        except ValueError as e:
            if isinstance(e, ConvergenceError):
                raise
            raise ConvergenceError(f"--levels {name}: {values!r} -- expected comma-separated numbers") from None
    return out


def sleeper_for_stations(base: RunConfig, stations: int) -> dict[str, float]:
    """Node density and link modulus for a ``stations`` mesh of the base sleeper: the sleeper
    mass (docs/model.md sec. 5, rho = m / (pi R^2 sum L)) and the static cantilever tip
    deflection (linear in 1/E) equal those of the base mesh, so only the discretisation changes."""
    from ..sleeper.calibrate import static_cantilever
    from ..sleeper.mesh import density_for_mass, node_masses, prism_mesh

    s = base.sleeper
    if stations == s.stations:
        return {"rho": s.internal.rho, "E": s.internal.E}
    m0 = float(node_masses(prism_mesh(s.length, s.width, s.height, s.stations, s.node_radius), s.internal.rho)[0].sum())
    rho = density_for_mass(prism_mesh(s.length, s.width, s.height, stations, s.node_radius), m0)
    tip0 = static_cantilever(s.internal.E, s).tip
    tip = static_cantilever(s.internal.E, s.model_copy(update={"stations": stations})).tip
    return {"rho": rho, "E": s.internal.E * tip / tip0}


def variant(base: RunConfig, knob: Knob, value: float) -> RunConfig:
    """``base`` with ``knob`` at ``value`` (validated: a bad level names the field)."""
    from pydantic import ValidationError

    from ..config.field_errors import format_validation_error

    d = base.model_dump()
    node = d
    *head, last = knob.field.split(".")
    for h in head:
        node = node[h]
    node[last] = int(value) if knob.integer else float(value)
    if knob.name in MESH_KNOBS:
        d["sleeper"]["internal"].update(sleeper_for_stations(base, int(value)))
    try:
        return RunConfig.model_validate(d)
    except ValidationError as e:
        raise ConvergenceError(f"--levels {knob.name}={value:g}: {format_validation_error(e)}") from None


@dataclass
class Level:
    """One run of the table: ``config`` loads from the bed and placement of ``upstream``
    (``None``: its own; the base for a load knob)."""

    knob: Knob
    value: float
    is_reference: bool
    config: RunConfig
    upstream: RunConfig | None = None


def dt_fixed_levels(base: RunConfig, dt_crit: float, n: int = 4) -> list[float]:
    """Fixed time steps that divide the half load period 1 / (2 f): the largest at most 0.7 x
    the critical step ``dt_crit`` of the placed state, then halving (``n`` levels). Every load
    extreme then falls exactly on a step, so the samples carry no +-dt/2 timing error (with an
    automatic step the extremes are met to within half a step, a saw-tooth error in dt)."""
    half = 0.5 / base.loading.frequency
    n0 = math.ceil(half / (0.7 * dt_crit))
    return [half / (n0 * 2**k) for k in range(n)]


def plan(base: RunConfig, knobs: Sequence[str], levels: dict[str, list[float]] | None = None,
         dt_crit: float | None = None) -> list[Level]:  # fmt: skip
    """Every (knob, level) to run, coarse to fine per knob; the finest is the reference.
    ``dt_fixed`` without given levels needs ``dt_crit`` (the placed state's critical step);
    without it the knob is left out (planned again once the base placement exists)."""
    out = []
    for name in knobs:
        if name not in KNOBS:
            raise ConvergenceError(f"--knob: {name!r} -- allowed: {', '.join(KNOBS)}")
        knob = KNOBS[name]
        vals = (levels or {}).get(name)
        if not vals and name == "dt_fixed":
            if dt_crit is None:
                continue
            vals = dt_fixed_levels(base, dt_crit)
        vals = vals or knob.default_levels(base)
        for i, v in enumerate(vals):
            up = base if knob.scope == "load" else None
            out.append(Level(knob, v, i == len(vals) - 1, variant(base, knob, v), up))
    for name in levels or {}:
        if name not in knobs:
            raise ConvergenceError(f"--levels {name}: knob not selected -- add --knob {name}")
    return out


FLOOR_NUDGE = 1e-6  # relative perturbation that makes a second, equally accurate run


def floor_level(ref: Level) -> Level | None:
    """The chaos floor of a knob: its reference run once more with a perturbation of
    ``FLOOR_NUDGE`` (relative) that changes no accuracy: dt_safety (dt_fixed when it is set)
    for a load knob (the load again from the same placed state), the sleeper's drop gap for a
    placement knob (placed again on the same bed). No refinement brings a level closer to the
    reference than this equally accurate run. None for a bed knob, whose floor is the
    bed-to-bed scatter."""
    d = ref.config.model_dump()
    if ref.knob.scope == "load" and d["numerics"]["dt_fixed"] > 0:
        d["numerics"]["dt_fixed"] *= 1.0 + FLOOR_NUDGE
    elif ref.knob.scope == "load":
        d["numerics"]["dt_safety"] *= 1.0 + FLOOR_NUDGE
    elif ref.knob.scope == "placement":
        d["placement"]["gap"] = d["placement"]["gap"] * (1.0 + FLOOR_NUDGE) + 1e-9
    else:
        return None
    return Level(ref.knob, ref.value, False, RunConfig.model_validate(d), ref.upstream)
