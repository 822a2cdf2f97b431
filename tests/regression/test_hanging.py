"""Turnout bearer and hanging sleeper (issue 18 item 3, docs/hanging.md): the configuration
(bounds, one-line errors, run ids), the void dug at the end of bed preparation, any number of
rail seats, and the gap under the sleeper on the tiny box."""

import copy

import numpy as np
import pytest
from phase_configs import tiny_config
from preset_ids import PRESET_IDS
from pydantic import ValidationError

from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.config.field_errors import format_validation_error
from sleeperstudy.config.models import RunConfig, preset, seat_factors, seat_x
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import read_results
from sleeperstudy.protocols.bed import in_void, stages_for, void_floor
from sleeperstudy.scene.assemble import make_bodies, make_spheres, make_walls
from sleeperstudy.scene.engine import make_params, new_scene
from sleeperstudy.sleeper.mesh import prism_mesh
from sleeperstudy.sleeper.model import add_sleeper, railhead_loads, seat_loads
from sleeperstudy.study.graph import run_id

VOID = {"x_min": 0.2, "x_max": 0.5, "depth": 0.06, "relax": 0.02}  # under the right end of the tiny sleeper
SEATS = (-0.25, 0.0, 0.25)


def _with(cfg: RunConfig, **paths) -> RunConfig:
    """``cfg`` with dotted fields (``a__b``) set, validated."""
    d = copy.deepcopy(cfg.model_dump())
    for path, value in paths.items():
        node = d
        *head, last = path.split("__")
        for part in head:
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
        node[last] = value
    return RunConfig.model_validate(d)


def _error(cfg, **paths) -> str:
    with pytest.raises(ValidationError) as err:
        _with(cfg, **paths)
    return format_validation_error(err.value)


def test_defaults_keep_every_preset_id_and_the_two_railheads():
    # the presets keep their ids (tests/preset_ids.py)
    for name, ids in PRESET_IDS.items():
        assert tuple(run_id(preset(name), ph) for ph in ("bed", "placement", "load")) == ids
    assert seat_x(preset("thesis")) == (-0.75, 0.75) and seat_factors(preset("thesis")) == (1.0, 1.0)


def test_each_option_enters_only_the_ids_of_the_phases_it_changes():
    base = preset("small")
    void = _with(base, compaction__void={"x_min": 0.5, "x_max": 1.3, "depth": 0.1})
    assert run_id(void, "bed") != run_id(base, "bed")
    seats = _with(base, placement__rail_seats=[-0.75, 0.0, 0.75])
    assert run_id(seats, "bed") == run_id(base, "bed") and run_id(seats, "placement") != run_id(base, "placement")
    gap = _with(base, loading__gap_range=[0.5, 1.3])
    assert run_id(gap, "placement") == run_id(base, "placement") and run_id(gap, "load") != run_id(base, "load")
    bearer = _with(base, sleeper__length=4.5, box__end_clearance=0.45)
    assert bearer.box.length == pytest.approx(5.4)  # the box grows with the sleeper
    assert run_id(bearer, "bed") != run_id(base, "bed")
    # the thesis box is its sleeper plus 0.45 m at each end: asking for that keeps the box
    assert _with(base, box__end_clearance=0.45).box.length == 3.5
    # a grown box is rounded to the picometre, so a void may reach its end wall
    small = _with(base, sleeper__length=1.4, box__end_clearance=0.1)
    assert small.box.length == 1.6  # not 1.4 + 2 x 0.1 = 1.5999999999999999
    assert _with(small, compaction__void={"x_min": 0.35, "x_max": 0.8, "depth": 0.06}).compaction.void.x_max == 0.8


