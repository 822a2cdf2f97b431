"""Run ids and the run graph: equal phase specs share one run, ids are stable hashes."""

from __future__ import annotations

from sleeperstudy.config.models import preset
from sleeperstudy.config.study import parse_study
from sleeperstudy.study.graph import build_graph, node_from_payload, run_id


def test_run_id_is_12_hex_and_ignores_threads_and_preset_label():
    a = preset("small")
    b = a.model_copy(update={"numerics": a.numerics.model_copy(update={"threads": 7}), "preset": "x"})
    rid = run_id(a, "bed")
    assert len(rid) == 12 and int(rid, 16) >= 0
    assert run_id(b, "bed") == rid and run_id(b, "load") == run_id(a, "load")


def test_load_parameters_do_not_change_bed_or_placement_ids():
    a = preset("small")
    b = a.model_copy(update={"loading": a.loading.model_copy(update={"fmax": 50e3})})
    assert run_id(a, "bed") == run_id(b, "bed")
    assert run_id(a, "placement") == run_id(b, "placement")
    assert run_id(a, "load") != run_id(b, "load")
    # F_min is reached during placement, so it changes the placement but not the bed
    c = a.model_copy(update={"loading": a.loading.model_copy(update={"fmin": 4e3})})
    assert run_id(a, "bed") == run_id(c, "bed") and run_id(a, "placement") != run_id(c, "placement")
    # a bed parameter changes every id downstream
    d = a.model_copy(update={"seed": 2})
    assert {run_id(d, p) for p in ("bed", "placement", "load")}.isdisjoint(
        {run_id(a, p) for p in ("bed", "placement", "load")}
    )


def test_graph_shares_beds_and_placements_and_links_parents():
    study = parse_study('name = "g"\n[[sweep]]\nseed = [1, 2]\nfmax = [30e3, 40e3, 50e3]\n')
    graph = build_graph(study.expand())
    assert graph.counts() == {"bed": 2, "placement": 2, "load": 6}
    for node in graph.by_phase("load"):
        placement = graph.nodes[node.parent]
        assert placement.phase == "placement"
        assert graph.nodes[placement.parent].phase == "bed"
        assert graph.nodes[placement.parent].config.seed == node.config.seed
    bed = graph.by_phase("bed")[0]
    assert len(graph.dependents(bed.key)) == 1 + 3
    order = [n.phase for n in graph.order()]
    assert order == sorted(order, key=["bed", "placement", "load"].index)


def test_payload_round_trip_checks_the_id():
    node = build_graph(parse_study('name = "p"').expand()).by_phase("load")[0]
    again = node_from_payload(node.payload())
    assert again.key == node.key and again.config == node.config
    bad = dict(node.payload(), run_id="000000000000")
    try:
        node_from_payload(bad)
    except ValueError as err:
        assert "hashes to" in str(err)
    else:  # pragma: no cover
        raise AssertionError("a payload with a wrong id was accepted")


def test_depth_first_order_puts_each_beds_chain_right_after_it():
    graph = build_graph(parse_study('name = "d"\n[[sweep]]\nseed = [1, 2, 3]\nfmax = [30e3, 40e3]\n').expand())
    order = graph.depth_first()
    assert sorted(n.key for n in order) == sorted(graph.nodes)
    seen = set()
    for node in order:  # topological: every run after its upstream run
        assert node.parent is None or node.parent in seen
        seen.add(node.key)
    assert [n.phase for n in order] == ["bed", "placement", "load", "load"] * 3
    assert [n.config.seed for n in order] == [1] * 4 + [2] * 4 + [3] * 4


def test_the_trajectory_revision_enters_every_id_and_each_spec(monkeypatch):
    from sleeperstudy.study import graph

    cfg = preset("small")
    ids = {p: run_id(cfg, p) for p in ("bed", "placement", "load")}
    node = build_graph(parse_study('name = "r"').expand()).by_phase("bed")[0]
    assert node.spec["revision"] == graph.TRAJECTORY_REVISION
    monkeypatch.setattr(graph, "TRAJECTORY_REVISION", graph.TRAJECTORY_REVISION + 1)
    assert all(run_id(cfg, p) != rid for p, rid in ids.items())
