"""Stiff and extreme cases (issue 7) on the tiny box of ``phase_configs.tiny_config``.

Each case runs the real phase code and asserts what proves it stable: a finite state, no
instability stop, the automatic time step responding as docs/model.md sec. 6 says, bounded
energies, and the figure the case is about. The time step (docs/dem.md "Time step") is

    dt = safety sqrt(2) min_b min(sqrt(m_b / K_t,b), sqrt(I_min,b / K_r,b)),

K summing every contact's kn and the beam links' Gershgorin row sums (sleeper.stiffness.link_kext)
on body b; ``scene.dt_info`` holds (safety, fixed dt, sqrt(2) min sqrt(m/K), limiting body).
The small-preset figures of the same cases are in docs/stability.md (studies/stability.toml).
"""

import hashlib
import json
import math
import re
import warnings

import numpy as np
import pytest
from phase_configs import tiny_config
from typer.testing import CliRunner

from sleeperstudy.cli.app import app
from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.config.models import RunConfig, preset
from sleeperstudy.io import schema as S
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import read_results
from sleeperstudy.io.timeseries import read_group
from sleeperstudy.protocols.bed import build_rainfall, prepare_bed, stages_for
from sleeperstudy.protocols.job import RESUME_FILE, Job
from sleeperstudy.protocols.placement import place_over_bed
from sleeperstudy.protocols.upstream import load_upstream, sleeper_mesh
from sleeperstudy.scene.edit import set_material, spatial_sort
from sleeperstudy.scene.engine import InstabilityError, StabilityWarning, refresh_dt
from sleeperstudy.sleeper.measure import sleeper_kinetic
from sleeperstudy.sleeper.model import add_sleeper, rebuild_coupled, run_coupled
from sleeperstudy.sleeper.persist import model_from_extra

# the one-line instability report of scene.engine._instability_message
MESSAGE = re.compile(
    r"unstable run at step (\d+), t = ([0-9.e+-]+) s, dt = ([0-9.e+-]+) s: .+ \(stable limit ([0-9.e+-]+) s, "
    r"safety ([0-9.]+)"
)


def config(**dotted) -> RunConfig:
    """tiny_config(1) with dotted-path overrides given as keyword names with ``__`` for dots."""
    d = tiny_config(1).model_dump()
    for path, value in dotted.items():
        node = d
        *head, last = path.split("__")
        for h in head:
            node = node[h]
        node[last] = value
    return RunConfig.model_validate(d)


def overlap_ratios(scene, model=None) -> float:
    """Largest overlap / smaller radius over the ballast pairs and, with a sleeper, overlap /
    sphere radius over its contacts (the ratio check_step compares with max_overlap)."""
    sp, p = scene.spheres, scene.pairs
    n = int(p.start[-1])
    owner = np.repeat(np.arange(sp.radius.size), np.diff(p.start))
    worst = float((p.overlap[:n] / np.minimum(sp.radius[owner], sp.radius[p.j[:n]])).max(initial=0.0))
    if model is not None and model.contacts is not None:
        sc = model.contacts
        ne = int(sc.n_eval[0])
        if ne:
            worst = max(worst, float((sc.c_overlap[:ne].max(axis=1) / sp.radius[sc.c_sphere[:ne]]).max()))
    return worst


def finite(scene) -> bool:
    b = scene.bodies
    return bool(np.isfinite(b.pos).all() and np.isfinite(b.vel).all() and np.isfinite(b.angmom).all())


def final_state(run_dir):
    scene, meta = load_checkpoint(run_dir / S.CHECKPOINT_FILE)
    extra = meta["extra"]
    return scene, (model_from_extra(extra) if "sleeper_model" in extra else None)


def insert_sleeper(bed_dir, cfg):
    """The placement phase's insert stage on a finished bed; lists and dt rebuilt."""
    scene, _ = load_upstream(bed_dir, "placement")
    spatial_sort(scene)
    offset, top = place_over_bed(scene, cfg)
    s = cfg.sleeper
    model = add_sleeper(
        scene, sleeper_mesh(cfg), rho=s.internal.rho, E=s.internal.E, nu=s.internal.nu, E_ext=s.external.E,
        nu_ext=s.external.nu, mu_ext=s.external.mu, contact_radius=s.contact_radius, offset=offset,
    )  # fmt: skip
    rebuild_coupled(scene, model)
    return scene, model, top


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return tmp_path_factory.mktemp("stability")