def test_bad_values_are_one_line_naming_the_field_the_value_and_what_is_allowed():
    base = preset("small")
    msg = _error(base, placement__rail_seats=[-1.0, 0.0, 2.0])
    assert msg == ("placement.rail_seats[2]: 2.0 m -- off the sleeper; allowed: > -1.3 and < 1.3 m "
                   "(sleeper.length 2.6 m, centre at 0)")  # fmt: skip
    assert "not above the seat before it" in _error(base, placement__rail_seats=[0.5, 0.0])
    msg = _error(base, placement__rail_seats=[-0.75, 0.0, 0.75], loading__seat_factors=[1.0, 1.0])
    assert msg == "loading.seat_factors: 2 values -- one per rail seat; allowed: 3 (placement.rail_seats)"
    msg = _error(base, compaction__void={"x_min": 0.5, "x_max": 2.0, "depth": 0.1})
    assert msg.startswith("compaction.void.x_max: 2.0 m -- outside the box; allowed: >= -1.75 and <= 1.75 m")
    assert "must be above compaction.void.x_min" in _error(base, compaction__void={"x_min": 0.5, "x_max": 0.2,
                                                                                   "depth": 0.1})  # fmt: skip
    msg = _error(base, compaction__void={"x_min": 0.5, "x_max": 1.2, "depth": -0.1})
    assert msg == "compaction.void.depth: -0.1 m -- too small; allowed: > 0 and <= 10 m"
    assert _error(base, box__end_clearance=11) == "box.end_clearance: 11 m -- too large; allowed: > 0 and <= 10 m"
    assert _error(base, loading__gap_range=[0.5, 0.4]) == "loading.gap_range: (0.5, 0.4) m -- empty; allowed: from < to"
    msg = _error(base, placement__rail_seats=[-0.75, 0.0, 0.75], loading__file="x.csv")
    assert msg.startswith("loading.file: a load file has two railheads")
    for msg in (_error(base, placement__rail_seats=[0.5, 0.0]), _error(base, box__end_clearance=-1)):
        assert "\n" not in msg


def test_a_swept_void_field_of_a_run_without_a_void_is_nan_in_the_netcdf_coordinates():
    from sleeperstudy.io.netcdf import config_value

    base = preset("small")
    void = _with(base, compaction__void={"x_min": 0.5, "x_max": 1.3, "depth": 0.1})
    assert config_value(void, "compaction.void.x_min") == 0.5
    assert np.isnan(config_value(base, "compaction.void.x_min"))  # 'sleeperstudy report' failed here


def test_in_void_takes_a_clump_with_any_part_in_the_region():
    centres = np.array([[0.0, 0.0, 0.10], [0.28, 0.0, 0.05], [0.5, 0.0, 0.10]])
    b = make_bodies(centres, np.full(3, 0.1), np.full((3, 3), 1e-5), first_sphere=np.array([0, 1, 2, 3]))
    s = make_spheres(np.array([0, 1, 2]), np.zeros((3, 3)), np.full(3, 0.02), np.zeros(3, np.int64))
    sc = new_scene(b, s, make_walls([], 3), np.array([[30e9, 0.2, 0.45, 2660.0]]), make_params())
    # clump 0 is left of the region, clump 1 reaches 0.07 (below a floor at 0.08), clump 2 pokes in
    assert in_void(sc, 0.3, 0.6, 0.08).tolist() == [False, False, True]
    assert in_void(sc, 0.3, 0.6, 0.06).tolist() == [False, True, True]
    assert in_void(sc, 0.3, 0.47, 0.0).tolist() == [False, True, False]


def test_the_void_stages_end_the_bed_and_only_with_a_void():
    names = [n for n, _ in stages_for(tiny_config())]
    assert names[-1] == "final-relax"
    cfg = _with(tiny_config(), compaction__void=VOID)
    assert [n for n, _ in stages_for(cfg)][-4:] == ["final-relax", "void-dig", "void-relax", "void-tidy"]
    assert void_floor(cfg) == pytest.approx(0.09)
    assert void_floor(_with(cfg, compaction__void__depth=0.5)) == 0.0  # deeper than the bed: to the floor


