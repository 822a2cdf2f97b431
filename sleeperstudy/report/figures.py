"""PNG figures mirroring the thesis's figures 28-39 (and table 7 as a chart), matplotlib Agg.

Each function takes cases (see :mod:`.cases`) and the output folder and returns the file.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .cases import Case, extremes, station_axis  # noqa: E402
from .summary import THESIS_TABLE7  # noqa: E402

DPI = 120


def _save(fig, out: Path, name: str) -> Path:
    path = Path(out) / name
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _greys(n: int) -> list:
    """Light grey (first cycle) to black (last): the thesis's 'increasing darkness'."""
    return [plt.cm.Greys(0.3 + 0.7 * i / max(n - 1, 1)) for i in range(n)]


def _railheads(ax, railhead_x: float | None) -> None:
    if railhead_x is None:
        return
    for x in (-railhead_x, railhead_x):
        ax.axvline(x, color="red", ls="--", lw=1)


def _broken(t, *ys) -> tuple:
    """The series with a NaN row in each gap longer than 10 row intervals (the middle cycles
    a long run does not store, docs/loading.md), so that no line is drawn across it."""
    t = np.asarray(t, dtype=float)
    d = np.diff(t)
    ok = np.isfinite(d) & (d > 0)
    if ok.sum() < 2:
        return (t, *ys)
    cut = np.flatnonzero(d > 10 * np.median(d[ok])) + 1
    return tuple(np.insert(np.asarray(a, dtype=float), cut, np.nan) for a in (t, *ys))


def contacts_time(case: Case, out: Path) -> Path:
    """Figure 28: sleeper-ballast contacts over time."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    t, n = _broken(case.data["time"].values, case.data["contacts"].values)
    ax.plot(t, n, lw=1, color="k")
    ax.set(xlabel="time since start of cyclic loading [s]", ylabel="sleeper-ballast contacts [-]")
    ax.set_title(f"Fig. 28: contacts at the sleeper-ballast interface ({case.label})", fontsize=9)
    ax.grid(alpha=0.3)
    return _save(fig, out, "fig28_contacts_time.png")


def deflection(case: Case, out: Path, level: int, railhead_x: float | None) -> Path:
    """Figures 29 (level 0, minima) and 30 (level 1, maxima): sleeper bottom profile per cycle."""
    x = station_axis(case.data, "x", "deflection_x")
    cycles, z = extremes(case.data, "deflection_z", level)
    _, z_all = extremes(case.data, "deflection_z", 0)
    z0 = float(np.nanmean(z_all[0])) if len(z_all) else 0.0
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, k, prof in zip(_greys(len(cycles)), cycles, z):
        ax.plot(
            x, 1e3 * (prof - z0), color=colour, lw=1.2, label=f"cycle {k + 1}" if k in (cycles[0], cycles[-1]) else None
        )
    _railheads(ax, railhead_x)
    what = "minimum" if level == 0 else "maximum"
    fig_no = 29 if level == 0 else 30
    ax.set(xlabel="x along the sleeper [m]", ylabel="sleeper bottom displacement [mm]")
    ax.set_title(f"Fig. {fig_no}: sleeper deflection at {what} load, every cycle ({case.label})", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, out, f"fig{fig_no}_deflection_{what[:3]}.png")


def settlement(case: Case, out: Path) -> Path:
    """Figure 31: settlement under both railheads at every load extreme."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    t = case.data["sample_time"].values.ravel()
    order = np.argsort(t)
    for name, ls in (("settlement_left", "-"), ("settlement_right", ":")):
        s = case.data[name].values.ravel()
        keep = np.isfinite(t[order]) & np.isfinite(s[order])
        ax.plot(
            t[order][keep], 1e3 * s[order][keep], ls=ls, color="k", marker=".", label=name.split("_")[1] + " railhead"
        )
    ax.set(xlabel="time since start of cyclic loading [s]", ylabel="settlement [mm]")
    ax.set_title(f"Fig. 31: sleeper settlement during the load cycles ({case.label})", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out, "fig31_settlement.png")


