"""The presets' run ids (bed, placement, load) as this code makes them, for the tests that prove
a new knob left at its default changes no run id. Trajectory revision 1 (study/graph.py); the
revision-0 ids, which name the runs in docs/thesis.md made before 17 Dec 2026, were thesis
f2d475c6b25d / 831799ff36a4 / a35c778dd713 and small 83d312e63eab / 27658246e1c4 / af0fe555f56a."""

PRESET_IDS = {
    "thesis": ("0b5c308444e5", "7dd91868421c", "4803fd435c77"),
    "small": ("156aa879d5b2", "48387c9a2698", "235a0eb74ba5"),
}
