"""Report: every figure (thesis figs. 28-39 + table 7), Markdown tables and bed statistics.

Results come from the fake phase runners through HDF5 and a ``read_results``-style reader
(the real small-preset runs are exercised in tests/regression/test_studies_expand.py when
the physics phases exist).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study  # noqa: E402
from sleeperstudy.io.netcdf import build_dataset  # noqa: E402
from sleeperstudy.report import make_report  # noqa: E402
from sleeperstudy.report.summary import describe, t975  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"
FIGURES = [
    "fig28_contacts_time.png",
    "fig29_deflection_min.png",
    "fig30_deflection_max.png",
    "fig31_settlement.png",
    "load_history.png",
    "fig32_pressure_min.png",
    "fig33_pressure_max.png",
    "fig34_beds_contacts_time.png",
    "fig35_beds_contacts_extremes.png",
    "fig36_beds_settlement.png",
    "beds_deflection_max.png",
    "fig37_amplitude_contacts.png",
    "fig38_amplitude_settlement.png",
    "fig39_amplitude_pressure.png",
    "table7_beds.png",
    "floor_pressure.png",
]


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    study = load_study(STUDIES / "quick.toml")
    graph, store = build_graph(study.expand()), RunStore(tmp / "runs")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok
    ds = build_dataset(graph, store, read=study_fakes.read_results, study=study)
    return tmp / "out", make_report(ds, tmp / "out", title="Study quick")


def test_every_figure_is_written_as_a_png(quick_report):
    out, result = quick_report
    assert [Path(f).name for f in result["figures"]] == FIGURES
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert (out / "results.nc").exists()


def test_groupings_follow_the_thesis(quick_report):
    _, result = quick_report
    assert result["reference"] == "bed 1, 40 kN"
    assert result["repeatability_beds"] == [1, 2]
    assert result["amplitudes_kN"] == [30.0, 40.0]


def test_summary_tables_put_our_numbers_next_to_the_thesis(quick_report):
    out, result = quick_report
    md = (out / "summary.md").read_text()
    for needle in (
        "thesis table 7",
        "| thesis bed 1 | 1476 | 294.5 | 8979 | 0.4043 |",
        "about 30 at 5 kN, 70 at 40 kN",
        "84.01 kN against 80.73 kN (4.06 %)",
        "95 % interval of the mean",
        "![fig39_amplitude_pressure.png]",
    ):
        assert needle in md, needle  # fmt: skip
    assert "preset `small`" in md  # the warning that thesis values are not comparable
    run = result["runs"]["bed 2, 40 kN"]
    assert run["contacts_max_last"] == 70 and run["contacts_min_last"] == 30
    assert run["force_applied_peak"] == pytest.approx(2 * 40e3 + 730.0)
    # the fakes bend a Gaussian dip at each railhead: a W at peak load, 0.2 mm deep
    assert run["is_w_max_last"] == 1.0 and 0.1e-3 < run["w_centre_rise_max_last"] < 0.2e-3
    assert 0.1e-3 < run["w_end_rise_max_last"] < 0.2e-3 and abs(run["tilt_max_last"]) < 1e-12
    assert run["w_peaks"] == run["peaks"] > 0 and run["arch_peaks"] == 0  # the same W at every peak
    assert "## Deflection shape after the last cycle" in md
    stats = result["bed_statistics"]["bed_porosity"]
    assert stats["n"] == 2 and stats["ci95_low"] < stats["mean"] < stats["ci95_high"]


def test_describe_matches_hand_computed_statistics():
    s = describe([1.0, 2.0, 3.0, 4.0, float("nan")])
    assert s["n"] == 4 and s["mean"] == 2.5
    assert s["std"] == pytest.approx(np.std([1, 2, 3, 4], ddof=1))
    assert s["se"] == pytest.approx(s["std"] / 2)
    assert s["ci95_high"] - s["mean"] == pytest.approx(3.182 * s["se"], rel=2e-4)
    assert math.isnan(describe([5.0])["std"]) and describe([])["n"] == 0
    assert t975(1) == pytest.approx(12.706, abs=5e-4) and t975(100) == pytest.approx(1.984, abs=5e-4)


def test_summary_reports_every_runs_numerical_health(quick_report):
    out, _ = quick_report
    md = (out / "summary.md").read_text()
    section = md.split("## Numerical health")[1].split("\n## ")[0]
    rows = [r for r in section.splitlines() if r.startswith("| bed ")]
    assert len(rows) == 4  # one per load run of the quick study
    # the fakes' bed dt is 2.2e-6 s and their load peak overlap 1.0-1.1 % R
    assert all(r.split("|")[3].strip() == "2.2" for r in rows)
    assert all(1.0 <= float(r.split("|")[6]) <= 1.1 for r in rows)


def test_runs_with_plastic_work_get_its_section_and_map_and_linear_runs_do_not(tmp_path, quick_report):
    out, result = quick_report
    assert "Plastic work" not in (out / "summary.md").read_text() and not (out / "plastic_work_map.png").exists()
    study = load_study(STUDIES / "cdm_small.toml")
    graph, store = build_graph(study.expand()), RunStore(tmp_path / "runs")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok
    ds = build_dataset(graph, store, read=study_fakes.read_results, study=study)
    res = make_report(ds, tmp_path / "out", title="Study cdm_small")
    md = (tmp_path / "out" / "summary.md").read_text()
    assert "## Plastic work of the load phase" in md
    section = md.split("## Plastic work of the load phase")[1].split("\n## ")[0]
    # the three CDM runs in both tables (by height, along the box), not the linear one
    assert section.count("sigma_max") == 6 and "ballast=linear" not in section
    assert "plastic_work_map.png" in [Path(f).name for f in res["figures"]]
    assert (tmp_path / "out" / "plastic_work_map.png").stat().st_size > 1000


def test_pressure_numbers_read_the_railhead_centre_and_floor_bins(quick_report):
    """The fake pressure peaks under the railheads, the fake floor under the box centre
    (tests/study_fakes.py): the numbers must pick those bins at the last maximum."""
    from study_fakes import load_results

    from sleeperstudy.config.models import preset

    _, result = quick_report
    numbers = result["runs"]["bed 1, 40 kN"]
    assert numbers["pressure_railheads_max_last"] > 1.5 * numbers["pressure_centre_max_last"]
    cfg = preset("small").model_copy(deep=True)
    cfg.seed, cfg.loading.fmax, cfg.loading.cycles = 1, 40e3, 3
    fake = load_results(cfg)
    last_max = fake["floor_pressure"][fake["sample_is_max"] == 1][-1]
    assert numbers["floor_pressure_peak_max_last"] == pytest.approx(last_max.max(), rel=1e-12)
    assert numbers["floor_pressure_mean_max_last"] == pytest.approx(last_max.mean(), rel=1e-12)


def test_the_shape_at_each_peak_is_the_w_numbers_of_that_peaks_stored_profile(quick_report):
    """The per-peak row of the summary against sleeper.profile_shape.w_shape on the fake run's
    own profile at each maximum (3 cycles: 3 peaks)."""
    from study_fakes import load_results

    from sleeperstudy.config.models import preset
    from sleeperstudy.sleeper.profile_shape import w_shape

    out, _ = quick_report
    cfg = preset("small").model_copy(deep=True)
    cfg.seed, cfg.loading.fmax, cfg.loading.cycles = 2, 30e3, 3
    fake = load_results(cfg)
    half = 0.5 * cfg.sleeper.length
    rail = half - cfg.placement.railhead_offset
    x = np.linspace(-half, half, cfg.sleeper.stations)
    peaks = [w_shape(x, z, -rail, rail) for z in fake["deflection_z"][fake["sample_is_max"] == 1]]
    assert len(peaks) == 3
    md = (out / "summary.md").read_text()
    for key, name in (("end_rise", "ends"), ("centre_rise", "centre")):
        row = next(line for line in md.splitlines() if line.startswith(f"| bed 2, 30 kN | {name} |"))
        cells = [c.strip() for c in row.strip("|").split("|")][2:]
        assert cells == [f"{1e3 * p[key]:+.2f}" for p in peaks]


def test_a_long_run_shows_its_first_and_last_peaks_with_a_gap_between():
    from sleeperstudy.report.summary import PEAK_COLUMNS, _peak_columns

    assert _peak_columns(3) == [0, 1, 2]
    cols = _peak_columns(100)
    half = PEAK_COLUMNS // 2
    assert cols == [*range(half), None, *range(100 - half, 100)]
