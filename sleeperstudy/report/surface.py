"""The bed's surface under the sleeper beside the shape its sleeper takes (thesis conclusion 2).

How much of what a sleeper does is the bed it lies on: a W (railheads lowest) is what a beam
on an even bed bends into under its two rail loads; a bed whose middle stands higher than its
rail seats carries the sleeper on its centre, and the loads then bend it into an arch. The
surface numbers come from each bed's final state (scene.bed_stats.footprint_surface); the
shapes from the load at the reference amplitude (report.summary.shape_numbers).
"""

from __future__ import annotations

from pathlib import Path

from ..io.checkpoint import CheckpointError, load_checkpoint
from ..scene.bed_stats import footprint_surface

CHECKPOINT = "checkpoint.h5"


def bed_surfaces(beds: list[tuple[int, Path, object]]) -> dict[int, dict]:
    """Per bed seed, for (seed, bed run dir, RunConfig) whose final state is kept: the
    surface numbers under that config's sleeper [m]."""
    out = {}
    for seed, run_dir, cfg in beds:
        path = Path(run_dir) / CHECKPOINT
        if not path.exists():  # an archive without checkpoints: the bed's state is not kept
            continue
        try:
            scene, _ = load_checkpoint(path)
        except CheckpointError:  # not a scene's state (another tool's file): no surface to give
            continue
        s = cfg.sleeper
        rx = 0.5 * s.length - cfg.placement.railhead_offset
        out[int(seed)] = footprint_surface(scene.spheres.pos, scene.spheres.radius, s.length, s.width, rx)
    return out


def surface_section(surfaces: dict[int, dict], shapes: dict[int, dict]) -> list[str]:
    """Markdown: per bed its surface's zones and the shape counts of its reference load."""
    if not surfaces:
        return []
    mm = lambda v: f"{1e3 * v:.2f}"  # noqa: E731
    header = ["bed", "middle [mm]", "rail seats [mm]", "ends [mm]", "middle over seats [mm]", "ends over seats [mm]",
              "peaks with a W / an arch"]  # fmt: skip
    lines = ["## Bed surface under the sleeper and the sleeper's shape (thesis conclusion 2)", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]  # fmt: skip
    for seed, s in sorted(surfaces.items()):
        n = shapes.get(seed)
        counts = f"{n['w_peaks']:.0f} / {n['arch_peaks']:.0f} of {n['peaks']:.0f}" if n else "-"
        zones = " | ".join(mm(s[f"surface_{k}"]) for k in ("middle", "seats", "ends", "middle_over_seats",
                                                             "ends_over_seats"))  # fmt: skip
        lines.append(f"| bed {seed} | {zones} | {counts} |")
    lines += ["", "Surface: the 90th percentile of the stone tops' height map (5 mm grid) over the sleeper's "
              "footprint in its middle (|x| < a third of the railheads' distance from the centre), at the rail "
              "seats (within 0.13 m of each railhead) and at the ends (outer 0.26 m), from the bed's final "
              "state. A middle above the seats carries the sleeper on its centre (an arch under load); a W "
              "needs the seats to carry.", ""]  # fmt: skip
    return lines
