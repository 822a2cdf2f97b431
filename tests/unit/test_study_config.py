"""Study files: parsing, expansion into resolved runs, and one clear line per kind of mistake."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import pytest

from sleeperstudy.config.study import StudyError, load_study, parse_study

STUDIES = Path(__file__).parents[2] / "studies"


def _error(text: str) -> str:
    with pytest.raises(StudyError) as info:
        parse_study(text, "bad.toml")
    return str(info.value)


@pytest.mark.parametrize("path", sorted(STUDIES.glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_study_validates_and_expands(path):
    study = load_study(path)
    runs = study.expand()
    assert runs, f"{path.name} expands to no run"
    assert study.name == path.stem


def test_embedded_quick_study_is_the_shipped_file():
    embedded = (files("sleeperstudy") / "studies" / "quick.toml").read_text(encoding="utf-8")
    assert embedded == (STUDIES / "quick.toml").read_text(encoding="utf-8")
    study = load_study(None)
    assert study.name == "quick" and study.preset == "small"
    assert sorted({(c.seed, c.loading.fmax) for _, c in study.expand()}) == [
        (1, 30e3), (1, 40e3), (2, 30e3), (2, 40e3)
    ]  # fmt: skip


def test_dotted_keys_and_nested_tables_are_the_same_override():
    dotted = parse_study('name = "a"\n[overrides]\n"loading.cycles" = 4\n"sleeper.internal.E" = 5e11\n')
    nested = parse_study('name = "a"\n[overrides.loading]\ncycles = 4\n[overrides.sleeper.internal]\nE = 5e11\n')
    (_, a), (_, b) = dotted.expand()[0], nested.expand()[0]
    assert a == b
    assert a.loading.cycles == 4 and a.sleeper.internal.E == 5e11
    assert a.sleeper.internal.rho == 10245.0  # the rest of the section keeps its preset value


def test_product_zip_points_and_union_without_duplicates():
    text = """
