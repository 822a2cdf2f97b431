"""``sleeperstudy calibrate``: node density and node Young's modulus of the PFM sleeper.

The lead registers :func:`calibrate_command` in the app (``app.command("calibrate")``); it is
a plain Typer command body, heavy imports inside so ``--help`` stays instant.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ..config.models import Cantilever, Sleeper
from .common import UserError, clean_errors, emit

_S, _C = Sleeper(), Cantilever()  # the defaults: config/models.py's thesis sleeper and cantilever


def calibrate_command(
    target_mass: float = typer.Option(_C.target_mass, min=0.0, help="sleeper mass to reproduce [kg]"),
    e_real: float = typer.Option(_C.E_real, "--e-real", min=0.0, help="Young's modulus of the real sleeper [Pa]"),
    width: float = typer.Option(_S.width, min=0.0, help="sleeper width (y) [m]"),
    height: float = typer.Option(_S.height, min=0.0, help="sleeper height (z) [m]"),
    length: float = typer.Option(_S.length, min=0.0, help="sleeper length (x) [m]"),
    stations: int = typer.Option(_S.stations, min=2, max=1001, help="nodes per long edge [-]"),
    node_radius: float = typer.Option(_S.node_radius, min=0.0, help="node / connection radius R [m]"),
    nu: float = typer.Option(_S.internal.nu, min=0.0, max=0.5, help="Poisson's ratio of the node material [-]"),
    force: float = typer.Option(_C.force, min=0.0, help="cantilever tip load [N]"),
    dynamic: bool = typer.Option(True, "--dynamic/--no-dynamic", help="also run the dynamic cantilever"),
    profile: bool = typer.Option(False, "--profile", help="print the station-by-station deflection"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
    out: str = typer.Option("", "--out", help="store the result as JSON in this file"),
) -> None:
    """Calibrate rho_node and E_node three ways: analytic, static solve, dynamic cantilever
    (3x the sleeper length, clamped, ``force`` at the tip), against Euler-Bernoulli."""
    with clean_errors():
        from ..sleeper.calibrate import calibrate

        if min(target_mass, e_real, width, height, length, node_radius, force) <= 0:
            raise UserError("target mass, E_real, width, height, length, node radius and force must be > 0")
        if node_radius >= 0.5 * min(width, height):
            raise UserError(f"node radius {node_radius} m must be below half the width and height")
        internal = _S.internal.model_copy(update={"nu": nu})
        sleeper = _S.model_copy(update=dict(length=length, width=width, height=height, stations=stations,
                                            node_radius=node_radius, internal=internal))  # fmt: skip
        cantilever = _C.model_copy(update=dict(target_mass=target_mass, E_real=e_real, force=force))
        cal = calibrate(sleeper, cantilever, dynamic=dynamic)
        data = cal.asdict()
        if out:
            path = Path(out)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(data, indent=2, default=float))
        st, dyn = cal.static, cal.dynamic
        lines = [
            f"sleeper {length} x {width} x {height} m, {stations} stations, R = {node_radius * 1e3:.3g} mm",
            f"node density      {cal.rho_node:12.1f} kg/m3  (mass check {cal.mass_check:.3f} kg)",
            f"E_node analytic   {cal.E_analytic / 1e9:12.2f} GPa  (E_real I_real / (4 pi R^2 (H/2)^2))",
            f"E_node static     {cal.E_static / 1e9:12.2f} GPa  (linear solve, {st['wall_time'] * 1e3:.0f} ms)",
        ]
        if dyn is not None:
            lines.append(
                f"E_node dynamic    {cal.E_dynamic / 1e9:12.2f} GPa  ({dyn['steps']} steps, {dyn['wall_time']:.1f} s,"
                " geometric nonlinearity included)"
            )
        lines.append(f"Euler-Bernoulli tip {st['tip_EB']:.5f} m (F L^3 / (3 E_real I_real), L = {3 * length:g} m)")
        lines.append(f"static  tip {st['tip']:.5f} m ({st['tip_error']:+.3%}), profile rms {st['profile_rms']:.3%}")
        if dyn is not None:
            lines.append(
                f"dynamic tip {dyn['tip']:.5f} m ({dyn['tip_error']:+.3%}), profile rms {dyn['profile_rms']:.3%}"
                " (at E_static)"
            )
        if profile:
            ref = dyn if dyn is not None else st
            lines.append("    x [m]    w_EB [m]    w [m]    error")
            for x, w_eb, w in zip(ref["x"], ref["w_EB"], ref["w"]):
                lines.append(f"  {x:7.3f}  {w_eb:9.5f}  {w:9.5f}  {(w - w_eb) / st['tip_EB']:+.3%}")
        if out:
            lines.append(f"stored in {out}")
        emit(data, as_json, "\n".join(lines))