def load_history(case: Case, out: Path) -> Path:
    """The applied railhead forces (the series) over time above the settlement at the samples:
    what a load file did to the sleeper (any load; for a cyclic one it repeats figure 31)."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for name, ls in (("load_left", "-"), ("load_right", ":")):
        if name in case.data:
            t, f = _broken(case.data["time"].values, case.data[name].values)
            top.plot(t, f / 1e3, ls=ls, color="k", lw=1, label=name.split("_")[1] + " railhead")
    top.set(ylabel="applied force [kN]")
    top.set_title(f"Applied load and settlement ({case.label})", fontsize=9)
    ts = case.data["sample_time"].values.ravel()
    order = np.argsort(ts)
    for name, ls in (("settlement_left", "-"), ("settlement_right", ":")):
        s = case.data[name].values.ravel()[order]
        keep = np.isfinite(ts[order]) & np.isfinite(s)
        side = name.split("_")[1]
        bottom.plot(ts[order][keep], 1e3 * s[keep], ls=ls, color="k", marker=".", label=f"{side} railhead")
    bottom.set(xlabel="time since start of loading [s]", ylabel="settlement [mm]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, out, "load_history.png")


def pressure(case: Case, out: Path, level: int, railhead_x: float | None) -> Path:
    """Figures 32 (minima) and 33 (maxima): pressure in bins along the sleeper, every cycle."""
    xb = station_axis(case.data, "bin", "pressure_x")
    cycles, p = extremes(case.data, "pressure", level)
    width = float(np.nanmin(np.diff(xb))) if len(xb) > 1 else 0.2
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, k, prof in zip(_greys(len(cycles)), cycles, p):
        ax.step(
            xb,
            prof / 1e3,
            where="mid",
            color=colour,
            lw=1.2,
            label=f"cycle {k + 1}" if k in (cycles[0], cycles[-1]) else None,
        )
    _railheads(ax, railhead_x)
    what = "minimum" if level == 0 else "maximum"
    fig_no = 32 if level == 0 else 33
    ax.set(xlabel=f"x along the sleeper [m] (bins of {width:.2f} m)", ylabel="pressure [kPa]")
    ax.set_title(f"Fig. {fig_no}: pressure along the sleeper at {what} load, every cycle ({case.label})", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, out, f"fig{fig_no}_pressure_{what[:3]}.png")


def _colours(n: int) -> list:
    return [plt.cm.viridis(i / max(n - 1, 1)) for i in range(n)]


def group_contacts_time(group: list[Case], out: Path) -> Path:
    """Figure 34: contacts over time for every bed."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, case in zip(_colours(len(group)), group):
        t, n = _broken(case.data["time"].values, case.data["contacts"].values)
        ax.plot(t, n, lw=0.9, color=colour, label=f"bed {case.seed}")
    ax.set(xlabel="time since start of cyclic loading [s]", ylabel="sleeper-ballast contacts [-]")
    ax.set_title(f"Fig. 34: contacts for different beds ({group[0].fmax / 1e3:g} kN)", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    return _save(fig, out, "fig34_beds_contacts_time.png")


def _extreme_lines(ax, group: list[Case], name: str, labels: list[str], scale: float = 1.0) -> None:
    for colour, case, label in zip(_colours(len(group)), group, labels):
        for level, ls in ((1, "-"), (0, ":")):
            k, v = extremes(case.data, name, level)
            ax.plot(
                k + (0.5 if level else 0.0) + 1,
                scale * v,
                ls=ls,
                color=colour,
                marker=".",
                label=label if level else None,
            )


def group_contacts_extremes(group: list[Case], out: Path, fig_no: int, labels: list[str], title: str) -> Path:
    """Figures 35 (beds) and 37 (amplitudes): contacts at maximum (solid) and minimum (dotted) load."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    _extreme_lines(ax, group, "sample_contacts", labels)
    ax.set(xlabel="load cycle [-]", ylabel="sleeper-ballast contacts [-]")
    ax.set_title(f"Fig. {fig_no}: {title}; solid at maximum, dotted at minimum load", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    name = "fig35_beds_contacts_extremes.png" if fig_no == 35 else "fig37_amplitude_contacts.png"
    return _save(fig, out, name)


def group_settlement(group: list[Case], out: Path, fig_no: int, labels: list[str], title: str) -> Path:
    """Figures 36 (beds) and 38 (amplitudes): left (solid) and right (dotted) railhead settlement."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, case, label in zip(_colours(len(group)), group, labels):
        t = case.data["sample_time"].values.ravel()
        order = np.argsort(t)
        for name, ls in (("settlement_left", "-"), ("settlement_right", ":")):
            s = case.data[name].values.ravel()[order]
            keep = np.isfinite(s) & np.isfinite(t[order])
            ax.plot(t[order][keep], 1e3 * s[keep], ls=ls, color=colour, label=label if ls == "-" else None)
    ax.set(xlabel="time since start of cyclic loading [s]", ylabel="settlement [mm]")
    ax.set_title(f"Fig. {fig_no}: {title}; solid left, dotted right railhead", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    name = "fig36_beds_settlement.png" if fig_no == 36 else "fig38_amplitude_settlement.png"
    return _save(fig, out, name)


def group_deflection(group: list[Case], out: Path, railhead_x: float | None) -> Path:
    """The beds' sleeper shapes at the first (dotted) and last (solid) peak, each profile minus
    its mean railhead height: a W has the centre and the ends above zero, an arch the centre
    above and the ends below (the thesis shows one bed's, figure 30, and states a W for all)."""
    x = station_axis(group[0].data, "x", "deflection_x") if group else np.zeros(0)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, case in zip(_colours(len(group)), group):
        _, z = extremes(case.data, "deflection_z", 1)
        if not len(z) or railhead_x is None:
            continue
        for prof, ls in ((z[0], ":"), (z[-1], "-")):
            rail = 0.5 * (np.interp(-railhead_x, x, prof) + np.interp(railhead_x, x, prof))
            ax.plot(x, 1e3 * (prof - rail), ls=ls, color=colour, label=f"bed {case.seed}" if ls == "-" else None)
    ax.axhline(0.0, color="k", lw=0.6)
    _railheads(ax, railhead_x)
    ax.set(xlabel="x along the sleeper [m]", ylabel="bottom height above the railheads [mm]")
    fmax = f" ({group[0].fmax / 1e3:g} kN)" if group else ""
    ax.set_title(f"Sleeper shape at the first (dotted) and last (solid) peak, per bed{fmax}", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    return _save(fig, out, "beds_deflection_max.png")


def amplitude_pressure(group: list[Case], out: Path, railhead_x: float | None) -> Path:
    """Figure 39: pressure at the maximum load of the last cycle, one line per F_max."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, case in zip(_colours(len(group)), group):
        xb = station_axis(case.data, "bin", "pressure_x")
        k, p = extremes(case.data, "pressure", 1)
        if len(k):
            ax.step(
                xb, p[-1] / 1e3, where="mid", color=colour, lw=1.4, label=f"{case.fmax / 1e3:g} kN (cycle {k[-1] + 1})"
            )
    _railheads(ax, railhead_x)
    ax.set(xlabel="x along the sleeper [m]", ylabel="pressure [kPa]")
    ax.set_title("Fig. 39: pressure at the maximum load of the last cycle", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out, "fig39_amplitude_pressure.png")


def floor_pressure(group: list[Case], out: Path, railhead_x: float | None) -> Path:
    """Pressure of the ballast on the box floor at the maximum load of the last cycle, one line
    per case (what an under-ballast mat spreads)."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for colour, case in zip(_colours(len(group)), group):
        xf = station_axis(case.data, "fx", "floor_x")
        k, p = extremes(case.data, "floor_pressure", 1)
        if len(k):
            ax.step(xf, p[-1] / 1e3, where="mid", color=colour, lw=1.4, label=f"{case.label} (cycle {k[-1] + 1})")
    _railheads(ax, railhead_x)
    ax.set(xlabel="x along the box [m]", ylabel="floor pressure [kPa]")
    ax.set_title("pressure on the box floor at the maximum load of the last cycle", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, out, "floor_pressure.png")


def bed_table_chart(group: list[Case], out: Path) -> Path:
    """Table 7 as a chart: bed mass, height, clump count and porosity per bed, thesis range shaded."""
    quantities = (
        ("bed_mass", "mass [kg]", 1.0, "mass_kg"),
        ("bed_height", "height [mm]", 1e3, "height_mm"),
        ("bed_clumps", "clumps [-]", 1.0, "clumps"),
        ("bed_porosity", "porosity [-]", 1.0, "porosity"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(10, 2.8))
    seeds = [c.seed for c in group]
    for ax, (name, label, scale, thesis_key) in zip(axes, quantities):
        values = [scale * c.bed_value(name) for c in group]
        ax.plot(seeds, values, "o", color="k", label="this study")
        ref = [row[thesis_key] for row in THESIS_TABLE7]
        ax.axhspan(min(ref), max(ref), color="tab:orange", alpha=0.3, label="thesis table 7")
        ax.set(xlabel="bed seed", title=label)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Table 7: bed properties after preparation", fontsize=9)
    return _save(fig, out, "table7_beds.png")


def plastic_maps(group: list[Case], out: Path, railhead_x: float | None) -> Path:
    """Where the load phase's plastic work is done (CDM): one map per case, along the box (x)
    and with height (z), in J per bin."""
    n = max(len(group), 1)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n + 0.6), squeeze=False)
    for ax, case in zip(axes[:, 0], group):
        x, z = case.data["plastic_x"].values, case.data["plastic_z"].values
        grid = np.nan_to_num(case.data["plastic_map"].values)
        dx, dz = x[1] - x[0], z[1] - z[0]
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="Greys",
                       extent=(x[0] - dx / 2, x[-1] + dx / 2, z[0] - dz / 2, z[-1] + dz / 2))  # fmt: skip
        fig.colorbar(im, ax=ax, label="J")
        _railheads(ax, railhead_x)
        ax.set(ylabel="z [m]")
        ax.set_title(case.label, fontsize=8)
    axes[-1, 0].set(xlabel="x along the box [m]")
    if not group:
        axes[0, 0].text(0.5, 0.5, "no plastic work (linear law)", ha="center", transform=axes[0, 0].transAxes)
    fig.suptitle("plastic work of the load phase", fontsize=9)
    return _save(fig, out, "plastic_work_map.png")


def long_runs(group: list[Case], out: Path) -> Path:
    """Long runs: settlement against the cycle number on linear and log axes, the settlement
    rate per cycle, and the contacts at maximum load with their saturation cycle."""
    from .long_runs import long_numbers, rate_per_cycle, settlement_by_cycle

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    for colour, case in zip(_colours(len(group)), group):
        n_after, s_after = settlement_by_cycle(case, 0)
        n_max, s_max = settlement_by_cycle(case, 1)
        for ax in axes[0]:
            ax.plot(n_after, 1e3 * s_after, color=colour, label=f"{case.label}, after the cycle")
            ax.plot(n_max, 1e3 * s_max, color=colour, ls=":", label=f"{case.label}, at maximum")
        rate = rate_per_cycle(s_after)
        axes[1, 0].plot(n_after[1:], 1e3 * np.abs(rate), color=colour, marker=".", ms=2, lw=0.8, label=case.label)
        k, counts = extremes(case.data, "sample_contacts", 1)
        axes[1, 1].plot(k + 1, counts, color=colour, lw=0.8, label=case.label)
        sat = long_numbers(case)["contacts_saturation_cycle"]
        if np.isfinite(sat):
            axes[1, 1].axvline(sat, color=colour, ls="--", lw=0.8)
    axes[0, 0].set(xlabel="load cycle N [-]", ylabel="settlement [mm]", title="settlement (linear)")
    axes[0, 1].set(xlabel="load cycle N [-]", ylabel="settlement [mm]", title="settlement (log N)", xscale="log")
    axes[1, 0].set(xlabel="load cycle N [-]", ylabel="|settlement of cycle N| [mm]", title="settlement rate",
                   xscale="log", yscale="log")  # fmt: skip
    axes[1, 1].set(xlabel="load cycle N [-]", ylabel="contacts at maximum load [-]",
                   title="contact count (dashed: saturated from)")  # fmt: skip
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.title.set_fontsize(9)
    axes[0, 0].legend(fontsize=6)
    return _save(fig, out, "long_runs.png")


def variants(groups: dict[str, list[Case]], out: Path, railhead_x: float | None) -> Path:
    """The variants of a study (report/variants.py) side by side: settlement and contacts per
    cycle, the sleeper's and the floor's pressure at the last maximum; a colour per variant,
    a line style per bed."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    styles = ["-", "--", ":", "-."]
    for colour, (name, cases) in zip((plt.cm.tab10(i % 10) for i in range(len(groups))), groups.items()):
        for i, case in enumerate(cases):
            ls = styles[i % len(styles)]
            label = f"{name}, bed {case.seed}"
            cl, sl = extremes(case.data, "settlement_left", 0)
            _, sr = extremes(case.data, "settlement_right", 0)
            axes[0, 0].plot(cl, 1e3 * 0.5 * (sl + sr), ls=ls, color=colour, marker=".", label=label)
            cn, n = extremes(case.data, "sample_contacts", 1)
            axes[0, 1].plot(cn + 1, n, ls=ls, color=colour, marker=".", label=label)
            for ax, var, coord, xvar in ((axes[1, 0], "pressure", "bin", "pressure_x"),
                                         (axes[1, 1], "floor_pressure", "fx", "floor_x")):  # fmt: skip
                if var not in case.data:
                    continue
                _, p = extremes(case.data, var, 1)
                if len(p):
                    ax.step(station_axis(case.data, coord, xvar), p[-1] / 1e3, where="mid", ls=ls, color=colour,
                            label=label)  # fmt: skip
    axes[0, 0].set(xlabel="cycle (minimum after it) [-]", ylabel="settlement, mean of railheads [mm]")
    axes[0, 1].set(xlabel="cycle [-]", ylabel="contacts at maximum load [-]")
    axes[1, 0].set(xlabel="x along the sleeper [m]", ylabel="sleeper pressure, last maximum [kPa]")
    axes[1, 1].set(xlabel="x along the box [m]", ylabel="floor pressure, last maximum [kPa]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        _railheads(ax, railhead_x)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("variants of the study: " + " vs ".join(groups), fontsize=9)
    return _save(fig, out, "variants.png")
