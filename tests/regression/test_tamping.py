"""Tamping (``compaction.plate = "rail_seats"``, docs/tamping.md): validated before anything
runs, off by default (the presets keep their run ids), the rail-seat plates push only the
stones under the rail seats, and a tiny bed made with them resumes bit-identically."""

import copy

import numpy as np
import pytest
from phase_configs import tiny_config
from preset_ids import PRESET_IDS
from pydantic import ValidationError

from sleeperstudy.config.field_errors import format_validation_error
from sleeperstudy.config.models import RunConfig, preset, seat_x
from sleeperstudy.config.phases import phase_spec
from sleeperstudy.dem.state import WALL_FLOOR, WALL_PLATE
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.protocols.bed import (
    BALLAST,
    STEEL,
    bed_walls,
    insert_plates,
    plate_area,
    plate_walls,
    prepare_bed,
)
from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import make_bodies, make_spheres
from sleeperstudy.scene.contact_laws import law_table_for
from sleeperstudy.study.graph import run_id

# the stored ids of main before the tamping option (as in tests/unit/test_layer_config.py)
IDS = PRESET_IDS


def _small(**compaction) -> RunConfig:
    d = preset("small").model_dump()
    d["compaction"].update(compaction)
    return RunConfig.model_validate(d)


def _error(d: dict) -> str:
    with pytest.raises(ValidationError) as info:
        RunConfig.model_validate(d)
    return format_validation_error(info.value)


@pytest.mark.parametrize("change, expected", [
    (dict(compaction=dict(plate="rail_seats", seat_width=0.0)),
     "compaction.seat_width: 0 m -- too small; allowed: > 0 and <= 5 m"),
    (dict(compaction=dict(plate="rail_seats", seat_width=9.0)),
     "compaction.seat_width: 9 m -- too large; allowed: > 0 and <= 5 m"),
    (dict(compaction=dict(plate="rail_seats", seat_width=1.6)),
     "compaction.seat_width (1.6 m) -- the plates at the rail seats x = -0.75 and 0.75 m would overlap; "
     "allowed: < 1.5 m"),
    (dict(compaction=dict(plate="rail_seats", seat_width=1.0), sleeper=dict(length=3.4),
          placement=dict(railhead_offset=0.2)),
     "compaction.seat_width (1.0 m) -- the plates at the rail seats x = -1.5 .. 1.5 m reach past the box walls; "
     "allowed: <= 0.5 m"),
    (dict(compaction=dict(plate="rail_seats"), placement=dict(railhead_offset=1.3)),
     "placement.railhead_offset (1.3 m) leaves no rail seats apart"),
    (dict(compaction=dict(plate="tines")), "compaction.plate: 'tines' -- Input should be 'full' or 'rail_seats'"),
])  # fmt: skip
def test_bad_tamping_input_is_one_line_naming_field_value_and_what_is_allowed(change, expected):
    d = preset("small").model_dump()
    for section, values in change.items():
        d[section].update(values)
    text = _error(d)
    assert "\n" not in text
    assert text.startswith(expected), text


def test_off_by_default_the_presets_keep_their_run_ids():
    for name, ids in IDS.items():
        cfg = preset(name)
        assert cfg.compaction.plate == "full"
        assert tuple(run_id(cfg, ph) for ph in ("bed", "placement", "load")) == ids
        assert "plate" not in phase_spec(cfg, "bed")["compaction"]
    # a seat width without rail-seat plates changes nothing
    assert run_id(_small(seat_width=0.3), "bed") == IDS["small"][0]


def test_rail_seat_plates_make_their_own_bed_named_by_the_seat_x():
    seats = _small(plate="rail_seats")
    spec = phase_spec(seats, "bed")["compaction"]
    assert spec["plate"] == "rail_seats" and spec["seat_x"] == [-0.75, 0.75]
    assert run_id(seats, "bed") != IDS["small"][0]
    assert run_id(_small(plate="rail_seats", seat_width=0.3), "bed") != run_id(seats, "bed")
    # the same seats from another sleeper length and railhead offset: the same bed
    d = seats.model_dump()
    d["sleeper"]["length"], d["placement"]["railhead_offset"] = 2.4, 0.45
    other = RunConfig.model_validate(d)
    assert seat_x(other) == (-0.75, 0.75)
    assert run_id(other, "bed") == run_id(seats, "bed") and run_id(other, "placement") != run_id(seats, "placement")


