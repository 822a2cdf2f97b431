"""Energy balance of a run: state energies at the ends of each stepping interval plus the
work ledger the kernels accumulate (dem.state P_E_*).

Balance over an interval, every term in J:

    d(kinetic) + d(potential) + d(elastic) = W_walls + W_loads - D_damping - D_slip - D_viscous

``elastic`` is the spring energy of every contact (sphere pairs, sphere-wall, sphere-sleeper)
and of the sleeper's links. The residual (left minus right) is the energy the time
integration creates or loses; it is reported relative to the largest single term (the energy
that passed through the system) or the largest kinetic + elastic energy present, if larger.
Edits between intervals (a material switch, trimming) are outside every interval and so
outside the balance. A scene's first interval must start from evaluated contacts (a fresh
scene with overlaps would show their energy as created); after an edit that changes the
contact law (a material switch) the stored wall forces are the old material's, so the
interval starts from ``snapshot_fresh``: the contacts evaluated anew, on a copy.
"""

from __future__ import annotations

import dataclasses

from ..dem.contact.pairs import pair_kernels
from ..dem.contact.sphere_totals import sphere_kernels
from ..dem.energy import link_energy, sleeper_contact_energy
from ..dem.state import P_DT, P_E_DAMP, P_E_LOADS, P_E_PLASTIC, P_E_SLIP, P_E_VISC, P_E_WALLS
from . import engine

LEDGER = {
    "damping": P_E_DAMP,
    "slip": P_E_SLIP,
    "viscous": P_E_VISC,
    "plastic": P_E_PLASTIC,
    "walls": P_E_WALLS,
    "loads": P_E_LOADS,
}
STATE = ("kinetic", "potential", "elastic")


def snapshot(scene: engine.Scene, model=None) -> dict:
    """State energies and ledger totals now (JSON-able floats)."""
    d = engine.diagnose(scene)
    elastic = d.elastic
    if model is not None:
        elastic += float(link_energy(scene.bodies, model.links))
        if model.contacts is not None:
            elastic += float(sleeper_contact_energy(scene.spheres, scene.mats, model.contacts, scene.laws))
    out = dict(kinetic=d.kinetic, potential=d.potential, elastic=elastic)
    out.update({name: float(scene.params[slot]) for name, slot in LEDGER.items()})
    return out


def snapshot_fresh(scene: engine.Scene, model=None) -> dict:
    """``snapshot`` of a ballast scene with its contact forces evaluated anew at the current
    positions and materials (a zero-length step on a copy: no shear increment, no viscous or
    wall work; a spring capped by a new friction coefficient is counted as slip, as the first
    real step would). The scene itself is untouched, so the trajectory does not change.
    ``model``: a sleeper in the scene, whose links and contacts join the elastic energy as in
    ``snapshot`` (the crib's material update in the lateral phase)."""

    def dup(nt):
        return type(nt)(*[a.copy() for a in nt])

    c = dataclasses.replace(scene, bodies=dup(scene.bodies), spheres=dup(scene.spheres), walls=dup(scene.walls),
                            pairs=dup(scene.pairs), params=scene.params.copy())  # fmt: skip
    c.params[P_DT] = 0.0
    # the twins the step loop uses (a run that never goes parallel compiles no parallel kernel)
    which = 0 if engine.use_parallel(c) else 1
    pairs_fn, spheres_fn = pair_kernels(c.laws)[which], sphere_kernels(c.laws)[which]
    pairs_fn(c.bodies, c.spheres, c.pairs, c.mats, c.params, c.laws)
    spheres_fn(c.bodies, c.spheres, c.pairs, c.walls, c.mats, c.params, c.laws)
    return snapshot(c, model)


def accumulate(total: dict, start: dict, end: dict) -> None:
    """Add the changes from ``start`` to ``end`` to ``total`` (in place). A ledger entry missing
    from ``start`` counts from zero: the stage began under a version without it and resumed
    from its checkpoint, whose params the loader pads with zeros (io.checkpoint)."""
    for k in STATE + tuple(LEDGER):
        total[k] = total.get(k, 0.0) + end[k] - start.get(k, 0.0)
    level = max(start["kinetic"] + start["elastic"], end["kinetic"] + end["elastic"])
    total["level"] = max(total.get("level", 0.0), level)


def combine(parts) -> dict:
    total: dict = {}
    for p in parts:
        for k, v in p.items():
            if k == "level":
                total[k] = max(total.get(k, 0.0), v)
            elif k in STATE or k in LEDGER:
                total[k] = total.get(k, 0.0) + v
    return total


def balance(delta: dict) -> dict:
    """Residual and relative error of accumulated changes ``delta`` (see the module doc)."""
    if not delta:
        return dict(residual=0.0, scale=0.0, relative_error=0.0)
    stored = sum(delta.get(k, 0.0) for k in STATE)
    supplied = delta.get("walls", 0.0) + delta.get("loads", 0.0)
    dissipated = (
        delta.get("damping", 0.0) + delta.get("slip", 0.0) + delta.get("viscous", 0.0) + delta.get("plastic", 0.0)
    )
    residual = stored - supplied + dissipated
    scale = max([abs(delta.get(k, 0.0)) for k in STATE + tuple(LEDGER)] + [delta.get("level", 0.0), 1e-300])
    out = {k: float(delta.get(k, 0.0)) for k in STATE + tuple(LEDGER)}
    out.update(residual=residual, scale=scale, relative_error=residual / scale)
    return out
