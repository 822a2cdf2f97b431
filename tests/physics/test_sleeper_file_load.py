"""A file-driven load on the coupled sleeper scene (one layer of spheres under the thesis
sleeper, as in test_sleeper_coupled): the railhead nodes receive the file's forces.

Newton per node: fext = sum of link forces + contact reactions + prescribed load
(dem.advance_sleeper.sleeper_internal). The links are internal (each acts on its two nodes
with opposite forces), so over all nodes sum(fext) - sum(cforce) is the applied load:
(F_lat,L + F_lat,R, 0, -(F_L + F_R)) at the step's time, F interpolated in the file.
"""

from __future__ import annotations

import numba
import numpy as np
from test_sleeper_coupled import _bed_with_sleeper

from sleeperstudy.config.load_file import read_load_file
from sleeperstudy.dem.advance_sleeper import sleeper_internal
from sleeperstudy.dem.links_batched import link_constants
from sleeperstudy.dem.state import P_DT, constant_signal, table_signal
from sleeperstudy.sleeper.model import run_coupled, set_signal

CSV = (
    "time [ms],F_left [kN],F_right [kN],F_left_lateral [kN],F_right_lateral [kN]\n"
    "0,5,4,0,0\n2,9,6,0.5,-0.2\n5,14,8,1.0,0.3\n9,6,12,0.0,0.8\n12,5,4,0,0\n"
)


def _file_loaded_scene(tmp_path):
    path = tmp_path / "load.csv"
    path.write_text(CSV)
    table = read_load_file(path)
    scene, model = _bed_with_sleeper(load=5000.0, gap=0.0)
    t0 = scene.time
    set_signal(model, table_signal(t0), table=(table.time, table.forces()))
    return scene, model, table, t0


def _interp(table, u):
    v = [np.interp(u, table.time, table.vertical[:, g]) for g in (0, 1)]
    lat = [np.interp(u, table.time, table.lateral[:, g]) for g in (0, 1)]
    return v, lat


def test_node_force_sums_equal_the_interpolated_file_force(tmp_path):
    numba.set_num_threads(1)
    scene, model, table, t0 = _file_loaded_scene(tmp_path)
    seen = []

    def check(sc, md):  # fext is the last step's, taken at clock - dt
        t_step = sc.time - sc.params[P_DT]
        nb = md.node_body
        total = sc.bodies.fext[nb].sum(axis=0) - md.contacts.cforce.sum(axis=0)
        (fl, fr), (ll, lr) = _interp(table, t_step - t0)
        scale = np.abs(sc.bodies.fext[nb]).sum()  # round-off of the cancelling link forces
        np.testing.assert_allclose(total, [ll + lr, 0.0, -(fl + fr)], atol=1e-9 * scale + 1e-6)
        seen.append(t_step - t0)

    run_coupled(scene, model, duration=0.011, chunk=200, on_chunk=check)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert len(seen) > 5 and max(seen) > 0.009  # checked across several file samples
    assert model.contact_count > 0


def test_each_railhead_gets_its_own_column(tmp_path):
    """Per railhead: the load part of fext (fext with the file minus fext with no load, same
    state) summed over that railhead's nodes is its file force, vertical and lateral."""
    scene, model, table, t0 = _file_loaded_scene(tmp_path)
    b, links = scene.bodies, model.links
    nn = links.node_body.shape[0]
    zeros = np.zeros((nn, 3))
    cst = link_constants(links)
    for u in (0.0, 0.0013, 0.005, 0.0071, 0.012):
        sleeper_internal(b, links, model.loads, t0 + u, zeros, zeros, cst)
        with_load = b.fext.copy()
        sleeper_internal(b, links, model.loads._replace(signal=constant_signal(0.0)), t0 + u, zeros, zeros, cst)
        part = with_load - b.fext
        (fl, fr), (ll, lr) = _interp(table, u)
        for g, (fv, flat) in enumerate(((fl, ll), (fr, lr))):
            nodes = links.node_body[model.loads.node[model.loads.group == g]]
            np.testing.assert_allclose(part[nodes].sum(axis=0), [flat, 0.0, -fv], rtol=1e-12, atol=1e-6)
        others = np.setdiff1d(np.arange(b.fext.shape[0]), links.node_body[model.loads.node])
        assert not part[others].any()
