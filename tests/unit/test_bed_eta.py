"""The bed's ETA plan for a compaction round (protocols.bed.planned_times) against measured
rounds: an upper estimate, but within a factor of four, where planning every cycle at the full
stroke put a thesis bed's run ETA at 9-10 h for a bed that took 79 min."""

import pytest

from sleeperstudy.config.models import preset
from sleeperstudy.protocols.bed import planned_times

# simulated time of measured compaction rounds [s] (from the beds' series: the stage column)
MEASURED = [
    ("thesis", [1.555, 0.922]),  # seed 1, the centre trim (docs/bed.md "Thesis scale")
    ("thesis", [1.603, 0.548]),  # seed 3, the thesis trim (bed-673e7502ec2f, docs/thesis.md)
    ("small", [0.443, 0.178]),  # seed 2 (docs/bed.md "Free plate travel")
]


@pytest.mark.parametrize(("name", "rounds"), MEASURED)
def test_a_compaction_round_is_planned_above_but_within_four_times_the_measured(name, rounds):
    plan = planned_times(preset(name))
    for k, measured in enumerate(rounds, start=1):
        assert measured <= plan[f"compaction-{k}"] <= 4 * measured, (name, k, plan[f"compaction-{k}"])


def test_without_free_travel_every_cycle_is_a_full_stroke():
    cfg = preset("thesis")
    c = cfg.compaction
    slow = cfg.model_copy(update={"compaction": c.model_copy(update={"free_speed": c.plate_speed})})
    depth = c.plate_gap + 2 * max(cfg.clump.radii) * cfg.clump.scale
    assert planned_times(slow)["compaction-1"] == pytest.approx(c.cycles * 2 * depth / c.plate_speed, rel=1e-12)
    assert planned_times(cfg)["compaction-1"] < planned_times(slow)["compaction-1"] / 2
