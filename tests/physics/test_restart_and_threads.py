"""Determinism: a checkpoint restart continues bit for bit, and the thread count does not
change results (owner-computes kernels with a fixed summation order: the agreement is in
fact exact, which is stronger than the round-off the issue allows)."""

import copy

import numpy as np

from sleeperstudy.dem._jit import set_threads
from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint
from sleeperstudy.scene import engine
from sleeperstudy.tools.demo import drop_scene

FIELDS = ("pos", "vel", "quat", "angmom")


def _state(scene):
    return {f: getattr(scene.bodies, f).copy() for f in FIELDS} | {
        "fs": scene.pairs.fs[: scene.pairs.start[-1]].copy(),
        "hist": scene.walls.hist.copy(),
        "time": scene.clock.copy(),
    }


def test_checkpoint_restart_equals_uninterrupted_run_bit_for_bit(tmp_path):
    scene = drop_scene(60, seed=3, box=(0.4, 0.3, 0.5))
    engine.run(scene, steps=4000)
    path = tmp_path / "c.h5"
    save_checkpoint(path, scene, "{}", "test", "mid")
    engine.run(scene, steps=6000)
    ref = _state(scene)
    again, meta = load_checkpoint(path)
    assert meta["stage"] == "mid"
    engine.run(again, steps=6000)
    got = _state(again)
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)
    assert int(again.step[0]) == int(scene.step[0]) == 10000


def test_one_and_two_threads_agree(monkeypatch):
    monkeypatch.setattr(engine, "PARALLEL_MIN_SPHERES", 0)  # force the parallel kernels
    base = drop_scene(80, seed=5, box=(0.4, 0.3, 0.5))
    out = []
    for n in (1, 2):
        set_threads(n)
        s = copy.deepcopy(base)
        engine.run(s, steps=3000)
        out.append(_state(s))
    set_threads(2)
    for k in out[0]:
        np.testing.assert_allclose(out[1][k], out[0][k], rtol=1e-12, atol=1e-15, err_msg=k)


def _arrays(scene):
    out = {}
    for part in ("bodies", "spheres", "walls", "pairs"):
        nt = getattr(scene, part)
        out |= {f"{part}.{name}": getattr(nt, name) for name in nt._fields}
    return out | {name: getattr(scene, name) for name in ("mats", "params", "clock", "step", "dt_info", "laws")}


def test_checkpoint_keeps_used_pair_rows_and_loads_every_array_exactly_at_full_capacity(tmp_path):
    """The file holds only the list's used rows, compressed, yet the loaded scene equals the
    saved one in every array, the pair records' capacity and zero tail included; a file of
    the earlier layout (every row, no capacity attribute) loads the same."""
    import h5py

    from sleeperstudy.io import schema as S

    scene = drop_scene(60, seed=3, box=(0.4, 0.3, 0.5))
    engine.run(scene, steps=3000)
    used, cap = int(scene.pairs.start[-1]), scene.pairs.j.shape[0]
    assert 0 < used < cap
    path = tmp_path / "c.h5"
    save_checkpoint(path, scene, "{}", "test", "mid")
    with h5py.File(path) as f:
        assert f[S.PAIRS]["fs"].shape == (used, 3) and f[S.PAIRS].attrs[S.CAPACITY_ATTR] == cap
        assert f[S.WALLS]["hist"].compression == "gzip"  # the large arrays are compressed
    loaded, _ = load_checkpoint(path)
    want = _arrays(scene)
    for name, got in _arrays(loaded).items():
        assert got.dtype == want[name].dtype, name
        np.testing.assert_array_equal(got, want[name], err_msg=name)
    with h5py.File(path, "a") as f:  # rewrite the pair records the earlier way
        g = f[S.PAIRS]
        del g.attrs[S.CAPACITY_ATTR]
        for name in scene.pairs._fields:
            del g[name]
            g.create_dataset(name, data=getattr(scene.pairs, name))
    older, _ = load_checkpoint(path)
    for name, got in _arrays(older).items():
        np.testing.assert_array_equal(got, want[name], err_msg=name)
