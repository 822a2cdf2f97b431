"""What ParaView shows of a stored frame (io/frames.py), as meshes of points and cells.

Each view is ``dict(points=(n, 3), cells=(m, k) node ids, cell_type=..., point_data={...},
cell_data={...})``, the shape io/xdmf.py writes:

- ``spheres``: one vertex per sphere with ``radius`` [m], ``clump`` (its body), ``orientation``
  (the clump's quaternion w, x, y, z), ``velocity`` [m/s] (of the sphere centre: clump velocity
  plus spin x lever) and ``depth`` [m] (below the highest sphere top of the frame);
- ``contacts``: one line per contact with ``normal_force`` [N] (> 0 in compression),
  ``tangential_force`` [N], ``overlap`` [m] and ``kind`` (:data:`BALLAST`, :data:`WALL`,
  :data:`SLEEPER`): between the two centres for sphere pairs, from the centre to the contact
  point for walls (the centre's foot on the plane) and the sleeper;
- ``sleeper``: the facet triangles over the node centres with ``displacement`` [m] from the
  placed state and ``velocity`` [m/s] per node and ``pressure`` [Pa] per facet;
- ``walls``: one quadrilateral per wall at its position, with ``wall`` (its index) and ``active``.
"""

from __future__ import annotations

import numpy as np

BALLAST, WALL, SLEEPER = 0, 1, 2  # contacts' ``kind``
VERTEX, LINE, TRIANGLE, QUAD = "vertex", "line", "triangle", "quad"


def sphere_view(frame: dict) -> dict:
    pos, radius, body = frame["sphere_pos"], frame["sphere_radius"], frame["sphere_body"]
    lever = pos - frame["body_pos"][body]
    velocity = frame["body_vel"][body] + np.cross(frame["body_omega"][body], lever)
    top = float((pos[:, 2] + radius).max()) if radius.size else 0.0
    return dict(
        points=pos,
        cells=np.arange(radius.size, dtype=np.int32)[:, None],
        cell_type=VERTEX,
        point_data=dict(
            radius=radius, clump=body, orientation=frame["body_quat"][body], velocity=velocity, depth=top - pos[:, 2]
        ),  # fmt: skip
        cell_data={},
    )


def _split(force: np.ndarray, normal: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """(normal magnitude, tangential magnitude) of ``force`` against unit ``normal``; ``sign``
    makes the normal part positive in compression."""
    along = np.einsum("ij,ij->i", force, normal)
    tangential = force - along[:, None] * normal
    return sign * along, np.linalg.norm(tangential, axis=1)


def contact_view(frame: dict) -> dict:
    pos, radius = frame["sphere_pos"], frame["sphere_radius"]
    ns = radius.size
    i, j = frame["pair_spheres"][:, 0], frame["pair_spheres"][:, 1]
    centre_line = pos[j] - pos[i]
    # the force on i points away from j in compression
    pair_fn, pair_ft = _split(frame["pair_force"], centre_line / np.linalg.norm(centre_line, axis=1)[:, None], -1.0)

    s, w = frame["wall_contact"][:, 0], frame["wall_contact"][:, 1]
    normal = frame["wall_normal"][w]
    foot = pos[s] - (radius[s] - frame["wall_contact_overlap"])[:, None] * normal
    wall_fn, wall_ft = _split(frame["wall_contact_force"], normal, 1.0)

    c = frame.get("sleeper_contact_sphere", np.zeros(0, np.int32))
    sl_point = frame.get("sleeper_contact_point", np.zeros((0, 3)))
    sl_fn, sl_ft = _split(frame.get("sleeper_contact_force", np.zeros((0, 3))),
                          frame.get("sleeper_contact_normal", np.zeros((0, 3))), 1.0)  # fmt: skip

    n_wall = s.size
    lines = np.concatenate([
        np.stack([i, j], axis=1),
        np.stack([s, ns + np.arange(n_wall)], axis=1),
        np.stack([c, ns + n_wall + np.arange(c.size)], axis=1),
    ]).astype(np.int32)  # fmt: skip
    kind = np.repeat(np.array([BALLAST, WALL, SLEEPER], np.int8), [i.size, n_wall, c.size])
    overlap = np.concatenate([frame["pair_overlap"], frame["wall_contact_overlap"],
                              frame.get("sleeper_contact_overlap", np.zeros(0))])  # fmt: skip
    return dict(
        points=np.concatenate([pos, foot, sl_point]),
        cells=lines,
        cell_type=LINE,
        point_data={},
        cell_data=dict(normal_force=np.concatenate([pair_fn, wall_fn, sl_fn]),
                       tangential_force=np.concatenate([pair_ft, wall_ft, sl_ft]), overlap=overlap, kind=kind),
    )  # fmt: skip


def sleeper_view(frame: dict, static: dict) -> dict | None:
    """None where the frame has no sleeper (a bed run)."""
    if "facet_pressure" not in frame or "node_body" not in static:
        return None
    nodes = static["node_body"]
    pos = frame["body_pos"][nodes]
    return dict(
        points=pos,
        cells=static["facets"],
        cell_type=TRIANGLE,
        point_data=dict(displacement=pos - static["node_pos_placed"], velocity=frame["body_vel"][nodes]),
        cell_data=dict(pressure=frame["facet_pressure"]),
    )


def wall_view(frame: dict) -> dict:
    centre, u, half = frame["wall_pos"], frame["wall_u"], frame["wall_half"]
    v = np.cross(frame["wall_normal"], u)
    corners = [centre + a * half[:, :1] * u + b * half[:, 1:] * v for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    nw = centre.shape[0]
    return dict(
        points=np.stack(corners, axis=1).reshape(-1, 3),
        cells=np.arange(4 * nw, dtype=np.int32).reshape(nw, 4),
        cell_type=QUAD,
        point_data={},
        cell_data=dict(wall=np.arange(nw, dtype=np.int32), active=frame["wall_active"]),
    )


def frame_views(frame: dict, static: dict) -> dict[str, dict]:
    """Every view of a frame by name, the sleeper's only where there is one."""
    views = dict(spheres=sphere_view(frame), contacts=contact_view(frame), walls=wall_view(frame))
    sleeper = sleeper_view(frame, static)
    if sleeper is not None:
        views["sleeper"] = sleeper
    return views
