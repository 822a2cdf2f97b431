"""Save and restore a SleeperModel inside a checkpoint (as ``extra`` array groups)."""

from __future__ import annotations

import json

import numpy as np

from ..dem.contact.sleeper import SleeperContacts
from ..dem.links import Links, Loads, empty_table
from .mesh import SleeperMesh
from .model import SleeperModel

_TUPLES = {"sleeper_links": Links, "sleeper_loads": Loads, "sleeper_contacts": SleeperContacts}
_MESH = ("nodes", "links", "facets", "facet_links", "link_facets")


def model_to_extra(model: SleeperModel) -> dict:
    out = {}
    for group, cls in _TUPLES.items():
        nt = getattr(model, group.removeprefix("sleeper_"))
        out[group] = {f: np.asarray(getattr(nt, f)) for f in cls._fields}
    mesh = {f: np.asarray(getattr(model.mesh, f)) for f in _MESH}
    mesh["radius"] = np.array([model.mesh.radius])
    out["sleeper_mesh"] = mesh
    meta = json.dumps({"internal": model.internal, "external": model.external})
    out["sleeper_model"] = {
        "node_body": model.node_body,
        "node_kext": model.node_kext,
        "meta": np.frombuffer(meta.encode(), np.uint8),
    }
    return out


def _contact_defaults(group: dict) -> dict:
    """Files written before the contact damage: every slot undamaged (its overlap unknown, 0);
    before the deferred reactions: their per-step scratch (c_count, c_plastic) empty."""
    shape = np.asarray(group["hactive"]).shape
    rows = np.asarray(group["c_overlap"]).shape
    return {"hdamage": np.zeros(shape), "hoverlap": np.zeros(shape), "c_count": np.zeros(rows[0], np.int64),
            "c_plastic": np.zeros(rows)}  # fmt: skip


def model_from_extra(extra: dict) -> SleeperModel:
    groups = dict(extra)
    groups["sleeper_contacts"] = _contact_defaults(extra["sleeper_contacts"]) | dict(extra["sleeper_contacts"])
    loads = extra["sleeper_loads"]
    if "table_time" not in loads:  # written before tabulated loads: no table
        times, forces = empty_table(len(loads["factor"]))
        groups["sleeper_loads"] = dict(loads, table_time=times, table_force=forces)
    parts = {g: cls(**{f: np.ascontiguousarray(groups[g][f]) for f in cls._fields}) for g, cls in _TUPLES.items()}
    m = extra["sleeper_mesh"]
    mesh = SleeperMesh(*(np.ascontiguousarray(m[f]) for f in _MESH[:3]), float(m["radius"][0]),
                       np.ascontiguousarray(m["facet_links"]), np.ascontiguousarray(m["link_facets"]))  # fmt: skip
    sm = extra["sleeper_model"]
    meta = json.loads(bytes(np.asarray(sm["meta"], np.uint8)).decode())
    return SleeperModel(
        mesh, np.ascontiguousarray(sm["node_body"]), parts["sleeper_links"], parts["sleeper_loads"],
        parts["sleeper_contacts"], np.ascontiguousarray(sm["node_kext"]), meta["internal"], meta["external"],
    )  # fmt: skip
