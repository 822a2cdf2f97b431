"""Write time and size of one ParaView frame at thesis scale (docs/paraview.md, "Cost").

No stored run has ~30000 spheres, so the frame is synthetic: 10000 three-sphere clumps with the
thesis radii at random places in the thesis box, the contact counts of a compacted small-preset
bed scaled up (0.83 sphere-sphere and 0.15 sphere-wall contacts per sphere), random forces, the
thesis sleeper mesh with 70 contacts. Measured: storing the frame in a run (``write_frame``, what
``frames = true`` adds at each sampling instant) and exporting it (views + HDF5 + XDMF).

    python benchmarks/frame_export.py [--clumps 10000] [--repeats 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from sleeperstudy.config.models import Sleeper
from sleeperstudy.io.frame_views import frame_views
from sleeperstudy.io.frames import read_frame, write_frame
from sleeperstudy.io.xdmf import write_series
from sleeperstudy.sleeper.mesh import prism_mesh

PAIRS_PER_SPHERE, WALL_CONTACTS_PER_SPHERE, SLEEPER_CONTACTS = 0.83, 0.15, 70


def synthetic_frame(clumps: int, seed: int = 0) -> tuple[dict, dict]:
    """(frame arrays, static arrays) of the size described in the module docstring."""
    rng = np.random.default_rng(seed)
    ns = 3 * clumps
    s = Sleeper()
    mesh = prism_mesh(s.length, s.width, s.height, s.stations, s.node_radius)
    nn, nf = mesh.n_nodes, mesh.facets.shape[0]
    nb = clumps + nn
    quat = rng.normal(size=(nb, 4))
    n_pairs, n_wall = int(PAIRS_PER_SPHERE * ns), int(WALL_CONTACTS_PER_SPHERE * ns)
    i = rng.integers(0, ns - 1, n_pairs)
    node_body = np.arange(clumps, nb)
    body_pos = np.concatenate([rng.uniform((-1.75, -0.5, 0.0), (1.75, 0.5, 0.35), (clumps, 3)), mesh.nodes])
    frame = dict(
        sphere_pos=np.repeat(body_pos[:clumps], 3, axis=0) + rng.normal(scale=0.01, size=(ns, 3)),
        sphere_radius=np.tile(np.array([0.0196875, 0.0163125, 0.0140625]), clumps),
        sphere_body=np.repeat(np.arange(clumps, dtype=np.int32), 3),
        body_pos=body_pos,
        body_quat=quat / np.linalg.norm(quat, axis=1)[:, None],
        body_vel=rng.normal(scale=1e-3, size=(nb, 3)),
        body_omega=rng.normal(scale=1e-2, size=(nb, 3)),
        pair_spheres=np.stack([i, i + 1], axis=1).astype(np.int32),
        pair_force=rng.normal(scale=50.0, size=(n_pairs, 3)),
        pair_overlap=rng.uniform(0, 1e-4, n_pairs),
        wall_contact=np.stack([rng.integers(0, ns, n_wall), rng.integers(0, 5, n_wall)], axis=1).astype(np.int32),
        wall_contact_force=rng.normal(scale=50.0, size=(n_wall, 3)),
        wall_contact_overlap=rng.uniform(0, 1e-4, n_wall),
        wall_pos=rng.normal(size=(6, 3)),
        wall_normal=np.tile([0.0, 0.0, 1.0], (6, 1)),
        wall_u=np.tile([1.0, 0.0, 0.0], (6, 1)),
        wall_half=np.ones((6, 2)),
        wall_active=np.array([1, 1, 1, 1, 1, 0], np.int8),
        sleeper_contact_sphere=rng.integers(0, ns, SLEEPER_CONTACTS).astype(np.int32),
        sleeper_contact_point=rng.normal(size=(SLEEPER_CONTACTS, 3)),
        sleeper_contact_force=rng.normal(scale=500.0, size=(SLEEPER_CONTACTS, 3)),
        sleeper_contact_normal=np.tile([0.0, 0.0, 1.0], (SLEEPER_CONTACTS, 1)),
        sleeper_contact_overlap=rng.uniform(0, 1e-4, SLEEPER_CONTACTS),
        facet_pressure=rng.uniform(0, 1e5, nf),
    )
    static = dict(node_body=node_body, facets=mesh.facets.astype(np.int32), node_pos_placed=mesh.nodes.copy())
    return frame, static


def measure(clumps: int, repeats: int) -> dict:
    frame, static = synthetic_frame(clumps)
    store, export = [], []
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / "result.h5"
        for k in range(repeats):
            t = time.perf_counter()
            write_frame(result, k, 0.1 * k, f"frame {k}", frame)
            store.append(time.perf_counter() - t)
        stored_bytes = result.stat().st_size / repeats
        for k in range(repeats):
            out = Path(tmp) / f"export{k}.h5"
            t = time.perf_counter()
            arrays, when, label = read_frame(result, k)
            files = write_series(out, [(when, label, frame_views(arrays, static))])
            export.append(time.perf_counter() - t)
        exported_bytes = sum(p.stat().st_size for p in [out, *files.values()])
    return dict(
        spheres=int(frame["sphere_radius"].size),
        sphere_contacts=int(frame["pair_overlap"].size),
        wall_contacts=int(frame["wall_contact_overlap"].size),
        store_s=float(np.median(store)),
        store_mb=stored_bytes / 1e6,
        export_s=float(np.median(export)),
        export_mb=exported_bytes / 1e6,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clumps", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    r = measure(args.clumps, args.repeats)
    print(f"{r['spheres']} spheres, {r['sphere_contacts']} sphere-sphere and {r['wall_contacts']} sphere-wall contacts")
    print(f"stored in the run: {r['store_s'] * 1e3:.0f} ms, {r['store_mb']:.2f} MB per frame")
    print(f"exported (read + views + HDF5 + XDMF): {r['export_s'] * 1e3:.0f} ms, {r['export_mb']:.2f} MB per frame")
    if args.json:
        args.json.write_text(json.dumps(r, indent=2))


if __name__ == "__main__":
    main()
