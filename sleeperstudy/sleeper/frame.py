"""The sleeper part of a frame (io.schema.FRAME_ARRAYS): its contacts of the last step and the
contact pressure on each facet; and what every frame shares (facets, placed node positions)."""

from __future__ import annotations

import numpy as np

from ..dem.contact.sleeper_features import F_EDGE, F_FACE, F_NODE
from ..scene import portable
from .model import SleeperModel


def sleeper_frame(scene, model: SleeperModel) -> dict[str, np.ndarray]:
    table = model.contact_table()
    return dict(
        sleeper_contact_sphere=table["sphere"].astype(np.int32),
        sleeper_contact_point=table["point"],
        sleeper_contact_force=table["force"],
        sleeper_contact_normal=table["normal"],
        sleeper_contact_overlap=table["overlap"],
        facet_pressure=facet_pressure(scene, model, table),
    )


def sleeper_static(scene, model: SleeperModel) -> dict[str, np.ndarray]:
    """Facets, node bodies and the node positions now, the reference of the displacements."""
    return dict(node_body=model.node_body.copy(), facets=model.mesh.facets.astype(np.int32),
                node_pos_placed=model.node_positions(scene.bodies))  # fmt: skip


def facet_areas(scene, model: SleeperModel) -> np.ndarray:
    pos = scene.bodies.pos[model.node_body]
    a, b, c = (pos[model.mesh.facets[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def facet_pressure(scene, model: SleeperModel, table: dict | None = None) -> np.ndarray:
    """(nf,) [Pa] normal force of the ballast on each facet over its current area.

    A contact on a face belongs to that face; one on an edge or a corner (the closest skeleton
    point is shared) is split equally over the facets that share the edge or the corner, so
    the pressures times the areas sum to the total normal contact force.
    """
    table = model.contact_table() if table is None else table
    facets = model.mesh.facets
    load = np.zeros(facets.shape[0])
    normal_force = portable.dot_rows(table["force"], table["normal"])  # > 0 in compression
    for key, fn in zip(table["feature"].tolist(), normal_force.tolist()):
        kind, ident = key % 4, key // 4
        if kind == F_FACE:
            owners = np.array([ident])
        elif kind == F_EDGE:
            owners = model.mesh.link_facets[ident]
            owners = owners[owners >= 0]
        elif kind == F_NODE:
            owners = np.flatnonzero(np.any(facets == ident, axis=1))
        else:
            raise ValueError(f"sleeper contact feature key {key}: unknown feature type {kind}")
        load[owners] += fn / owners.size
    return load / facet_areas(scene, model)