@pytest.fixture(scope="module")
def base(store):
    """The tiny box test at its defaults (links 424 GPa, 6 mm nodes, 8 kN): bed, placement, load."""
    out = {}
    for phase in ("bed", "placement", "load"):
        summary, key = run_phase(phase, tiny_config(1), store, quiet=True)
        out[phase] = (summary, store / key)
    return out


def _node_limited(scene, model) -> bool:
    return int(scene.dt_info[3]) in set(model.node_body.tolist())


# --------------------------------------------------------------------------- sleeper links


def test_links_10x_stiffer_shorten_the_step_by_sqrt10(base):
    """Before the sleeper touches the bed its nodes feel only the links, K_b = kext ~ E
    (kn = E A / L, ks = 12 E I / L^3, kr = E I / L, ktw = G J / L, all linear in E), so the
    limiting step is sqrt(2) min sqrt(m / K) ~ E^-1/2: 10x stiffer links give exactly
    1/sqrt(10) (round-off), and a node (not a clump) limits it at 424 GPa already."""
    bed_dir = base["bed"][1]
    crit = {}
    for E in (424e9, 4240e9):
        scene, model, _ = insert_sleeper(bed_dir, config(sleeper__internal__E=E))
        assert _node_limited(scene, model), f"E = {E:.3g} Pa: body {int(scene.dt_info[3])} limits, not a node"
        crit[E] = scene.dt_info[2]
    assert crit[424e9] / crit[4240e9] == pytest.approx(math.sqrt(10.0), rel=1e-9)


def test_links_at_4240_gpa_place_the_sleeper_stably(store, base):
    # held 0.15 s at F_min, not the tiny preset's 0.05 s: after 0.05 s the sleeper still rings
    # on its few contacts and the balance at that instant was -2 %, -7.9 % and -13.9 % on three
    # trajectories of the same physics (Intel and AMD before scene.portable, and after it);
    # after 0.15 s it is -0.43 % (0.30 s: -0.71 %), so it can be asked to close
    cfg = config(sleeper__internal__E=4240e9, placement__hold_time=0.15)
    summary, key = run_phase("placement", cfg, store, quiet=True)
    scene, model = final_state(store / key)
    base_summary, base_dir = base["placement"]
    base_scene, _ = final_state(base_dir)
    assert finite(scene)
    assert _node_limited(scene, model)
    # in contact the sleeper-ballast kn (5 GPa, unchanged) adds to the links' kext, so the
    # ratio is sqrt(10) only to within what the contacts add on the limiting node (< 2 %)
    assert base_scene.dt_info[2] / scene.dt_info[2] == pytest.approx(math.sqrt(10.0), rel=0.02)
    assert summary["health"]["peak_overlap_ratio"] < cfg.numerics.max_overlap
    # no vibration left: the rms node speed sqrt(2 KE / M) is the slow creep under F_min
    # after the hold (1.3 cm/s with 424 GPa links after 0.05 s), bounded here by 3 cm/s
    mass = float(scene.bodies.mass[model.node_body].sum())
    assert math.sqrt(2 * sleeper_kinetic(scene, model) / mass) < 0.03
    assert abs(summary["force_balance_offset"]) < 0.02  # the contacts carry F_min and the weight
    assert summary["contacts_at_fmin"] > 0


# --------------------------------------------------------------------------- steel walls


def test_steel_walls_step_follows_the_harmonic_contact_stiffness(base):
    """Same bed state, ballast 3 -> 30 GPa against 200 GPa steel walls: ballast-ballast
    kn = E R grows 10x, ballast-wall kn = 2 E E_s R / (E + E_s) grows 10 (E_s + 3) / (E_s + 30)
    = 8.83x (Yade FrictPhys; dem.contact.law.stiffness), so the step must fall by a factor
    between 1/sqrt(10) and 1/sqrt(8.83), whichever contacts the limiting body has."""
    scene, _ = final_state(base["bed"][1])
    assert scene.mats[0, 0] == 3e9 and scene.mats[1, 0] == 200e9
    refresh_dt(scene)  # the checkpoint's dt_info is from the last rebuild, not this state
    before = scene.dt_info[2]
    set_material(scene, 0, E=30e9)
    e_s = scene.mats[1, 0]
    wall_gain = 10.0 * (e_s + 3e9) / (e_s + 30e9)
    ratio = scene.dt_info[2] / before
    assert 1.0 / math.sqrt(10.0) * (1 - 1e-9) <= ratio <= 1.0 / math.sqrt(wall_gain) * (1 + 1e-9)