def _stones_on_the_floor(cfg: RunConfig, xs, r=0.02):
    """One sphere per x on the floor of cfg's box (no neighbours touch), settled."""
    n = len(xs)
    pos = np.array([[x, 0.0, r] for x in xs])
    mass = np.full(n, cfg.ballast.rho * 4.0 / 3.0 * np.pi * r**3)
    bodies = make_bodies(pos, mass, np.full((n, 3), 0.4 * mass[0] * r * r), first_sphere=np.arange(n + 1))
    spheres = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, r), np.full(n, BALLAST))
    b, s = cfg.ballast, cfg.box.material
    mats = np.array([[b.E, b.nu, b.mu, b.rho], [s.E, s.nu, s.mu, s.rho]])
    assert STEEL == 1
    params = engine.make_params(damping=0.2, skin=0.1 * r)
    scene = engine.new_scene(bodies, spheres, bed_walls(cfg, n), mats, params)
    scene.laws = law_table_for(cfg, "bed")
    engine.run(scene, duration=0.02, chunk=200)
    return scene


def test_rail_seat_plates_push_the_stones_under_the_seats_and_leave_the_others():
    # tiny box 1.0 m, seats at +-0.25 m, plates 0.2 m long: [-0.35, -0.15] and [0.15, 0.35]
    cfg = tiny_config()
    d = cfg.model_dump()
    d["compaction"].update(plate="rail_seats", seat_width=0.2)
    cfg = RunConfig.model_validate(d)
    xs = [-0.25, -0.05, 0.0, 0.2, 0.25, 0.45]
    under = np.array([True, False, False, True, True, False])
    scene = _stones_on_the_floor(cfg, xs)
    z_rest = scene.bodies.pos[:, 2].copy()
    plates = plate_walls(cfg)
    assert plates == [WALL_PLATE, WALL_PLATE + 1] and scene.walls.mode.shape[0] == WALL_PLATE + 2
    z0 = insert_plates(scene, cfg)
    assert z0 == pytest.approx(z_rest[under].max() + 0.02 + cfg.compaction.plate_gap)
    # down at plate_speed until 1 mm into the stones under the seats
    engine.run(scene, duration=(cfg.compaction.plate_gap + 0.001) / cfg.compaction.plate_speed, chunk=200)
    push = scene.walls.sphere_force[:, plates, 2].sum(axis=1)  # the plates' force on each stone, z
    floor = scene.walls.sphere_force[:, WALL_FLOOR, 2]
    weight = scene.bodies.mass * 9.81
    assert np.all(push[under] < -10 * weight[under])  # pressed down, many times its weight
    assert np.all(floor[under] > 10 * weight[under])
    assert np.all(scene.bodies.pos[under, 2] < z_rest[under] - 1e-5)
    # beside the plates nothing touches: at rest on the floor as before
    assert np.all(scene.walls.sphere_force[~under][:, plates] == 0.0)
    np.testing.assert_allclose(floor[~under], weight[~under], rtol=1e-3)
    np.testing.assert_allclose(scene.bodies.pos[~under, 2], z_rest[~under], atol=1e-7)
    # the plates' stress is their force over their own footprint
    assert plate_area(cfg) == pytest.approx(2 * 0.2 * cfg.box.width)


def test_the_whole_bed_plate_pushes_every_stone():
    cfg = tiny_config()
    scene = _stones_on_the_floor(cfg, [-0.45, -0.05, 0.0, 0.25, 0.45])
    assert plate_walls(cfg) == [WALL_PLATE] and scene.walls.mode.shape[0] == WALL_PLATE + 1
    insert_plates(scene, cfg)
    engine.run(scene, duration=(cfg.compaction.plate_gap + 0.001) / cfg.compaction.plate_speed, chunk=200)
    assert np.all(scene.walls.sphere_force[:, WALL_PLATE, 2] < 0.0)


def _seat_bed_config():
    d = copy.deepcopy(tiny_config().model_dump())
    d["compaction"].update(plate="rail_seats", seat_width=0.2)
    return RunConfig.model_validate(d)


def test_a_tiny_bed_compacted_under_the_rail_seats_resumes_bit_identically(tmp_path):
    cfg = _seat_bed_config()
    ref = prepare_bed(cfg, tmp_path / "ref")
    assert ref["clumps"] > 0 and not ref["resumed"]
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):
        calls["n"] += 1
        if calls["n"] == 40:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        prepare_bed(cfg, tmp_path / "cut", progress=interrupt, checkpoint_every=0.0)
    got = prepare_bed(cfg, tmp_path / "cut")
    assert got["resumed"]
    a, _ = load_checkpoint(tmp_path / "ref" / "checkpoint.h5")
    b, _ = load_checkpoint(tmp_path / "cut" / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(a.bodies, f), getattr(b.bodies, f), err_msg=f)
    assert a.time == b.time
    # both plates were there and are withdrawn
    assert a.walls.mode.shape[0] == WALL_PLATE + 2 and not a.walls.active[plate_walls(cfg)].any()