name = "s"
[[sweep]]
seed = [1, 2]
fmax = [30e3, 40e3]
[[sweep]]
mode = "zip"
seed = [1, 3]
fmax = [30e3, 50e3]            # (1, 30 kN) repeats the first group: kept once
[[sweep]]
points = [{ seed = 4, "placement.gap" = 0.1 }, { seed = 5, numerics = { dt_safety = 0.5 } }]
"""
    runs = parse_study(text).expand()
    keys = [(c.seed, c.loading.fmax) for _, c in runs]
    assert keys == [(1, 30e3), (1, 40e3), (2, 30e3), (2, 40e3), (3, 50e3), (4, 40e3), (5, 40e3)]
    assert runs[5][1].placement.gap == 0.1
    assert runs[6][1].numerics.dt_safety == 0.5


def test_any_field_can_be_swept_by_dotted_path():
    runs = parse_study('name = "m"\n[[sweep]]\n"ballast.mu" = [0.3, 0.45, 0.6]\n').expand()
    assert [c.ballast.mu for _, c in runs] == [0.3, 0.45, 0.6]


def test_thesis_study_is_beds_1_to_6_at_40kn_plus_bed_1_at_30_and_50kn():
    runs = load_study(STUDIES / "thesis.toml").expand()
    assert sorted((c.seed, c.loading.fmax) for _, c in runs) == sorted(
        [(s, 40e3) for s in range(1, 7)] + [(1, 30e3), (1, 50e3)]
    )
    assert all(c.preset == "thesis" for _, c in runs)


def test_stability_study_holds_every_extreme_case():
    runs = [c for _, c in load_study(STUDIES / "stability.toml").expand()]
    assert {c.sleeper.internal.E for c in runs} >= {424e9, 4240e9}
    assert {c.loading.fmax for c in runs} >= {100e3, 200e3}
    assert any(c.box.material.E == 200e9 and c.ballast.E == 30e9 for c in runs)
    assert any(c.placement.gap == 0.1 for c in runs)
    assert any(c.rainfall.mu < 1e-3 for c in runs)
    assert any(c.sleeper.node_radius <= 0.001 for c in runs)
    assert any(c.numerics.dt_fixed > 0 for c in runs)


BAD = [
    ("unknown top-level key", 'name = "x"\ncolour = 1', "colour: 1 -- unknown key; allowed: name, description"),
    ("unknown executor key", 'name = "x"\n[executor]\nworker = 3', "executor.worker: 3 -- unknown key; allowed: kind"),
    ("missing name", 'preset = "small"', "name: (missing) -- Field required"),
    ("bad preset", 'name = "x"\npreset = "huge"', "preset: 'huge' -- Input should be 'thesis' or 'small'"),
    (
        "unknown dotted override",
        'name = "x"\n[overrides]\n"loading.fmaxx" = 1',
        "overrides.loading.fmaxx: 1 -- unknown field; allowed in loading: fmax, fmin",
    ),
    (
        "unknown nested override",
        'name = "x"\n[overrides.sleeper]\nlenght = 2.0',
        "overrides.sleeper.lenght: 2.0 -- unknown field; allowed in sleeper: length",
    ),
    (
        "wrong type",
        'name = "x"\n[overrides]\n"loading.cycles" = "ten"',
        "overrides: loading.cycles: 'ten' -- Input should be a valid integer",
    ),
    (
        "out of range override",
        'name = "x"\n[overrides]\n"numerics.damping" = 1.5',
        "overrides: numerics.damping: 1.5 -- too large; allowed: >= 0 and < 1",
    ),
    (
        "out of range sweep value",
        'name = "x"\n[[sweep]]\nseed = [1]\nfmax = [40e3, -5.0]',
        "sweep point 1 (seed=1, loading.fmax=-5.0): loading.fmax: -5 N -- too small; allowed: > 0 and <= 1e+07 N",
    ),
    (
        "unknown sweep path",
        'name = "x"\n[[sweep]]\n"sleeper.internal.G" = [1e9]',
        "sweep[0].sleeper.internal.G: [1000000000.0] -- unknown field; allowed in sleeper.internal: E, nu, mu, rho",
    ),
    (
        "unknown sweep key",
        'name = "x"\n[[sweep]]\nmodes = "zip"',
        "sweep[0].modes: 'zip' -- unknown key; allowed: mode, points, fmax",
    ),
    ("axis not a list", 'name = "x"\n[[sweep]]\nseed = 3', "sweep[0].seed: 3 -- a sweep axis must be a list of values"),
    ("empty axis", 'name = "x"\n[[sweep]]\nfmax = []', "sweep[0].loading.fmax: [] -- a sweep axis needs at least one"),
    (
        "zip of unequal axes",
        'name = "x"\n[[sweep]]\nmode = "zip"\nseed = [1, 2]\nfmax = [30e3]',
        "sweep[0].mode: 'zip' -- zipped axes need equal lengths, got seed: 2, loading.fmax: 1",
    ),
    ("bad mode", 'name = "x"\n[[sweep]]\nmode = "cross"\nseed = [1]', "sweep[0].mode: 'cross' -- Input should be"),
    (
        "unknown key in a point",
        'name = "x"\n[[sweep]]\npoints = [{ sede = 1 }]',
        "sweep[0].points[0].sede: 1 -- unknown field; allowed in the run configuration: preset, seed",
    ),
    (
        "inconsistent values",
        'name = "x"\n[overrides]\n"loading.fmin" = 50e3',
        "loading.fmin (50000.0 N) must not exceed loading.fmax (40000.0 N)",
    ),
    ("not TOML", 'name = "x" y', "bad.toml: not valid TOML -- "),
]


@pytest.mark.parametrize(("kind", "text", "expected"), BAD, ids=[b[0] for b in BAD])
def test_each_kind_of_bad_study_gets_one_clear_line(kind, text, expected):
    message = _error(text)
    assert len(message.splitlines()) == 1, message
    assert message.startswith("bad.toml: ")
    assert expected in message, message
    assert "Traceback" not in message and "pydantic" not in message


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(StudyError, match=r"^study: '.*nope.toml' -- no such file$"):
        load_study(tmp_path / "nope.toml")