def test_bed_of_30_gpa_ballast_in_steel_walls_settles(store, base):
    cfg = config(ballast__E=30e9, box__material__E=200e9)
    summary, key = run_phase("bed", cfg, store, quiet=True)
    scene, _ = final_state(store / key)
    assert finite(scene)
    assert summary["clumps"] > 0 and 0.3 < summary["porosity"] < 0.75
    assert overlap_ratios(scene) < 0.01
    # energies bounded: the kinetic energy left after the final relaxation is below 2e-3 of
    # the bed's potential energy scale M g H (measured 4e-4: a stone or two still rolling;
    # an instability grows it by orders of magnitude), and the energy balance closes
    b = scene.bodies
    ke = 0.5 * float((b.mass * (b.vel**2).sum(axis=1)).sum())
    assert ke < 2e-3 * float(b.mass.sum()) * cfg.gravity * summary["height"]
    health = summary["health"]
    assert abs(health["energy"]["relative_error"]) < 0.01
    assert health["peak_overlap_ratio"] < 0.1  # 333 kPa plate stress on 30 GPa stones
    # automatic step, limited by a clump, about 1/sqrt(10) of the 3 GPa bed's (same
    # protocol, other contacts: the harmonic window above, widened by 15 % for the
    # different final configuration)
    base_scene, _ = final_state(base["bed"][1])
    refresh_dt(scene)
    refresh_dt(base_scene)
    assert scene.dt_info[1] == 0.0 and scene.params[0] == pytest.approx(0.7 * scene.dt_info[2])
    assert 0 <= int(scene.dt_info[3]) < scene.bodies.mass.size
    assert 0.85 / math.sqrt(10.0) < scene.dt_info[2] / base_scene.dt_info[2] < 1.15 / math.sqrt(10.0)


# --------------------------------------------------------------------------- high loads


@pytest.fixture(scope="module")
def high_loads(store, base):
    out = {}
    for fmax in (100e3, 200e3):
        summary, key = run_phase("load", tiny_config(1, fmax=fmax), store, quiet=True)
        out[fmax] = (summary, store / key)
    return out


@pytest.mark.parametrize("fmax", [100e3, 200e3])
def test_high_peak_loads_settle_finitely_within_max_overlap(high_loads, base, fmax):
    """F_max 100 and 200 kN per railhead (12.5x and 25x the tiny box's 8 kN) on the tiny
    sleeper. The linear contact law's kn does not depend on the force, so the links still
    limit the step and it stays the placed sleeper's (contacts add < 2 %)."""
    summary, run_dir = high_loads[fmax]
    scene, model = final_state(run_dir)
    r = read_results(run_dir)
    cfg = tiny_config(1, fmax=fmax)
    assert finite(scene)
    settle = 0.5 * (r["settlement_left"] + r["settlement_right"])
    assert np.isfinite(settle).all()
    # a real, finite settlement: more than at 8 kN, less than the bed is deep
    base_r = read_results(base["load"][1])
    assert 0.0 < settle[-1] < cfg.rainfall.target_height
    assert settle[-1] > 0.5 * (base_r["settlement_left"][-1] + base_r["settlement_right"][-1])
    assert summary["health"]["peak_overlap_ratio"] < cfg.numerics.max_overlap
    # force balance at every peak within 2 % (as tests/regression/test_load_phase.py)
    peak = r["sample_is_max"] == 1
    off = (r["force_contacts"][peak] - r["force_applied"][peak]) / r["force_applied"][peak]
    assert np.all(np.abs(off) < 0.02), off
    assert r["sample_contacts"][peak].min() > r["sample_contacts"][~peak].min()
    # energies bounded: the sleeper ends (at F_min) with < 1 % of its largest kinetic energy
    assert r["sleeper_kinetic"][-1] < 0.01 * r["sleeper_kinetic"].max()
    placed, _ = final_state(base["placement"][1])
    assert _node_limited(scene, model)
    assert scene.dt_info[2] == pytest.approx(placed.dt_info[2], rel=0.02)


