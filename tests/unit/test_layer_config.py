"""The elastic layers' blocks (``sleeper.pad``, ``box.mat``): bad input is one line naming the
field, the value and the allowed range before anything runs; off, the runs keep their ids and
law tables; on, the modulus reaches the law record of its family only."""

import copy

import numpy as np
import pytest
from preset_ids import PRESET_IDS
from pydantic import ValidationError

from sleeperstudy.config.field_errors import format_validation_error
from sleeperstudy.config.models import RunConfig, preset
from sleeperstudy.dem.contact import law
from sleeperstudy.dem.state import FAMILY_PAIR, FAMILY_SLEEPER, FAMILY_WALL, L_LAYER
from sleeperstudy.scene.contact_laws import law_table_for
from sleeperstudy.study.graph import run_id

BASE = preset("small").model_dump()
# the stored ids of main before the layers (abf2ac7)
IDS = PRESET_IDS


def _config(pad=None, mat=None, contact=None):
    d = copy.deepcopy(BASE)
    if pad is not None:
        d["sleeper"]["pad"] = pad
    if mat is not None:
        d["box"]["mat"] = mat
    if contact is not None:
        d["contact"] = contact
    return RunConfig.model_validate(d)


@pytest.mark.parametrize("kw, expected", [
    (dict(pad={"modulus": 0.0}), "sleeper.pad.modulus: 0 N/m3 -- too small; allowed: >= 1e+06 and <= 1e+12 N/m3"),
    (dict(pad={"modulus": 2.5e8, "thickness": 0.2}), "sleeper.pad.thickness: 0.2 m -- too large; allowed: > 0 and"),
    (dict(mat={"modulus": 1e13}), "box.mat.modulus: 1e+13 N/m3 -- too large; allowed: >= 100000 and <= 1e+12 N/m3"),
    (dict(mat={"modulus": 1e8, "damping": 0.1}), "box.mat.damping:"),
])  # fmt: skip
def test_bad_layer_input_is_one_line_naming_field_value_and_range(kw, expected):
    with pytest.raises(ValidationError) as info:
        _config(**kw)
    text = format_validation_error(info.value)
    assert "\n" not in text
    assert text.startswith(expected), text


def test_without_layers_the_runs_keep_their_ids_and_law_tables():
    for name, ids in IDS.items():
        assert tuple(run_id(preset(name), ph) for ph in ("bed", "placement", "load")) == ids
        for phase in ("bed", "placement"):
            assert np.array_equal(law_table_for(preset(name), phase)[:, L_LAYER], np.zeros(3))


def test_the_pad_is_a_sleeper_family_layer_and_the_mat_a_floor_layer_in_every_phase():
    small = preset("small")
    padded = _config(pad={"modulus": 2.5e8})
    matted = _config(mat={"modulus": 5e7})
    # the pad first acts at placement: the bed is shared; the mat carries the bed from the start
    assert run_id(padded, "bed") == run_id(small, "bed")
    assert run_id(padded, "placement") != run_id(small, "placement")
    assert run_id(matted, "bed") != run_id(small, "bed")
    t = law_table_for(padded, "placement")
    assert t[FAMILY_SLEEPER, L_LAYER] == 2.5e8 and t[FAMILY_WALL, L_LAYER] == 0.0 and t[FAMILY_PAIR, L_LAYER] == 0.0
    for phase in ("bed", "placement"):
        t = law_table_for(matted, phase)
        assert t[FAMILY_WALL, L_LAYER] == 5e7 and t[FAMILY_SLEEPER, L_LAYER] == 0.0
    # with the Hertzian laws the record keeps the law and adds the layer
    both = _config(pad={"modulus": 2.5e8}, mat={"modulus": 5e7}, contact={"sleeper": "hertz_mindlin"})
    t = law_table_for(both, "placement")
    assert law.model_of(t, FAMILY_SLEEPER) == law.HERTZ_MINDLIN and t[FAMILY_SLEEPER, L_LAYER] == 2.5e8


def test_pack_law_refuses_a_negative_layer():
    with pytest.raises(ValueError, match="bedding modulus"):
        law.pack_law(law.LINEAR, layer=-1.0)
