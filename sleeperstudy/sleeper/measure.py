"""What a loading run measures on the sleeper (docs/model.md sec. 8), from one state.

Definitions (docs/loading.md):
- deflection profile: per station along x, the mean height of the bottom nodes minus the
  node radius (the bottom surface), against the stations' current x;
- settlement under a railhead: bottom height interpolated at the railhead x, relative to
  the same quantity at the start of cyclic loading (positive = down);
- pressure: the vertical contact forces of the ballast on the sleeper summed in
  ``loading.pressure_bins`` equal bins along the nominal length, over bin length x width;
- force balance: the sum of vertical contact forces against the applied railhead loads
  plus the sleeper weight, offset = (contacts - applied) / applied;
- contact-area fraction: the overlap circles pi (2 R delta - delta^2) of the contacts on
  the bottom face (|n_z| > 0.7) over the bottom area L x W;
- contact counts, three ways (what "a contact" is differs between codes): every touching
  sphere-surface contact (overlap > 0, the thesis figures' count), those carrying a
  compressive normal force (a contact opening fast can have its dashpot cancel the spring),
  and the stones (clumps) touching the sleeper;
- gap over a range (the hanging sleeper, docs/hanging.md): at each bottom station inside
  the range, the bottom height minus the highest sphere top among the spheres whose centres
  lie under the sleeper's face (|y| < W/2) and within half a station spacing of the station
  in x (the floor, z = 0, where there are none); its minimum and mean over the stations,
  and the vertical contact force and contact count with contact points in the range.
"""

from __future__ import annotations

import numpy as np

from ..config.models import gap_range, seat_x
from ..dem.links import load_signal
from ..dem.load_table import group_force
from ..dem.state import SIG_MODE, SIG_TABLE
from ..scene import portable
from .mesh import station_nodes


def bottom_profile(scene, model):
    mesh = model.mesh
    z_ref = mesh.nodes[:, 2]
    bottom = z_ref < z_ref.mean()
    pos = scene.bodies.pos[model.node_body]
    xs, zs = [], []
    for group in station_nodes(mesh):
        g = group[bottom[group]]
        if g.size == 0:
            continue
        xs.append(pos[g, 0].mean())
        zs.append(pos[g, 2].mean() - mesh.radius)
    return np.array(xs), np.array(zs)


def applied_loads(scene, model) -> tuple[float, float]:
    """Vertical railhead forces (left, right) now [N]: the first and the last rail seat."""
    if int(model.loads.signal[SIG_MODE]) == SIG_TABLE:
        return tuple(float(group_force(scene.time, model.loads, g)[0]) for g in (0, model.loads.factor.size - 1))
    f = load_signal(scene.time, model.loads.signal)
    fac = model.loads.factor
    left = f * fac[0]
    right = f * fac[-1] if fac.size > 1 else f
    return float(left), float(right)


def seat_forces(scene, model) -> list[float]:
    """Vertical force on every rail seat (load group) now [N]; two seats: :func:`applied_loads`."""
    ng = model.loads.factor.size
    if ng == 2:
        return list(applied_loads(scene, model))
    if int(model.loads.signal[SIG_MODE]) == SIG_TABLE:
        return [float(group_force(scene.time, model.loads, g)[0]) for g in range(ng)]
    f = load_signal(scene.time, model.loads.signal)
    return [float(f * fac) for fac in model.loads.factor]


def gap_over(scene, x, z, x_from: float, x_to: float, half_width: float) -> np.ndarray:
    """Gap under the sleeper at each bottom station (x, z) inside ``x_from < x < x_to`` [m]
    (the station nearest the range's middle when none lies inside): bottom height minus the
    highest sphere top under the face (|y| < half_width) within half a station spacing."""
    inside = np.flatnonzero((x > x_from) & (x < x_to))
    if inside.size == 0:
        inside = np.array([int(np.argmin(np.abs(x - 0.5 * (x_from + x_to))))])
    h = float(np.median(np.diff(x))) if x.size > 1 else np.inf
    sp = scene.spheres
    near = (np.abs(sp.pos[:, 1]) < half_width) & (sp.pos[:, 0] > x_from - h) & (sp.pos[:, 0] < x_to + h)
    top = sp.pos[near, 2] + sp.radius[near]
    xs = sp.pos[near, 0]
    under = np.abs(xs[None, :] - x[inside, None]) < 0.5 * h  # (stations, spheres)
    highest = np.where(under, top[None, :], 0.0).max(axis=1, initial=0.0)
    return z[inside] - highest


def gap_fields(scene, model, cfg, x, z, px, fz) -> dict:
    """The gap record of a sample (nothing without config.models.gap_range)."""
    rng = gap_range(cfg)
    if rng is None:
        return {}
    gap = gap_over(scene, x, z, rng[0], rng[1], 0.5 * cfg.sleeper.width)
    in_range = (px > rng[0]) & (px < rng[1])
    return dict(gap_min=float(gap.min()), gap_mean=float(gap.mean()), gap_force=float(fz[in_range].sum()),
                gap_contacts=int(in_range.sum()))  # fmt: skip