def test_seat_loads_generalise_the_two_railheads():
    mesh = prism_mesh(0.8, 0.2, 0.1, 9, 0.006)
    sc = new_scene(*_empty_scene())
    two = railhead_loads(add_sleeper(sc, mesh), -0.25, 0.25, [0.0, 5e3], (1.0, 0.5))
    sc = new_scene(*_empty_scene())
    same = seat_loads(add_sleeper(sc, mesh), (-0.25, 0.25), [0.0, 5e3], (1.0, 0.5))
    for a, b in zip(two, same, strict=True):
        np.testing.assert_array_equal(a, b)
    sc = new_scene(*_empty_scene())
    three = seat_loads(add_sleeper(sc, mesh), SEATS, [0.0, 5e3], (1.0, 2.0, 0.5))
    assert three.factor.tolist() == [1.0, 2.0, 0.5] and sorted(set(three.group.tolist())) == [0, 1, 2]
    for g in range(3):  # each seat's shares sum to one, around its x
        sel = three.group == g
        assert -three.share[sel, 2].sum() == pytest.approx(1.0)
        assert abs(mesh.nodes[three.node[sel], 0].mean() - SEATS[g]) < 0.06


def test_seat_forces_are_the_signal_times_each_factor_for_one_two_or_three_seats():
    from sleeperstudy.dem.state import constant_signal
    from sleeperstudy.sleeper.measure import applied_loads, seat_forces

    mesh = prism_mesh(0.8, 0.2, 0.1, 9, 0.006)
    for xs, fac in (((0.0,), (0.5,)), ((-0.25, 0.25), (1.0, 0.5)), (SEATS, (1.0, 2.0, 0.5))):
        sc = new_scene(*_empty_scene())
        model = add_sleeper(sc, mesh)
        seat_loads(model, xs, constant_signal(4e3), fac)
        assert seat_forces(sc, model) == [4e3 * f for f in fac]
        assert applied_loads(sc, model)[0] == 4e3 * fac[0]


