"""Sleeper benchmarks (docs/benchmarks.md, section "Elastic sleeper").

1. cantilever (7.8 m, thesis cross-section) cost per step against node and link count,
   serial step loop (advance_sleeper_only), after compilation;
2. static linear solve and dynamic calibration wall times;
3. per-step cost of the sleeper resting on a dense bed relative to the bare bed (the lead's
   cached bench bed ``runs/bench_bed.h5`` when present, else a synthetic sphere layer).

Usage: ``python benchmarks/bench_sleeper.py [--bed runs/bench_bed.h5] [--json out.json]
[--figures docs/figures]``. Timings are medians of repeats; the machine's load is reported.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from pathlib import Path

import numpy as np

from sleeperstudy.dem._jit import set_threads
from sleeperstudy.scene import engine
from sleeperstudy.sleeper.calibrate import cantilever_mesh, dynamic_cantilever, static_cantilever
from sleeperstudy.sleeper.mesh import THESIS, prism_mesh, station_nodes
from sleeperstudy.sleeper.model import CLAMPED, add_sleeper, railhead_loads, run_coupled
from sleeperstudy.sleeper.standalone import run_sleeper_only, sleeper_only
from sleeperstudy.tools.bench_loaded import seat_level


def _median_time(fn, repeats=5):
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return float(np.median(out))


def bench_cantilever(stations_per_sleeper=(16, 31, 61), steps=4000) -> list[dict]:
    rows = []
    for s in stations_per_sleeper:
        mesh = cantilever_mesh(THESIS.model_copy(update={"stations": s}))
        blocked = np.zeros(mesh.n_nodes, np.int64)
        blocked[station_nodes(mesh)[0]] = CLAMPED
        so = sleeper_only(mesh, gravity=(0, 0, 0), blocked=blocked)
        so.cforce[station_nodes(mesh)[-1], 2] = -625.0
        run_sleeper_only(so, steps=50)  # compile / warm
        t = _median_time(lambda so=so: run_sleeper_only(so, steps=steps, chunk=steps)) / steps
        rows.append(
            dict(
                stations_per_2_6m=s,
                nodes=mesh.n_nodes,
                links=mesh.n_links,
                us_per_step=t * 1e6,
                ns_per_link_step=t * 1e9 / mesh.n_links,
                dt=float(so.params[0]),
            )
        )
    mesh = prism_mesh()
    so = sleeper_only(mesh)
    run_sleeper_only(so, steps=50)
    t = _median_time(lambda: run_sleeper_only(so, steps=steps, chunk=steps)) / steps
    rows.append(
        dict(
            stations_per_2_6m=31,
            nodes=124,
            links=366,
            us_per_step=t * 1e6,
            ns_per_link_step=t * 1e9 / 366,
            dt=float(so.params[0]),
            note="thesis sleeper, free",
        )
    )
    return rows


def _synthetic_bed():
    from sleeperstudy.scene.assemble import box_walls, make_bodies, make_spheres, make_walls

    r = 0.016
    xs = np.arange(-1.7 + r, 1.7, 2 * r)
    ys = np.arange(-0.48 + r, 0.48, 2 * r)
    zs = np.arange(r, 0.30, 2 * r)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    c = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    n = len(c)
    b = make_bodies(c, np.full(n, 0.0456), np.full((n, 3), 4.7e-6), first_sphere=np.arange(n + 1))
    s = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, r), np.zeros(n, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    walls = make_walls(box_walls(3.5, 1.0, 0.6, mat=1), n)
    return engine.new_scene(b, s, walls, mats, engine.make_params())


def _stage_times(scene, model, n=400) -> dict:
    """Wall time of the sleeper's own per-step stages on a resting state (not the bed's)."""
    from sleeperstudy.dem.advance_sleeper import sleeper_internal
    from sleeperstudy.dem.contact.sleeper_twins import sleeper_contacts
    from sleeperstudy.dem.links_batched import link_constants

    b, sp, sc = copy.deepcopy(scene.bodies), copy.deepcopy(scene.spheres), copy.deepcopy(model.contacts)
    out = {}
    for threads in (1, 2):
        set_threads(threads)
        sleeper_contacts(b, sp, scene.mats, scene.params, scene.laws, sc)
        t = _median_time(
            lambda: [sleeper_contacts(b, sp, scene.mats, scene.params, scene.laws, sc) for _ in range(n)], 3
        )
        out[f"contacts_{threads}_threads"] = t / n * 1e6
    set_threads(1)
    cst = link_constants(model.links)
    sleeper_internal(b, model.links, model.loads, 0.0, sc.cforce, sc.ctorque, cst)
    t = _median_time(
        lambda: [sleeper_internal(b, model.links, model.loads, 0.0, sc.cforce, sc.ctorque, cst) for _ in range(n)], 3
    )
    out["links_and_nodes"] = t / n * 1e6
    set_threads(None)
    return out


def bench_bed(bed_path=None, steps=200, threads=(1, 2), settle=0.012) -> dict:
    if bed_path and Path(bed_path).exists():
        from sleeperstudy.io.checkpoint import load_checkpoint

        base, _ = load_checkpoint(bed_path)
        source = str(bed_path)
    else:
        base = _synthetic_bed()
        source = "synthetic cubic sphere layer (no bed checkpoint found)"
    mesh = prism_mesh()
    level = seat_level(base, mesh)
    engine.run(base, steps=20)
    with_sleeper = copy.deepcopy(base)
    model = add_sleeper(with_sleeper, mesh, offset=(0.0, 0.0, level + 0.006 + 0.08 + 2e-4))
    t0 = with_sleeper.time
    railhead_loads(model, -0.75, 0.75, [1, 0.0, 5000.0, t0, t0 + 0.5 * settle])
    run_coupled(with_sleeper, model, duration=settle, chunk=1000)  # settle onto the bed under 2 x 5 kN
    lim = int(with_sleeper.dt_info[3])
    res = dict(
        source=source,
        spheres=int(base.spheres.radius.size),
        contacts_sleeper=model.contact_count,
        candidates=int(model.contacts.n_cand[0]),
        force_balance=float(model.contacts.cforce[:, 2].sum()),
        dt_bed=float(base.params[0]),
        dt_with_sleeper=float(with_sleeper.params[0]),
        dt_limited_by="sleeper node" if lim in set(model.node_body.tolist()) else "ballast body",
        runs=[],
    )
    res["sleeper_stages_us_per_step"] = _stage_times(with_sleeper, model)
    for n in threads:
        set_threads(n)
        a = copy.deepcopy(base)
        b = copy.deepcopy(with_sleeper)
        mb = copy.deepcopy(model)
        engine.run(a, steps=20)
        run_coupled(b, mb, steps=20)
        ta = _median_time(lambda a=a: engine.run(a, steps=steps, chunk=steps), 2) / steps
        tb = _median_time(lambda b=b, mb=mb: run_coupled(b, mb, steps=steps, chunk=steps), 2) / steps
        res["runs"].append(
            dict(
                threads=n,
                bare_us_per_step=ta * 1e6,
                sleeper_us_per_step=tb * 1e6,
                ratio=tb / ta,
                contacts=mb.contact_count,
            )
        )
    set_threads(None)
    return res


def figures(out: Path, static, dyn, cant_rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    x = np.array(static.x)
    ax[0].plot(x, np.array(static.w_EB) * 1e3, "k-", label="Euler-Bernoulli")
    ax[0].plot(x, np.array(static.w) * 1e3, "o", ms=3, label="static solve")
    if dyn is not None:
        ax[0].plot(dyn.x, np.array(dyn.w) * 1e3, "x", ms=3, label="dynamic run")
    ax[0].set_xlabel("x from clamp [m]")
    ax[0].set_ylabel("deflection [mm]")
    ax[0].legend()
    ax[0].set_title("7.8 m cantilever, 2500 N, E_node 424 GPa")
    err = (np.array(static.w) - np.array(static.w_EB)) / static.tip_EB * 100
    ax[1].plot(x, err, "o-", ms=3, label="static")
    if dyn is not None:
        ax[1].plot(dyn.x, (np.array(dyn.w) - np.array(dyn.w_EB)) / dyn.tip_EB * 100, "x-", ms=3, label="dynamic")
    ax[1].set_xlabel("x from clamp [m]")
    ax[1].set_ylabel("(w - w_EB) / tip_EB [%]")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / "sleeper_cantilever_profile.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    rows = [r for r in cant_rows if "note" not in r]
    ax.plot([r["links"] for r in rows], [r["us_per_step"] for r in rows], "o-", label="sleeperstudy, 1 core")
    ax.axhline(296.0, color="r", ls="--", label="Yade, 1086 links (296 us)")
    ax.set_xlabel("links")
    ax.set_ylabel("us per step")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "sleeper_cantilever_cost.png", dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bed", default="runs/bench_bed.h5")
    ap.add_argument("--json", default=None)
    ap.add_argument("--figures", default=None)
    ap.add_argument("--skip-bed", action="store_true")
    ap.add_argument("--skip-cantilever", action="store_true")
    args = ap.parse_args()
    res = dict(machine=f"{os.cpu_count()} cores", load_average_start=os.getloadavg())
    st = dyn = None
    if not args.skip_cantilever:
        set_threads(1)
        res["cantilever"] = bench_cantilever()
        st = static_cantilever(424e9)
        res["static_solve_s"] = _median_time(lambda: static_cantilever(424e9), 3)
        dyn = dynamic_cantilever(424e9)
        res["dynamic_calibration"] = dict(
            wall_s=dyn.wall_time,
            steps=dyn.steps,
            tip=dyn.tip,
            tip_error=dyn.tip_error,
            us_per_step=dyn.wall_time / dyn.steps * 1e6,
        )
        set_threads(None)
    if not args.skip_bed:
        res["bed"] = bench_bed(args.bed)
    res["load_average_end"] = os.getloadavg()
    text = json.dumps(res, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)
    if args.figures and st is not None:
        figures(Path(args.figures), st, dyn, res["cantilever"])


if __name__ == "__main__":
    main()