# --------------------------------------------------------------------------- 0.1 m drop


def test_sleeper_dropped_from_0_1_m_is_stopped_by_the_bed_and_settles(base):
    """Free fall under local damping lambda: a_z = -(1 - lambda) g (the damping opposes the
    acceleration while a and v agree in sign, docs/dem.md), so after falling the gap the
    sleeper meets the bed at v >= sqrt(2 (1 - lambda) g gap) = 1.25 m/s (not 1.40). The bed
    must stop it within a few milliseconds (contact forces, not numerical blow-up), then it
    comes to rest lying on the bed, the step unchanged (the fall adds no stiffness; on the
    tiny box the links limit it)."""
    cfg = config(placement__gap=0.1)
    scene, model, top = insert_sleeper(base["bed"][1], cfg)
    nodes = model.node_body
    rec = []

    def hook(sc, m):
        b = sc.bodies
        rec.append((sc.time, b.vel[nodes, 2].mean(), sleeper_kinetic(sc, m), m.contact_count, sc.dt_info[2],
                    int(sc.dt_info[3]) in set(nodes.tolist()), overlap_ratios(sc, m), finite(sc)))  # fmt: skip

    run_coupled(scene, model, duration=0.3, chunk=50, on_chunk=hook)
    t, vz, ke, contacts, crit, node_limited, worst, ok = (np.array(c) for c in zip(*rec))
    assert ok.all() and node_limited.all()
    first = int(np.argmax(contacts > 0))
    assert first > 2, "the sleeper started in contact"
    lam, g = cfg.numerics.damping, cfg.gravity
    # the free fall: v linear in t with slope (1 - lambda) g (exact for this integrator up
    # to round-off; 0.1 % allows for the mean over nodes), and no contact before the gap
    slope = np.polyfit(t[:first], vz[:first], 1)[0]
    assert -slope == pytest.approx((1 - lam) * g, rel=1e-3)
    v_impact = -vz[:first].min()
    assert v_impact > 0.99 * math.sqrt(2 * (1 - lam) * g * cfg.placement.gap)
    # stopped by the bed: within 10 ms of the first contact the sleeper moves down at less
    # than 5 % of the impact speed (the tiny box even bounces: the mean velocity turns upward)
    soon = (t >= t[first]) & (t <= t[first] + 0.01)
    assert vz[soon].max() > -0.05 * v_impact
    ke_impact = 0.5 * float(scene.bodies.mass[nodes].sum()) * v_impact**2
    assert ke[-1] < 1e-4 * ke_impact
    assert worst.max() < cfg.numerics.max_overlap
    assert crit.max() / crit.min() < 1.02
    # resting on the bed: its bottom surface within one stone radius of the highest stone
    bottom = scene.bodies.pos[nodes, 2].min() - model.mesh.radius
    r_stone = float(scene.spheres.radius.max())
    assert abs(bottom - top) < r_stone, (bottom, top)


# --------------------------------------------------------------------------- frictionless rain