def _empty_scene():
    b = make_bodies(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), first_sphere=np.array([0]))
    s = make_spheres(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
    return b, s, make_walls([], 0), np.array([[30e9, 0.2, 0.45, 2660.0]]), make_params()


@pytest.fixture(scope="module")
def hanging(tmp_path_factory):
    """The tiny box with a void under the sleeper's right end and three rail seats."""
    root = tmp_path_factory.mktemp("hanging")
    cfg = _with(tiny_config(1), compaction__void=VOID, placement__rail_seats=list(SEATS))
    summary, key = run_phase("load", cfg, root, quiet=True)
    return cfg, summary, root, root / key


def test_the_void_is_empty_after_preparation(hanging):
    cfg, _, root, _ = hanging
    (bed_dir,) = root.glob("bed-*")
    bed = read_results(bed_dir)
    assert bed["removed_by_void"] > 0 and bed["void_clumps_left"] == 0
    assert bed["void_floor"] == pytest.approx(cfg.compaction.trim_height - VOID["depth"])
    scene, _ = load_checkpoint(bed_dir / "checkpoint.h5")
    sp = scene.spheres
    inside = (sp.pos[:, 0] + sp.radius > VOID["x_min"]) & (sp.pos[:, 0] - sp.radius < VOID["x_max"])
    assert inside.sum() > 0  # stones below the void's floor remain
    assert float((sp.pos[inside, 2] + sp.radius[inside]).max()) <= bed["void_floor"]
    assert bed["clumps"] == bed["summary"]["clumps_rained"] - bed["summary"]["removed_by_trimming"] - bed[
        "removed_by_void"]  # fmt: skip


def test_the_hanging_end_closes_its_gap_under_load_and_every_seat_is_loaded(hanging):
    cfg, summary, _, run_dir = hanging
    r = read_results(run_dir)
    n = 2 * cfg.loading.cycles + 1
    assert r["gap_min"].shape == r["gap_force"].shape == (n,) and r["gap"].size > 0
    assert r["settlement_seats"].shape == (n, 3)
    np.testing.assert_allclose(r["seat_x"], SEATS)
    # the sleeper hangs over the void at F_min
    assert summary["gap_min_start"] > 0
    is_max = r["sample_is_max"] == 1
    # and comes down at the peaks: at each peak the hanging end's gap is smaller and its seat lower
    # than at the minimum that follows (after scene.portable: gap 88.8 / 92.6 and 69.9 / 81.5 mm,
    # right seat -2.1 / -4.0 and -2.5 / -4.1 mm). Not against the start: on that trajectory the
    # hanging end drifts up by 4 mm over the two cycles (the tiny box's few coarse stones).
    peaks = np.flatnonzero(is_max)
    assert np.all(r["gap_min"][peaks] < r["gap_min"][peaks + 1]), r["gap_min"]
    assert np.all(r["settlement_seats"][peaks, 2] > r["settlement_seats"][peaks + 1, 2]), r["settlement_seats"]
    assert r["gap_mean"][0] >= r["gap_min"][0]
    # the applied force counts the three seats: 3 F at a peak, plus the sleeper weight
    weight = r["force_applied"][0] - 3 * cfg.loading.fmin
    np.testing.assert_allclose(r["force_applied"][is_max] - weight, 3 * cfg.loading.fmax, rtol=1e-6)
    np.testing.assert_allclose(r["settlement_seats"][:, 0], r["settlement_left"])
    np.testing.assert_allclose(r["settlement_seats"][:, 2], r["settlement_right"])


def test_a_bed_interrupted_after_digging_resumes_to_the_same_void(hanging, tmp_path):
    from sleeperstudy.protocols.bed import prepare_bed

    cfg, _, root, _ = hanging
    (bed_dir,) = root.glob("bed-*")
    ref, _ = load_checkpoint(bed_dir / "checkpoint.h5")

    def interrupt(stage, t, t_end, steps, wall):
        if stage == "void-relax":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        prepare_bed(cfg, tmp_path, progress=interrupt, checkpoint_every=0.0)
    s = prepare_bed(cfg, tmp_path)
    assert s["resumed"] and s["void_clumps_left"] == 0
    got, _ = load_checkpoint(tmp_path / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)


def test_the_gap_and_the_void_reach_the_netcdf_with_units(hanging, tmp_path):
    from sleeperstudy.io.netcdf import build_dataset, roundtrip_problems, write_netcdf
    from sleeperstudy.study.graph import build_graph
    from sleeperstudy.study.store import RunStore

    cfg, _, root, _ = hanging
    ds = build_dataset(build_graph([({"seed": 1}, cfg)]), RunStore(root))
    assert ds["gap_min"].attrs["units"] == "m" and "level" in ds["gap_min"].dims
    assert ds["settlement_seats"].sizes["seat"] == 3
    assert float(ds["bed_void_clumps_left"].values.ravel()[0]) == 0
    assert "railhead_x_m" not in ds.attrs and list(ds.attrs["rail_seats_m"]) == list(SEATS)
    write_netcdf(ds, tmp_path / "results.nc")
    assert roundtrip_problems(ds, tmp_path / "results.nc") == []


def test_a_hanging_load_interrupted_mid_cycle_resumes_to_the_same_gap_record(hanging, tmp_path):
    from sleeperstudy.protocols.loading import cyclic_load

    cfg, _, root, ref_dir = hanging
    placed = root / f"placement-{run_id(cfg, 'placement')}"
    calls = {"n": 0}

    def interrupt(stage, t, t_end, steps, wall):
        calls["n"] += 1
        if stage == "cyclic" and calls["n"] > 15:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, tmp_path, placed, progress=interrupt, checkpoint_every=0.0)
    cyclic_load(cfg, tmp_path, placed)
    a, b = read_results(ref_dir), read_results(tmp_path)
    for k in ("gap_min", "gap_mean", "gap_force", "gap_contacts", "settlement_seats", "deflection_z", "pressure"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