def gap_now(scene, model, cfg) -> float | None:
    """The smallest gap over config.models.gap_range now [m] (a time-series column)."""
    rng = gap_range(cfg)
    if rng is None:
        return None
    x, z = bottom_profile(scene, model)
    return float(gap_over(scene, x, z, rng[0], rng[1], 0.5 * cfg.sleeper.width).min())


def sleeper_kinetic(scene, model) -> float:
    b = scene.bodies
    nb = model.node_body
    et = 0.5 * float((b.mass[nb] * (b.vel[nb] ** 2).sum(axis=1)).sum())
    er = 0.5 * float(((b.angmom[nb] ** 2) / b.inertia[nb]).sum())
    return et + er


def sleeper_sample(scene, model, cfg) -> dict:
    s = cfg.sleeper
    x, z = bottom_profile(scene, model)
    half = 0.5 * s.length
    seats = seat_x(cfg)
    x_left, x_right = seats[0], seats[-1]
    table = model.contact_table()
    fz = table["force"][:, 2] if table["force"].size else np.zeros(0)
    px = table["point"][:, 0] if table["point"].size else np.zeros(0)
    nb = cfg.loading.pressure_bins
    edges = np.linspace(-half, half, nb + 1)
    sums = np.zeros(nb)
    if fz.size:
        idx = np.clip(np.searchsorted(edges, px, side="right") - 1, 0, nb - 1)
        np.add.at(sums, idx, fz)
    pressure = sums / ((s.length / nb) * s.width)
    left, right = applied_loads(scene, model)
    weight = float(scene.bodies.mass[model.node_body].sum()) * cfg.gravity
    applied = (left + right if len(seats) == 2 else sum(seat_forces(scene, model))) + weight
    contact_sum = float(fz.sum())
    area = 0.0
    if fz.size:
        bottom = np.abs(table["normal"][:, 2]) > 0.7
        r = scene.spheres.radius[table["sphere"][bottom]]
        d = table["overlap"][bottom]
        area = float((np.pi * np.clip(2 * r * d - d * d, 0, None)).sum()) / (s.length * s.width)
    loaded = stones = 0
    if fz.size:
        f_n = portable.dot_rows(table["force"], table["normal"])  # on the sleeper, along sphere -> sleeper
        loaded = int((f_n > 0.0).sum())
        stones = int(np.unique(scene.spheres.body[table["sphere"]]).size)
    return dict(
        time=scene.time,
        contacts=int(model.contact_count),
        contacts_loaded=loaded,
        contact_stones=stones,
        deflection_x=x,
        deflection_z=z,
        z_left=float(np.interp(x_left, x, z)),
        z_right=float(np.interp(x_right, x, z)),
        pressure_x=0.5 * (edges[1:] + edges[:-1]),
        pressure=pressure,
        force_contacts=contact_sum,
        force_applied=applied,
        force_balance_offset=(contact_sum - applied) / applied if applied > 0 else float("nan"),
        contact_area_fraction=area,
        load_left=left,
        load_right=right,
        z_seats=np.interp(np.asarray(seats), x, z),
        **gap_fields(scene, model, cfg, x, z, px, fz),
    )


PUSH_CLASSES = ("base", "crib", "shoulder")


def end_face_nodes(model, end: int = -1) -> np.ndarray:
    """Node indices of the sleeper's end face at the -x end (``end=-1``) or the +x end (``+1``)
    of the reference mesh (the nodes of its first or last station)."""
    groups = station_nodes(model.mesh)
    xs = [model.mesh.nodes[g, 0].mean() for g in groups]
    return np.asarray(groups[int(np.argmin(xs)) if end < 0 else int(np.argmax(xs))], np.int64)


def push_sample(scene, model, driven: np.ndarray, x0: float) -> dict:
    """The push test's record now (docs/lateral.md): the push force of the drive on the
    ``driven`` nodes along +x (minus their total force from links, contacts and loads, which the
    prescribed velocity cancels), the displacement of those nodes along x since ``x0`` [m], and
    the resistance of the ballast along -x (minus the sum of the x contact forces on the sleeper)
    split by the contact normal's largest component: base (z: bottom and top faces), crib
    (y: the long side faces), shoulder (x: the end faces)."""
    b = scene.bodies
    nb = model.node_body[driven]
    push = -float(b.fext[nb, 0].sum())
    disp = float(b.pos[nb, 0].mean()) - x0
    table = model.contact_table()
    parts = dict.fromkeys(PUSH_CLASSES, 0.0)
    counts = dict.fromkeys(PUSH_CLASSES, 0)
    if table["force"].size:
        axis = np.argmax(np.abs(table["normal"]), axis=1)  # 0 x, 1 y, 2 z
        for name, a in zip(PUSH_CLASSES, (2, 1, 0)):
            on = axis == a
            parts[name] = -float(table["force"][on, 0].sum())
            counts[name] = int(on.sum())
    node_pos = b.pos[model.node_body]
    return dict(
        push_force=push,
        push_displacement=disp,
        resistance=sum(parts.values()),
        **{f"resistance_{k}": v for k, v in parts.items()},
        **{f"contacts_{k}": v for k, v in counts.items()},
        sleeper_z=float(node_pos[:, 2].mean()),
    )