def _surface(scene, L, W, cell=0.05):
    """Mean and standard deviation of the highest sphere top per 5 cm column."""
    sp = scene.spheres
    top = sp.pos[:, 2] + sp.radius
    ix = np.clip(((sp.pos[:, 0] + L / 2) // cell).astype(int), 0, int(math.ceil(L / cell)) - 1)
    iy = np.clip(((sp.pos[:, 1] + W / 2) // cell).astype(int), 0, int(math.ceil(W / cell)) - 1)
    h = np.full((int(math.ceil(L / cell)), int(math.ceil(W / cell))), -np.inf)
    np.maximum.at(h, (ix, iy), top)
    h = h[np.isfinite(h)]
    return float(h.mean()), float(h.std())


def test_near_zero_friction_rainfall_settles_lower_and_flatter(tmp_path):
    """Rainfall + settling at mu = 1e-4 against mu = 0.45 (the ballast's): friction does not
    enter the step (K sums kn only), so both run on the automatic step; frictionless stones
    slide into a denser, lower and flatter heap, and take longer to come to rest."""
    out = {}
    for mu in (1e-4, 0.45):
        cfg = config(rainfall__mu=mu)
        job = Job(tmp_path / f"mu{mu}", "bed", cfg.model_dump_json())
        job.run_stages(stages_for(cfg)[:2])  # rainfall, settle
        sc = job.scene
        assert finite(sc)
        assert sc.dt_info[1] == 0.0 and sc.params[0] == pytest.approx(0.7 * sc.dt_info[2])
        series = read_group(job.result, S.SERIES)
        # no energy created: the kinetic energy never exceeds the potential energy m g z the
        # clumps had above the floor when rained (the rainfall stage is deterministic in the seed)
        cloud = build_rainfall(cfg, np.random.default_rng(cfg.seed)).bodies
        pe0 = float((cloud.mass * cloud.pos[:, 2]).sum()) * cfg.gravity
        assert np.isfinite(series["kinetic_energy"]).all()
        assert series["kinetic_energy"].max() < pe0
        assert overlap_ratios(sc) < cfg.numerics.max_overlap
        out[mu] = (*_surface(sc, cfg.box.length, cfg.box.width), job.stage_sim["settle"])
    (h_low, s_low, t_low), (h_high, s_high, t_high) = out[1e-4], out[0.45]
    assert h_low < h_high, out
    assert s_low < s_high, out
    assert t_low > t_high, out


# --------------------------------------------------------------------------- 1 mm nodes


def test_one_mm_node_radius_keeps_the_step_and_transmits_the_load(store, base):
    """Node mass m = rho pi R^2 L / 2 and axial kn = E pi R^2 / L both scale with R^2, so the
    axial term kn / m = 2 E / (rho L^2) that limits the step does not depend on R; the shear
    and bending terms (ks, coupling ~ R^4 / R^2) only shrink, so at 1 mm the step is the same
    or slightly longer. The 36x lighter, 1296x less bending-stiff sleeper still carries the
    load: force balance at every peak within 2 %."""
    small = config(sleeper__node_radius=0.001)
    s6, m6, _ = insert_sleeper(base["bed"][1], tiny_config(1))
    s1, m1, _ = insert_sleeper(base["bed"][1], small)
    assert _node_limited(s1, m1) and _node_limited(s6, m6)
    assert 1.0 - 1e-9 <= s1.dt_info[2] / s6.dt_info[2] < 1.1
    mass6 = float(s6.bodies.mass[m6.node_body].sum())
    mass1 = float(s1.bodies.mass[m1.node_body].sum())
    assert mass1 / mass6 == pytest.approx((1.0 / 6.0) ** 2, rel=1e-12)

    summary, key = run_phase("load", small, store, quiet=True)
    scene, model = final_state(store / key)
    r = read_results(store / key)
    assert finite(scene)
    assert summary["health"]["peak_overlap_ratio"] < small.numerics.max_overlap
    peak = r["sample_is_max"] == 1
    off = (r["force_contacts"][peak] - r["force_applied"][peak]) / r["force_applied"][peak]
    assert np.all(np.abs(off) < 0.02), off
    assert r["sample_contacts"][peak].min() > 0
    assert np.isfinite(r["settlement_left"]).all() and np.isfinite(r["settlement_right"]).all()


# --------------------------------------------------------------------------- forced dt


def _tiny_sets() -> list[str]:
    """--set FIELD=VALUE arguments that turn the small preset into tiny_config(1)."""
    out = []

    def walk(a, b, path):
        for k, v in b.items():
            if isinstance(v, dict):
                walk(a[k], v, path + [k])
            elif a[k] != v:
                out.extend(["--set", f"{'.'.join(path + [k])}={json.dumps(v)}"])

    walk(preset("small").model_dump(), tiny_config(1).model_dump(), [])
    return out


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_forced_unstable_step_stops_the_cli_with_one_line_and_keeps_the_checkpoint(tmp_path):
    """numerics.dt_fixed = 1e-3 s, ~9x the stable limit of the rained cloud: warned before the
    first step, stopped at the first stiff contact (well within 1000 steps) with one line
    naming step, time, dt, the stable limit and the safety factor; exit status non-zero, no
    traceback; the run folder keeps its last good checkpoint (resume.h5 after the rainfall
    stage), loadable and finite, and a second attempt stops the same way without touching it."""
    args = ["prepare-bed", "--preset", "small", "--seed", "1", "--store", str(tmp_path), *_tiny_sets()]
    args += ["--set", "numerics.dt_fixed=1e-3"]
    runner = CliRunner()
    with pytest.warns(StabilityWarning, match=r"numerics.dt_fixed = 0.001 s exceeds the estimated stable limit"):
        res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, res.output
    line = errors[0]
    m = MESSAGE.search(line)
    assert m, line
    step, t, dt, limit, safety = int(m[1]), float(m[2]), float(m[3]), float(m[4]), float(m[5])
    assert 0 < step < 1000
    assert dt == 1e-3 and t == pytest.approx(step * dt)
    assert limit < dt and safety == 0.7
    assert "numerics.dt_fixed = 0.001 s is" in line and "lower numerics.dt_fixed" in line

    (run_dir,) = tmp_path.glob("bed-*")
    status = json.loads((run_dir / "status.json").read_text())
    assert status["state"] == "failed" and status["error"] == line.removeprefix("error: ")
    assert not (run_dir / S.CHECKPOINT_FILE).exists()  # the phase never claimed a result
    resume = run_dir / RESUME_FILE
    scene, meta = load_checkpoint(resume)
    assert meta["phase"] == "bed" and json.loads(meta["stage"])["stage"] == 1  # after rainfall
    assert int(scene.step[0]) < step and finite(scene)
    series = read_group(run_dir / S.RESULT_FILE, S.SERIES)
    assert all(np.isfinite(v).all() for v in series.values())
    assert series["time"].max() <= scene.time  # nothing recorded past the checkpoint

    digest = _sha(resume)
    with pytest.warns(StabilityWarning):
        again = runner.invoke(app, args)
    assert again.exit_code == 2
    assert [x for x in again.output.splitlines() if x.startswith("error:")] == [line]
    assert _sha(resume) == digest


def test_instability_that_appears_later_is_stopped_and_the_last_good_checkpoint_resumes(tmp_path):
    """numerics.dt_fixed = 8e-5 s is within the limit of the soft rainfall (0.3 GPa) but ~2x
    the limit of the 3 GPa bed under the compaction plate: the run steps thousands of good
    steps, the warning comes when the limit falls below the fixed step, and the run stops
    later, at the runtime check. With a checkpoint at every chunk boundary the saved state
    is the last one that passed the checks (finite, overlaps below max_overlap, speeds below
    v_limit), earlier than the failing step, and resuming from it reproduces the same stop:
    nothing after it reached the disk."""
    cfg = config(numerics__dt_fixed=8e-5)
    with pytest.warns(StabilityWarning) as warned, pytest.raises(InstabilityError) as err:
        prepare_bed(cfg, tmp_path, checkpoint_every=0.0)
    first = re.search(r"at step (\d+)", str(warned[0].message))
    assert int(first[1]) > 0, "the fixed step was above the limit from the start"
    m = MESSAGE.search(str(err.value))
    assert m, str(err.value)
    step = int(m[1])
    assert step > int(first[1])

    scene, meta = load_checkpoint(tmp_path / RESUME_FILE)
    saved_step = int(scene.step[0])
    assert 0 < saved_step < step
    assert json.loads(meta["stage"])["stage"] >= 3  # after the material update at least
    assert finite(scene)
    assert np.sqrt((scene.bodies.vel**2).sum(axis=1)).max() < cfg.numerics.v_limit
    assert overlap_ratios(scene) < cfg.numerics.max_overlap
    series = read_group(tmp_path / S.RESULT_FILE, S.SERIES)
    assert all(np.isfinite(v).all() for v in series.values())
    assert series["time"].max() <= scene.time + 1e-12

    # the resumed run (a new scene) need not warn again: it warns only if a rebuild between the
    # saved state and the failure finds the limit below the fixed step (one trajectory had none)
    with warnings.catch_warnings(), pytest.raises(InstabilityError) as again:
        warnings.simplefilter("ignore", StabilityWarning)
        prepare_bed(cfg, tmp_path, checkpoint_every=0.0)
    assert str(again.value) == str(err.value)
