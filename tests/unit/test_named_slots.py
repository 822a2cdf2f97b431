"""Rule 4 of the layout: no record is indexed by position outside ``dem/state.py``.

The parameter record, the time-step record, the wall motion columns and modes, the load
signal, the sleeper's external record and the material table are read and written through
the names ``dem.state`` gives their slots (``params[P_DT]``, ``dt_info[DT_CRITICAL]``,
``walls.par[WALL_PLATE, W_T0]``); a literal index would silently change the physics when a
column moves. The check greps the package source, so it must also see a planted literal.
"""

import re
from pathlib import Path

import pytest

import sleeperstudy

PACKAGE = Path(sleeperstudy.__file__).parent
STATE = PACKAGE / "dem" / "state.py"

# a record name followed by an index that starts with (or has, after a row index) a digit
PATTERNS = {
    "params": re.compile(r"\bparams\[\s*\d"),
    "dt_info": re.compile(r"\bdt_info\[\s*\d"),
    "wall par": re.compile(r"\bpar\[[^\]\[,]+,\s*\d"),
    "wall mode": re.compile(r"\bmode\[[^\]]+\]\s*=\s*\d|\bmode\s*==\s*\d"),
    "load signal": re.compile(r"\b(?:signal|sig)\[\s*\d"),
    "sleeper ext": re.compile(r"\bext\[\s*\d"),
    "material table": re.compile(r"\bmats\[[^\]\[,]+,\s*\d"),
}


def positional_indices(text: str) -> list[str]:
    """``record: line`` for every positional index of a named record in ``text``."""
    found = []
    for line in text.splitlines():
        code = line.split("#", 1)[0]
        for what, pattern in PATTERNS.items():
            if pattern.search(code):
                found.append(f"{what}: {line.strip()}")
    return found


def test_no_record_is_indexed_by_position_outside_the_state_module():
    bad = [
        f"{f.relative_to(PACKAGE.parent)}: {hit}"
        for f in sorted(PACKAGE.rglob("*.py"))
        if f != STATE
        for hit in positional_indices(f.read_text())
    ]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    "planted",
    [
        "dt = sc.params[0]",
        "crit = scene.dt_info[2]",
        "w.par[PLATE, 7] = scene.time",
        "w.par[FLOOR, 3:6] = (0.0, 0.0, a)",
        "walls.vel[w, k] = walls.par[w, 3 + k] * om",
        "w.mode[FLOOR] = 2",
        "if mode == 1:",
        "return sig[1]",
        "model.loads.signal[0] = 2.0",
        "R = sc.ext[4]",
        "scene.mats[0, 2] = mu",
    ],
)
def test_the_check_sees_a_planted_positional_index(planted):
    assert positional_indices(f"x = 1\n    {planted}  # a comment\n")


@pytest.mark.parametrize(
    "fine",
    [
        "dt = sc.params[P_DT]",
        "crit = scene.dt_info[DT_CRITICAL]",
        "w.par[WALL_PLATE, W_VEL : W_VEL + 3] = (0.0, 0.0, v)",
        "w.mode[WALL_FLOOR] = WALL_SINUSOID",
        "x = params[P_GX], 2  # params[0] in a comment",
        "ext[X_MODE] = WALL_LIKE",
    ],
)
def test_named_slots_pass_the_check(fine):
    assert not positional_indices(fine)
