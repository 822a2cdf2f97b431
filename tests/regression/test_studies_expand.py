"""The shipped studies expand to the documented run graphs; end to end with the real phases.

The graph sizes are the contract of ``studies/*.toml`` (docs/studies.md). The end-to-end
test runs a reduced quick study through the real small-preset phases and the report; it is
skipped until ``sleeperstudy/scene/{bed,placement,loading}.py`` exist.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sleeperstudy.config.study import load_study, parse_study
from sleeperstudy.study.graph import build_graph

STUDIES = Path(__file__).parents[2] / "studies"

EXPECTED = {
    "quick": {"bed": 2, "placement": 2, "load": 4},
    "thesis": {"bed": 6, "placement": 6, "load": 8},
    "amplitude": {"bed": 1, "placement": 1, "load": 3},
    # 9 cases on bed 1: 4 change the bed (walls, rainfall friction, forced dt and the stiff-link
    # cases share the default bed), 7 distinct placements (F_max cases share one)
    "stability": {"bed": 4, "placement": 7, "load": 9},
    "bogie": {"bed": 1, "placement": 1, "load": 1},
    # per seed: the pad leaves the bed shared, the mat makes its own (docs/model.md sec. 4a)
    "layers": {"bed": 4, "placement": 8, "load": 8},
    # the void is made in the bed: a bed, a placement and a load with it and without
    "hanging": {"bed": 2, "placement": 2, "load": 2},
    # the plate makes the bed: per seed one bed of each plate (docs/tamping.md)
    "tamping": {"bed": 4, "placement": 4, "load": 4},
    # push tests (docs/lateral.md): two vertical loads per seed on one placement, no cyclic load
    "lateral": {"bed": 2, "placement": 2, "load": 0, "lateral": 4},
    "thesis_long": {"bed": 1, "placement": 1, "load": 1},
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_shipped_study_expands_to_its_expected_run_counts(name):
    graph = build_graph(load_study(STUDIES / f"{name}.toml").expand())
    assert graph.counts() == EXPECTED[name]


def test_thesis_study_shares_bed_1_between_three_loads():
    graph = build_graph(load_study(STUDIES / "thesis.toml").expand())
    bed1 = next(n for n in graph.by_phase("bed") if n.config.seed == 1)
    loads = [k for k in graph.dependents(bed1.key) if k.startswith("load-")]
    assert sorted(graph.nodes[k].config.loading.fmax for k in loads) == [30e3, 40e3, 50e3]
    assert len({graph.nodes[k].parent for k in loads}) == 1  # one placed sleeper for all three


def test_the_long_thesis_run_starts_from_the_thesis_studys_bed_1_placement():
    thesis = build_graph(load_study(STUDIES / "thesis.toml").expand())
    long = build_graph(load_study(STUDIES / "thesis_long.toml").expand())
    (load,) = long.by_phase("load")
    assert load.config.loading.cycles == 100
    assert load.parent in thesis.nodes  # the same placement, so the same bed
    assert load.key not in thesis.nodes


def test_expansion_is_deterministic():
    a = build_graph(load_study(STUDIES / "thesis.toml").expand())
    b = build_graph(load_study(STUDIES / "thesis.toml").expand())
    assert list(a.nodes) == list(b.nodes)


@pytest.mark.slow
def test_real_small_preset_end_to_end(tmp_path):
    """1 bed, 2 loads of 1 cycle on the small preset: run, rerun skips, NetCDF round trip, every figure."""
    from sleeperstudy.io.netcdf import build_dataset, roundtrip_problems
    from sleeperstudy.report import make_report
    from sleeperstudy.study.executors import run_local
    from sleeperstudy.study.store import RunStore

    text = 'name = "e2e"\npreset = "small"\n[overrides]\n"loading.cycles" = 1\n'
    study = parse_study(text + "[[sweep]]\nseed = [1]\nfmax = [30e3, 40e3]\n")
    graph, store = build_graph(study.expand()), RunStore(tmp_path / "runs")
    out = run_local(graph, store, workers=1)
    assert out.ok, out.as_dict()
    assert run_local(graph, store, workers=1).counts() == {"skipped": 4}
    ds = build_dataset(graph, store, study=study)
    result = make_report(ds, tmp_path / "report")
    assert roundtrip_problems(ds, result["netcdf"]) == []
    assert len(result["figures"]) == 16 and all(Path(f).stat().st_size > 10_000 for f in result["figures"])
